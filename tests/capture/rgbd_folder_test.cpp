// RGB-D folders (rgbd_folder.h): the take folder written and read back, the real public layouts in
// ../shared/data/depth-frames (TUM, Redwood, the PCL grabber's), and the clear errors for folders that do not
// hold what they claim.
#include "meshreel/capture/rgbd_folder.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/capture/take.h"
#include "test_env.h"

namespace meshreel::capture {
namespace {

namespace fs = std::filesystem;
const std::string kData = std::string(MESHREEL_SHARED_DATA_DIR) + "/depth-frames";

fs::path fresh(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meshreel_rgbd_" + name);
  fs::remove_all(d);
  return d;
}

// A 40x30 frame: a ramp of depths and a colour pattern that differs per pixel and per frame.
DepthFrame pattern_frame(int k, bool color) {
  DepthFrame f;
  f.intrinsics = {40, 30, 50.0, 51.0, 19.5, 14.5};
  f.depth.resize(40 * 30);
  for (int v = 0; v < 30; ++v)
    for (int u = 0; u < 40; ++u) f.depth[size_t(v * 40 + u)] = uint16_t((u + v) % 7 == 0 ? 0 : 600 + 3 * u + 2 * v + k);
  if (color) {
    f.color.width = 40;
    f.color.height = 30;
    f.color.rgb.resize(40 * 30 * 3);
    for (size_t i = 0; i < f.color.rgb.size(); ++i) f.color.rgb[i] = uint8_t((i * 7 + size_t(k) * 31) % 251);
  }
  return f;
}

TakeFolderInfo pattern_info() {
  TakeFolderInfo info;
  info.intrinsics = {40, 30, 50.0, 51.0, 19.5, 14.5};
  info.depth_units_per_metre = 1000;
  info.fps = 25;
  return info;
}

fs::path write_take(const std::string& name, int frames, bool color) {
  const fs::path dir = fresh(name);
  auto w = TakeFolderWriter::create(dir.string(), pattern_info());
  EXPECT_TRUE(w.ok()) << w.error().message;
  for (int k = 0; k < frames; ++k) EXPECT_TRUE(w->add(pattern_frame(k, color)).ok());
  EXPECT_TRUE(w->finish().ok());
  return dir;
}

TEST(RgbdFolder, TakeFolderRoundTripsDepthColourAndIntrinsics) {
  const fs::path dir = write_take("round_trip", 3, true);
  EXPECT_TRUE(fs::is_regular_file(dir / "depth" / "000002.png"));
  EXPECT_TRUE(fs::is_regular_file(dir / "color" / "000002.png"));
  auto folder = scan_rgbd_folder(dir.string());
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  EXPECT_EQ(folder->layout, RgbdLayout::TakeFolder);
  ASSERT_EQ(folder->frames.size(), 3u);
  EXPECT_TRUE(folder->has_color());
  ASSERT_TRUE(folder->intrinsics && folder->depth_units_per_metre && folder->fps);
  EXPECT_EQ(folder->intrinsics->fy, 51.0);
  EXPECT_EQ(folder->intrinsics->width, 40);
  EXPECT_EQ(*folder->fps, 25);
  for (size_t k = 0; k < 3; ++k) {
    auto f = read_rgbd_frame(*folder, k, *folder->intrinsics, *folder->depth_units_per_metre);
    ASSERT_TRUE(f.ok()) << f.error().message;
    const DepthFrame want = pattern_frame(int(k), true);
    EXPECT_EQ(f->depth, want.depth) << k;
    EXPECT_EQ(f->color.rgb, want.color.rgb) << k;  // PNG: lossless
  }
  // Each point takes its own pixel's colour.
  auto f = read_rgbd_frame(*folder, 1, *folder->intrinsics, 1000);
  ASSERT_TRUE(f.ok());
  const OrganizedPointCloud org = back_project(*f);
  ASSERT_TRUE(org.cloud.has_colors());
  for (int64_t i = 0; i < org.cloud.size(); i += 97) {
    const size_t px = size_t(org.pixel_of_point[size_t(i)]) * 3;
    EXPECT_FLOAT_EQ(org.cloud.C(i, 1), f->color.rgb[px + 1] / 255.0f) << i;
  }
}

TEST(RgbdFolder, TakeFolderIsATakeWithColourInItsTargets) {
  const fs::path dir = write_take("as_take", 2, true);
  auto take = open_take(dir.string());
  ASSERT_TRUE(take.ok()) << take.error().message;
  EXPECT_EQ((*take)->kind(), TakeKind::DepthImages);
  EXPECT_EQ((*take)->frame_count(), 2);
  EXPECT_EQ((*take)->fps(), 25) << "the folder's rate, not the default";
  auto f = (*take)->next();
  ASSERT_TRUE(f.ok() && f->has_value()) << (f.ok() ? "no frame" : f.error().message);
  EXPECT_TRUE((*f)->target.cloud.has_colors());
  EXPECT_EQ((*f)->name, "000000");
  // The image source reads it too (Capture's images:DIR), with no intrinsics given.
  auto src = open_image_sequence(dir.string(), std::nullopt, std::nullopt);
  ASSERT_TRUE(src.ok()) << src.error().message;
  EXPECT_TRUE((*src)->info().has_color);
  EXPECT_EQ((*src)->info().fps, 25);
  auto frame = (*src)->next_frame(100);
  ASSERT_TRUE(frame.ok() && frame->has_value());
  EXPECT_EQ((**frame).color.width, 40);
}

TEST(RgbdFolder, WriterNeverWritesOverATakeAndUnfinishedTakesAreNamed) {
  const fs::path dir = write_take("no_overwrite", 1, false);
  auto again = TakeFolderWriter::create(dir.string(), pattern_info());
  ASSERT_FALSE(again.ok());
  EXPECT_NE(again.error().message.find("never written over"), std::string::npos) << again.error().message;
  EXPECT_FALSE(fs::exists(dir / "color")) << "depth only: no colour folder";
  // A writer that did not finish leaves no intrinsics.json: the folder says it is unfinished.
  const fs::path open_dir = fresh("unfinished");
  auto w = TakeFolderWriter::create(open_dir.string(), pattern_info());
  ASSERT_TRUE(w.ok());
  ASSERT_TRUE(w->add(pattern_frame(0, false)).ok());
  auto s = scan_rgbd_folder(open_dir.string());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("intrinsics.json"), std::string::npos) << s.error().message;
  // Colour that comes and goes within a take, or of another size than the depth, is refused.
  EXPECT_FALSE(w->add(pattern_frame(1, true)).ok());
  DepthFrame odd = pattern_frame(2, true);
  odd.color.width = 20;
  auto w2 = TakeFolderWriter::create(fresh("odd_color").string(), pattern_info());
  ASSERT_TRUE(w2.ok());
  auto st = w2->add(odd);
  ASSERT_FALSE(st.ok());
  EXPECT_NE(st.error().message.find("registered"), std::string::npos) << st.error().message;
}

TEST(RgbdFolder, BadTakeFoldersGiveClearErrors) {
  // A colour frame missing from a take.
  const fs::path missing = write_take("missing_color", 3, true);
  fs::remove(missing / "color" / "000001.png");
  auto s = scan_rgbd_folder(missing.string());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("000001"), std::string::npos) << s.error().message;
  EXPECT_NE(s.error().message.find("missing"), std::string::npos) << s.error().message;

