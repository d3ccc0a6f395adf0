// Commands the panels issue that need more than one Workspace call or a job. No ImGui, no GL: tested
// headless with the model library.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <variant>

#include "jobs.h"
#include "meshreel/affine_icp.h"
#include "meshreel/depth_frame.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/kdtree.h"
#include "meshreel/rbf_deform.h"
#include "meshreel/registration_target.h"
#include "meshreel/rigid_icp.h"
#include "meshreel/units.h"
#include "workspace.h"

namespace meshreel::app {

// A job that reads a mesh file (OBJ, PLY, glTF) with meshreel::read_mesh on the worker and, on the UI
// thread, adds it to the workspace and selects it. `unit` overrides the guess.
JobFn make_open_mesh_job(std::string path, std::optional<Unit> unit = std::nullopt);

// Submits make_open_mesh_job; the job is named "Open <file name>".
uint64_t open_mesh(Jobs& jobs, const std::string& path, std::optional<Unit> unit = std::nullopt);

// ---- Opening any supported input ----------------------------------------------------------------------
enum class OpenKind { Mesh, Animation, ThreeBa, DepthImage };
struct OpenParams {
  std::optional<Unit> unit;             // overrides the guess (meshes and animations)
  bool as_animation = false;            // read a glTF as an animation (else: its first frame as a mesh)
  std::string topology_path;            // .pc2: the topology mesh; empty: <same name>.obj beside it
  double fps = 30.0;                    // OBJ frames and PC2: the rate; glTF: the sampling rate
  CameraIntrinsics intrinsics;          // depth PNG
  double depth_units_per_metre = 1000.0;
  int depth_stride_px = 2;              // depth PNG back-projection subsampling
};
// .3ba: ThreeBa; .pc2, a folder, a glob, or glTF with as_animation: Animation; .png/.tif: DepthImage.
OpenKind classify_open_path(const std::string& path, const OpenParams& params);
JobFn make_open_job(std::string path, OpenParams params = {});
uint64_t open_file(Jobs& jobs, const std::string& path, const OpenParams& params = {});

// ---- Compression --------------------------------------------------------------------------------------
enum class Codec { V1, Legacy };
struct CompressSettings {
  Codec codec = Codec::V1;
  int components = 0;            // n (0: chosen to meet a bound)
  double max_error_mm = 0.0;     // bound on the largest vertex error (0: unused)
  double kg_percent = 0.0;       // bound on the KG error (0: unused)
  bool rate_distortion = true;   // also compress at n = 1, 2, 4, ... for the curve
  int max_curve_points = 7;
};
// Compresses `input` on the worker; the result (decoded frames, PCA, sizes, errors, curve, and `input` as the
// original) is added as an Animation asset named "<name>.3ba" and selected.
JobFn make_compress_job(std::shared_ptr<const Animation> input, std::string name, CompressSettings settings);
// Writes the asset's .3ba (v1 bytes as encoded, legacy through write_legacy_3ba) or .glb.
JobFn make_save_3ba_job(std::shared_ptr<const CompressedAnimation> compressed,
                        std::shared_ptr<const std::string> v1_bytes, std::string path);
JobFn make_export_glb_job(std::shared_ptr<const CompressedAnimation> compressed, std::string path);

// ---- Registration -------------------------------------------------------------------------------------
enum class RegisterMethod { Rigid, Affine, Rbf, Graph };
const char* register_method_name(RegisterMethod method);

struct RegisterSettings {
  RegisterMethod method = RegisterMethod::Rigid;
  RigidIcpParams rigid;
  AffineIcpParams affine;
  RbfDeformParams rbf;
  DeformationGraphParams graph;
  // Store targets are meshes or point clouds, never depth images, so denoising starts off (0) and the field
  // reads "0.0" rather than the library's automatic -1.
  TargetParams target{.denoise_radius_mm = 0.0};
  bool centroid_start = true;                 // rigid/affine without landmarks: centroid onto centroid
  std::optional<Eigen::Matrix4d> T_target_source_init;  // from landmarks (wins over centroid_start)
};

using RegisterTargetData = std::variant<std::shared_ptr<const Mesh>, std::shared_ptr<const PointCloud>>;

// A steppable registration shared by the Step and Run jobs. Only one job uses it at a time (the Register tab
// disables its buttons while one runs); the solver lives on the heap so the target it points to stays put.
class RegisterSession {
 public:
  RegisterSession(std::shared_ptr<const Mesh> source, RegisterTargetData target, RegisterSettings settings,
                  uint64_t source_id, uint64_t target_id, std::string name);
  ~RegisterSession();
  RegisterSession(const RegisterSession&) = delete;
  RegisterSession& operator=(const RegisterSession&) = delete;

  // Worker side. init() builds the target and the solver (once); step() runs one iteration.
  Status init();
  bool step();
  bool done() const;
  int max_iterations() const;
  // The current result as a new mesh (source topology, Q = distance to the target) and its diagnostics.
  std::shared_ptr<const Mesh> result_mesh() const;
  std::shared_ptr<const RegistrationInfo> info() const;

  const std::string& name() const { return name_; }
  const RegisterSettings& settings() const { return settings_; }
  // UI side: the asset showing the result (0 until the first job lands).
  uint64_t result_asset_id = 0;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  RegisterSettings settings_;
  std::string name_;
};

// Runs `max_steps` iterations (0: until the solver stops) on the worker, with progress and cancel; the apply
// step adds the result asset or replaces its data.
JobFn make_register_job(std::shared_ptr<RegisterSession> session, int max_steps);

// Distance from each row of V to the nearest point of `tree` (mm).
VectorXf distances_to(const KdTree& tree, const MatrixX3f& V);

// ---- Picking ------------------------------------------------------------------------------------------
// The first surface point hit by the ray (origin + t dir, t > 0): the nearest triangle hit for a mesh with
// faces, else the point nearest to the ray among those within `point_radius_mm` of it.
std::optional<Eigen::Vector3f> pick_point(const MatrixX3f& V, const MatrixX3i& F, const Eigen::Vector3f& origin,
                                          const Eigen::Vector3f& dir, float point_radius_mm);

}  // namespace meshreel::app
