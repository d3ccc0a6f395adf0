// Compression benchmark: rate-distortion of the legacy layout, the v1 codec, raw PC2, PC2 + zstd and glTF
// morph targets on the synthetic ICT face sequence and the Khronos Fox and MorphStressTest animations;
// encode, decode and CPU playback times. Prints markdown (scripts/bench compression writes it to
// docs/benchmarks.md). --large instead times PCA and the v1 encode on a 1,000-frame, 30,000-vertex
// animation (the "seconds, not minutes" target), each step in a forked child for its peak memory.
//   compression_bench [--data DIR] [--quick | --large]
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "meshreel/animation_io.h"
#include "meshreel/codec_v1.h"
#include "meshreel/gltf_export.h"
#include "meshreel/ict_sequence.h"
#include "meshreel/legacy_3ba.h"
#include "meshreel/playback.h"

using namespace meshreel;
namespace fs = std::filesystem;

namespace {

// CPU time of this process: the benchmark machine is shared, and the targets are stated for one core.
double now() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct Dataset {
  std::string name;
  Animation anim;
};

std::string cpu_name() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  }
  return "unknown CPU";
}

double bpfv(uint64_t bytes, const Animation& a) { return 8.0 * double(bytes) / double(a.num_frames() * a.num_vertices()); }

void row(const char* format, const std::string& setting, uint64_t bytes, const Animation& a, double kg, double max_mm,
         double enc_s, double dec_s) {
  std::printf("| %s | %s | %llu | %.3f | %.1f | %.4f | %.4f | %s | %s |\n", format, setting.c_str(), (unsigned long long)bytes,
              bpfv(bytes, a), 96.0 / bpfv(bytes, a), kg, max_mm, enc_s >= 0 ? (std::to_string(enc_s).substr(0, 5) + " s").c_str() : "-",
              dec_s >= 0 ? (std::to_string(dec_s).substr(0, 5) + " s").c_str() : "-");
}

