// Headless Chromium driven through the DevTools protocol over a pipe (--remote-debugging-pipe: commands in on
// fd 3, replies out on fd 4, each a JSON object ended by a NUL byte). Used by the web player's tests and its
// benchmark. Plain --dump-dom and --screenshot are not enough: they take the page at its load event, and the
// player's decoder answers from a WebWorker after that; here a test waits for the page to say it is done.
#pragma once

#include <sys/types.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace meshreel::web_test {

struct ChromiumOptions {
  int width_px = 640;  // the page's viewport
  int height_px = 480;
  bool allow_file_access =
      false;  // let file:// pages fetch file:// URLs (the player folder without a server)
  double start_timeout_s = 120.0;  // a hang guard: a loaded machine starts a browser slowly
};

class HeadlessChromium {
 public:
  // Starts the browser (the first of $MESHREEL_CHROMIUM, chromium, chromium-browser, google-chrome on PATH)
  // with software WebGL (SwiftShader). Null, with the reason in `why_not`, when it is not installed or does
  // not answer: the caller skips.
  static std::unique_ptr<HeadlessChromium> start(const ChromiumOptions& options, std::string& why_not);
  ~HeadlessChromium();  // closes the browser; kills its process group if it does not exit in 5 s
  HeadlessChromium(const HeadlessChromium&) = delete;
  HeadlessChromium& operator=(const HeadlessChromium&) = delete;

  // Loads `url` afresh and waits for its load event. False with `error` set on failure or timeout.
  bool navigate(const std::string& url, double timeout_s, std::string& error);
  // Evaluates a JavaScript expression in the page, awaiting it when it is a promise, and returns its value
  // (returnByValue). Empty with `error` set when it throws or does not settle within `timeout_s`.
  std::optional<nlohmann::json> evaluate(const std::string& expression, double timeout_s, std::string& error);
  // The viewport as PNG bytes.
  std::optional<std::string> screenshot_png(std::string& error);
  // Exceptions and console messages the page reported since the last navigate, one per line.
  std::string page_log() const;
  const std::string& executable() const { return exe_; }

 private:
  HeadlessChromium() = default;
  // Sends one command and waits for its reply; events seen meanwhile are kept in events_.
  std::optional<nlohmann::json> call(const std::string& method, const nlohmann::json& params, bool in_page,
                                     double timeout_s, std::string& error);
  bool read_messages(double timeout_s);  // false on timeout or a closed pipe

  std::string exe_;
  std::string profile_dir_;
  pid_t pid_ = -1;
  int to_browser_ = -1, from_browser_ = -1;
  std::string session_;
  std::string buffer_;
  std::vector<nlohmann::json> replies_, events_;
  int next_id_ = 1;
};

}  // namespace meshreel::web_test
