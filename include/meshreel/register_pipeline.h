// The registration pipeline: every caller (meshreel register / track / demo, the Register tab, the
// benchmarks) builds a RegisterPlan and runs it here, so they cannot disagree.
//
//   start     given transform, landmark pairs (Kabsch, Arun et al. 1987), centroid onto centroid, or the
//             automatic search over the 24 axis-aligned orientations (rigid_icp.h)
//   rigid     ICP from that start (Besl & McKay 1992; point-to-plane, Chen & Medioni 1991); on sensor data
//             then refined on the measured points under the sensor's noise model (measurement_refit.h)
//   method    nothing more (rigid), one global affine map, the thesis's RBF warp of control-point corrections,
//             or the embedded deformation graph (Sumner et al. 2007, as used by Li, Sumner & Pauly 2008)
//
// RegisterSession runs those stages one iteration per step() (the UI shows every iteration); register_mesh()
// runs it to the end. Tracker carries a take frame by frame after Li et al. 2008, section 5: each frame starts
// from the last good one (a short rigid step from its deformed shape, then the method warm-started with its
// node transforms composed with that step); a frame that fails its bounds is reported and tracking goes on
// from the last good frame; a run can be resumed from a saved TrackState.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "meshreel/affine_icp.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/measurement_refit.h"
#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/rbf_deform.h"
#include "meshreel/registration_target.h"
#include "meshreel/rigid_icp.h"
#include "meshreel/status.h"

namespace meshreel {

enum class RegisterMethod { Rigid, Affine, Rbf, Graph };
inline constexpr RegisterMethod kRegisterMethods[] = {RegisterMethod::Rigid, RegisterMethod::Affine,
                                                      RegisterMethod::Rbf, RegisterMethod::Graph};
// "rigid", "affine", "rbf", "graph": the one name table (CLI --method, --set register.method, reports).
const char* method_name(RegisterMethod method);
std::optional<RegisterMethod> parse_method(std::string_view name);
inline constexpr const char* kMethodChoices = "rigid, affine, rbf or graph";

enum class StartKind { Automatic, Centroid, Given, Landmarks };
const char* start_kind_name(StartKind kind);

struct RegisterStart {
  StartKind kind = StartKind::Automatic;
  Eigen::Matrix4d T_target_source_mm = Eigen::Matrix4d::Identity();  // Given
  MatrixX3d source_landmarks_mm, target_landmarks_mm;                 // Landmarks: 3+ pairs, row for row
  AutoOrientParams orient;                                            // Automatic
};

struct RegisterPlan {
  RegisterStart start;
  RegisterMethod method = RegisterMethod::Rigid;
  RigidIcpParams rigid;           // the rigid stage, run for every method
  // The rigid stage's last step on a depth frame (an organized target with a noise model): the pose refined
  // on the measured points (measurement_refit.h). Off: the ICP's pose as it is.
  bool refine_on_measurements = true;
  MeasurementRefitParams measurement_refit;
  AffineIcpParams affine;
  RbfDeformParams rbf;
  DeformationGraphParams graph;
  Eigen::VectorXd graph_initial_node_params;  // warm start for the graph (12 per node); empty: identity
};

enum class RegisterStage { Rigid, Method, Done };

// The most iterations the method's stage runs (0 for Rigid: the rigid stage is the whole method).
int method_iteration_budget(const RegisterPlan& plan);

struct RegisterResult {
  RegisterMethod method = RegisterMethod::Rigid;
  std::string start;              // how the rigid stage was started, in words
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();  // rigid stage (affine: the affine map), mm
  MatrixX3f V;                    // the source in the target frame after the stages run so far (mm)
  RigidIcpResult rigid;           // the rigid stage's own result (its T_target_source the refined pose)
  MeasurementRefitResult measurement_refit;  // the rigid stage's refinement (iterations 0: not run)
  // The last stage run (the rigid stage for Method::Rigid):
  bool converged = false;
  int iterations = 0;             // all stages
  std::vector<double> rms_history_mm;  // per iteration, all stages in order
  double rms_mm = 0.0;
  double inlier_fraction = 0.0;
  double seconds = 0.0;           // all stages, the start search included
  std::string message;            // why the last stage stopped
  Eigen::VectorXd node_params;    // graph: the node transforms (warm start for the next frame)
  int num_nodes = 0;              // graph: nodes; RBF: control points
  // graph: how many nodes the evidence test held at the rigid answer, moved part way, left free (all 0 when
  // the test was off; DeformationGraphParams::evidence_z_start)
  int nodes_held = 0, nodes_partial = 0, nodes_free = 0;
  // The source's rigid pose (mm): the rigid stage's, refined for the graph by the evidence test over the parts
  // it held (DeformationGraphResult::T_reference_correction). Tracking carries it as TrackState::T_pose.
  Eigen::Matrix4d T_pose = Eigen::Matrix4d::Identity();
};

class RegisterSession {
 public:
  RegisterSession();
  ~RegisterSession();
  RegisterSession(const RegisterSession&) = delete;
  RegisterSession& operator=(const RegisterSession&) = delete;

