// meshreel capture / frames as a user runs them: real processes, each bounded by `timeout`, so a hang fails
// the test instead of stalling it. Bad input must give exit code 1 and a one-line reason.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <string>

#include "meshreel/io/mesh_io.h"

namespace {

namespace fs = std::filesystem;

struct CliRun {
  int rc = -1;
  std::string out;
};

// Runs the CLI with args (a shell fragment), with environment `env`. `timeout` kills a hung run after 240 s
// (exit 124, which no test expects): that is the hang check; how fast a run ends is never asserted, since it
// depends on how busy the machine is.
CliRun run(const std::string& args, const std::string& env = "env -u MESHREEL_VIRTUAL_SENSOR") {
  const std::string cmd = env + " timeout -k 5 240 " + MESHREEL_CLI_EXE + " " + args + " 2>&1";
  CliRun r;
  FILE* p = popen(cmd.c_str(), "r");
  std::array<char, 4096> buf{};
  while (p && fgets(buf.data(), buf.size(), p)) r.out += buf.data();
  const int st = p ? pclose(p) : -1;
  r.rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

fs::path temp_dir() {
  static const fs::path d = [] {
    fs::path p = fs::temp_directory_path() / ("meshreel-capture-cli-" + std::to_string(::getpid()));
    fs::create_directories(p);
    return p;
  }();
  return d;
}

TEST(CaptureCli, NoDeviceAttachedIsAClearError) {
  const CliRun r = run("capture --source device --mode static --out " + (temp_dir() / "x.ply").string());
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("no OpenNI2 depth camera found"), std::string::npos) << r.out;
}

TEST(CaptureCli, CorruptRecordingAndEightBitImagesAndMissingIntrinsics) {
  const fs::path bad = temp_dir() / "corrupt.oni";
  {
    std::ofstream f(bad, std::ios::binary);
    f << "NI10";
    for (int i = 0; i < 3000; ++i) f.put(static_cast<char>((i * 31) & 0xff));
  }
  CliRun r = run("frames " + bad.string() + " --out-dir " + (temp_dir() / "fr").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("corrupt.oni"), std::string::npos) << r.out;

  const fs::path eight = temp_dir() / "eight";
  fs::create_directories(eight);
  cv::imwrite((eight / "d0.png").string(), cv::Mat(30, 40, CV_8UC1, cv::Scalar(9)));
  r = run("capture --source images:" + eight.string() + " --intrinsics 50,50,20,15 --out " + (temp_dir() / "e.ply").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("must be 16-bit unsigned, found 8-bit"), std::string::npos) << r.out;
  r = run("capture --source images:" + eight.string() + " --out " + (temp_dir() / "e.ply").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("intrinsics missing"), std::string::npos) << r.out;
  r = run("capture --source images:" + eight.string() + " --intrinsics 50,50 --out " + (temp_dir() / "e.ply").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("expected 4 numbers"), std::string::npos) << r.out;
  r = run("capture --source images:" + eight.string() + " --intrinsics 50,50,20,15 --color-offset-mm 25,0 --out " +
          (temp_dir() / "e.ply").string());
  EXPECT_EQ(r.rc, 1);
  EXPECT_NE(r.out.find("--color-offset-mm: colour camera offset: expected X,Y,Z"), std::string::npos) << r.out;
}

TEST(CaptureCli, StaticScanMeshedByPoissonFromTheBundledRecording) {
  const fs::path out = temp_dir() / "poisson.ply";
  const std::string oni = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_face_expressions.oni";
  const CliRun r = run("capture --source oni:" + oni + " --mode static --frames 10 --max-depth-mm 800 --mesh poisson --poisson-depth 6 --out " +
                       out.string());
  ASSERT_EQ(r.rc, 0) << r.out;
  auto mesh = meshreel::read_mesh(out.string(), {meshreel::Unit::Millimetre, {}});
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  EXPECT_GT(mesh->mesh.num_faces(), 2000);
  // The face in front of the camera, not a balloon around it: compared with the points of the same scan,
  // the surface stays in their depth range and at most twice as wide.
  const CliRun pts = run("capture --source oni:" + oni + " --mode static --frames 10 --max-depth-mm 800 --mesh none --out " +
                         (temp_dir() / "points.ply").string());
  ASSERT_EQ(pts.rc, 0) << pts.out;
  auto points = meshreel::read_mesh((temp_dir() / "points.ply").string(), {meshreel::Unit::Millimetre, {}});
  ASSERT_TRUE(points.ok());
  const meshreel::AlignedBox3 box = meshreel::bounding_box(mesh->mesh.V);
  const meshreel::AlignedBox3 pbox = meshreel::bounding_box(points->mesh.V);
  EXPECT_LT(box.largest_extent(), 2.0f * pbox.largest_extent());
  EXPECT_GT(box.largest_extent(), 0.8f * pbox.largest_extent());
  EXPECT_GT(box.min.z(), pbox.min.z() - 20.0f);
  EXPECT_LT(box.max.z(), pbox.max.z() + 60.0f);
}

// Virtual sensor serving images: 3 good frames, then one that cannot be read, so the sensor stops sending.
TEST(CaptureCli, VirtualSensorThatStopsSendingTimesOut) {
  const fs::path dir = temp_dir() / "stops";
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir / ("depth_" + std::to_string(i) + ".png")).string(), cv::Mat(48, 64, CV_16UC1, cv::Scalar(700 + i)));
  std::ofstream(dir / "depth_3.png") << "not a png";
  const CliRun r = run("capture --source virtual:" + dir.string() +
                        " --intrinsics 60,60,31.5,23.5 --frames 30 --timeout-ms 1000 --out " + (temp_dir() / "s.ply").string(),
                    "");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("no depth frame within 1000 ms"), std::string::npos) << r.out;
}

