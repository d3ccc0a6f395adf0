#include "meshreel/io/atomic_file.h"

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
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    return Error{path + ": cannot replace the file (" + ec.message() + ")"};
  }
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
