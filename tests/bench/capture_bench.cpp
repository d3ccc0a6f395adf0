// Capture benchmarks: back-projection of a 640x480 frame, combining 30 frames, grid meshing, and recording
// from the virtual OpenNI2 sensor at 30 fps. Prints a markdown table (docs/benchmarks-capture.md).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "virtual_driver/virtual_sensor.h"

using namespace meshreel;
using namespace meshreel::capture;
namespace fs = std::filesystem;

// The times of `reps` runs of f, in ms, fastest first.
template <class F>
std::vector<double> sorted_times_ms(int reps, F&& f) {
  std::vector<double> t;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    t.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(t.begin(), t.end());
  return t;
}

template <class F>
double median_ms(int reps, F&& f) {
  const std::vector<double> t = sorted_times_ms(reps, f);
  return t[t.size() / 2];
}

// Median and fastest of `reps` runs, as "median ms (fastest)": on a shared machine the fastest run is closest
// to what the code costs, the median to what a user sees.
template <class F>
std::string median_and_min_ms(int reps, F&& f) {
  const std::vector<double> t = sorted_times_ms(reps, f);
  char text[64];
  std::snprintf(text, sizeof text, "%.2f ms (fastest %.2f)", t[t.size() / 2], t[0]);
  return text;
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string one, five, fifteen;
  f >> one >> five >> fifteen;
  return one + " " + five + " " + fifteen;
}

