// Compression benchmark: rate-distortion of the legacy layout, the v1 codec, raw PC2, PC2 + zstd and glTF
// morph targets on the synthetic ICT face sequence and the Khronos Fox and MorphStressTest animations;
// encode, decode and CPU playback times. Prints markdown (scripts/bench compression writes it to
// docs/benchmarks-compression.md).
//   compression_bench [--data DIR] [--quick]
#include <zstd.h>

#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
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
    const uint64_t legacy_same_error = bytes;
    row("**v1 .3ba**", "max " + std::to_string(E).substr(0, 4) + " mm, n=" + std::to_string(v->components) + ", step " +
        std::to_string(v->coefficient_step_mm).substr(0, 5) + " mm, " + std::to_string(double(legacy_same_error) / double(v->bytes.size())).substr(0, 5) +
        "x smaller than legacy", v->bytes.size(), a, v->error.kg_percent, v->error.max_mm, venc, vdec);
    points.push_back({E, v->components, std::move(c), double(v->bytes.size())});
    (void)topo_legacy;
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

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  bool quick = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else if (!std::strcmp(argv[i], "--quick")) quick = true;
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
