// When the virtual sensor delivers each frame: like a real sensor, at its rate and on a fixed clock. Frame k is
// due k periods after the first frame was ready, never earlier; a frame delivered a little late (the host
// oversleeping, a slow image read) is followed by the next on the same clock, so the rate stays exact instead
// of drifting. A frame that is late by a whole period or more (a mesh that takes longer than a period to
// render) restarts the clock from its own delivery: such a source runs at the rate it can, with no burst of
// catch-up frames.
#pragma once

#include <chrono>

namespace meshreel::capture {

class FramePacer {
 public:
  using clock = std::chrono::steady_clock;

  explicit FramePacer(double fps)
      : period_(std::chrono::duration_cast<clock::duration>(std::chrono::duration<double>(1.0 / fps))) {}

  // The time to deliver the next frame, which was ready at `ready` (the first call starts the clock there).
  clock::time_point due(clock::time_point ready) {
    if (!started_) {
      started_ = true;
      due_ = ready;
    }
    return due_;
  }
  // The frame due() was asked for went out at `sent`: schedules the one after it.
  void delivered(clock::time_point sent) { due_ = (sent - due_ >= period_) ? sent + period_ : due_ + period_; }

  clock::duration period() const { return period_; }

 private:
  clock::duration period_;
  clock::time_point due_{};
  bool started_ = false;
};

}  // namespace meshreel::capture
