// Commands the panels issue that need more than one Workspace call or a job. No ImGui, no GL: tested
// headless with the model library.
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <variant>

#include "jobs.h"
#include "meshreel/capture/take.h"
#include "meshreel/depth_frame.h"
#include "meshreel/head_stabilization.h"
#include "meshreel/prepare_model.h"
#include "meshreel/kdtree.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/registration_target.h"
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

// ---- Preparing a base model (the Import tab's steps) ---------------------------------------------------

// Runs one step (prepare_model.h) on a copy of the mesh on the worker; applying it replaces the asset's mesh
// as an undoable edit, unless the asset changed meanwhile (then nothing happens and the log says so).
JobFn make_prepare_job(uint64_t asset_id, std::shared_ptr<const Mesh> mesh, PrepareStep step);
// Reads a reconstruction's camera poses (a COLMAP text model or Meshroom's cameras.sfm, photo_set.h) and
// judges the shoot; adds the cameras as frusta (a mesh, one pyramid per photo pointing where it looked,
// coloured by ring: red for photos on no ring) carrying the verdicts, and the sparse points when there are
// any, in the reconstruction's own frame and unit.
JobFn make_photo_set_job(std::string path, PhotoCheckParams params = {});
// Capture's Generate meshes: every frame of a recording or image folder meshed (or kept as points), turned
// into the view frame, as one take asset named `name` (with its TakeGeneration, so a project can keep it
// by reference).
JobFn make_generate_take_job(TakeGeneration generation, std::string name);
// The frames themselves, for callers that place them elsewhere (a project's takes read again on open).
Expected<std::shared_ptr<const TakeFrames>> generate_take(const TakeGeneration& generation, const ProgressFn& progress);
// Writes the mesh as OBJ (the texture placed beside it), PLY or .glb (texture embedded), in `unit`.
JobFn make_save_mesh_job(std::shared_ptr<const Mesh> mesh, std::string path, Unit unit);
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
// `take`: the scans a tracked input came from, kept on the result for display beside it (may be null).
JobFn make_compress_job(std::shared_ptr<const Animation> input, std::string name, CompressSettings settings,
                        std::shared_ptr<const TakeFrames> take = nullptr);
// Writes the asset's .3ba (v1 bytes as encoded, legacy through write_legacy_3ba) or .glb.
JobFn make_save_3ba_job(std::shared_ptr<const CompressedAnimation> compressed,
                        std::shared_ptr<const std::string> v1_bytes, std::string path);
JobFn make_export_glb_job(std::shared_ptr<const CompressedAnimation> compressed, std::string path);

// ---- Registration ----------------------------------------------------------------------------------------
// The Register tab's settings: a plan for the one pipeline in core (register_pipeline.h: the same defaults as
// `meshreel register`, so the tab and the CLI give the same result on the same input), how the target is
// read, and the tracking bounds.
struct RegisterSettings {
  RegisterPlan plan;
  // Store targets are meshes or point clouds, so denoising starts off (0) and the field reads "0.0" rather
  // than the library's automatic -1; a take of depth data (a recording, depth images) denoises by default.
  TargetParams target{.denoise_radius_mm = 0.0};
  TrackParams track;  // its plan is `plan` when a take is tracked; the rest: warm start and failure bounds
  // Tracking: remove the head's rigid motion from every frame (head_stabilization.h), so the animation is in
  // the base model's frame and the head's pose per frame is its own track (Animation::head_poses).
  bool stabilize = true;
  // With stabilising: the head track smoothed after the take (smooth_head_track), as `meshreel track` does.
  HeadTrackSmoothParams head_smooth;
  // With stabilising: each vertex's path through the stabilised frames smoothed after the take
  // (smooth_expression), as `meshreel track` does.
  ExpressionSmoothParams expression_smooth;
  // Depth takes: the background behind the subject dropped per frame (capture::TakeParams::background_gap_mm;
  // 0: kept), for a recording picked here and for a take asset read again from its recording.
  double background_gap_mm = capture::TakeParams{}.background_gap_mm;
  // Tracking with the graph: a second pass over the whole take after the first (retrack_frame: each frame tied
  // to its neighbours' first-pass maps), which damps the sensor noise's jitter at twice the time.
  bool second_pass = false;
};

