// The whole OpenNI2 path through MeshReel's virtual driver: enumerate, open, stream, record to .oni, play back.
// The recorder is asynchronous (the file may start one frame late and hold N-1 of N), so frames are compared
// by content against the frames the sensor renders, never by position.
#include <gtest/gtest.h>

#include <fstream>
#include <filesystem>

#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "test_env.h"
#include "virtual_driver/virtual_sensor.h"

namespace meshreel::capture {
namespace {

const VirtualSensor& sensor() {
  static const VirtualSensor s = [] {
    auto spec = read_virtual_sensor_spec(test::sensor_spec_path());
    EXPECT_TRUE(spec.ok());
    auto vs = VirtualSensor::load(*spec);
    EXPECT_TRUE(vs.ok()) << (vs ? "" : vs.error().message);
    return std::move(vs.value());
  }();
  return s;
}

// Equal depth, except that Debian's OpenNI2 16z codec (the recorder's lossless depth codec) sometimes gives the
// last pixels of a frame the value of the pixel after them: seen on 1 frame in ~20, at most 2 pixels, in the
// final row. Anything else must be identical.
bool same_frame(const std::vector<uint16_t>& ref, const std::vector<uint16_t>& got, bool allow_codec_tail) {
  if (ref.size() != got.size()) return false;
  const size_t tail = allow_codec_tail ? 8 : 0;
  for (size_t q = 0; q < ref.size(); ++q) {
    if (ref[q] == got[q]) continue;
    if (q + tail < ref.size() || std::abs(int(ref[q]) - int(got[q])) > 16) return false;
  }
  return true;
}

// The index of the sensor frame equal to f (searching [from, from + span)), or -1.
int64_t match(const DepthFrame& f, int64_t from, int64_t span = 40, bool allow_codec_tail = false) {
  for (int64_t i = std::max<int64_t>(0, from); i < from + span; ++i) {
    auto ref = sensor().frame(i);
    if (ref && same_frame(ref->depth, f.depth, allow_codec_tail)) return i;
  }
  return -1;
}

// How long a read waits for a frame before the test calls it lost. It only turns a hang into a failure: a read
// returns as soon as its frame is there, and a loaded machine under sanitizers may take far longer than the
// sensor's period (test timings are never asserted; capture_bench measures them).
constexpr int kFrameWaitMs = 15000;

// Reads the next live frame into `frame` and the index of the rendered frame it equals (searched from `from`)
// into `index`; a fatal test failure when none arrives or it matches none (call with ASSERT_NO_FATAL_FAILURE).
void read_live(DepthSource& src, int64_t from, int k, DepthFrame& frame, int64_t& index) {
  auto f = src.next_frame(kFrameWaitMs);
  ASSERT_TRUE(f.ok()) << f.error().message;
  ASSERT_TRUE(f->has_value());
  index = match(**f, from);
  ASSERT_GE(index, 0) << "live frame " << k << " matches no rendered frame";
  frame = std::move(**f);
}

TEST(VirtualOpenNI, DriverIsLoadedAndEnumerated) {
  ASSERT_TRUE(virtual_driver_available()) << "the suite did not re-execute with the private OpenNI2 folder";
  auto list = list_openni_devices();
  ASSERT_TRUE(list.ok()) << list.error().message;
  bool found = false;
  for (const auto& d : *list) found = found || d.uri == kVirtualSensorUri;
  EXPECT_TRUE(found);
}

TEST(VirtualOpenNI, OpensAndStreamsFramesInOrder) {
  auto src = open_openni_device(kVirtualSensorUri);
  ASSERT_TRUE(src.ok()) << src.error().message;
  const SourceInfo& info = (*src)->info();
  EXPECT_EQ(info.intrinsics.width, 160);
  EXPECT_EQ(info.intrinsics.height, 120);
  EXPECT_NEAR(info.intrinsics.fx, 131.25, 1e-3);  // from the FOV the driver reports
  EXPECT_NEAR(info.intrinsics.fy, 131.25, 1e-3);
  EXPECT_NEAR(info.intrinsics.cx, 79.5, 1e-9);
  EXPECT_EQ(info.depth_units_per_metre, 1000);
  EXPECT_EQ(info.fps, 60);
  int64_t prev = -1;
  for (int k = 0; k < 8; ++k) {
    DepthFrame f;
    int64_t i = -1;
    ASSERT_NO_FATAL_FAILURE(read_live(**src, prev + 1, k, f, i));
    // In order, never repeated or going back. A live stream keeps only its newest frame for a reader that
    // falls behind (under sanitizers on a loaded machine this one does), so gaps are not a fault here;
    // that nothing is lost on the way to a file is RecordsToOniAndPlaysBackEveryFrame's check.
    if (prev >= 0) {
      EXPECT_GT(i, prev) << "live frames out of order";
    }
    prev = i;
    // The sphere (radius 100, centre at 600 mm) is in the middle, not mirrored: the wall at 900 mm around it.
    EXPECT_NEAR(f.depth_mm(80, 60), 500, 8);
    EXPECT_NEAR(f.depth_mm(3, 60), 900, 10);
  }
  (*src)->close();
}

// Timestamps count from the first frame's delivery and follow frame_pacer.h: frame i (by content) is never
// sent before i periods of the spec's 60 fps. How late frames are depends on the host (under sanitizers on a
// loaded machine the sphere renders slower than 60 fps): that is a timing, measured by capture_bench, not
// asserted here. The pacing rule itself is FramePacer's tests'.
TEST(VirtualOpenNI, DeliversOnTheSensorClock) {
  auto src = open_openni_device(kVirtualSensorUri);
  ASSERT_TRUE(src.ok()) << src.error().message;
  const double period_s = 1.0 / 60;
  int64_t prev = -1;
  for (int k = 0; k < 40; ++k) {
    DepthFrame f;
    int64_t i = -1;
    ASSERT_NO_FATAL_FAILURE(read_live(**src, prev + 1, k, f, i));
    prev = i;
    const double t = f.timestamp_s;
    EXPECT_GE(t, i * period_s - 1e-6) << "frame " << i << " sent early";
  }
  (*src)->close();
}

// Every frame handed to the recorder is in the file and plays back, in the sensor's order, with the sensor's
// timestamps. What is checked is the file, never the speed of the run: a loaded machine makes the reading loop
// fall behind (it counts frames by the sensor's frame numbers, so that changes nothing here).
TEST(VirtualOpenNI, RecordsToOniAndPlaysBackEveryFrame) {
  const std::string path = test::temp_dir() + "/rec.oni";
  RecordParams rp;
  rp.frames = 20;
  rp.frame_timeout_ms = kFrameWaitMs;
  auto r = record_oni(kVirtualSensorUri, path, rp);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GE(r->frames_seen, 20);
  EXPECT_GE(r->frames_in_file, 19);
  EXPECT_LE(r->frames_in_file, r->frames_seen + 4);

  const double period_s = 1.0 / 60;
  std::vector<int64_t> first_indices;
  std::vector<double> first_times;
  for (int pass = 0; pass < 2; ++pass) {  // reopening reads from the start again (instead of seek())
    auto src = open_oni_file(path);
    ASSERT_TRUE(src.ok()) << src.error().message;
    ASSERT_EQ((*src)->info().frame_count.value_or(0), r->frames_in_file);
    EXPECT_NEAR((*src)->info().intrinsics.fx, 131.25, 1e-3);
    int64_t prev = -1, n = 0;
    double prev_t = -1, t0 = 0;
    int64_t i0 = 0;
    while (true) {
      auto f = (*src)->next_frame(kFrameWaitMs);
      ASSERT_TRUE(f.ok()) << f.error().message;
      if (!f->has_value()) break;
      // Consecutive by content: the first may be any early frame (the recorder starts asynchronously), each
      // next one must be the sensor's very next frame, so none was dropped on the way to the file.
      const int64_t i = match(**f, prev + 1, prev < 0 ? 40 : 1, true);
      ASSERT_GE(i, 0) << "played frame " << n << " differs from every rendered frame near " << prev + 1;
      // The sensor's clock, kept by the file (which counts from its own first frame): stamps rise, and since
      // the sensor sends frame i no sooner than i periods after its clock started, and less than a period
      // late unless it restarts its clock later (frame_pacer.h), frames i0 < i lie at least (i - i0 - 1)
      // periods apart (1 us: OpenNI2 stamps in whole microseconds). A loaded machine only spreads them out.
      const double t = (*f)->timestamp_s;
      if (n == 0) {
        i0 = i;
        t0 = t;
      } else {
        EXPECT_GT(t, prev_t) << "played frame " << n << ": timestamps must rise";
        EXPECT_GE(t - t0, (i - i0 - 1) * period_s - 1e-6)
            << "played frame " << n << " (sensor frame " << i << ") is stamped " << t - t0 << " s after frame " << i0;
      }
      if (pass == 0) {
        first_indices.push_back(i);
        first_times.push_back(t);
      } else if (n < static_cast<int64_t>(first_indices.size())) {
        EXPECT_EQ(i, first_indices[n]) << "the second playback differs at frame " << n;
        EXPECT_EQ(t, first_times[n]) << "the second playback's timestamp differs at frame " << n;
      }
      prev = i;
      prev_t = t;
      ++n;
    }
    EXPECT_EQ(n, r->frames_in_file);
    (*src)->close();
  }
}

TEST(VirtualOpenNI, StaticScanFromRecordingAndGridMesh) {
  const std::string path = test::temp_dir() + "/scan.oni";
  RecordParams rp;
  rp.frames = 12;
  ASSERT_TRUE(record_oni(kVirtualSensorUri, path, rp).ok());
  auto src = open_oni_file(path);
  ASSERT_TRUE(src.ok());
  StaticScanParams sp;
  sp.frames = 10;
  sp.max_depth_mm = 800;  // the sphere only, not the wall
  auto scan = static_scan(**src, sp);
  ASSERT_TRUE(scan.ok()) << scan.error().message;
  EXPECT_EQ(scan->frames_read, 10);
  ASSERT_GT(scan->mesh.V.rows(), 500);
  EXPECT_GT(scan->mesh.F.rows(), scan->mesh.V.rows());
  EXPECT_LT(scan->mesh.V.col(2).maxCoeff(), 800.f);
  // Points lie on the sphere: |p - c| = 100 mm.
  const Eigen::Vector3f c(0, 0, 600);
  double worst = 0;
  for (Eigen::Index i = 0; i < scan->mesh.V.rows(); ++i)
    worst = std::max(worst, std::abs((scan->mesh.V.row(i).transpose() - c).norm() - 100.0));
  EXPECT_LT(worst, 6.0);
}

// The suite's sphere has vertex colours, so the device has a colour stream: registered to depth (the colour
// camera is the depth camera's pinhole), and each depth frame paired with the colour frame of the same sensor
// frame: its colour equals the colour the sensor rendered for that frame exactly, noise included (the noise
// differs from frame to frame, so a colour paired with the wrong depth frame differs).
TEST(VirtualOpenNI, ColourStreamIsRegisteredAndPairedWithItsDepthFrame) {
  ASSERT_TRUE(sensor().has_color());
  auto src = open_openni_device(kVirtualSensorUri);
  ASSERT_TRUE(src.ok()) << src.error().message;
  const SourceInfo& info = (*src)->info();
  ASSERT_TRUE(info.has_color) << info.color_registration;
  EXPECT_NE(info.color_registration.find("registration"), std::string::npos) << info.color_registration;
  int64_t prev = -1;
  int with_color = 0;
  for (int k = 0; k < 30 && with_color < 4; ++k) {
    DepthFrame f;
    int64_t i = -1;
    ASSERT_NO_FATAL_FAILURE(read_live(**src, prev + 1, k, f, i));
    prev = i;
    // This reader is slow (each check renders frames to compare with), so it falls behind the sensor; a depth
    // frame whose colour the stream had already replaced may then come without colour. Whenever colour comes,
    // it is that very frame's.
    if (f.color.empty()) continue;
    ++with_color;
    ASSERT_EQ(f.color.width, 160);
    ASSERT_EQ(f.color.height, 120);
    auto ref = sensor().frame(i);
    ASSERT_TRUE(ref.ok());
    ASSERT_FALSE(ref->color.empty());
    EXPECT_TRUE(f.color.rgb == ref->color.rgb) << "live frame " << k << " (sensor frame " << i << ") carries another frame's colour";
    auto other = sensor().frame(i + 1);
    EXPECT_FALSE(f.color.rgb == other->color.rgb) << "the sensor's colour noise does not differ between frames";
  }
  EXPECT_GE(with_color, 4) << "of 30 live frames, fewer than 4 came with their colour";
  (*src)->close();
}

// A recording keeps colour: the recorder stores the colour stream (JPEG), playback pairs it with depth, and
// every played frame's colour is the sensor's colour for that frame up to the JPEG's loss.
TEST(VirtualOpenNI, RecordsColourAndPlaysItBackWithEachDepthFrame) {
  const std::string path = test::temp_dir() + "/rgbd.oni";
  RecordParams rp;
  rp.frames = 12;
  rp.frame_timeout_ms = kFrameWaitMs;
  auto r = record_oni(kVirtualSensorUri, path, rp);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->color);
  auto src = open_oni_file(path);
  ASSERT_TRUE(src.ok()) << src.error().message;
  ASSERT_TRUE((*src)->info().has_color);
  EXPECT_NE((*src)->info().description.find("with colour"), std::string::npos) << (*src)->info().description;
  int64_t prev = -1, n = 0, with_color = 0;
  while (true) {
    auto f = (*src)->next_frame(kFrameWaitMs);
    ASSERT_TRUE(f.ok()) << f.error().message;
    if (!f->has_value()) break;
    const int64_t i = match(**f, prev + 1, prev < 0 ? 40 : 1, true);
    ASSERT_GE(i, 0) << "played frame " << n;
    prev = i;
    ++n;
    if ((*f)->color.empty()) continue;
    ++with_color;
    auto ref = sensor().frame(i);
    ASSERT_TRUE(ref.ok());
    double diff = 0;
    for (size_t q = 0; q < ref->color.rgb.size(); ++q) diff += std::abs(int(ref->color.rgb[q]) - int((*f)->color.rgb[q]));
    diff /= double(ref->color.rgb.size());
    EXPECT_LT(diff, 4.0) << "played frame " << n << ": mean colour difference " << diff << " levels";
  }
  EXPECT_EQ(n, r->frames_in_file);
  // The recorder is asynchronous per stream: the first or last frame may lack its colour, no more.
  EXPECT_GE(with_color, n - 2);
  (*src)->close();
}

// A hang here is caught by ctest's per-test timeout; the time taken is not asserted (it is the machine's).
TEST(VirtualOpenNI, BadInputFailsWithAMessage) {
  auto dev = open_openni_device("no-such-device://x");
  ASSERT_FALSE(dev.ok());
  EXPECT_NE(dev.error().message.find("no-such-device://x"), std::string::npos);

  const std::string bad = test::temp_dir() + "/corrupt.oni";
  {
    std::ofstream f(bad, std::ios::binary);
    f << "NI10";
    for (int i = 0; i < 4000; ++i) f.put(static_cast<char>((i * 7919) & 0xff));
  }
  auto oni = open_oni_file(bad);
  ASSERT_FALSE(oni.ok());
  EXPECT_NE(oni.error().message.find("corrupt.oni"), std::string::npos) << oni.error().message;
  const std::string text = test::temp_dir() + "/text.oni";
  { std::ofstream(text) << "this is not a recording, just some text that is long enough to pass the size check.\n"; }
  auto t = open_oni_file(text);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.error().message.find("not an .oni recording"), std::string::npos);
  auto missing = open_oni_file(test::temp_dir() + "/missing.oni");
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.error().message.find("no such recording"), std::string::npos);
}

}  // namespace
}  // namespace meshreel::capture