int main(int argc, char** argv) {
  const fs::path dir = fs::temp_directory_path() / ("meshreel-capture-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const char* src_dir = std::getenv("MESHREEL_BENCH_MESH");
  const std::string spec_path = (dir / "bench.vsensor").string();
  {
    std::ofstream f(spec_path);
    f << "mesh = " << (src_dir ? src_dir : MESHREEL_SOURCE_MESH) << "\nmesh_unit = cm\ndistance_mm = 650\n"
      << "background_mm = 250\nwidth = 640\nheight = 480\nfps = 30\n";
  }
  ::setenv(kVirtualSensorEnv, spec_path.c_str(), 1);
  if (Status st = reexec_with_private_openni(argc, argv); !st) std::fprintf(stderr, "%s\n", st.error().message.c_str());

  auto spec = read_virtual_sensor_spec(spec_path);
  auto vs = VirtualSensor::load(*spec);
  if (!vs) {
    std::fprintf(stderr, "%s\n", vs.error().message.c_str());
    return 1;
  }
  std::printf("| benchmark | figure | target |\n|---|---|---|\n");

  // Back-projection of a real 640x480 frame (PCL grabber) when present, else a virtual one.
  DepthFrame frame;
  std::string what = "virtual ICT face, 640x480";
  const std::string pcl = std::string(MESHREEL_SHARED_DATA_DIR) + "/depth-frames/pcl-grabber/frame_20121214T142255.814212_depth.tiff";
  CameraIntrinsics K;
  K.cx = 320;
  K.cy = 240;
  if (auto f = read_depth_image(pcl, K, 1000)) {
    frame = *f;
    what = "real PCL frame, 640x480";
  } else {
    frame = vs->frame(0).value();
  }
  int64_t npts = 0;
  std::printf("| load average at the start (/proc/loadavg) | %s | |\n", load_average().c_str());
  // A capture loop passes the same output every frame, so its buffers are reused (no page faults); a fresh
  // output per call pays a page fault per 4 KiB of the ~9 MB it writes.
  BackProjectParams one, two;
  one.threads = 1;
  two.threads = 2;
  OrganizedPointCloud reused1, reused2;
  const std::string bp1 = median_and_min_ms(200, [&] { back_project(frame, one, reused1); });
  const std::string bp2 = median_and_min_ms(200, [&] { back_project(frame, two, reused2); });
  npts = reused1.cloud.size();
  BackProjectParams nonorm = one;
  nonorm.estimate_normals = false;
  OrganizedPointCloud reused_nn;
  const std::string bp_nn = median_and_min_ms(200, [&] { back_project(frame, nonorm, reused_nn); });
  // Live frames differ in their point count: alternate the frame with a copy that lost a few pixels.
  DepthFrame fewer = frame;
  for (size_t i = 0; i < fewer.depth.size(); i += 997) fewer.depth[i] = 0;
  OrganizedPointCloud alternating;
  int flip = 0;
  const std::string bp_alt = median_and_min_ms(200, [&] { back_project((flip++ & 1) ? fewer : frame, one, alternating); });
  const std::string bp_fresh1 = median_and_min_ms(30, [&] { (void)back_project(frame, one).cloud.size(); });
  const std::string bp_fresh2 = median_and_min_ms(30, [&] { (void)back_project(frame, two).cloud.size(); });
  std::printf("| back_project (%s, %lld points), with normals, reused output, 1 thread | %s | <= 2 ms |\n",
              what.c_str(), static_cast<long long>(npts), bp1.c_str());
  std::printf("| back_project, with normals, reused output, 2 threads | %s | <= 2 ms |\n", bp2.c_str());
  std::printf("| back_project, with normals, reused output, 1 thread, point count changing every frame | %s | <= 2 ms |\n",
              bp_alt.c_str());
  std::printf("| back_project, without normals, reused output, 1 thread | %s | |\n", bp_nn.c_str());
  std::printf("| back_project, with normals, fresh output each call, 1 thread | %s | |\n", bp_fresh1.c_str());
  std::printf("| back_project, with normals, fresh output each call, 2 threads | %s | |\n", bp_fresh2.c_str());

  // --back-project: only the rows above (quick to rerun while tuning).
  if (argc > 1 && std::string(argv[1]) == "--back-project") return 0;

  std::vector<DepthFrame> frames;
  for (int i = 0; i < 30; ++i) frames.push_back(vs->frame(i).value());
  const double fuse = median_ms(5, [&] { (void)fuse_depth_frames(frames); });
  DepthFusionParams med;
  med.method = DepthFusionMethod::Median;
  const double fuse_med = median_ms(5, [&] { (void)fuse_depth_frames(frames, med); });
  std::printf("| combine 30 frames 640x480, mean near median | %.1f ms | < 1000 ms (30 frames at 30 fps) |\n", fuse);
  std::printf("| combine 30 frames 640x480, median | %.1f ms | < 1000 ms |\n", fuse_med);
  const DepthFusionResult fused = fuse_depth_frames(frames).value();
  const OrganizedPointCloud pc = back_project(fused.frame);
  const double gm = median_ms(20, [&] { (void)grid_mesh(pc); });
  std::printf("| grid mesh of the combined frame (%lld points) | %.2f ms | |\n", static_cast<long long>(pc.cloud.size()), gm);
  const double bil = median_ms(3, [&] { (void)bilateral_filter_depth(fused.frame); });
  std::printf("| bilateral smoothing 640x480 (sigma 2 px, 4 mm) | %.1f ms | |\n", bil);
  const double render = median_ms(10, [&] { (void)vs->frame(3); });
  std::printf("| virtual sensor: render one 640x480 frame (26,719-vertex head) | %.1f ms | < 33 ms |\n", render);

  RecordParams rp;
  rp.frames = 90;
  auto rec = record_oni(kVirtualSensorUri, (dir / "rec.oni").string(), rp);
  if (!rec) {
    std::printf("| record 90 frames | FAILED: %s | |\n", rec.error().message.c_str());
  } else {
    std::printf("| record 90 frames 640x480 from the virtual sensor via openni::Recorder | %.2f fps, %lld not read live (recorder still got them), "
                "%lld frames in the file | 30 fps, 0 dropped |\n",
                rec->fps, static_cast<long long>(rec->index_gaps), static_cast<long long>(rec->frames_in_file));
    std::printf("| .oni size (90 frames, 16z lossless) | %.1f MB | |\n", fs::file_size(dir / "rec.oni") / 1e6);
    auto src = open_oni_file((dir / "rec.oni").string());
    if (src) {
      int n = 0;
      const auto t0 = std::chrono::steady_clock::now();
      while (true) {
        auto f = (*src)->next_frame(2000);
        if (!f || !f->has_value()) break;
        ++n;
      }
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("| play back the .oni (manual stepping) | %d frames, %.0f frames/s | every frame |\n", n, n / s);
      (*src)->close();
    }
  }
  std::error_code ec;
  fs::remove_all(dir, ec);
  return 0;
}
