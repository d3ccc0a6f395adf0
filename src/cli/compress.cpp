#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/animation_io.h"
#include "meshreel/codec_v1.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/legacy_3ba.h"
#include "progress_bar.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel compress --in INPUT [--topology OBJ] --out ANIM.3ba [--format v1|legacy]
                         (--components N | --max-error-mm E | --kg-percent P) [--report R.json]

Compresses a vertex animation with trajectory PCA into a .3ba file.
  --in INPUT          a folder or glob of OBJ frames (natural name order), a .pc2 cache, or a .gltf/.glb animation
  --topology OBJ      triangles and UVs for a .pc2 cache
  --out FILE          the .3ba to write
  --format F          v1 (default: quantised, entropy-coded) or legacy (the thesis's float layout)
  --components N      keep N principal components
  --max-error-mm E    smallest file whose largest vertex error over all frames is at most E mm
  --kg-percent P      smallest file whose Karni-Gotsman error is at most P percent
  --report R.json     write sizes, rates and errors (including per frame) as JSON
  --fps F             frame rate (glTF sampling rate; stored for OBJ and PC2 input), default 30
  --clip N            which glTF animation to sample (default 0)
  --units U           the input's unit (mm, cm, m) instead of the guess from its size
  --coefficient-step-mm S   v1: fixed coefficient quantisation step instead of the search
Prints bits per frame per vertex (bpfv), ratios against raw float32 frames (96 bpfv) and the legacy layout,
and the KG, RMS and maximum errors.
)";

}  // namespace

int cmd_compress(const Argv& argv) {
  Args args(argv, {"in", "topology", "out", "format", "components", "max-error-mm", "kg-percent", "report", "fps", "clip", "units", "coefficient-step-mm"},
            {"help"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const auto in = args.get("in"), out = args.get("out");
  if (!in || !out) throw UsageError("needs --in and --out (see --help)");
  const std::string format = args.get("format").value_or("v1");
  if (format != "v1" && format != "legacy") throw UsageError("--format must be v1 or legacy, got '" + format + "'");
  const int n = args.get_int("components", 0);
  const double max_mm = args.get_double("max-error-mm", 0.0), kg = args.get_double("kg-percent", 0.0);
  if (int(n > 0) + int(max_mm > 0) + int(kg > 0) != 1) {
    throw UsageError("give exactly one of --components N, --max-error-mm E, --kg-percent P (positive)");
  }
  AnimationLoadParams lp;
  lp.topology_path = args.get("topology").value_or("");
  lp.fps = args.get_double("fps", 30.0);
  lp.gltf_animation = args.get_int("clip", 0);
  lp.units = unit_option(args, "units");
  ProgressBar bar("compress");
  const auto t0 = std::chrono::steady_clock::now();
  auto loaded = load_animation(*in, lp, bar.callback());
  if (!loaded) throw UsageError(loaded.error().message);
  const Animation& a = loaded->animation;
  const double t_load = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int64_t F = a.num_frames(), V = a.num_vertices();

  ReconstructionError err;
  uint64_t bytes = 0;
  int components = 0;
  double t_encode = 0.0, step = 0.0;
  bool met = true;
  const auto t1 = std::chrono::steady_clock::now();
  if (format == "legacy") {
    // The thesis's layout has no place for a head track: the stabilised frames are stored, the motion is not.
    if (!a.head_poses.empty())
      std::fprintf(stderr, "meshreel compress: the legacy layout cannot store the head track of %s; %s holds the "
                           "stabilised face only (use --format v1 to keep the head's motion)\n",
                   in->c_str(), out->c_str());
    PcaParams pp;
    pp.components = n;
    pp.max_error_mm = max_mm;
    pp.kg_percent = kg;
    auto r = pca_compress(a, pp, bar.callback());
    if (!r) throw UsageError(r.error().message);
    t_encode = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    if (Status st = write_legacy_3ba(*out, make_compressed(a, r->pca)); !st) throw UsageError(st.error().message);
    err = r->error;
    components = int(r->pca.num_components());
    met = r->bound_met;
  } else {
    CodecV1Params vp;
    vp.components = n;
    vp.max_error_mm = max_mm;
    vp.kg_percent = kg;
    vp.coefficient_step_mm = args.get_double("coefficient-step-mm", 0.0);
    auto r = encode_v1(a, vp, bar.callback());
    if (!r) throw UsageError(r.error().message);
    t_encode = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    const std::string& data = r->bytes;
    if (Status st = write_file_atomically(*out, [&](std::ostream& o) { o.write(data.data(), std::streamsize(data.size())); return Status::Ok(); }); !st) {
      throw UsageError(st.error().message);
    }
    err = r->error;
    components = r->components;
    step = r->coefficient_step_mm;
    met = r->bound_met;
  }
  bar.finish();
  bytes = std::filesystem::file_size(*out);
  const double bpfv = 8.0 * double(bytes) / double(F * V);
  const uint64_t legacy = legacy_3ba_size(F, V, components, a.topology.F.rows(), a.topology.has_uvs() ? a.topology.UV.rows() : 0);
  std::printf("%s -> %s (%s): %lld frames x %lld vertices, %d components\n", in->c_str(), out->c_str(), format.c_str(),
              (long long)F, (long long)V, components);
  std::printf("  size      %llu bytes, %.3f bpfv, %.1fx smaller than raw float32 frames (96 bpfv), %.2fx vs legacy layout\n",
              (unsigned long long)bytes, bpfv, 96.0 / bpfv, double(legacy) / double(bytes));
  std::printf("  error     KG %.4f %%, RMS %.4f mm, max %.4f mm%s\n", err.kg_percent, err.rms_mm, err.max_mm,
              met ? "" : "  (bound NOT met)");
  std::printf("  time      load %.2f s, encode %.2f s\n", t_load, t_encode);
  if (auto rp = args.get("report")) {
    // nlohmann escapes the paths (a quote or backslash in a file name) and writes numbers exactly.
    const nlohmann::ordered_json j = {{"input", *in},
                                      {"output", *out},
                                      {"format", format},
                                      {"frames", F},
                                      {"vertices", V},
                                      {"components", components},
                                      {"bytes", bytes},
                                      {"bpfv", bpfv},
                                      {"ratio_vs_raw_float32", 96.0 / bpfv},
                                      {"legacy_bytes", legacy},
                                      {"ratio_vs_legacy", double(legacy) / double(bytes)},
                                      {"kg_percent", err.kg_percent},
                                      {"rms_mm", err.rms_mm},
                                      {"max_mm", err.max_mm},
                                      {"bound_met", met},
                                      {"coefficient_step_mm", step},
                                      {"encode_seconds", t_encode},
                                      {"load_seconds", t_load},
                                      {"max_mm_per_frame", err.max_mm_per_frame},
                                      {"rms_mm_per_frame", err.rms_mm_per_frame}};
    const std::string text = j.dump(2) + "\n";
    if (Status st = write_file_atomically(*rp, [&](std::ostream& o) { o << text; return Status::Ok(); }, false); !st) {
      throw UsageError(st.error().message);
    }
  }
  return met ? 0 : 2;
}

}  // namespace meshreel::cli
