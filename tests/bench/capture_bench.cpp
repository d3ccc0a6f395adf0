// Capture benchmarks: back-projection of a 640x480 frame, combining 30 frames, grid meshing, and recording
// from the virtual OpenNI2 sensor: rendering every frame, and at its nominal 30 fps from pre-made frames (an
// image folder served by the same driver). Prints a markdown table (docs/benchmarks.md, capture section).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "virtual_driver/virtual_sensor.h"

extern char** environ;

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

constexpr int kPremadeFrames = 30;

// The content of a depth frame, less its last 8 pixels: Debian's 16z codec sometimes changes the final pixels
// of a frame (see tests/capture/virtual_openni_test.cpp), everything else comes back bit for bit.
size_t frame_key(const std::vector<uint16_t>& depth) {
  const size_t n = depth.size() > 8 ? depth.size() - 8 : 0;
  return std::hash<std::string_view>{}(std::string_view(reinterpret_cast<const char*>(depth.data()), n * 2));
}

// The 30 fps point at 640x480, which rendering the head (~45 ms a frame) cannot show: 30 frames rendered once
// into a folder, served by the virtual driver at the spec's 30 fps, recorded through record_oni (the path of
// `meshreel capture --mode dynamic`). The driver reads the spec when OpenNI2 starts, once per process, so
// this runs in a process of its own (`--record-images`).
int record_premade_frames(const VirtualSensor& renderer, const fs::path& dir, const std::string& frames_spec) {
  const fs::path folder = dir / "frames";
  fs::create_directories(folder);
  std::unordered_map<size_t, int> image_of_key;
  for (int i = 0; i < kPremadeFrames; ++i) {
    auto f = renderer.frame(i);
    char name[32];
    std::snprintf(name, sizeof name, "depth_%02d.png", i);
    if (!f || !write_depth_png((folder / name).string(), *f)) {
      std::printf("| record from pre-made frames | FAILED: cannot make frame %d | |\n", i);
      return 1;
    }
    image_of_key[frame_key(f->depth)] = i;
  }
  const CameraIntrinsics& K = renderer.spec().intrinsics;
  {
    std::ofstream f(frames_spec);
    f << "images = " << folder.string() << "\nwidth = " << K.width << "\nheight = " << K.height << "\nfx = " << K.fx
      << "\nfy = " << K.fy << "\nfps = 30\n";
  }
  const std::string load = load_average();
  RecordParams rp;
  rp.frames = 90;
  const std::string oni = (dir / "frames.oni").string();
  auto rec = record_oni(kVirtualSensorUri, oni, rp);
  if (!rec) {
    std::printf("| record 90 frames from pre-made frames | FAILED: %s | |\n", rec.error().message.c_str());
    return 1;
  }
  // Read the file back: which pre-made image each frame is (by content), and the driver's timestamps.
  int n = 0, unknown = 0;
  int64_t content_gaps = 0, time_gaps = 0;
  int prev_image = -1;
  double prev_t = -1, max_dt = 0;
  std::vector<double> times;  // the driver's timestamps, in file order
  const double period = 1.0 / 30;
  if (auto src = open_oni_file(oni)) {
    while (true) {
      auto f = (*src)->next_frame(2000);
      if (!f || !f->has_value()) break;
      const auto it = image_of_key.find(frame_key((*f)->depth));
      const int image = it == image_of_key.end() ? -1 : it->second;
      if (image < 0) ++unknown;
      else if (prev_image >= 0) content_gaps += (image - prev_image - 1 + kPremadeFrames) % kPremadeFrames;
      if (image >= 0) prev_image = image;
      const double t = (*f)->timestamp_s;
      times.push_back(t);
      if (prev_t >= 0) {
        max_dt = std::max(max_dt, t - prev_t);
        time_gaps += std::max(0L, std::lround((t - prev_t) / period) - 1);
      }
      prev_t = t;
      ++n;
    }
    (*src)->close();
  } else {
    std::printf("| play back the pre-made-frame .oni | FAILED: %s | |\n", src.error().message.c_str());
    return 1;
  }
  std::printf("| load average before recording from pre-made frames (/proc/loadavg) | %s | |\n", load.c_str());
  std::printf("| record 90 frames 640x480 from pre-made frames (%d virtual-sensor PNGs, looped) at the sensor's 30 fps "
              "via openni::Recorder: rate, first to last frame read | %.2f fps (%lld frames in %.3f s) | 30 fps |\n",
              kPremadeFrames, rec->fps, static_cast<long long>(rec->frames_seen),
              rec->fps > 0 ? (rec->frames_seen - 1) / rec->fps : 0.0);
  std::printf("| the same: frames numbered by the driver vs frames in the .oni (file count / read back) | %lld vs %lld / %d "
              "| every numbered frame in the file |\n",
              static_cast<long long>(rec->frames_seen), static_cast<long long>(rec->frames_in_file), n);
  std::printf("| the same: gaps in frame numbers read live; frames missing in the file by content, by timestamp; "
              "frames matching no pre-made image | %lld; %lld, %lld; %d | 0 |\n",
              static_cast<long long>(rec->index_gaps), static_cast<long long>(content_gaps),
              static_cast<long long>(time_gaps), unknown);
  // The driver's clock: the slope of a line fitted to the timestamps (frame k of the file at k periods, as
  // there are no gaps), and how late the latest frame was against the first frame's schedule.
  double mean_k = 0, mean_t = 0, sxy = 0, sxx = 0, latest_ms = 0, earliest_ms = 0;
  const size_t m = times.size();
  for (size_t k = 0; k < m; ++k) mean_k += static_cast<double>(k) / m, mean_t += times[k] / m;
  for (size_t k = 0; k < m; ++k) {
    sxy += (k - mean_k) * (times[k] - mean_t);
    sxx += (k - mean_k) * (k - mean_k);
    latest_ms = std::max(latest_ms, (times[k] - times[0] - k * period) * 1e3);
    earliest_ms = std::min(earliest_ms, (times[k] - times[0] - k * period) * 1e3);
  }
  std::printf("| the same: driver timestamps in the file: clock rate (line fit), longest interval, frames "
              "against the first one's schedule | %.3f fps, %.1f ms, %.1f to +%.1f ms | 30 fps, 33.3 ms, never early |\n",
              sxy > 0 ? sxx / sxy : 0.0, max_dt * 1e3, earliest_ms, latest_ms);
  std::printf("| the same: CPU of the process while recording (driver, recorder, read loop; 2 cores) | %.0f%% of one core "
              "(%.2f s CPU in %.2f s) | |\n",
              rec->seconds > 0 ? 100.0 * rec->cpu_seconds / rec->seconds : 0.0, rec->cpu_seconds, rec->seconds);
  // The driver's own work per frame: reading one pre-made PNG (the recorder's compression and this process's
  // read loop are the rest of the CPU above).
  auto images = read_virtual_sensor_spec(frames_spec);
  auto reader = images ? VirtualSensor::load(*images) : Expected<VirtualSensor>(images.error());
  if (reader) {
    int64_t k = 0;
    const std::string read_ms = median_and_min_ms(30, [&] { (void)reader->frame(k++); });
    std::printf("| the same: the driver's work per frame, reading one pre-made 640x480 PNG | %s | |\n", read_ms.c_str());
  }
  std::fflush(stdout);
  return 0;
}

