// Shared by the CLI test files: run the real `meshreel` (or any shell command) and capture what a user sees.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>

namespace meshreel::cli_test {

struct CliRun {
  int exit_code = -1;
  std::string out;  // stdout and stderr together
};

// Runs `cmd` through the shell with stderr folded into stdout.
inline CliRun run_shell(const std::string& cmd) {
  CliRun r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// Runs the meshreel executable under test with `args` (a shell fragment).
inline CliRun run_cli(const std::string& args) { return run_shell(std::string(MESHREEL_CLI_EXE) + " " + args); }

// Runs `args` and expects the exit code and, when `text` is not empty, that text in what it printed.
inline CliRun expect_cli(const std::string& args, int exit_code, const std::string& text = {}) {
  CliRun r = run_cli(args);
  EXPECT_EQ(r.exit_code, exit_code) << args << "\n" << r.out;
  if (!text.empty()) {
    EXPECT_NE(r.out.find(text), std::string::npos) << args << "\n" << r.out;
  }
  return r;
}

// Runs the Khronos glTF-Validator (tests/tools/validate_gltf.js through node) on `path` and expects it to
// find 0 errors. Returns false without checking anything when node or the validator is not installed, with
// the reason in `why_not` (the caller skips: GTEST_SKIP() << why_not).
inline bool expect_valid_gltf(const std::string& path, std::string& why_not) {
  if (run_shell("command -v node").exit_code != 0) {
    why_not = "node is not installed: glTF-Validator not run";
    return false;
  }
  const std::string tools = std::string(MESHREEL_SOURCE_DIR) + "/tests/tools";
  if (!std::filesystem::exists(tools + "/node_modules/gltf-validator")) {
    why_not = "gltf-validator is not installed (scripts/setup runs npm ci --prefix tests/tools)";
    return false;
  }
  const CliRun v = run_shell("node " + tools + "/validate_gltf.js \"" + path + "\"");
  EXPECT_EQ(v.exit_code, 0) << path << "\n" << v.out;
  EXPECT_NE(v.out.find("errors 0 "), std::string::npos) << path << "\n" << v.out;
  return true;
}

// An empty folder <tmp>/<prefix><name>_<pid>, emptied first if a previous run left it.
inline std::filesystem::path fresh_temp_dir(const std::string& prefix, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / (prefix + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace meshreel::cli_test
