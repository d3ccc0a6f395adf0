// The messages panel's model: every message with its wall-clock time. Errors are also mirrored to stderr
// so automated runs (--screenshot) leave a trace without anyone looking at the window.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace meshreel::app {

enum class LogLevel { Info, Warning, Error };

struct LogEntry {
  std::chrono::system_clock::time_point time;
  LogLevel level = LogLevel::Info;
  std::string text;
};

class Log {
 public:
  void info(std::string text) { add(LogLevel::Info, std::move(text)); }
  void warning(std::string text) { add(LogLevel::Warning, std::move(text)); }
  void error(std::string text) { add(LogLevel::Error, std::move(text)); }
  void add(LogLevel level, std::string text);

  const std::vector<LogEntry>& entries() const { return entries_; }
  void clear() { entries_.clear(); }
  // Number of errors ever logged: the banner shows the newest one until dismissed.
  size_t error_count() const { return error_count_; }

  bool mirror_to_stderr = true;

 private:
  std::vector<LogEntry> entries_;
  size_t error_count_ = 0;
};

// "14:03:27" in local time.
std::string format_clock(std::chrono::system_clock::time_point time);
const char* log_level_name(LogLevel level);

}  // namespace meshreel::app
