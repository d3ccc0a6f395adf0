// What the fuzz harnesses share. The readers take paths (they stat, map and name the file in their errors),
// so each input is written to a file in a private scratch folder, named with the extension that picks the
// reader; inputs made of several files (OBJ + MTL, a COLMAP model) are split at kPartSeparator.
//
// Every harness is built twice: with clang's libFuzzer by scripts/fuzz (long runs), and with replay_main.cpp
// into the sanitizer build, where ctest replays the committed corpus and the crashes found so far.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace meshreel::fuzz {

inline constexpr std::string_view kPartSeparator = "\n@@meshreel-fuzz-part@@\n";

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    namespace fs = std::filesystem;
    std::error_code ec;
    // /dev/shm: a fuzzer writes each of its millions of inputs; keep that off the disk.
    const fs::path base = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    fs::path d = base / ("meshreel-fuzz-" + std::to_string(::getpid()));
    fs::create_directories(d, ec);
    std::atexit([] {
      std::error_code e;
      fs::remove_all(scratch_dir(), e);
    });
    return d;
  }();
  return dir;
}

inline std::string write_file(const std::string& name, std::string_view bytes) {
  const std::filesystem::path p = scratch_dir() / name;
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
  return p.string();
}

inline void remove_file(const std::string& name) {
  std::error_code ec;
  std::filesystem::remove(scratch_dir() / name, ec);
}

// The input cut at kPartSeparator into at most `max_parts` pieces (the last keeps any further separators).
inline std::vector<std::string_view> split_parts(const uint8_t* data, size_t size, size_t max_parts) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string_view> parts;
  while (parts.size() + 1 < max_parts) {
    const size_t at = rest.find(kPartSeparator);
    if (at == std::string_view::npos) break;
    parts.push_back(rest.substr(0, at));
    rest.remove_prefix(at + kPartSeparator.size());
  }
  parts.push_back(rest);
  return parts;
}

}  // namespace meshreel::fuzz