int main(int argc, char** argv) {
  // --record-images: only the pre-made-frame recording rows (also how the full run gets them, in a child).
  const bool premade_only = argc > 1 && std::string(argv[1]) == "--record-images";
  const fs::path dir = fs::temp_directory_path() / ("meshreel-capture-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const char* src_dir = std::getenv("MESHREEL_BENCH_MESH");
  const std::string spec_path = (dir / "bench.vsensor").string();
  {
    std::ofstream f(spec_path);
    f << "mesh = " << (src_dir ? src_dir : MESHREEL_SOURCE_MESH) << "\nmesh_unit = cm\ndistance_mm = 650\n"
      << "background_mm = 250\nwidth = 640\nheight = 480\nfps = 30\n";
  }
  const std::string frames_spec = (dir / "frames.vsensor").string();
  ::setenv(kVirtualSensorEnv, premade_only ? frames_spec.c_str() : spec_path.c_str(), 1);
  if (Status st = reexec_with_private_openni(argc, argv); !st) std::fprintf(stderr, "%s\n", st.error().message.c_str());

  auto spec = read_virtual_sensor_spec(spec_path);
  auto vs = VirtualSensor::load(*spec);
  if (!vs) {
    std::fprintf(stderr, "%s\n", vs.error().message.c_str());
    return 1;
  }
  if (premade_only) {
    if (argc < 3 || std::string(argv[2]) != "--rows-only") std::printf("| benchmark | figure | target |\n|---|---|---|\n");
    const int rc = record_premade_frames(*vs, dir, frames_spec);
    std::error_code ec;
    fs::remove_all(dir, ec);
    return rc;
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
  std::fflush(stdout);
  char self[] = "/proc/self/exe", mode[] = "--record-images", rows[] = "--rows-only";
  char* child_argv[] = {argv[0], mode, rows, nullptr};
  pid_t pid = 0;
  int status = 0;
  if (posix_spawn(&pid, self, nullptr, nullptr, child_argv, environ) != 0 || waitpid(pid, &status, 0) != pid ||
      !WIFEXITED(status) || WEXITSTATUS(status) != 0)
    std::printf("| record from pre-made frames | FAILED: the --record-images run did not finish | |\n");
  return 0;
}