  // Finds the start (the automatic search reports progress and may be cancelled: then an error) and sets up
  // the rigid stage. `target` must outlive the session; `source` is copied. Errors: a source with fewer than 3
  // finite vertices, bad landmarks, or what a stage's solver rejects.
  Status init(const RegistrationTarget& target, const Mesh& source, const RegisterPlan& plan,
              const ProgressFn& progress = {});
  // One iteration of the current stage; moves on to the next stage when one ends. False once done.
  bool step();
  bool done() const;
  RegisterStage stage() const;
  // Upper bound on the iterations left to run, for progress bars.
  int iteration_budget() const;
  const RegisterResult& result() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Runs a session to the end; progress over the iteration budget, cancel keeps the result so far (converged
// false, message "cancelled"). An init error comes back as message with converged false and V empty.
Expected<RegisterResult> register_mesh(const RegistrationTarget& target, const Mesh& source,
                                       const RegisterPlan& plan, const ProgressFn& progress = {});

// ---- Tracking a take -------------------------------------------------------------------------------------

struct TrackParams {
  RegisterPlan plan;               // the first frame's start, rigid stage, method and its parameters
  int warm_rigid_iterations = 30;  // later frames: rigid ICP from the last good deformed shape
  // Later frames' graph stiffness starts at this multiple of its floor (the shape is already close), so a
  // frame runs a short, soft schedule instead of the first frame's full one. A stiffer start pulls the warm
  // start back towards the rest shape and the frame ends behind the face's motion. Measured (tracking_bench,
  // 2026-12-24, graph visible RMS at 10 / 3 / 2 / 1): the recorded performance 4.114 / 3.858 / 3.751 / 3.649
  // mm, the moderate take 0.457 / 0.445 / 0.442 / 0.451, the strong take 0.860 / 0.840 / 0.837 / 0.858, the
  // turning take 0.540 / - / 0.462 / 0.459, the still take 0.063 at all; the demo 1.90 / 1.81 (a jaw frame
  // failed) / 1.73 / 1.73 mm. At 1 stabilising the recorded performance adds 0.009 mm, at 2 0.004.
  double warm_stiffness_factor = 2.0;
  // Later frames' graph: E_temporal's weight towards the previous frame's node maps, moved by this frame's rigid
  // step (DeformationGraphParams::w_temporal; per node and mm^2, like w_fit). Measured with the evidence test
  // (tracking_bench, 2026-12-22, visible RMS at 0 / 3 / 10): the recorded performance 4.302 / 4.114 / 4.100 mm,
  // the moderate take 0.466 / 0.457 / 0.489, the strong take 0.884 / 0.856 / 0.893, the turning take 0.595 /
  // 0.540 / 0.541; 10 and more lag where expressions rise and fall within a few frames. (Before the evidence
  // test, 30 cost the performance 0.76x -> 0.90x the best rigid alignment's mean at 30 fps.) Used on sensor
  // data only (a target with a noise model): a clean target has no noise to damp, and there the tie only lags
  // (a noise-free bending strip: 0.66 mm from the truth with it, under 0.5 without).
  double w_temporal = 3.0;
  // The second pass over a whole take (retrack_frame, optional): E_temporal's weight towards the mean of a
  // frame's neighbours' first-pass maps, before and after it (centred in time, so it does not lag as the first
  // pass's tie to the previous frame does).
  double second_pass_w_temporal = 30.0;
  // Later frames' graph: the rigid answer its evidence test measures the scan against is the pose carried by
  // each frame's rigid step of the last deformed shape (TrackState::T_pose). That shape's errors feed the
  // chain, and once the pose has drifted the test frees the whole face and the graph does not come back. With
  // this on, rigid ICP of the undeformed source from that pose is a second candidate, and the test keeps the
  // one that explains more of the seen face (DeformationGraphPriors::rigid_alternatives).
  bool source_pose_candidate = true;
  // The graph on sensor data (a target with a noise model): a frame where the evidence test frees no node
  // (no part of the face moved clearly beyond the sensor's noise, DeformationGraphParams::evidence_z_full) is
  // the rigid tracker's answer, carried alongside (TrackState::T_rigid): the graph is then exactly the rigid
  // method on that frame instead of another estimate of the same pose with its own noise; unless the two poses
  // differ by over 1 mm (the rigid tracker slipped). A failed graph frame does not hold the rigid tracker back.
  // Measured (tracking_bench, 2026-12-25): see docs/registration.md, "A frame where nothing moved".
  bool rigid_when_nothing_moved = true;
  double max_rms_mm = 3.0;         // a frame whose final RMS exceeds this fails
  double min_inlier_fraction = 0.2;  // a frame with fewer paired source vertices than this fails
};

// What a good frame leaves for the next one; enough to resume a run.
struct TrackState {
  Eigen::Matrix4d T_rest = Eigen::Matrix4d::Identity();  // rigid (affine for Affine) part, source to target, mm
  Eigen::VectorXd node_params;     // graph: node transforms about T_rest-moved rest positions (else empty)
  // The rigid answer for this frame: the source's pose carried by every frame's rigid step (equal to T_rest
  // but for the graph, whose T_rest stays the first frame's while its node maps carry the motion). The
  // graph's evidence test measures the scan against it and holds unsupported nodes there.
  Eigen::Matrix4d T_pose = Eigen::Matrix4d::Identity();
  // The graph: the rigid tracker's own pose, carried alongside (each frame's rigid step of the undeformed
  // source from the last one, exactly as RegisterMethod::Rigid tracks; TrackParams::rigid_when_nothing_moved).
  // Empty for the other methods, targets without a noise model or with the evidence test off, with it off, and
  // in a state saved before it was kept (the next frame then starts it from T_pose).
  std::optional<Eigen::Matrix4d> T_rigid;
};

struct TrackFrameResult {
  bool ok = false;                 // registered within the bounds; else the tracker keeps its last good state
  MatrixX3f V;                     // the registered source (target frame, mm); empty when it did not run
  TrackState state;                // the state this frame reached (the next frame's start when ok)
  double rms_mm = 0.0;
  double inlier_fraction = 0.0;
  int iterations = 0;
  double seconds = 0.0;
  std::string start;               // "first frame: ..." or "from frame k"
  std::string message;             // why it stopped, or why it failed
  int nodes_held = 0, nodes_partial = 0, nodes_free = 0;  // graph: the evidence test (RegisterResult)
  // Graph: the evidence test freed no node and the frame is the carried rigid tracker's answer
  // (TrackParams::rigid_when_nothing_moved).
  bool rigid_answer = false;
};

class Tracker {
 public:
  Tracker(Mesh source, TrackParams params);
  // Carries on as if a frame had just ended in `last_good` (a resumed run).
  void resume(const TrackState& last_good);
  // Registers the source onto the next frame of the take. Progress covers this frame; a cancel returns a
  // failed frame with message "cancelled" and leaves the state as it was.
  TrackFrameResult track(const RegistrationTarget& target, const ProgressFn& progress = {});
  const std::optional<TrackState>& last_good() const { return good_; }
  const Mesh& source() const { return source_; }
  const TrackParams& params() const { return params_; }

 private:
  Mesh source_;
  TrackParams params_;
  std::optional<TrackState> good_;
};

// The second pass over a tracked take, forward and backward at once: frame k registered again from its
// first-pass state with the graph tied (E_temporal, second_pass_w_temporal) to the mean of the first-pass node
// maps of frames k-1 and k+1. Each frame's noise differs, its neighbours' mean is its motion without it; a
// redescending weight lets real motion through. Graph only, and both neighbours are needed (else ok false,
// the message says why: the ends of a take stay as tracked).
TrackFrameResult retrack_frame(const Mesh& source, const TrackParams& params, const RegistrationTarget& target,
                               const TrackState& state, const TrackState* before, const TrackState* after,
                               const ProgressFn& progress = {});

// Rows of V moved by T (4 x 4, mm); double inside.
MatrixX3f transform_points(const MatrixX3f& V, const Eigen::Matrix4d& T);

}  // namespace meshreel
