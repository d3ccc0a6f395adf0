// Shared by `meshreel register`, `track` and `demo`: loading targets (meshes, point files, depth images),
// turning the command line into a RegisterPlan for the one pipeline in core (register_pipeline.h), writing
// results in the source's own layout and unit, and the JSON reports.
#pragma once

#include <string>

#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include "args.h"
#include "meshreel/capture/take.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/registration_target.h"

namespace meshreel::cli {

// --method NAME (one of kMethodChoices), or `fallback` when not given; a usage error names the choices.
RegisterMethod method_option(const Args& args, RegisterMethod fallback);

struct LoadedTarget {
  RegistrationTarget target;
  double mm_per_unit = 1.0;  // of the target file (depth images: 1, positions are mm)
  bool depth_camera_frame = false;  // a depth image, or a scan file marked as in a depth camera's frame
};
// PLY/OBJ/glTF, or a 16-bit PNG/TIFF depth image (needs --intrinsics fx,fy,cx,cy and --depth-scale).
LoadedTarget load_target(const std::string& path, const Args& args);

// A take's reading parameters from the command line: --units / --target-units (scans), --intrinsics and
// --depth-scale (depth images), --min-depth-mm / --max-depth-mm (depth data), --denoise-mm, --fps.
capture::TakeParams take_params(const Args& args);

// The plan's stages from the command line (--max-iterations, --metric, --correspondence, --max-dist-mm,
// --node-spacing-mm, --no-color, --no-measurement-refit, --evidence-z); the start is the automatic orientation
// search until the caller sets another.
RegisterPlan plan_from_args(const Args& args, RegisterMethod method);

// Writes V (mm, one row per source vertex) in the source file's unit. An OBJ source is copied line by line with
// only its `v` lines replaced, so quads, UVs, normals' indices, groups and materials stay exactly as they were.
// depth_camera_frame: V is in a depth camera's frame; the file says so (kDepthCameraFrameMarker).
Status write_like_source(const std::string& out_path, const std::string& source_path, const ImportedMesh& source,
                         const MatrixX3f& V_mm, bool depth_camera_frame = false);

// A registration's diagnostics as JSON (method, start, transform, rigid stage, last stage).
nlohmann::ordered_json result_json(const RegisterResult& r);
nlohmann::ordered_json matrix_json(const Eigen::Matrix4d& T);
// Writes `report` (indented) to `path` through a temporary file; a usage error when that fails.
void write_report(const std::string& path, const nlohmann::ordered_json& report);

}  // namespace meshreel::cli