  // Colour of another size than its depth image.
  const fs::path sized = write_take("sized_color", 1, true);
  ColorImage small;
  small.width = 20;
  small.height = 15;
  small.rgb.assign(20 * 15 * 3, 128);
  ASSERT_TRUE(write_color_image((sized / "color" / "000000.png").string(), small).ok());
  auto folder = scan_rgbd_folder(sized.string());
  ASSERT_TRUE(folder.ok());
  auto f = read_rgbd_frame(*folder, 0, *folder->intrinsics, 1000);
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.error().message.find("20x15"), std::string::npos) << f.error().message;
  EXPECT_NE(f.error().message.find("40x30"), std::string::npos) << f.error().message;

  // An 8-bit depth PNG in a take.
  const fs::path eight = write_take("eight_bit", 1, false);
  ASSERT_TRUE(cv::imwrite((eight / "depth" / "000000.png").string(), cv::Mat(30, 40, CV_8UC1, cv::Scalar(90))));
  auto take = open_take(eight.string());
  ASSERT_TRUE(take.ok()) << take.error().message;
  auto frame = (*take)->next();
  ASSERT_FALSE(frame.ok());
  EXPECT_NE(frame.error().message.find("000000.png"), std::string::npos) << frame.error().message;
  EXPECT_NE(frame.error().message.find("16-bit"), std::string::npos) << frame.error().message;
  EXPECT_NE(frame.error().message.find("8-bit"), std::string::npos) << frame.error().message;

  // intrinsics.json that is not what it should be.
  std::ofstream(eight / "intrinsics.json") << R"({"width": 40, "height": 30, "fx": -5, "fy": 50, "cx": 1, "cy": 1, "depth_units_per_metre": 1000, "fps": 30})";
  auto bad = scan_rgbd_folder(eight.string());
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("intrinsics.json"), std::string::npos) << bad.error().message;
  std::ofstream(eight / "intrinsics.json") << R"({"width": 40)";
  EXPECT_FALSE(scan_rgbd_folder(eight.string()).ok());
  std::ofstream(eight / "intrinsics.json") << R"({"width": 1e300, "height": 30, "fx": 5, "fy": 50, "cx": 1, "cy": 1, "depth_units_per_metre": 1000, "fps": 30})";
  auto huge = scan_rgbd_folder(eight.string());
  ASSERT_FALSE(huge.ok());
  EXPECT_NE(huge.error().message.find("width must be a whole number"), std::string::npos) << huge.error().message;
}

