#include "log.h"

#include <cstdio>
#include <ctime>

namespace meshreel::app {

const char* log_level_name(LogLevel level) {
  switch (level) {
    case LogLevel::Info: return "info";
    case LogLevel::Warning: return "warning";
    case LogLevel::Error: return "error";
  }
  return "?";
}

std::string format_clock(std::chrono::system_clock::time_point time) {
  const std::time_t t = std::chrono::system_clock::to_time_t(time);
  std::tm local{};
  localtime_r(&t, &local);
  char text[16];
  std::strftime(text, sizeof text, "%H:%M:%S", &local);
  return text;
}

void Log::add(LogLevel level, std::string text) {
  LogEntry e{std::chrono::system_clock::now(), level, std::move(text)};
  if (mirror_to_stderr) {
    std::fprintf(stderr, "[%s] %s: %s\n", format_clock(e.time).c_str(), log_level_name(level), e.text.c_str());
  }
  if (level == LogLevel::Error) ++error_count_;
  entries_.push_back(std::move(e));
}

}  // namespace meshreel::app
