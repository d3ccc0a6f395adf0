// meshreel register: the base model onto one scan through the registration pipeline (register_pipeline.h):
// the start, the rigid stage, then the chosen method; the output keeps the source's layout and unit.
#include <cstdio>

#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/registration_io.h"
#include "progress_bar.h"
#include "registration_common.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel register --source S --target T [--method rigid|affine|rbf|graph] [options]

Registers the source mesh (the base model) onto the target (a scan): a rigid stage, then the chosen method.
  --source S            OBJ/PLY/glTF mesh; the output keeps its vertex count and order, polygons and UVs
  --target T            PLY/OBJ mesh or points, or a 16-bit depth PNG/TIFF (with --intrinsics and --depth-scale)
  --method M            rigid (default), affine, rbf or graph
  --units U             unit of both mesh files (mm, cm, m) instead of the guess; --source-units/--target-units
  --intrinsics F        fx,fy,cx,cy of the depth image (pixels)
  --depth-scale S       depth units per metre (1000 for mm PNGs, 5000 for TUM)
  --color C             8-bit colour image registered to the depth image target: the graph's texture term
                        follows the source's texture in it (the source needs UVs and a texture)
  --no-color            depth alone (no texture term), even with --color or a take with colour
  --init T.txt          start transform: 4 rows of 4 numbers, mapping source to target in the files' own units
  --landmarks L.txt     start from 3+ pairs "sx sy sz tx ty tz" (files' units)
  (with neither, the start orientation is searched automatically over the 24 axis-aligned rotations)
  --max-iterations N    rigid ICP iterations (default 200)
  --metric p2p|p2plane  rigid ICP metric (default p2plane)
  --no-measurement-refit
                        keep the ICP's pose; by default a depth image's rigid stage ends with the pose
                        refined on the measured points under the sensor's noise model
  --correspondence C    kdtree (default), brute, projective (depth-image targets)
  --max-dist-mm D       reject pairs farther than D mm (default: adaptive only)
  --node-spacing-mm D   deformation graph node spacing (default 18)
  --evidence-z A:B      graph: a node keeps none of its change where the rigid answer's misfit to the
                        measured points stands under A sigma above their noise, all of it over B (default 2:4;
                        0:0 off: every node free)
  --denoise-mm R        smooth the target's depth noise first (MLS quadric fit, radius R mm; 0: off);
                        default: on for depth images (7.5 mm, whatever the resolution), off for meshes
  --out OUT.obj         the registered source, in the target frame, written in the source's unit
  --transform-out T.txt the rigid (or affine) transform, source to target, in the files' own units
  --report R.json       iterations, RMS history, inlier fraction, converged flag
Exit code 0 when registered (also when not converged: see the report), 1 on errors.
)";

}  // namespace

int cmd_register(const Argv& argv) {
  Args args(argv,
            {"source", "target", "method", "units", "source-units", "target-units", "intrinsics", "depth-scale", "init",
             "landmarks", "max-iterations", "metric", "correspondence", "max-dist-mm", "node-spacing-mm", "evidence-z", "denoise-mm", "color", "out",
             "transform-out", "report"},
            {"help", "no-color", "no-measurement-refit"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const auto src_path = args.get("source");
  const auto tgt_path = args.get("target");
  if (!src_path || !tgt_path) throw UsageError("needs --source and --target (see --help)");
  const RegisterMethod method = method_option(args, RegisterMethod::Rigid);
  RegisterPlan plan = plan_from_args(args, method);
  ReadMeshParams rp;
  rp.units = unit_option(args, "source-units");
  if (!rp.units) rp.units = unit_option(args, "units");
  auto src = read_mesh(*src_path, rp);
  if (!src) throw UsageError(src.error().message);
  if (src->mesh.num_vertices() < 3) throw UsageError(*src_path + ": source has fewer than 3 vertices");
  LoadedTarget tgt = load_target(*tgt_path, args);
  const double s_src = mm_per_unit(src->file_unit), s_tgt = tgt.mm_per_unit;

  if (auto p = args.get("init")) {
    auto T = read_transform(*p);
    if (!T) throw UsageError(T.error().message);
    plan.start.kind = StartKind::Given;
    plan.start.T_target_source_mm = transform_to_mm(*T, s_src, s_tgt);
  } else if (auto p = args.get("landmarks")) {
    auto L = read_landmarks(*p);
    if (!L) throw UsageError(L.error().message);
    plan.start.kind = StartKind::Landmarks;
    plan.start.source_landmarks_mm = L->source * s_src;
    plan.start.target_landmarks_mm = L->target * s_tgt;
  }
  ProgressBar bar("register");
  auto result = register_mesh(tgt.target, src->mesh, plan, bar.callback());
  bar.finish();
  if (!result) throw UsageError(*src_path + " -> " + *tgt_path + ": " + result.error().message);
  const RegisterResult& rep = *result;
  std::printf("%s -> %s: %s, start %s\n  rigid: %s after %d iterations, RMS %.3f mm, inliers %.1f%%\n", src_path->c_str(),
              tgt_path->c_str(), method_name(method), rep.start.c_str(), rep.rigid.converged ? "converged" : "NOT converged",
              rep.rigid.iterations, rep.rigid.rms_mm, 100 * rep.rigid.inlier_fraction);
  if (method != RegisterMethod::Rigid)
    std::printf("  %s: %s after %d iterations, RMS %.3f mm, inliers %.1f%% (%s)\n", method_name(method),
                rep.converged ? "converged" : "NOT converged", rep.iterations - rep.rigid.iterations, rep.rms_mm,
                100 * rep.inlier_fraction, rep.message.c_str());
  else if (!rep.rigid.converged)
    std::printf("  (%s)\n", rep.rigid.message.c_str());
  if (auto out = args.get("out"))
    if (Status st = write_like_source(*out, *src_path, *src, rep.V, tgt.depth_camera_frame); !st) throw UsageError(st.error().message);
  if (auto out = args.get("transform-out"))
    if (Status st = write_transform(*out, transform_from_mm(rep.T_target_source, s_src, s_tgt),
                                    "T_target_source: maps " + *src_path + " points into " + *tgt_path + " (file units)");
        !st)
      throw UsageError(st.error().message);
  if (auto out = args.get("report")) {
    nlohmann::ordered_json j = result_json(rep);
    j["source"] = *src_path;
    j["target"] = *tgt_path;
    write_report(*out, j);
  }
  return 0;
}

}  // namespace meshreel::cli