// A device that stops in the middle of a recording (here: the virtual sensor's fourth image is unreadable, so it
// stops sending, as an unplugged camera does): the frames so far stay in a closed .oni that plays back, and
// the error says what happened and where they are.
TEST(CaptureCli, RecordingInterruptedKeepsTheFramesSoFar) {
  const fs::path dir = temp_dir() / "unplugged";
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir / ("depth_" + std::to_string(i) + ".png")).string(), cv::Mat(48, 64, CV_16UC1, cv::Scalar(700 + i)));
  std::ofstream(dir / "depth_3.png") << "not a png";
  const fs::path oni = temp_dir() / "unplugged.oni";
  fs::remove(oni);
  CliRun r = run("capture --source virtual:" + dir.string() + " --intrinsics 60,60,31.5,23.5 --mode dynamic --frames 30 "
                 "--timeout-ms 1000 --out " + oni.string(), "");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("stopped during the take"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("kept in " + oni.string()), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(oni)) << r.out;
  for (const auto& e : fs::directory_iterator(oni.parent_path()))
    EXPECT_EQ(e.path().string().find("unplugged.oni.tmp"), std::string::npos) << "temporary file left: " << e.path();
  r = run("frames " + oni.string() + " --out-dir " + (temp_dir() / "unplugged_frames").string() + " --format obj --mesh grid");
  ASSERT_EQ(r.rc, 0) << r.out;
  int frames = 0;
  for (const auto& e : fs::directory_iterator(temp_dir() / "unplugged_frames")) frames += e.path().extension() == ".obj";
  EXPECT_GE(frames, 2);
  EXPECT_LE(frames, 3);
}

