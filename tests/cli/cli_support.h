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

// An empty folder <tmp>/<prefix><name>_<pid>, emptied first if a previous run left it.
inline std::filesystem::path fresh_temp_dir(const std::string& prefix, const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path d = fs::temp_directory_path() / (prefix + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

}  // namespace meshreel::cli_test
