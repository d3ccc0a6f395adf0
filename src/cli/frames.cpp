// meshreel frames: one point cloud or grid mesh per frame of a recording or an image folder.
#include <cstdio>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "progress_bar.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel frames REC.oni|DIR --out-dir DIR [--format obj|ply] [--mesh none|grid] [options]

Writes DIR/frame_00000.<format>, ... : the points (with normals) or grid mesh of every frame, in mm in the
camera frame. REC.oni plays through OpenNI2 frame by frame; a folder of 16-bit depth images needs --intrinsics.
  --format obj|ply            default ply
  --mesh none|grid            default none (points)
  --intrinsics fx,fy,cx,cy    pixels (required for a folder; overrides a recording's FOV-derived ones)
  --depth-scale U             depth units per metre of images (default 1000 = mm; TUM: 5000)
  --min-depth-mm A, --max-depth-mm B   keep readings in [A, B]
  --max-frames N              stop after N frames
)";

}  // namespace

int cmd_frames(const Argv& argv) {
  Args args(argv, {"out-dir", "format", "mesh", "intrinsics", "depth-scale", "min-depth-mm", "max-depth-mm", "max-frames"},
            {"help"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("needs one REC.oni or DIR (see --help)");
  const std::string in = args.positional()[0];
  const auto out_dir = args.get("out-dir");
  if (!out_dir) throw UsageError("needs --out-dir (see --help)");
  capture::SourceSpec spec;
  std::error_code ec;
  spec.kind = std::filesystem::is_directory(in, ec) ? capture::SourceKind::Images : capture::SourceKind::OniFile;
  spec.location = in;
  if (auto k = args.get("intrinsics")) {
    auto K = capture::parse_intrinsics(*k);
    if (!K) throw UsageError(K.error().message);
    spec.intrinsics = *K;
  }
  if (args.get("depth-scale")) spec.depth_units_per_metre = args.get_double("depth-scale", 1000);
  capture::ConvertFramesParams cp;
  cp.format = args.get("format").value_or("ply");
  auto mesh = capture::parse_scan_mesh(args.get("mesh").value_or("none"));
  if (!mesh) throw UsageError(mesh.error().message);
  cp.mesh = *mesh;
  cp.min_depth_mm = args.get_double("min-depth-mm", 0.0);
  cp.max_depth_mm = args.get_double("max-depth-mm", 0.0);
  cp.max_frames = args.get_int("max-frames", 0);
  if (cp.format != "obj" && cp.format != "ply") throw UsageError("--format must be obj or ply");
  if (cp.mesh == capture::ScanMesh::Poisson) throw UsageError("--mesh must be none or grid");
  auto source = capture::open_depth_source(spec);
  if (!source) throw UsageError(source.error().message);
  const std::string desc = (*source)->info().description;
  ProgressBar bar("frames");
  auto r = capture::convert_frames(**source, *out_dir, cp, bar.callback());
  (*source)->close();
  bar.finish();
  if (!r) throw UsageError(r.error().message);
  std::printf("wrote %lld frames to %s (%s, %s)\n  source  %s\n  points  %.0f per frame on average, %.2f s\n",
              static_cast<long long>(r->frames), out_dir->c_str(), cp.format.c_str(),
              cp.mesh == capture::ScanMesh::Grid ? "grid meshes" : "points with normals", desc.c_str(),
              r->frames ? static_cast<double>(r->points_total) / static_cast<double>(r->frames) : 0.0, r->seconds);
  return 0;
}

}  // namespace meshreel::cli
