// A depth source read on its own thread, for a live view: the caller never waits on next_frame and takes only
// the newest frame. Opening happens on that thread too, because a device can take seconds to open or time
// out. Recordings and image folders are paced at their recorded rate and start again from their first frame
// at the end, so a view of them keeps playing; a live device that stalls for a moment is waited for.
// LiveFrames turns the same stream back into a DepthSource, so that static_scan combines the frames the
// view is showing (the workbench's Capture tab runs it on a job while the view goes on).
#pragma once

#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "meshreel/capture/depth_source.h"
#include "meshreel/depth_frame.h"

namespace meshreel::capture {

// A line for the caller's log: the source opened, a live source stalled, or (error) why reading stopped.
struct LiveMessage {
  bool error = false;
  std::string text;
};

class LiveCapture {
 public:
  // Starts the reader thread, which opens the source named by `spec`.
  explicit LiveCapture(SourceSpec spec);
  // Stops and joins the reader: within one next_frame wait (250 ms) plus the source's close, or once an open
  // still in progress gives up (OpenParams::timeout_ms).
  ~LiveCapture();
  LiveCapture(const LiveCapture&) = delete;
  LiveCapture& operator=(const LiveCapture&) = delete;

  // The newest frame and its number when that number is above `seen` (numbers start at 1 and grow by one
  // per frame read, so a caller that is slower than the source skips frames instead of queueing them).
  bool newest(uint64_t seen, DepthFrame& out, uint64_t& number) const;
  // Waits up to timeout_ms for a frame numbered above `seen` and moves `seen` to it; nullopt when none came,
  // or at once when the reader has failed or is stopping.
  std::optional<DepthFrame> wait_newer(uint64_t& seen, int timeout_ms) const;
  uint64_t frame_number() const;  // of the newest frame; 0 before the first
  // Messages since the last call, oldest first.
  std::vector<LiveMessage> take_messages();
  bool opened() const;      // the source opened (it may have failed since)
  bool failed() const;      // reading stopped for good; take_messages() says why
  SourceInfo info() const;  // empty until opened()
  const SourceSpec& spec() const { return spec_; }

 private:
  void loop();
  void message(bool error, std::string text);
  void fail(std::string text);
  bool stopping() const;

  const SourceSpec spec_;
  mutable std::mutex mutex_;
  mutable std::condition_variable changed_;
  std::shared_ptr<const DepthFrame> frame_;
  uint64_t frame_number_ = 0;
  SourceInfo info_;
  bool opened_ = false, failed_ = false, stopping_ = false;
  std::vector<LiveMessage> messages_;
  std::thread thread_;  // last: started once every member above exists
};

// A DepthSource over a LiveCapture that has opened: each next_frame is the first frame newer than the last
// one it returned (or than the newest at construction). close() leaves the LiveCapture running.
class LiveFrames : public DepthSource {
 public:
  explicit LiveFrames(std::shared_ptr<const LiveCapture> live);
  const SourceInfo& info() const override { return info_; }
  Expected<std::optional<DepthFrame>> next_frame(int timeout_ms) override;
  void close() override {}

 private:
  std::shared_ptr<const LiveCapture> live_;
  SourceInfo info_;
  uint64_t seen_ = 0;
};

}  // namespace meshreel::capture