void bench(const Dataset& d, const std::vector<double>& bounds_mm) {
  const Animation& a = d.anim;
  const int64_t F = a.num_frames(), V = a.num_vertices();
  const double extent = bounding_box(a.frames[0]).largest_extent();
  std::printf("\n### %s: %lld frames x %lld vertices, %lld triangles, %lld UVs, extent %.1f mm\n\n", d.name.c_str(),
              (long long)F, (long long)V, (long long)a.topology.F.rows(), (long long)a.topology.UV.rows(), extent);
  std::printf("| format | setting | bytes | bpfv | ratio vs 96 bpfv | KG %% | max mm | encode (CPU) | decode (CPU) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const uint64_t pc2 = 32 + uint64_t(F * V) * 12;
  row("raw PC2", "float32 xyz, no topology", pc2, a, 0, 0, -1, -1);
  {
    const fs::path tmp = fs::temp_directory_path() / "meshreel_bench.pc2";
    if (!write_pc2(tmp.string(), a).ok()) return;
    std::ifstream in(tmp, std::ios::binary);
    std::string raw((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::string z(ZSTD_compressBound(raw.size()), '\0');
    const double t0 = now();
    const size_t n = ZSTD_compress(z.data(), z.size(), raw.data(), raw.size(), 19);
    const double t1 = now();
    std::string back(raw.size(), '\0');
    ZSTD_decompress(back.data(), back.size(), z.data(), n);
    row("PC2 + zstd", "level 19, lossless", n, a, 0, 0, t1 - t0, now() - t1);
  }
  const uint64_t topo_legacy = 4 + 24 * uint64_t(a.topology.F.rows()) + 4 + 8 * uint64_t(a.topology.has_uvs() ? a.topology.UV.rows() : 0);
  struct Point {
    double bound;
    int n;
    CompressedAnimation legacy;
    double v1_bytes;
  };
  std::vector<Point> points;
  CodecV1Sizes first_sizes;
  for (double E : bounds_mm) {
    PcaParams pp;
    pp.max_error_mm = E;
    double t0 = now();
    auto r = pca_compress(a, pp);
    const double enc = now() - t0;
    if (!r) {
      std::printf("| legacy .3ba | max %.2f mm | error: %s |\n", E, r.error().message.c_str());
      continue;
    }
    const uint64_t bytes = legacy_3ba_size(F, V, r->pca.num_components(), a.topology.F.rows(), a.topology.has_uvs() ? a.topology.UV.rows() : 0);
    CompressedAnimation c = make_compressed(a, r->pca);
    const fs::path tmp = fs::temp_directory_path() / "meshreel_bench.3ba";
    (void)write_legacy_3ba(tmp.string(), c);
    t0 = now();
    auto back = read_legacy_3ba(tmp.string());
    const double dec = now() - t0;
    row("legacy .3ba", "max " + std::to_string(E).substr(0, 4) + " mm, n=" + std::to_string(r->pca.num_components()), bytes, a,
        r->error.kg_percent, r->error.max_mm, enc, dec);
    auto glb = export_glb(c);
    if (glb) {
      row("glTF morph targets", "same PCA, " + std::to_string(glb->morph_targets) + " targets", glb->bytes.size(), a,
          r->error.kg_percent, r->error.max_mm, -1, -1);
    }
    CodecV1Params vp;
    vp.max_error_mm = E;
    t0 = now();
    auto v = encode_v1(a, vp);
    const double venc = now() - t0;
    if (!v) {
      std::printf("| v1 .3ba | max %.2f mm | error: %s |\n", E, v.error().message.c_str());
      continue;
    }
    t0 = now();
    auto vd = decode_v1(v->bytes, "bench");
    const double vdec = now() - t0;
    // Like for like: the legacy layout has no texture (the thesis viewer read it from a file beside the .3ba),
    // while v1 embeds it, so the ratio leaves the embedded texture out.
    const uint64_t legacy_same_error = bytes, v1_without_texture = v->bytes.size() - v->sizes.texture;
    const std::string texture = v->sizes.texture > 0 ? " (texture excluded: v1 embeds it in " + std::to_string(v->sizes.texture) +
                                                           " bytes, legacy keeps it in a separate file)" : "";
    row("**v1 .3ba**", "max " + std::to_string(E).substr(0, 4) + " mm, n=" + std::to_string(v->components) + ", step " +
        std::to_string(v->coefficient_step_mm).substr(0, 5) + " mm, " + std::to_string(double(legacy_same_error) / double(v1_without_texture)).substr(0, 5) +
        "x smaller than legacy" + texture, v->bytes.size(), a, v->error.kg_percent, v->error.max_mm, venc, vdec);
    if (points.empty()) first_sizes = v->sizes;
    points.push_back({E, v->components, std::move(c), double(v->bytes.size())});
    (void)topo_legacy;
  }
  if (!points.empty()) {
    const CodecV1Sizes& z = first_sizes;
    std::printf("\nv1 at max %.2f mm, bytes by section (with their headers): header %llu, mean %llu, basis %llu, "
                "coefficients %llu, triangles %llu, UVs %llu, texture %llu.\n", points.front().bound,
                (unsigned long long)z.header, (unsigned long long)z.mean, (unsigned long long)z.basis,
                (unsigned long long)z.coefficients, (unsigned long long)z.topology, (unsigned long long)z.uvs,
                (unsigned long long)z.texture);
  }
  // Playback: CPU decode of one frame (positions; positions + normals + seam gather) at 32 components.
  PcaParams pp;
  pp.components = 32;
  auto r = pca_compress(a, pp);
  if (r) {
    PlaybackDecoder dec(make_compressed(a, r->pca));
    MatrixX3f P, Ps, Ns;
    const int reps = 200;
    double t0 = now();
    for (int i = 0; i < reps; ++i) dec.decode_positions(i % F, P);
    const double pos_ms = 1000.0 * (now() - t0) / reps;
    t0 = now();
    for (int i = 0; i < reps / 4; ++i) dec.decode_split(i % F, Ps, Ns);
    const double full_ms = 1000.0 * (now() - t0) / (reps / 4);
    std::printf("\nPlayback (CPU, one core, %lld components): positions %.3f ms/frame; positions + normals + seam "
                "gather (%zu split vertices) %.3f ms/frame.\n", (long long)r->pca.num_components(), pos_ms,
                dec.split().source_vertex.size(), full_ms);
  }
}


// ---- --large: 1,000 frames x 30,000 vertices ----

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double peak_rss_mib() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return double(u.ru_maxrss) / 1024.0;  // Linux reports KiB
}

// Splits triangles 1-to-4 in mesh order (edge midpoints, and UV midpoints, shared with neighbours) until
// the mesh has at least `target` vertices: a denser patch whose new vertices follow their edges in every
// frame. Split triangles leave T-junctions with unsplit neighbours, which no codec stage minds.
void densify(Animation& a, int64_t target) {
  Mesh& t = a.topology;
  const bool uv = t.has_uvs();
  std::vector<std::pair<int32_t, int32_t>> new_v, new_uv;  // the two ends of each new vertex's / UV's edge
  std::map<std::pair<int32_t, int32_t>, int32_t> mid_v, mid_uv;
  auto midpoint = [](std::map<std::pair<int32_t, int32_t>, int32_t>& mid, std::vector<std::pair<int32_t, int32_t>>& added,
                     int64_t base, int32_t i, int32_t j) {
    const auto key = std::minmax(i, j);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const int32_t id = int32_t(base + int64_t(added.size()));
    added.push_back(key);
    return mid.emplace(key, id).first->second;
  };
  const int64_t V0 = t.V.rows(), U0 = t.UV.rows(), F0 = t.F.rows();
  std::vector<Eigen::RowVector3i> faces, uv_faces;
  for (Eigen::Index f = 0; f < F0; ++f) {
    const Eigen::RowVector3i c = t.F.row(f);
    if (V0 + int64_t(new_v.size()) >= target) {
      faces.push_back(c);
      if (uv) uv_faces.push_back(t.FUV.row(f));
      continue;
    }
    const int32_t ab = midpoint(mid_v, new_v, V0, c[0], c[1]), bc = midpoint(mid_v, new_v, V0, c[1], c[2]),
                  ca = midpoint(mid_v, new_v, V0, c[2], c[0]);
    for (const Eigen::RowVector3i& n : {Eigen::RowVector3i(c[0], ab, ca), Eigen::RowVector3i(ab, c[1], bc),
                                        Eigen::RowVector3i(ca, bc, c[2]), Eigen::RowVector3i(ab, bc, ca)}) {
      faces.push_back(n);
    }
    if (uv) {
      const Eigen::RowVector3i u = t.FUV.row(f);
      const int32_t uab = midpoint(mid_uv, new_uv, U0, u[0], u[1]), ubc = midpoint(mid_uv, new_uv, U0, u[1], u[2]),
                    uca = midpoint(mid_uv, new_uv, U0, u[2], u[0]);
      for (const Eigen::RowVector3i& n : {Eigen::RowVector3i(u[0], uab, uca), Eigen::RowVector3i(uab, u[1], ubc),
                                          Eigen::RowVector3i(uca, ubc, u[2]), Eigen::RowVector3i(uab, ubc, uca)}) {
        uv_faces.push_back(n);
      }
    }
  }
  auto grow = [](auto& M, int64_t base, const std::vector<std::pair<int32_t, int32_t>>& added) {
    M.conservativeResize(base + int64_t(added.size()), Eigen::NoChange);
    for (size_t i = 0; i < added.size(); ++i) M.row(base + int64_t(i)) = 0.5f * (M.row(added[i].first) + M.row(added[i].second));
  };
  for (MatrixX3f& P : a.frames) grow(P, V0, new_v);
  if (uv) grow(t.UV, U0, new_uv);
  t.F.resize(Eigen::Index(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) t.F.row(Eigen::Index(i)) = faces[i];
  if (uv) {
    t.FUV.resize(Eigen::Index(uv_faces.size()), 3);
    for (size_t i = 0; i < uv_faces.size(); ++i) t.FUV.row(Eigen::Index(i)) = uv_faces[i];
  }
  t.V = a.frames.front();
  t.source_polygon_count = t.F.rows();
}

// One row of the large table.
struct LargeRow {
  explicit LargeRow(std::string step_name, std::string error_message = "")
      : step(std::move(step_name)), error(std::move(error_message)) {}
  std::string step, error, randomized = "-";
  int64_t components = 0;
  double max_mm = 0, kg_percent = 0;
  bool bound_met = false;
};

// Runs `step` (returning a LargeRow) in a forked child, so that its ru_maxrss is the step's own peak (which
// starts from the input animation's pages the child shares with this process); the child prints the row.
template <class Step>
void timed_in_child(double bound_mm, Step step) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid == 0) {
    const double tc = now(), tw = wall_now();
    const LargeRow r = step();
    const double cpu = now() - tc, wall = wall_now() - tw;
    if (!r.error.empty()) {
      std::printf("| %s | max %.2f mm | error: %s |\n", r.step.c_str(), bound_mm, r.error.c_str());
    } else {
      std::printf("| %s | max %.2f mm | %lld | %s | %.4f | %.4f | %s | %.1f s | %.1f s | %.0f MiB |\n", r.step.c_str(), bound_mm,
                  (long long)r.components, r.randomized.c_str(), r.max_mm, r.kg_percent, r.bound_met ? "yes" : "**no**", cpu,
                  wall, peak_rss_mib());
    }
    std::fflush(stdout);
    _exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) std::printf("| (step failed: status %d) |\n", status);
}

void bench_large(const std::string& data) {
  const double c0 = now();
  IctSequenceParams ip;
  ip.frames = 1000;
  auto ict = make_ict_sequence(data + "/ict-facekit", ip);
  if (!ict) {
    std::printf("\nICT data missing: %s\n", ict.error().message.c_str());
    return;
  }
  Animation a = std::move(*ict);
  const int64_t V_ict = a.num_vertices();
  densify(a, 30000);
  std::printf("\n### Large: ICT FaceKit synthetic performance, 1000 frames x %lld vertices\n\n", (long long)a.num_vertices());
  std::printf("The 240-frame sequence's generator run for 1000 frames (same seed and weights process) on the %lld-vertex "
              "ICT head, densified to %lld vertices by splitting its first triangles 1-to-4 (%lld triangles, %lld UVs). "
              "Built in %.1f s CPU; input frames %.0f MiB; this process's peak RSS %.0f MiB after building it.\n",
              (long long)V_ict, (long long)a.num_vertices(), (long long)a.topology.F.rows(), (long long)a.topology.UV.rows(),
              now() - c0, double(a.num_frames() * a.num_vertices() * 12) / 1048576.0, peak_rss_mib());
  std::printf("\nEach step runs in a forked child; its peak RSS (ru_maxrss) includes the input frames it shares with the parent.\n\n");
  std::printf("| step | bound | components | randomized SVD | max mm | KG %% | bound met | CPU | wall | peak RSS |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  struct PcaRun {
    double bound_mm;
    int power_iterations;
  };
  for (const PcaRun run : {PcaRun{1.0, 2}, PcaRun{1.0, 1}, PcaRun{0.45, 2}, PcaRun{0.45, 1}}) {
    timed_in_child(run.bound_mm, [&] {
      PcaParams pp;
      pp.max_error_mm = run.bound_mm;
      pp.randomized_power_iterations = run.power_iterations;
      auto r = pca_compress(a, pp);
      if (!r) return LargeRow("PCA (pca_compress)", r.error().message);
      LargeRow row("PCA (pca_compress)");
      row.randomized = r->randomized ? "yes, " + std::to_string(run.power_iterations) + " power iteration(s)" : "no";
      row.components = r->pca.num_components();
      row.max_mm = r->error.max_mm;
      row.kg_percent = r->error.kg_percent;
      row.bound_met = r->bound_met;
      return row;
    });
  }
  for (double E : {1.0, 2.0}) {
    timed_in_child(E, [&] {
      CodecV1Params vp;
      vp.max_error_mm = E;
      auto v = encode_v1(a, vp);
      if (!v) return LargeRow("v1 encode (encode_v1)", v.error().message);
      LargeRow row("v1 encode (encode_v1), " + std::to_string(v->bytes.size()) + " bytes, " +
                   std::to_string(bpfv(v->bytes.size(), a)).substr(0, 5) + " bpfv");
      row.components = v->components;
      row.max_mm = v->error.max_mm;
      row.kg_percent = v->error.kg_percent;
      row.bound_met = v->bound_met;
      return row;
    });
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  bool quick = false, large = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
    else if (!std::strcmp(argv[i], "--large")) large = true;
  }
  if (large) {
    bench_large(data);
    return 0;
  }
  std::printf("## Compression\n\nMachine: %s, one core (Eigen without threads), times are CPU seconds of the process. Built Release.\n", cpu_name().c_str());
  std::printf("bpfv = bits per frame per vertex of the whole file (topology and UVs included, except raw PC2, which "
              "has none); ratio against raw float32 frames (96 bpfv); errors against the input in mm.\n");
  std::vector<Dataset> sets;
  IctSequenceParams ip;
  if (quick) ip.frames = 60;
  auto ict = make_ict_sequence(data + "/ict-facekit", ip);
  if (ict) sets.push_back({"ICT FaceKit synthetic performance (57 expressions, smooth random weights, slight head motion)", std::move(*ict)});
  else std::printf("\nICT data missing: %s\n", ict.error().message.c_str());
  AnimationLoadParams fox;
  fox.gltf_animation = 1;
  auto f = load_animation(data + "/gltf-animations/Fox.glb", fox);
  if (f) sets.push_back({"Khronos Fox (skinned), clip 'Walk' sampled at 30 fps, unit " + std::string(unit_name(f->file_unit)) + (f->unit_was_guessed ? " (guessed)" : ""), std::move(f->animation)});
  AnimationLoadParams morph;
  auto m = load_animation(data + "/gltf-animations/MorphStressTest.gltf", morph);
  if (m) sets.push_back({"Khronos MorphStressTest (8 morph targets), clip 0 at 30 fps, unit " + std::string(unit_name(m->file_unit)) + (m->unit_was_guessed ? " (guessed)" : ""), std::move(m->animation)});
  for (const Dataset& d : sets) bench(d, quick ? std::vector<double>{0.5} : std::vector<double>{2.0, 1.0, 0.5, 0.25});
  return 0;
}
