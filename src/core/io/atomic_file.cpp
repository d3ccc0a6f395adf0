#include "meshreel/io/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace meshreel {

namespace fs = std::filesystem;

namespace {

std::string temp_name_for(const std::string& path) {
  static std::atomic<unsigned> counter{0};
  std::ostringstream s;
  s << path << ".tmp-" << ::getpid() << "-" << counter++;
  return s.str();
}

// Flushes a file's data (or a folder's entries) to the disk. Without it a crash soon after the rename can
// leave the new name pointing at an empty or partial file on ext4/xfs (the rename reaches the journal
// before the data does). Filesystems that cannot sync (EINVAL: some FUSE and special files) count as done.
Status sync_to_disk(const std::string& path, bool folder) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | (folder ? O_DIRECTORY : 0));
  if (fd < 0) {
    // A folder we may not open for reading still gets its rename; only the durability is weaker.
    if (folder) return Status::Ok();
    return Error{path + ": cannot open to flush it (" + std::strerror(errno) + ")"};
  }
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0 && err != EINVAL && err != ENOTSUP) {
    return Error{path + ": flushing to disk failed (" + std::strerror(err) + ")"};
  }
  return Status::Ok();
}

}  // namespace

Status write_file_atomically(const std::string& path, const std::function<Status(std::ostream&)>& write,
                             bool binary) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Error{path + ": is a directory, not a file"};
  const std::string tmp = temp_name_for(path);
  {
    std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
    if (!out) return Error{path + ": cannot create a file there (" + std::strerror(errno) + ")"};
    Status st = write(out);
    out.flush();
    const bool good = static_cast<bool>(out);
    out.close();
    if (!st.ok() || !good || out.fail()) {
      fs::remove(tmp, ec);
      if (!st.ok()) return st;
      return Error{path + ": writing failed (disk full or I/O error)"};
    }
  }
  if (Status synced = sync_to_disk(tmp, false); !synced.ok()) {
    fs::remove(tmp, ec);
    return Error{path + ": writing failed (" + synced.error().message + ")"};
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Error{path + ": cannot replace the file (" + ec.message() + ")"};
  }
  // The rename itself is durable only once the folder's entry is on disk. Best effort: the file is
  // already in place, and a failure here must not read as "the old file is still there".
  const fs::path parent = fs::path(path).parent_path();
  (void)sync_to_disk(parent.empty() ? std::string(".") : parent.string(), true);
  return Status::Ok();
}

Expected<std::string> read_file_bytes(const std::string& path, size_t max_bytes) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return Error{path + ": no such file"};
  if (fs::is_directory(path, ec)) return Error{path + ": is a directory, not a file"};
  const auto size = fs::file_size(path, ec);
  if (ec) return Error{path + ": cannot read its size (" + ec.message() + ")"};
  if (size > max_bytes) {
    return Error{path + ": file is " + std::to_string(size) + " bytes, more than the " +
                 std::to_string(max_bytes) + " bytes accepted"};
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open (" + std::strerror(errno) + ")"};
  std::string bytes(static_cast<size_t>(size), '\0');
  in.read(bytes.data(), static_cast<std::streamsize>(size));
  if (static_cast<size_t>(in.gcount()) != size) return Error{path + ": could not read the whole file"};
  return bytes;
}

}  // namespace meshreel
