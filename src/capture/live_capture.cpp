// LiveCapture: one reader thread per open source, handing the newest frame to the UI thread under a mutex.
// Only the newest frame is kept (a live view wants the present, not a queue that grows while it draws).
#include "meshreel/capture/live_capture.h"

#include <algorithm>
#include <chrono>
#include <utility>

namespace meshreel::capture {

namespace {

// How long one next_frame call waits: also how long stopping the reader can take.
constexpr int kReadWaitMs = 250;

}  // namespace

LiveCapture::LiveCapture(SourceSpec spec) : spec_(std::move(spec)) {
  thread_ = std::thread([this] { loop(); });
}

LiveCapture::~LiveCapture() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

bool LiveCapture::newest(uint64_t seen, DepthFrame& out, uint64_t& number) const {
  std::lock_guard<std::mutex> lock(mutex_);
  if (frame_number_ <= seen || !frame_) return false;
  out = *frame_;
  number = frame_number_;
  return true;
}

std::optional<DepthFrame> LiveCapture::wait_newer(uint64_t& seen, int timeout_ms) const {
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait_for(lock, std::chrono::milliseconds(timeout_ms),
                    [&] { return stopping_ || failed_ || frame_number_ > seen; });
  if (frame_number_ <= seen || !frame_) return std::nullopt;
  seen = frame_number_;
  return *frame_;
}

uint64_t LiveCapture::frame_number() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return frame_number_;
}

std::vector<LiveMessage> LiveCapture::take_messages() {
  std::lock_guard<std::mutex> lock(mutex_);
  return std::exchange(messages_, {});
}

bool LiveCapture::opened() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return opened_;
}

bool LiveCapture::failed() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return failed_;
}

SourceInfo LiveCapture::info() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return info_;
}

void LiveCapture::message(bool error, std::string text) {
  std::lock_guard<std::mutex> lock(mutex_);
  messages_.push_back({error, std::move(text)});
}

bool LiveCapture::stopping() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return stopping_;
}

void LiveCapture::fail(std::string text) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    failed_ = true;
    messages_.push_back({true, std::move(text)});
  }
  changed_.notify_all();
}

void LiveCapture::loop() {
  auto opened = open_depth_source(spec_);
  if (!opened) return fail(opened.error().message);
  std::unique_ptr<DepthSource> source = std::move(opened.value());
  {
    std::lock_guard<std::mutex> lock(mutex_);
    info_ = source->info();
    opened_ = true;
    messages_.push_back({false, "capture: opened " + info_.description});
    if (info_.has_color && !info_.color_registration.empty())
      messages_.push_back({false, "capture: colour " + info_.color_registration});
  }
  const bool recording = spec_.kind == SourceKind::OniFile || spec_.kind == SourceKind::Images;
  const auto period = std::chrono::duration<double>(1.0 / std::max(1.0, info_.fps));
  auto next_due = std::chrono::steady_clock::now();
  while (!stopping()) {
    auto got = source->next_frame(kReadWaitMs);
    if (!got) {
      // Live sources may stall for a moment; a recording that fails is over.
      if (recording) {
        source->close();
        return fail(got.error().message);
      }
      message(false, "capture: " + got.error().message);
      continue;
    }
    if (!got.value()) {
      // End of a recording or folder: start again from the first frame, so the view keeps playing.
      source->close();
      auto again = open_depth_source(spec_);
      if (!again) return fail(again.error().message);
      source = std::move(again.value());
      continue;
    }
    {
      std::lock_guard<std::mutex> lock(mutex_);
      frame_ = std::make_shared<const DepthFrame>(std::move(*got.value()));
      ++frame_number_;
    }
    changed_.notify_all();
    // Files are read as fast as they decode: pace them at the recorded rate.
    if (recording) {
      next_due += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
      std::unique_lock<std::mutex> lock(mutex_);
      changed_.wait_until(lock, next_due, [&] { return stopping_; });
    }
  }
  source->close();
}

LiveFrames::LiveFrames(std::shared_ptr<const LiveCapture> live)
    : live_(std::move(live)), info_(live_->info()), seen_(live_->frame_number()) {}

Expected<std::optional<DepthFrame>> LiveFrames::next_frame(int timeout_ms) {
  auto f = live_->wait_newer(seen_, timeout_ms);
  if (!f)
    return Error{"capture: no new frame within " + std::to_string(timeout_ms) + " ms from " +
                 info_.description};
  return std::optional<DepthFrame>(std::move(*f));
}

}  // namespace meshreel::capture
