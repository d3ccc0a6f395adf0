// The web player's decode time (web/decode-worker.js in headless Chromium) beside the desktop decoder's
// (decode_v1, parse_legacy_3ba) on the ICT 240-frame sequence, as v1 and as a legacy file at the same
// bound; and, while it is there, the page's #dump of a frame against the desktop decode of the same frame.
// Prints markdown (scripts/bench web writes it into docs/benchmarks.md). Not part of the test suite.
//   web_player_bench [SHARED_DATA_DIR] [--loads N] [--keep DIR]   (--keep: write the files there and leave
//   them)
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "headless_chromium.h"
#include "meshreel/codec_v1.h"
#include "meshreel/compressed_animation.h"
#include "meshreel/ict_sequence.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/legacy_3ba.h"
#include "meshreel/pca_codec.h"

namespace {

namespace fs = std::filesystem;
using namespace meshreel;

double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

struct Desktop {
  double cpu_ms = 0, wall_ms = 0;
};

template <class F>
Desktop time_desktop(int reps, F&& decode) {
  std::vector<double> cpu, wall;
  for (int i = 0; i < reps; ++i) {
    const double c0 = cpu_now(), w0 = wall_now();
    decode();
    cpu.push_back(1000 * (cpu_now() - c0));
    wall.push_back(1000 * (wall_now() - w0));
  }
  return {median(cpu), median(wall)};
}

struct Web {
  double decode_ms = 0, prepare_ms = 0, round_trip_ms = 0, upload_ms = 0, first_frame_ms = 0;
  double dump_max_diff_mm = -1;
  std::string error;
};

const char* kSettled = R"JS(new Promise((resolve) => {
  const t0 = performance.now();
  const poll = () => {
    const d = document.documentElement.dataset;
    if ((d.meshreelState === 'ready' && d.meshreelDrawnFrame !== undefined) || d.meshreelState === 'error' || performance.now() - t0 > 120000) {
      const pre = document.getElementById('meshreel-dump');
      resolve({ state: d.meshreelState, error: document.getElementById('meshreel-error').textContent,
                timings: window.meshreel.timings, dump: pre.textContent });
    } else setTimeout(poll, 10);
  };
  poll();
}))JS";

