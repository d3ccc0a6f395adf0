// LiveCapture: the threaded reader behind the workbench's live view, on the bundled recording (paced, looped
// at its end), on the virtual sensor through OpenNI2 (a scan of the frames the view shows), and on a file
// that is not there. Every wait has a generous deadline that only turns a hang into a failure; no time is
// asserted (capture_bench measures them).
#include "meshreel/capture/live_capture.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "meshreel/capture/depth_scan.h"
#include "test_env.h"

namespace meshreel::capture {
namespace {

namespace fs = std::filesystem;

const std::string kBundledOni = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_face_expressions.oni";

// Hang guard for one wait: far longer than a frame period or an open, even under sanitizers.
constexpr int kHangGuardMs = 20000;

bool has_error(const std::vector<LiveMessage>& messages) {
  for (const LiveMessage& m : messages)
    if (m.error) return true;
  return false;
}

// Equal depth, except that Debian's OpenNI2 16z codec sometimes decodes the last pixels of a frame to the
// value of the pixel after them (seen on about 1 frame in 20, at most 2 pixels, in the final row; not the
// same frames on every decode: a loaded sanitizer run met it here). Anything else must be identical.
bool same_frame(const DepthFrame& a, const DepthFrame& b) {
  if (a.width() != b.width() || a.depth.size() != b.depth.size()) return false;
  const size_t tail = 8;
  for (size_t q = 0; q < a.depth.size(); ++q) {
    if (a.depth[q] == b.depth[q]) continue;
    if (q + tail < a.depth.size() || std::abs(int(a.depth[q]) - int(b.depth[q])) > 16) return false;
  }
  return true;
}

// Index of the recording's frame equal to f, searching forwards (cyclically) from `from`; -1 when none.
int64_t match(const std::vector<DepthFrame>& ref, const DepthFrame& f, int64_t from) {
  const int64_t n = int64_t(ref.size());
  for (int64_t k = 0; k < n; ++k) {
    const int64_t i = (from + k) % n;
    if (same_frame(ref[size_t(i)], f)) return i;
  }
  return -1;
}

// For a failure message: how the frame differs from the closest of the recording's (a codec tail, or a torn
// frame from a race, would look different here).
std::string closest(const std::vector<DepthFrame>& ref, const DepthFrame& f) {
  size_t best = SIZE_MAX, best_i = 0, first_q = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    if (ref[i].depth.size() != f.depth.size()) continue;
    size_t n = 0, q0 = SIZE_MAX;
    for (size_t q = 0; q < f.depth.size(); ++q)
      if (ref[i].depth[q] != f.depth[q]) {
        ++n;
        q0 = std::min(q0, q);
      }
    if (n < best) {
      best = n;
      best_i = i;
      first_q = q0;
    }
  }
  return "closest recording frame " + std::to_string(best_i) + ": " + std::to_string(best) + " of " +
         std::to_string(f.depth.size()) + " pixels differ, the first at " + std::to_string(first_q);
}

TEST(LiveCapture, PlaysTheBundledRecordingFromTheStartAgainAtItsEnd) {
  if (!fs::exists(kBundledOni)) GTEST_SKIP() << "bundled recording absent: " << kBundledOni;
  // The recording's frames, read directly, as the reference.
  std::vector<DepthFrame> ref;
  {
    auto src = open_oni_file(kBundledOni);
    ASSERT_TRUE(src.ok()) << src.error().message;
    for (;;) {
      auto f = (*src)->next_frame(kHangGuardMs);
      ASSERT_TRUE(f.ok()) << f.error().message;
      if (!f->has_value()) break;
      ref.push_back(std::move(**f));
    }
    (*src)->close();
  }
  ASSERT_GE(ref.size(), 3u);

  LiveCapture live(SourceSpec{SourceKind::OniFile, kBundledOni, {}, {}, {}});
  uint64_t seen = 0;
  auto first = live.wait_newer(seen, kHangGuardMs);
  ASSERT_TRUE(first.has_value()) << "no frame; failed: " << live.failed();
  EXPECT_TRUE(live.opened());
  EXPECT_FALSE(live.failed());
  EXPECT_EQ(live.info().intrinsics.width, ref[0].width());
  EXPECT_TRUE(live.info().frame_count.has_value());
  const std::vector<LiveMessage> opening = live.take_messages();
  ASSERT_FALSE(opening.empty());
  EXPECT_FALSE(opening.front().error);
  EXPECT_NE(opening.front().text.find("opened"), std::string::npos) << opening.front().text;
  EXPECT_TRUE(live.take_messages().empty()) << "messages are taken once";

  // Every frame shown is one of the recording's, in order, and after the last the first comes again. The
  // reader keeps only the newest frame, so a slow test thread may skip some (even the very first): order is
  // checked, not adjacency.
  int64_t at = match(ref, *first, 0);
  ASSERT_GE(at, 0) << "the first frame shown is none of the recording's (" << closest(ref, *first) << ")";
  uint64_t number = seen;
  bool wrapped = false;
  for (int reads = 0; !wrapped && reads < 10 * int(ref.size()); ++reads) {
    auto f = live.wait_newer(seen, kHangGuardMs);
    ASSERT_TRUE(f.has_value()) << "no frame after " << number << "; failed: " << live.failed();
    EXPECT_GT(seen, number) << "frame numbers grow";
    number = seen;
    const int64_t i = match(ref, *f, at);
    ASSERT_GE(i, 0) << "frame " << seen << " is none of the recording's (" << closest(ref, *f) << ")";
    wrapped = i < at;
    at = i;
  }
  EXPECT_TRUE(wrapped) << "the recording did not start again after its last frame";
  EXPECT_FALSE(live.failed());
  EXPECT_FALSE(has_error(live.take_messages()));

  // newest() hands over a frame only when it is newer than the one the caller has.
  DepthFrame shown;
  uint64_t shown_number = 0;
  ASSERT_TRUE(live.newest(0, shown, shown_number));
  EXPECT_GE(shown_number, number);
  EXPECT_GE(match(ref, shown, 0), 0);
  DepthFrame again;
  uint64_t again_number = 0;
  if (live.newest(shown_number, again, again_number)) {
    EXPECT_GT(again_number, shown_number);
  }
  EXPECT_FALSE(live.newest(UINT64_MAX, again, again_number));
}

TEST(LiveCapture, AScanCombinesTheFramesTheViewShows) {
  // The virtual sensor the suite's main() set up: a sphere in front of a wall, through OpenNI2.
  ASSERT_TRUE(virtual_driver_available());
  auto live = std::make_shared<LiveCapture>(SourceSpec{SourceKind::Device, kVirtualSensorUri, {}, {}, {}});
  uint64_t seen = 0;
  ASSERT_TRUE(live->wait_newer(seen, kHangGuardMs).has_value()) << "no frame; failed: " << live->failed();
  LiveFrames frames(live);
  EXPECT_EQ(frames.info().intrinsics.width, 160);
  StaticScanParams p;
  p.frames = 5;
  p.mesh = ScanMesh::None;
  p.frame_timeout_ms = kHangGuardMs;
  auto scan = static_scan(frames, p);
  ASSERT_TRUE(scan.ok()) << scan.error().message;
  EXPECT_EQ(scan->frames_read, 5);
  EXPECT_GT(scan->points, 1000);
  // The scan took frames the view had not shown yet: the live capture moved on past them.
  EXPECT_GE(live->frame_number(), seen + 5);
  frames.close();
  EXPECT_FALSE(live->failed()) << "closing the scan's source leaves the view running";
}

TEST(LiveCapture, AMissingRecordingFailsWithItsName) {
  const std::string missing = (fs::path(test::temp_dir()) / "no_such_take.oni").string();
  LiveCapture live(SourceSpec{SourceKind::OniFile, missing, {}, {}, {}});
  uint64_t seen = 0;
  // Returns as soon as the reader fails; the deadline only guards against a hang.
  EXPECT_FALSE(live.wait_newer(seen, kHangGuardMs).has_value());
  ASSERT_TRUE(live.failed());
  EXPECT_FALSE(live.opened());
  EXPECT_EQ(live.frame_number(), 0u);
  const std::vector<LiveMessage> messages = live.take_messages();
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_TRUE(messages[0].error);
  EXPECT_NE(messages[0].text.find("no_such_take.oni"), std::string::npos) << messages[0].text;
  LiveFrames frames(std::make_shared<LiveCapture>(SourceSpec{SourceKind::OniFile, missing, {}, {}, {}}));
  EXPECT_FALSE(frames.next_frame(kHangGuardMs).ok());
}

}  // namespace
}  // namespace meshreel::capture