// Dynamic capture into a take folder (rgbd_folder.h): a real RGB-D folder's depth and colour, a recording's
// depth, a source that stops mid-take, and a take that is never written over.
TEST(CaptureCli, DynamicCaptureIntoATakeFolder) {
  const std::string redwood = std::string(MESHREEL_SHARED_DATA_DIR) + "/depth-frames/redwood";
  if (fs::exists(redwood)) {
    const fs::path out = temp_dir() / "redwood_take";
    fs::remove_all(out);
    CliRun r = run("capture --source images:" + redwood + " --mode dynamic --frames 0 --out " + out.string() + "/");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("5, with colour"), std::string::npos) << r.out;
    EXPECT_TRUE(fs::is_regular_file(out / "depth" / "000004.png"));
    EXPECT_TRUE(fs::is_regular_file(out / "color" / "000004.png"));
    std::ifstream in(out / "intrinsics.json");
    const std::string json((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_NE(json.find("\"fx\": 525.0"), std::string::npos) << json;
    r = run("capture --source images:" + redwood + " --mode dynamic --frames 2 --out " + out.string() + "/");
    EXPECT_EQ(r.rc, 1) << r.out;
    EXPECT_NE(r.out.find("never written over"), std::string::npos) << r.out;
    // The take folder is itself a source (and a take): its own intrinsics, no --intrinsics needed.
    const fs::path again = temp_dir() / "redwood_take_again";
    fs::remove_all(again);
    r = run("capture --source images:" + out.string() + " --mode dynamic --frames 2 --out " + again.string() + "/");
    ASSERT_EQ(r.rc, 0) << r.out;
    EXPECT_NE(r.out.find("2, with colour"), std::string::npos) << r.out;
  }
  const std::string oni = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_face_expressions.oni";
  const fs::path from_oni = temp_dir() / "oni_take";
  fs::remove_all(from_oni);
  CliRun r = run("capture --source oni:" + oni + " --mode dynamic --frames 3 --out " + from_oni.string() + "/", "");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("3, with colour"), std::string::npos) << r.out;  // the bundled recording has colour
  EXPECT_TRUE(fs::is_regular_file(from_oni / "depth" / "000002.png"));
  EXPECT_TRUE(fs::is_regular_file(from_oni / "color" / "000002.png"));
  EXPECT_FALSE(fs::exists(from_oni / "depth" / "000003.png"));

  // A source that stops sending after three frames: they are kept in a finished take folder.
  const fs::path dir = temp_dir() / "unplugged_take_src";
  fs::create_directories(dir);
  for (int i = 0; i < 3; ++i)
    cv::imwrite((dir / ("depth_" + std::to_string(i) + ".png")).string(), cv::Mat(48, 64, CV_16UC1, cv::Scalar(700 + i)));
  std::ofstream(dir / "depth_3.png") << "not a png";
  const fs::path cut = temp_dir() / "unplugged_take";
  fs::remove_all(cut);
  r = run("capture --source images:" + dir.string() + " --intrinsics 60,60,31.5,23.5 --mode dynamic --frames 30 --out " +
          cut.string() + "/");
  EXPECT_EQ(r.rc, 1) << r.out;
  EXPECT_NE(r.out.find("stopped during the take"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3 frames it sent before are kept"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::is_regular_file(cut / "intrinsics.json")) << "the take folder is finished";
  EXPECT_TRUE(fs::is_regular_file(cut / "depth" / "000002.png"));
}

TEST(CaptureCli, VirtualMeshRecordedThenConverted) {
  const std::string mesh = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_neutral.obj";
  const fs::path oni = temp_dir() / "v.oni";
  CliRun r = run("capture --source virtual:" + mesh + " --mode dynamic --frames 6 --out " + oni.string(), "");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("6 delivered by the sensor"), std::string::npos) << r.out;
  r = run("frames " + oni.string() + " --out-dir " + (temp_dir() / "vf").string() + " --format obj --mesh grid --max-frames 3");
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_TRUE(fs::exists(temp_dir() / "vf" / "frame_00002.obj"));
  r = run("capture --source oni:" + oni.string() + " --frames 5 --max-depth-mm 1500 --mesh none --out " +
          (temp_dir() / "v.ply").string());
  ASSERT_EQ(r.rc, 0) << r.out;
  EXPECT_NE(r.out.find("5 combined"), std::string::npos) << r.out;
}

// A sensor without depth-to-colour registration, its colour camera 25 mm to the side (the virtual sensor's
// colour_offset_mm: it then offers no registration mode). Given the offset, `capture` reprojects colour onto
// the depth image with the parallax and agrees with a colour camera at the depth camera's own pinhole (the
// registered truth); without it, the colour is off by the parallax (about 10 px at 650 mm) and says so.
TEST(CaptureCli, ColourCameraOffsetReprojectsAnUnregisteredSensorsColour) {
  const std::string mesh = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_neutral.obj";
  auto spec = [&](const std::string& name, const std::string& extra) {
    const fs::path p = temp_dir() / name;
    std::ofstream f(p);
    f << "mesh = " << mesh << "\nmesh_unit = cm\ndistance_mm = 650\nwidth = 320\nheight = 240\nfx = 262.5\nfy = 262.5\n"
      << "noise = false\ncolor = on\n" << extra;
    return p.string();
  };
  const std::string beside = spec("beside.vsensor", "color_offset_mm = 25,0,0\n"), at = spec("at.vsensor", "");
  auto take = [&](const std::string& sensor, const std::string& name, const std::string& flags) {
    const fs::path out = temp_dir() / name;
    const CliRun r = run("capture --source virtual:" + sensor + " --mode dynamic --frames 2 " + flags + " --out " +
                             out.string() + "/",
                         "");
    EXPECT_EQ(r.rc, 0) << r.out;
    // How colour was brought onto depth, as the run says it.
    EXPECT_NE(r.out.find(flags.empty() ? (sensor == at ? "registration" : "assumed at the depth camera")
                                       : "the given depth-to-colour pose"),
              std::string::npos)
        << r.out;
    return std::pair{cv::imread((out / "color" / "000000.png").string(), cv::IMREAD_COLOR),
                     cv::imread((out / "depth" / "000000.png").string(), cv::IMREAD_UNCHANGED)};
  };
  const auto [truth, depth] = take(at, "at", "");
  const auto [given, d1] = take(beside, "given", "--color-offset-mm 25,0,0");
  const auto [ignored, d2] = take(beside, "ignored", "");
  ASSERT_FALSE(truth.empty());
  ASSERT_FALSE(given.empty());
  ASSERT_FALSE(ignored.empty());
  // Over the face's pixels: the share whose colour is within 12 levels of the truth's in every channel.
  auto agree = [&](const cv::Mat& c) {
    int64_t n = 0, ok = 0;
    for (int y = 0; y < depth.rows; ++y)
      for (int x = 0; x < depth.cols; ++x) {
        const uint16_t z = depth.at<uint16_t>(y, x);
        if (z == 0 || z > 900) continue;
        ++n;
        const cv::Vec3b a = c.at<cv::Vec3b>(y, x), b = truth.at<cv::Vec3b>(y, x);
        ok += std::abs(a[0] - b[0]) <= 12 && std::abs(a[1] - b[1]) <= 12 && std::abs(a[2] - b[2]) <= 12;
      }
    EXPECT_GT(n, 5000);
    return double(ok) / double(std::max<int64_t>(1, n));
  };
  const double a_given = agree(given), a_ignored = agree(ignored);
  std::printf("colour within 12 levels of the registered truth: offset given %.3f, ignored %.3f\n", a_given, a_ignored);
  EXPECT_GT(a_given, 0.95);
  EXPECT_LT(a_ignored, 0.6);
}

}  // namespace