// `loads` fresh page loads of `html`; the first with #dump=`dump_frame`, compared against `reference`.
Web time_web(web_test::HeadlessChromium& b, const fs::path& html, int loads, int dump_frame,
             const MatrixX3f& reference) {
  Web w;
  std::vector<double> decode, prepare, trip, upload, first;
  for (int i = 0; i < loads; ++i) {
    std::string err;
    const std::string url =
        "file://" + fs::absolute(html).string() + (i == 0 ? "#dump=" + std::to_string(dump_frame) : "");
    if (!b.navigate(url, 60, err)) {
      w.error = err;
      return w;
    }
    auto v = b.evaluate(kSettled, 150, err);
    if (!v || v->value("state", "") != "ready") {
      w.error = v ? v->value("error", "not ready") : err;
      return w;
    }
    const auto& t = (*v)["timings"];
    decode.push_back(t.value("decodeMs", 0.0));
    prepare.push_back(t.value("prepareMs", 0.0));
    trip.push_back(t.value("workerRoundTripMs", 0.0));
    upload.push_back(t.value("uploadMs", 0.0));
    first.push_back(t.value("firstFrameMs", 0.0));
    if (i == 0) {
      const auto dump = nlohmann::json::parse(v->value("dump", ""), nullptr, false);
      if (dump.is_array() && dump.size() == size_t(3 * reference.rows())) {
        w.dump_max_diff_mm = 0;
        for (Eigen::Index r = 0; r < reference.rows(); ++r)
          for (int c = 0; c < 3; ++c)
            w.dump_max_diff_mm = std::max(w.dump_max_diff_mm, std::abs(dump[size_t(3 * r + c)].get<double>() -
                                                                       double(reference(r, c))));
      }
    }
  }
  w.decode_ms = median(decode);
  w.prepare_ms = median(prepare);
  w.round_trip_ms = median(trip);
  w.upload_ms = median(upload);
  w.first_frame_ms = median(first);
  return w;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  int loads = 5;
  std::string keep;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--loads" && i + 1 < argc)
      loads = std::max(1, std::atoi(argv[++i]));
    else if (a == "--keep" && i + 1 < argc)
      keep = argv[++i];
    else
      data = a;
  }
  auto seq = make_ict_sequence(data + "/ict-facekit");
  if (!seq) {
    std::printf("ICT sequence unavailable: %s\n", seq.error().message.c_str());
    return 1;
  }
  const Animation& a = *seq;
  const fs::path dir = !keep.empty()
                           ? fs::path(keep)
                           : fs::temp_directory_path() / ("meshreel_web_bench_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const double bound_mm = 1.0;

  CodecV1Params vp;
  vp.max_error_mm = bound_mm;
  auto v1 = encode_v1(a, vp);
  PcaParams pp;
  pp.max_error_mm = bound_mm;
  auto pca = pca_compress(a, pp);
  if (!v1 || !pca) {
    std::printf("encode failed: %s\n", !v1 ? v1.error().message.c_str() : pca.error().message.c_str());
    return 1;
  }
  const fs::path v1_path = dir / "ict.3ba", legacy_path = dir / "ict_legacy.3ba";
  (void)write_file_atomically(v1_path.string(), [&](std::ostream& o) {
    o.write(v1->bytes.data(), std::streamsize(v1->bytes.size()));
    return Status::Ok();
  });
  (void)write_legacy_3ba(legacy_path.string(), make_compressed(a, pca->pca));
  const std::string legacy_bytes = *read_file_bytes(legacy_path.string());

  const int reps = 5;
  const Desktop d_v1 = time_desktop(reps, [&] { (void)decode_v1(v1->bytes, "bench"); });
  const Desktop d_legacy = time_desktop(reps, [&] { (void)parse_legacy_3ba(legacy_bytes, "bench"); });

  const int dump_frame = 120;
  const MatrixX3f ref_v1 = frame_of(pca_reconstruct(decode_v1(v1->bytes, "bench")->pca), dump_frame);
  const MatrixX3f ref_legacy =
      frame_of(pca_reconstruct(parse_legacy_3ba(legacy_bytes, "bench")->pca), dump_frame);

  std::string why_not;
  web_test::ChromiumOptions o;
  o.width_px = 1280;
  o.height_px = 720;
  auto browser = web_test::HeadlessChromium::start(o, why_not);
  if (!browser) {
    std::printf("headless Chromium unavailable: %s\n", why_not.c_str());
    return 1;
  }
  std::string version;
  if (FILE* p = ::popen(("\"" + browser->executable() + "\" --version 2>/dev/null").c_str(), "r")) {
    char line[256];
    if (std::fgets(line, sizeof line, p)) version = line;
    ::pclose(p);
    while (!version.empty() && (version.back() == '\n' || version.back() == ' ')) version.pop_back();
  }
  struct Row {
    const char* format;
    fs::path file;
    uint64_t bytes;
    int components;
    Desktop desktop;
    const MatrixX3f* ref;
    Web web;
  };
  std::vector<Row> rows = {
      {"v1", v1_path, v1->bytes.size(), v1->components, d_v1, &ref_v1, {}},
      {"legacy", legacy_path, legacy_bytes.size(), int(pca->pca.num_components()), d_legacy, &ref_legacy, {}},
  };
  for (Row& r : rows) {
    const fs::path html = dir / (r.file.stem().string() + ".html");
    const std::string cmd = std::string("\"") + MESHREEL_CLI_EXE + "\" export \"" + r.file.string() +
                            "\" --format html --out \"" + html.string() + "\" > /dev/null";
    if (std::system(cmd.c_str()) != 0) {
      r.web.error = "meshreel export failed";
      continue;
    }
    r.web = time_web(*browser, html, loads, dump_frame, *r.ref);
  }

  std::printf("### Decode time: web player (headless Chromium) vs desktop, ICT 240-frame sequence\n\n");
  std::printf(
      "ICT sequence, %lld frames x %lld vertices, %lld triangles, compressed at max %.1f mm (v1: encode_v1; "
      "legacy: "
      "pca_compress), each exported with `meshreel export --format html` and opened from disk in %s, %s "
      "(headless, SwiftShader WebGL2, 1280x720). Desktop: the C++ reader on the bytes in memory, median of "
      "%d runs, "
      "one thread. Web: median of %d fresh page loads, performance.now() around each step.\n\n",
      (long long)a.num_frames(), (long long)a.num_vertices(), (long long)a.topology.F.rows(), bound_mm,
      browser->executable().c_str(), version.c_str(), reps, loads);
  std::printf(
      "| file | bytes | components | desktop decode (CPU ms) | desktop decode (wall ms) | web decode in the "
      "worker (ms) | "
      "web seam split, bounds, GPU layout (ms) | page: worker round trip (ms) | page: GPU upload (ms) | "
      "page: first frame after navigation start (ms) | "
      "#dump=%d vs desktop, max mm |\n",
      dump_frame);
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Row& r : rows) {
    if (!r.web.error.empty()) {
      std::printf("| %s | %llu | %d | %.1f | %.1f | error: %s | | | | | |\n", r.format,
                  (unsigned long long)r.bytes, r.components, r.desktop.cpu_ms, r.desktop.wall_ms,
                  r.web.error.c_str());
      continue;
    }
    std::printf("| %s | %llu | %d | %.1f | %.1f | **%.1f** | %.1f | %.1f | %.1f | %.1f | %.2g |\n", r.format,
                (unsigned long long)r.bytes, r.components, r.desktop.cpu_ms, r.desktop.wall_ms,
                r.web.decode_ms, r.web.prepare_ms, r.web.round_trip_ms, r.web.upload_ms, r.web.first_frame_ms,
                r.web.dump_max_diff_mm);
  }
  std::printf("\n");
  std::error_code ec;
  if (keep.empty()) fs::remove_all(dir, ec);
  return 0;
}