// A static scan averages colour with the depth: five frames of the same surface whose colour rises by one
// level per frame give the mean, the middle frame's.
TEST(RgbdFolder, StaticScanAveragesColourWithTheDepth) {
  const fs::path dir = fresh("static_color");
  auto w = TakeFolderWriter::create(dir.string(), pattern_info());
  ASSERT_TRUE(w.ok());
  for (int k = 0; k < 5; ++k) {
    DepthFrame f = pattern_frame(0, true);
    for (uint8_t& c : f.color.rgb) c = uint8_t(c % 200 + k);
    ASSERT_TRUE(w->add(f).ok());
  }
  ASSERT_TRUE(w->finish().ok());
  auto src = open_image_sequence(dir.string(), std::nullopt, std::nullopt);
  ASSERT_TRUE(src.ok()) << src.error().message;
  StaticScanParams sp;
  sp.frames = 5;
  sp.mesh = ScanMesh::Grid;
  auto scan = static_scan(**src, sp);
  ASSERT_TRUE(scan.ok()) << scan.error().message;
  ASSERT_TRUE(scan->mesh.has_colors());
  const DepthFrame middle = [] {
    DepthFrame f = pattern_frame(0, true);
    for (uint8_t& c : f.color.rgb) c = uint8_t(c % 200 + 2);
    return f;
  }();
  // Vertex i is the i-th valid pixel in row order (back_project's order).
  int64_t i = 0, checked = 0;
  for (size_t px = 0; px < middle.depth.size() && i < scan->mesh.V.rows(); ++px) {
    if (middle.depth[px] == 0) continue;
    if (i % 37 == 0) {
      EXPECT_NEAR(scan->mesh.C(i, 0) * 255.0f, float(middle.color.rgb[px * 3]), 0.51f) << px;
      ++checked;
    }
    ++i;
  }
  EXPECT_GT(checked, 10);
}

TEST(RgbdFolder, RedwoodLayoutWithItsIntrinsicsAndColour) {
  const std::string dir = kData + "/redwood";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared data absent: " << dir;
  auto folder = scan_rgbd_folder(dir);
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  EXPECT_EQ(folder->layout, RgbdLayout::Redwood);
  ASSERT_EQ(folder->frames.size(), 5u);
  EXPECT_TRUE(folder->has_color());
  EXPECT_EQ(fs::path(folder->frames[3].color).filename(), "00003.jpg");
  ASSERT_TRUE(folder->intrinsics);
  EXPECT_EQ(folder->intrinsics->fx, 525.0);
  EXPECT_EQ(folder->intrinsics->cx, 319.5);
  EXPECT_EQ(folder->intrinsics->cy, 239.5);
  auto f = read_rgbd_frame(*folder, 0, *folder->intrinsics, *folder->depth_units_per_metre);
  ASSERT_TRUE(f.ok()) << f.error().message;
  EXPECT_EQ(f->color.width, 640);
  EXPECT_EQ(f->color.height, 480);
  const OrganizedPointCloud org = back_project(*f);
  ASSERT_TRUE(org.cloud.has_colors());
  // A real indoor scene: the colours vary (not one grey), and the points are in metres' range of mm.
  EXPECT_GT((org.cloud.C.col(0).array() - org.cloud.C.col(0).mean()).abs().mean(), 0.03);
  EXPECT_GT(org.cloud.P.col(2).mean(), 300.0);
  EXPECT_LT(org.cloud.P.col(2).mean(), 6000.0);
}

