// A progress bar on stderr when it is a terminal; silent otherwise (logs and pipes stay clean).
#pragma once

#include <chrono>
#include <string>
#include <string_view>

#include "meshreel/progress.h"

namespace meshreel::cli {

class ProgressBar {
 public:
  explicit ProgressBar(std::string label);
  ~ProgressBar();
  // Draws at most ~20 times a second; always returns true (the CLI cancels with Ctrl-C).
  bool update(double fraction, std::string_view stage);
  void finish();
  ProgressFn callback();
  static bool enabled();

 private:
  std::string label_;
  bool active_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point last_{};
  std::chrono::steady_clock::time_point start_;
};

}  // namespace meshreel::cli