using RegisterTargetData = std::variant<std::shared_ptr<const Mesh>, std::shared_ptr<const PointCloud>>;

// A steppable registration shared by the Step and Run jobs: the core RegisterSession plus what the tab shows
// (the result with its distance heatmap). Only one job uses it at a time (the Register tab disables its
// buttons while one runs); the target lives here so the solver's pointer to it stays valid.
class RegisterSession {
 public:
  RegisterSession(std::shared_ptr<const Mesh> source, RegisterTargetData target, RegisterSettings settings,
                  uint64_t source_id, uint64_t target_id, std::string name);
  ~RegisterSession();
  RegisterSession(const RegisterSession&) = delete;
  RegisterSession& operator=(const RegisterSession&) = delete;

  // Worker side. init() builds the target and finds the start (once; may be cancelled); step() runs one
  // iteration of the pipeline's current stage.
  Status init(const ProgressFn& progress = {});
  bool step();
  bool done() const;
  int iteration_budget() const;
  // The current result as a new mesh (source topology, Q = distance to the target) and its diagnostics.
  std::shared_ptr<const Mesh> result_mesh() const;
  std::shared_ptr<const RegistrationInfo> info() const;
  const RegisterResult& result() const;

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

// Runs `max_steps` iterations (0: until the pipeline ends) on the worker, with progress and cancel; the apply
// step adds the result asset or replaces its data.
JobFn make_register_job(std::shared_ptr<RegisterSession> session, int max_steps);

// Distance from each row of V to the nearest point of `tree` (mm).
VectorXf distances_to(const KdTree& tree, const MatrixX3f& V);

// ---- Tracking a take ---------------------------------------------------------------------------------------
// What the Track job shares with the Register tab while it runs: per-frame figures for the plot and the
// newest registered frame for the viewport. The job writes under the mutex; the tab copies under it.
struct TrackLive {
  struct Frame {
    std::string name;
    bool ok = false;
    double rms_mm = 0.0, inlier_fraction = 0.0, seconds = 0.0;
    int iterations = 0;
    std::string message;
  };
  mutable std::mutex mutex;
  std::vector<Frame> frames;
  int64_t total = 0;
  std::shared_ptr<const Mesh> newest;  // the newest registered frame (view frame), Q = distance to its scan
  std::shared_ptr<const ColorImage> newest_color;  // its scan's registered colour (empty: the take has none)
  uint64_t version = 0;                // moves on every change
};

// A take to track: one in the store (its frames as they are shown), or a recording / folder / glob read one
// frame at a time (capture/take.h). Depth data is brought into the view frame, as the Capture tab does.
struct TakeInput {
  std::shared_ptr<const TakeFrames> store;
  std::string spec;
  capture::TakeParams params;
};

// Tracks `source` through the take with the pipeline's Tracker: progress "frame i of N", cancel keeps the
// frames done. The result is an Animation asset in the source's vertex order with its polygons, UVs and
// texture, at the take's frame rate, holding (for display beside it) the take's frames, subsampled for file
// takes; it is selected, so Compress and Play take it. Errors: a source without faces, an empty take.
JobFn make_track_job(std::shared_ptr<const Mesh> source, TakeInput take, RegisterSettings settings, std::string name,
                     std::shared_ptr<TrackLive> live);

// ---- Picking ------------------------------------------------------------------------------------------
// The first surface point hit by the ray (origin + t dir, t > 0): the nearest triangle hit for a mesh with
// faces, else the point nearest to the ray among those within `point_radius_mm` of it.
std::optional<Eigen::Vector3f> pick_point(const MatrixX3f& V, const MatrixX3i& F, const Eigen::Vector3f& origin,
                                          const Eigen::Vector3f& dir, float point_radius_mm);

}  // namespace meshreel::app