TEST(RgbdFolder, PclGrabberLayoutReadsItsXmlAndTimes) {
  const std::string dir = kData + "/pcl-grabber";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared data absent: " << dir;
  auto folder = scan_rgbd_folder(dir);
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  EXPECT_EQ(folder->layout, RgbdLayout::PclGrabber);
  ASSERT_EQ(folder->frames.size(), 3u);
  EXPECT_TRUE(folder->has_color());
  ASSERT_TRUE(folder->intrinsics && folder->depth_units_per_metre);
  EXPECT_EQ(folder->intrinsics->cx, 320.0);
  EXPECT_EQ(*folder->depth_units_per_metre, 1000.0);
  // frame_20121214T142255.814212, ...56.068683, ...56.332395: ~0.26 s apart.
  ASSERT_TRUE(folder->fps);
  EXPECT_GT(*folder->fps, 3.7);
  EXPECT_LT(*folder->fps, 4.0);
  EXPECT_NEAR(*folder->frames[1].timestamp_s - *folder->frames[0].timestamp_s, 0.254471, 1e-6);
  auto take = open_take(dir);
  ASSERT_TRUE(take.ok()) << take.error().message;
  auto f = (*take)->next();
  ASSERT_TRUE(f.ok() && f->has_value()) << (f.ok() ? "no frame" : f.error().message);
  EXPECT_TRUE((*f)->target.cloud.has_colors());
}

TEST(RgbdFolder, TumLayoutAssociatesByTimestampAtFiveThousandUnits) {
  const std::string depth = kData + "/tum/TUM_depth.png", color = kData + "/tum/TUM_color.png";
  if (!fs::exists(depth)) GTEST_SKIP() << "shared data absent: " << depth;
  // The real frame in TUM's sequence layout: lists of timestamped files, colour 10 ms off the depth (within
  // associate.py's 20 ms), a second colour frame too far from any depth frame, and a depth frame with none.
  const fs::path dir = fresh("tum");
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "depth");
  fs::copy_file(depth, dir / "depth" / "1305031102.160407.png");
  fs::copy_file(depth, dir / "depth" / "1305031102.500000.png");
  fs::copy_file(color, dir / "rgb" / "1305031102.175304.png");
  fs::copy_file(color, dir / "rgb" / "1305031103.900000.png");
  std::ofstream(dir / "depth.txt") << "# depth maps\n# file: 'rgbd_dataset_freiburg1_xyz.bag'\n# timestamp filename\n"
                                      "1305031102.160407 depth/1305031102.160407.png\n1305031102.500000 depth/1305031102.500000.png\n";
  std::ofstream(dir / "rgb.txt") << "# color images\n1305031102.175304 rgb/1305031102.175304.png\n1305031103.900000 rgb/1305031103.900000.png\n";
  auto folder = scan_rgbd_folder(dir.string());
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  EXPECT_EQ(folder->layout, RgbdLayout::Tum);
  ASSERT_EQ(folder->frames.size(), 1u);
  EXPECT_EQ(fs::path(folder->frames[0].color).filename(), "1305031102.175304.png");
  EXPECT_NE(folder->note.find("1 depth frames"), std::string::npos) << folder->note;
  EXPECT_EQ(*folder->depth_units_per_metre, 5000.0);
  EXPECT_FALSE(folder->intrinsics) << "TUM folders do not state their camera";
  auto src = open_image_sequence(dir.string(), std::nullopt, std::nullopt);
  ASSERT_FALSE(src.ok());
  EXPECT_NE(src.error().message.find("intrinsics"), std::string::npos) << src.error().message;
  CameraIntrinsics fr1{640, 480, 517.3, 516.5, 318.6, 255.3};
  src = open_image_sequence(dir.string(), fr1, std::nullopt);
  ASSERT_TRUE(src.ok()) << src.error().message;
  auto f = (*src)->next_frame(100);
  ASSERT_TRUE(f.ok() && f->has_value());
  EXPECT_EQ((**f).depth_units_per_metre, 5000.0);
  EXPECT_EQ((**f).color.width, 640);
  EXPECT_NEAR((**f).timestamp_s, 1305031102.160407, 1e-3);
  // A list naming a file outside the folder is refused, not followed.
  std::ofstream(dir / "depth.txt") << "1305031102.160407 ../../etc/passwd\n";
  auto hostile = scan_rgbd_folder(dir.string());
  ASSERT_FALSE(hostile.ok());
  EXPECT_NE(hostile.error().message.find("not a file inside the folder"), std::string::npos) << hostile.error().message;
}

TEST(RgbdFolder, FlatFolderPairsDepthWithItsColourByName) {
  const std::string dir = kData + "/tum";
  if (!fs::exists(dir)) GTEST_SKIP() << "shared data absent: " << dir;
  auto folder = scan_rgbd_folder(dir);
  ASSERT_TRUE(folder.ok()) << folder.error().message;
  EXPECT_EQ(folder->layout, RgbdLayout::DepthImages);
  ASSERT_EQ(folder->frames.size(), 1u);
  EXPECT_EQ(fs::path(folder->frames[0].color).filename(), "TUM_color.png");
}

}  // namespace
}  // namespace meshreel::capture
