// Shared by `meshreel register` and `meshreel track`: loading targets (meshes, point files, depth images),
// running the rigid stage and one non-rigid method, and writing results in the source's own layout and unit.
#pragma once

#include <optional>
#include <string>

#include <Eigen/Core>

#include "args.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/registration_target.h"
#include "meshreel/rigid_icp.h"

namespace meshreel::cli {

enum class Method { Rigid, Affine, Rbf, Graph };
Method parse_method(const std::string& s);
const char* method_name(Method m);

struct LoadedTarget {
  RegistrationTarget target;
  double mm_per_unit = 1.0;  // of the target file (depth images: 1, positions are mm)
};
// PLY/OBJ/glTF, or a 16-bit PNG/TIFF depth image (needs --intrinsics fx,fy,cx,cy and --depth-scale).
LoadedTarget load_target(const std::string& path, const Args& args);

struct StageReport {
  Method method = Method::Rigid;
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();  // mm
  MatrixX3f V;                     // deformed source in the target frame, mm
  RigidIcpResult rigid;
  bool converged = false;          // of the last stage
  int iterations = 0;
  double rms_mm = 0, inlier_fraction = 0, seconds = 0;
  std::string message;
  std::string start;               // how the rigid stage was started
};

// Rigid stage from init (or the automatic orientation search when init is empty), then the method.
StageReport run_registration(const RegistrationTarget& target, const Mesh& source, Method method,
                             const std::optional<Eigen::Matrix4d>& init_mm, const Args& args, const ProgressFn& progress,
                             bool skip_rigid_refine = false);

// Writes V (mm, one row per source vertex) in the source file's unit. An OBJ source is copied line by line with
// only its `v` lines replaced, so quads, UVs, normals' indices, groups and materials stay exactly as they were.
Status write_like_source(const std::string& out_path, const std::string& source_path, const ImportedMesh& source,
                         const MatrixX3f& V_mm);

std::string report_json(const StageReport& r, const std::string& source, const std::string& target);
// A string as the inside of a JSON string literal: quotes, backslashes and control characters escaped (file
// names may hold any of them). Shared by every command's --report.
std::string json_escape(const std::string& s);

}  // namespace meshreel::cli
