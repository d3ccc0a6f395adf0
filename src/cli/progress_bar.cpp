#include "progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>

namespace meshreel::cli {

bool ProgressBar::enabled() { return ::isatty(STDERR_FILENO) == 1; }

ProgressBar::ProgressBar(std::string label)
    : label_(std::move(label)), active_(enabled()), start_(std::chrono::steady_clock::now()) {}

ProgressBar::~ProgressBar() { finish(); }

bool ProgressBar::update(double fraction, std::string_view stage) {
  if (!active_ || finished_) return true;
  const auto now = std::chrono::steady_clock::now();
  if (fraction < 1.0 && now - last_ < std::chrono::milliseconds(50)) return true;
  last_ = now;
  fraction = std::clamp(fraction, 0.0, 1.0);
  constexpr int kWidth = 30;
  const int filled = int(fraction * kWidth + 0.5);
  const double secs = std::chrono::duration<double>(now - start_).count();
  std::fprintf(stderr, "\r%s [%.*s%*s] %3d%% %.1fs %-24.24s", label_.c_str(), filled,
               "##############################", kWidth - filled, "", int(fraction * 100 + 0.5), secs,
               std::string(stage).c_str());
  std::fflush(stderr);
  return true;
}

void ProgressBar::finish() {
  if (!active_ || finished_) return;
  finished_ = true;
  std::fprintf(stderr, "\r\033[K");
  std::fflush(stderr);
}

ProgressFn ProgressBar::callback() {
  return [this](double f, std::string_view s) { return update(f, s); };
}

}  // namespace meshreel::cli
