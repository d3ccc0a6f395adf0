#include "meshreel/io/atomic_file.h"
#include "test_support.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace meshreel {
namespace {

using ::meshreel::test_support::TempDir;
using ::meshreel::test_support::read_text;
using ::meshreel::test_support::write_bytes;
using ::meshreel::test_support::write_text;

namespace fs = std::filesystem;

std::vector<std::string> names_in(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

TEST(WriteFileAtomically, CreatesNewFile) {
  TempDir dir;
  const std::string path = dir.file("new.txt");
  const Status s = write_file_atomically(path, [](std::ostream& out) {
    out << "hello";
    return Status::Ok();
  });
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(read_text(path), "hello");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"new.txt"});
}

TEST(WriteFileAtomically, SuccessReplacesExistingFile) {
  TempDir dir;
  const std::string path = dir.file("target.bin");
  write_text(path, "old contents that are longer than the new ones");
  const std::string payload("new\0bytes\xff", 10);
  const Status s = write_file_atomically(path, [&](std::ostream& out) {
    out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
    return Status::Ok();
  });
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(read_text(path), payload);
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"target.bin"});
}

TEST(WriteFileAtomically, CallbackErrorLeavesExistingFileAndNoTemp) {
  TempDir dir;
  const std::string path = dir.file("keep.txt");
  write_text(path, "precious");
  bool called = false;
  const Status s = write_file_atomically(path, [&](std::ostream& out) -> Status {
    called = true;
    out << "half a file";
    out.flush();
    return Error{"simulated failure half way"};
  });
  EXPECT_TRUE(called);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("simulated failure"), std::string::npos) << s.error().message;
  EXPECT_EQ(read_text(path), "precious");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"keep.txt"});
}

TEST(WriteFileAtomically, CallbackErrorWithNoExistingFileCreatesNothing) {
  TempDir dir;
  const Status s = write_file_atomically(dir.file("never.txt"), [](std::ostream& out) -> Status {
    out << "x";
    return Error{"nope"};
  });
  EXPECT_FALSE(s.ok());
  EXPECT_TRUE(names_in(dir.path()).empty());
}

TEST(WriteFileAtomically, BadStreamCountsAsFailure) {
  TempDir dir;
  const std::string path = dir.file("keep.txt");
  write_text(path, "precious");
  const Status s = write_file_atomically(path, [](std::ostream& out) {
    out << "partial";
    out.setstate(std::ios::badbit);
    return Status::Ok();
  });
  EXPECT_FALSE(s.ok());
  EXPECT_EQ(read_text(path), "precious");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"keep.txt"});
}

TEST(WriteFileAtomically, MissingFolderFailsWithoutCallingOrCreating) {
  TempDir dir;
  write_text(dir.file("other.txt"), "untouched");
  const std::string path = dir.file("no/such/dir/out.txt");
  const Status s = write_file_atomically(path, [](std::ostream& out) {
    out << "x";
    return Status::Ok();
  });
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("out.txt"), std::string::npos) << s.error().message;
  EXPECT_FALSE(fs::exists(dir.path() / "no"));
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"other.txt"});
  EXPECT_EQ(read_text(dir.file("other.txt")), "untouched");
}

TEST(WriteFileAtomically, TextModeWritesText) {
  TempDir dir;
  const std::string path = dir.file("t.txt");
  const Status s = write_file_atomically(
      path,
      [](std::ostream& out) {
        out << "a\nb\n";
        return Status::Ok();
      },
      /*binary=*/false);
  ASSERT_TRUE(s.ok());
  EXPECT_EQ(read_text(path), "a\nb\n");
}

TEST(WriteFileAtomically, RepeatedWritesLeaveOneFile) {
  TempDir dir;
  const std::string path = dir.file("r.txt");
  for (int i = 0; i < 5; ++i) {
    const Status s = write_file_atomically(path, [i](std::ostream& out) {
      out << i;
      return Status::Ok();
    });
    ASSERT_TRUE(s.ok());
  }
  EXPECT_EQ(read_text(path), "4");
  EXPECT_EQ(names_in(dir.path()), std::vector<std::string>{"r.txt"});
}

TEST(ReadFileBytes, ReadsBinaryExactly) {
  TempDir dir;
  const std::string payload("\x00\x01\x02\r\n\x1a\xff", 7);
  write_text(dir.file("b.bin"), payload);
  auto r = read_file_bytes(dir.file("b.bin"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(*r, payload);
}

TEST(ReadFileBytes, EmptyFileIsEmptyString) {
  TempDir dir;
  write_text(dir.file("e.bin"), "");
  auto r = read_file_bytes(dir.file("e.bin"));
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->empty());
}

TEST(ReadFileBytes, RefusesFilesOverTheLimit) {
  TempDir dir;
  write_text(dir.file("big.bin"), std::string(1000, 'x'));
  auto r = read_file_bytes(dir.file("big.bin"), 999);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("big.bin"), std::string::npos) << r.error().message;
  auto ok = read_file_bytes(dir.file("big.bin"), 1000);
  ASSERT_TRUE(ok.ok()) << ok.error().message;
  EXPECT_EQ(ok->size(), 1000u);
}

TEST(ReadFileBytes, MissingFileAndDirectoryAreErrors) {
  TempDir dir;
  auto missing = read_file_bytes(dir.file("ghost.bin"));
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("ghost.bin"), std::string::npos) << missing.error().message;
  fs::create_directories(dir.path() / "folder.bin");
  auto folder = read_file_bytes(dir.file("folder.bin"));
  ASSERT_FALSE(folder.ok());
  EXPECT_NE(folder.error().message.find("folder.bin"), std::string::npos) << folder.error().message;
}

}  // namespace
}  // namespace meshreel
