#include "headless_chromium.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace meshreel::web_test {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::string find_executable() {
  if (const char* e = std::getenv("MESHREEL_CHROMIUM"); e && *e) return e;
  const char* path = std::getenv("PATH");
  if (!path) return {};
  for (const char* name : {"chromium", "chromium-browser", "google-chrome", "google-chrome-stable"}) {
    std::stringstream dirs(path);
    std::string dir;
    while (std::getline(dirs, dir, ':')) {
      const fs::path p = fs::path(dir) / name;
      if (::access(p.c_str(), X_OK) == 0) return p.string();
    }
  }
  return {};
}

double seconds_left(Clock::time_point deadline) {
  return std::chrono::duration<double>(deadline - Clock::now()).count();
}

std::string base64_decode(const std::string& in) {
  auto value = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::string out;
  uint32_t acc = 0;
  int bits = 0;
  for (char c : in) {
    const int v = value(c);
    if (v < 0) continue;
    acc = (acc << 6) | uint32_t(v);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += char((acc >> bits) & 0xFF);
    }
  }
  return out;
}

}  // namespace

std::unique_ptr<HeadlessChromium> HeadlessChromium::start(const ChromiumOptions& o, std::string& why_not) {
  // A browser that exits mid-write must fail the call, not kill the test with SIGPIPE.
  ::signal(SIGPIPE, SIG_IGN);
  std::unique_ptr<HeadlessChromium> b(new HeadlessChromium());
  b->exe_ = find_executable();
  if (b->exe_.empty()) {
    why_not = "no chromium on PATH (scripts/setup installs Debian's chromium; or set MESHREEL_CHROMIUM)";
    return nullptr;
  }
  b->profile_dir_ = (fs::temp_directory_path() / ("meshreel_chromium_" + std::to_string(::getpid()) + "_" +
                                                  std::to_string(Clock::now().time_since_epoch().count())))
                        .string();
  const std::string log_path = b->profile_dir_ + ".log";
  int in[2], out[2];
  if (::pipe2(in, O_CLOEXEC) != 0 || ::pipe2(out, O_CLOEXEC) != 0) {
    why_not = "cannot create pipes for chromium";
    return nullptr;
  }
  std::vector<std::string> args = {
      b->exe_, "--headless", "--no-sandbox", "--remote-debugging-pipe", "--user-data-dir=" + b->profile_dir_,
      // Software WebGL: the test machines have no GPU; SwiftShader is Chromium's own rasteriser.
      "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-first-run",
      "--no-default-browser-check", "--disable-extensions", "--disable-background-networking",
      "--disable-component-update", "--mute-audio", "--hide-scrollbars",
      "--window-size=" + std::to_string(o.width_px) + "," + std::to_string(o.height_px)};
  if (o.allow_file_access) args.push_back("--allow-file-access-from-files");
  args.push_back("about:blank");
  const pid_t pid = ::fork();
  if (pid < 0) {
    why_not = "cannot fork";
    return nullptr;
  }
  if (pid == 0) {
    // Its own process group, so that the browser's helper processes go with it if it must be killed.
    ::setpgid(0, 0);
    // Moved out of the way first: a pipe end may already sit on fd 3 or 4, where dup2 would keep its
    // close-on-exec flag (or overwrite the other end).
    const int cmd = ::fcntl(in[0], F_DUPFD_CLOEXEC, 10), reply = ::fcntl(out[1], F_DUPFD_CLOEXEC, 10);
    ::dup2(cmd, 3);
    ::dup2(reply, 4);
    const int devnull = ::open("/dev/null", O_RDWR);
    const int log = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(devnull, 0);
    ::dup2(devnull, 1);
    ::dup2(log >= 0 ? log : devnull, 2);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  ::close(in[0]);
  ::close(out[1]);
  b->pid_ = pid;
  b->to_browser_ = in[1];
  b->from_browser_ = out[0];
  ::fcntl(b->from_browser_, F_SETFL, ::fcntl(b->from_browser_, F_GETFL) | O_NONBLOCK);

  std::string err;
  auto targets = b->call("Target.getTargets", nlohmann::json::object(), false, o.start_timeout_s, err);
  if (!targets) {
    std::ifstream log(log_path);
    std::string text((std::istreambuf_iterator<char>(log)), {});
    if (text.size() > 1500) text = "..." + text.substr(text.size() - 1500);
    why_not = b->exe_ + " did not start or answer (" + err + "); its stderr:\n" + text;
    return nullptr;
  }
  std::string target;
  for (const auto& t : (*targets)["targetInfos"]) {
    if (t.value("type", "") == "page") target = t.value("targetId", "");
  }
  if (target.empty()) {
    why_not = b->exe_ + " has no page to drive";
    return nullptr;
  }
  auto attached = b->call("Target.attachToTarget", {{"targetId", target}, {"flatten", true}}, false, 10, err);
  if (!attached) {
    why_not = "cannot attach to the page (" + err + ")";
    return nullptr;
  }
  b->session_ = (*attached)["sessionId"].get<std::string>();
  for (const char* m : {"Page.enable", "Runtime.enable"}) {
    if (!b->call(m, nlohmann::json::object(), true, 10, err)) {
      why_not = std::string(m) + " failed (" + err + ")";
      return nullptr;
    }
  }
  // The viewport exactly as asked: --window-size counts the (invisible) browser frame.
  if (!b->call("Emulation.setDeviceMetricsOverride",
               {{"width", o.width_px}, {"height", o.height_px}, {"deviceScaleFactor", 1}, {"mobile", false}},
               true, 10, err)) {
    why_not = "cannot set the viewport (" + err + ")";
    return nullptr;
  }
  return b;
}

HeadlessChromium::~HeadlessChromium() {
  if (pid_ > 0) {
    std::string err;
    if (to_browser_ >= 0) call("Browser.close", nlohmann::json::object(), false, 3, err);
    bool exited = false;
    for (int i = 0; i < 100 && !exited; ++i) {
      exited = ::waitpid(pid_, nullptr, WNOHANG) == pid_;
      if (!exited) ::usleep(50000);
    }
    if (!exited) {
      ::kill(-pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  if (to_browser_ >= 0) ::close(to_browser_);
  if (from_browser_ >= 0) ::close(from_browser_);
  std::error_code ec;
  if (!profile_dir_.empty()) {
    fs::remove_all(profile_dir_, ec);
    fs::remove(profile_dir_ + ".log", ec);
  }
}

bool HeadlessChromium::read_messages(double timeout_s) {
  pollfd p{from_browser_, POLLIN, 0};
  if (::poll(&p, 1, int(std::max(0.0, timeout_s) * 1000)) <= 0) return false;
  char chunk[65536];
  bool any = false;
  for (;;) {
    const ssize_t n = ::read(from_browser_, chunk, sizeof chunk);
    if (n > 0) {
      buffer_.append(chunk, size_t(n));
      any = true;
      continue;
    }
    if (n == 0 && !any) return false;  // the browser closed the pipe
    break;
  }
  size_t end;
  while ((end = buffer_.find('\0')) != std::string::npos) {
    nlohmann::json m = nlohmann::json::parse(buffer_.substr(0, end), nullptr, false);
    buffer_.erase(0, end + 1);
    if (m.is_discarded()) continue;
    (m.contains("id") ? replies_ : events_).push_back(std::move(m));
  }
  return true;
}

std::optional<nlohmann::json> HeadlessChromium::call(const std::string& method, const nlohmann::json& params,
                                                     bool in_page, double timeout_s, std::string& error) {
  const int id = next_id_++;
  nlohmann::json msg = {{"id", id}, {"method", method}, {"params", params}};
  if (in_page) msg["sessionId"] = session_;
  const std::string text = msg.dump() + '\0';
  for (size_t done = 0; done < text.size();) {
    const ssize_t n = ::write(to_browser_, text.data() + done, text.size() - done);
    if (n <= 0) {
      error = method + ": the browser's pipe is closed";
      return std::nullopt;
    }
    done += size_t(n);
  }
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  for (;;) {
    for (auto it = replies_.begin(); it != replies_.end(); ++it) {
      if ((*it)["id"] == id) {
        nlohmann::json r = std::move(*it);
        replies_.erase(it);
        if (r.contains("error")) {
          error = method + ": " + r["error"].dump();
          return std::nullopt;
        }
        return r["result"];
      }
    }
    const double left = seconds_left(deadline);
    if (left <= 0 || !read_messages(left)) {
      error = method +
              (left <= 0 ? ": no answer in " + std::to_string(timeout_s) + " s" : ": the browser exited");
      return std::nullopt;
    }
  }
}

bool HeadlessChromium::navigate(const std::string& url, double timeout_s, std::string& error) {
  // Through about:blank, so that a URL differing from the current one only after '#' still loads afresh
  // (a fragment change alone fires no load event).
  if (url != "about:blank" && !navigate("about:blank", timeout_s, error)) return false;
  events_.clear();
  auto r = call("Page.navigate", {{"url", url}}, true, timeout_s, error);
  if (!r) return false;
  if (r->contains("errorText")) {
    error = url + ": " + (*r)["errorText"].get<std::string>();
    return false;
  }
  const auto deadline =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(timeout_s));
  for (;;) {
    for (const auto& e : events_) {
      if (e.value("method", "") == "Page.loadEventFired") return true;
    }
    const double left = seconds_left(deadline);
    if (left <= 0 || !read_messages(left)) {
      error = url + ": no load event in " + std::to_string(timeout_s) + " s";
      return false;
    }
  }
}

std::optional<nlohmann::json> HeadlessChromium::evaluate(const std::string& expression, double timeout_s,
                                                         std::string& error) {
  auto r =
      call("Runtime.evaluate", {{"expression", expression}, {"awaitPromise", true}, {"returnByValue", true}},
           true, timeout_s, error);
  if (!r) return std::nullopt;
  if (r->contains("exceptionDetails")) {
    error = "the page threw: " + (*r)["exceptionDetails"].dump();
    return std::nullopt;
  }
  const auto& v = (*r)["result"];
  return v.contains("value") ? v["value"] : nlohmann::json();
}

std::optional<std::string> HeadlessChromium::screenshot_png(std::string& error) {
  auto r = call("Page.captureScreenshot", {{"format", "png"}}, true, 30, error);
  if (!r) return std::nullopt;
  return base64_decode((*r)["data"].get<std::string>());
}

std::string HeadlessChromium::page_log() const {
  std::string out;
  for (const auto& e : events_) {
    const std::string m = e.value("method", "");
    if (m == "Runtime.exceptionThrown" || m == "Runtime.consoleAPICalled")
      out += e["params"].dump().substr(0, 800) + "\n";
  }
  return out;
}

}  // namespace meshreel::web_test
