#include "meshreel/io/point_file.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "meshreel/io/ply.h"

namespace fs = std::filesystem;
using namespace meshreel;

namespace {

fs::path temp_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meshreel_pf_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write_bytes(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

std::string record(float x, float y, float z, float c) {
  std::string s(16, '\0');
  const float v[4] = {x, y, z, c};
  std::memcpy(s.data(), v, 16);  // the test host is little-endian, like the documented layout
  return s;
}

}  // namespace

TEST(PointFile, ReadsAsciiWithConfidence) {
  const fs::path d = temp_dir("ascii");
  write_bytes(d / "scan.xyzc", "# phone dump\n100 0 0 0.5\n\n0,200,0,1\n0\t0\t300\t0.25\n");
  ReadPointFileParams p;
  p.units = Unit::Millimetre;
  auto r = read_point_file((d / "scan.xyzc").string(), p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->cloud.size(), 3);
  ASSERT_TRUE(r->cloud.has_confidence());
  EXPECT_FLOAT_EQ(r->cloud.P(1, 1), 200.0f);
  EXPECT_FLOAT_EQ(r->cloud.confidence(0), 0.5f);
  EXPECT_FLOAT_EQ(r->cloud.confidence(2), 0.25f);
  EXPECT_EQ(r->format, PointFileFormat::Ascii);
}

TEST(PointFile, AsciiInMetresIsGuessedAndScaled) {
  const fs::path d = temp_dir("metres");
  write_bytes(d / "scan.txt", "0 0 0.5 1\n0.2 0.2 0.6 1\n");
  auto r = read_point_file((d / "scan.txt").string());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->file_unit, Unit::Metre);
  EXPECT_TRUE(r->unit_was_guessed);
  EXPECT_NEAR(r->cloud.P(1, 2), 600.0f, 1e-3f);
}

TEST(PointFile, BinaryRoundTripAndLayout) {
  const fs::path d = temp_dir("binary");
  write_bytes(d / "scan.bin", record(1, 2, 300, 0.75f) + record(-4, 5, 320, 0.0f));
  ReadPointFileParams p;
  p.units = Unit::Millimetre;
  auto r = read_point_file((d / "scan.bin").string(), p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->cloud.size(), 2);
  EXPECT_FLOAT_EQ(r->cloud.P(1, 0), -4.0f);
  EXPECT_FLOAT_EQ(r->cloud.confidence(0), 0.75f);
  EXPECT_FLOAT_EQ(r->cloud.confidence(1), 0.0f);

  ASSERT_TRUE(write_point_file((d / "out.xyzcb").string(), r->cloud).ok());
  EXPECT_EQ(fs::file_size(d / "out.xyzcb"), 32u);
  auto back = read_point_file((d / "out.xyzcb").string(), p);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(back->cloud.P.isApprox(r->cloud.P));
  EXPECT_TRUE(back->cloud.confidence.isApprox(r->cloud.confidence));

  ASSERT_TRUE(write_point_file((d / "out.xyzc").string(), r->cloud).ok());
  auto txt = read_point_file((d / "out.xyzc").string(), p);
  ASSERT_TRUE(txt.ok()) << txt.error().message;
  EXPECT_TRUE(txt->cloud.confidence.isApprox(r->cloud.confidence));
}

TEST(PointFile, PlyConfidenceBecomesConfidence) {
  const fs::path d = temp_dir("ply");
  write_bytes(d / "scan.ply",
              "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\n"
              "property float confidence\nend_header\n0 0 100 0.9\n10 0 100 0.1\n");
  ReadPointFileParams p;
  p.units = Unit::Millimetre;
  auto r = read_point_file((d / "scan.ply").string(), p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->cloud.has_confidence());
  EXPECT_FLOAT_EQ(r->cloud.confidence(0), 0.9f);
  EXPECT_FLOAT_EQ(r->cloud.confidence(1), 0.1f);
}

TEST(PointFile, MalformedFilesNameFileAndPosition) {
  const fs::path d = temp_dir("bad");
  struct Case {
    std::string name, content, expect;
  };
  const std::vector<Case> cases = {
      {"short.xyzc", "1 2 3 1\n4 5 6\n", "short.xyzc:2"},
      {"junk.xyzc", "1 2 3 1\n1 2 x 1\n", "junk.xyzc:2"},
      {"nan.xyzc", "# c\n1 2 nan 1\n", "nan.xyzc:2"},
      {"neg.xyzc", "1 2 3 -1\n", "neg.xyzc:1"},
      {"many.xyzc", "1 2 3 4 5\n", "many.xyzc:1"},
      {"empty.xyzc", "# nothing\n", "empty.xyzc: no points"},
      {"trunc.bin", record(1, 2, 3, 1) + std::string(7, '\0'), "byte 16"},
      {"nanbin.bin", record(1, 2, 3, 1) + record(1, std::nanf(""), 3, 1), "byte 20"},
      {"negbin.bin", record(1, 2, 3, -0.5f), "byte 12"},
      {"kind.dat", "1 2 3 4\n", "unknown point file type"},
  };
  for (const Case& c : cases) {
    write_bytes(d / c.name, c.content);
    auto r = read_point_file((d / c.name).string());
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_NE(r.error().message.find(c.name), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(c.expect), std::string::npos) << r.error().message;
  }
  auto missing = read_point_file((d / "missing.xyzc").string());
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("missing.xyzc"), std::string::npos);
}
