// The virtual sensor's delivery schedule (src/capture/virtual_driver/frame_pacer.h) on made-up times; the
// driver's timestamps through OpenNI2 are checked in virtual_openni_test.cpp (DeliversOnTheSensorClock).
#include <gtest/gtest.h>

#include <chrono>

#include "virtual_driver/frame_pacer.h"

namespace meshreel::capture {
namespace {

using clock = FramePacer::clock;
using std::chrono::milliseconds;

TEST(FramePacer, StartsWhenTheFirstFrameIsReadyAndKeepsAFixedClock) {
  FramePacer p(30);
  const clock::duration P = p.period();
  const clock::time_point t0 = clock::time_point() + milliseconds(1000);
  // The first frame took 30 ms to read: the clock starts then, so the second is a whole period later.
  const clock::time_point first_ready = t0 + milliseconds(30);
  EXPECT_EQ(p.due(first_ready), first_ready);
  p.delivered(first_ready);
  for (int k = 1; k < 90; ++k) {
    const clock::time_point due = p.due(first_ready + (k - 1) * P + milliseconds(2));  // ready early
    EXPECT_EQ(due, first_ready + k * P) << "frame " << k;
    // Delivered up to 20 ms late (oversleeping): the next frame stays on the clock, no drift.
    p.delivered(due + milliseconds(k % 21));
  }
  EXPECT_EQ(p.due(first_ready), first_ready + 90 * P);
}

TEST(FramePacer, NeverEarlyAndNoBurstAfterAFrameLateByMoreThanAPeriod) {
  FramePacer p(30);
  const clock::duration P = p.period();
  const clock::time_point t0 = clock::time_point() + milliseconds(1000);
  p.delivered(p.due(t0));
  // Frame 1 ready 45 ms after its slot (a slow render): sent at once, and frame 2, ready right after it,
  // waits a whole period instead of following at once.
  const clock::time_point late = t0 + P + milliseconds(45);
  EXPECT_EQ(p.due(late), t0 + P);  // already past: sent when ready
  p.delivered(late);
  EXPECT_EQ(p.due(late + milliseconds(1)), late + P);
  p.delivered(late + P);
  EXPECT_EQ(p.due(late + P), late + 2 * P);
  // A source that is always slower than its rate (each frame 45 ms) runs at its own rate: each frame goes out
  // when it is ready.
  clock::time_point sent = late + 2 * P;
  p.delivered(sent);
  for (int k = 0; k < 5; ++k) {
    const clock::time_point ready = sent + milliseconds(45);
    const clock::time_point due = p.due(ready);
    EXPECT_LE(due, ready) << "frame " << k << " held back although its slot has passed";
    sent = ready;
    p.delivered(sent);
  }
}

}  // namespace
}  // namespace meshreel::capture
