// Rigid ICP: the source (model) is moved onto the target (scan) by a rigid (or similarity) transform
// T_target_source that minimises, over reliable closest-point pairs (p_i, q_i) with target normals n_i,
//   point-to-point:  sum_i |T p_i - q_i|^2            (Besl & McKay 1992; closed form by Kabsch/Umeyama)
//   point-to-plane:  sum_i ((T p_i - q_i) . n_i)^2    (Chen & Medioni 1991; linearised, 6x6 normal equations)
// Pairs come from a k-d tree, brute force or projective association (organized targets), and are rejected by
// distance (fixed or adaptive), normal angle and target boundary (see CorrespondenceParams).
// Stops at max_iterations, when the RMS changes by less than rms_change_tolerance_mm, or when it drops below
// rms_target_mm. Non-convergence is reported in the result, never thrown.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/point_cloud.h"
#include "meshreel/progress.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"

namespace meshreel {

enum class IcpMetric { PointToPoint, PointToPlane };

struct RigidIcpParams {
  IcpMetric metric = IcpMetric::PointToPlane;
  CorrespondenceParams correspondence;
  int max_iterations = 200;               // the thesis' recommendation
  double rms_change_tolerance_mm = 1e-4;  // stop when |RMS_k - RMS_k-1| is below this or nothing moves;
                                          // negative: always run max_iterations (benchmarks)
  double rms_target_mm = 0.0;             // stop when the RMS is below this (0: never)
  bool estimate_scale = false;            // Umeyama uniform scale (point-to-point only)
  int max_source_points = 0;              // random subsample of the source per solve; 0: all points
  int min_correspondences = 10;           // fewer pairs than this ends the solve as not converged
  uint64_t seed = 1;                      // for the subsample
};

struct RigidIcpResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  double scale = 1.0;                  // uniform scale inside T (1 unless estimate_scale)
  bool converged = false;              // stopped by a tolerance, with enough pairs
  int iterations = 0;
  std::vector<double> rms_history_mm;  // RMS point-to-point distance of the accepted pairs, per iteration
  std::vector<double> inlier_history;  // inlier fraction per iteration
  double rms_mm = 0.0;                 // last RMS
  double inlier_fraction = 0.0;        // accepted pairs / source points used, last iteration
  int64_t num_inliers = 0;
  double seconds = 0.0;
  std::string message;                 // why it stopped
};

// Steppable ICP for the UI. The target must outlive the solver.
class RigidIcpSolver {
 public:
  // A source with confidence weighs each of its pairs by it (times the target point's confidence, if any),
  // e.g. how sure a caller is that a part did not deform. Errors: empty or non-finite source, a source point
  // count below min_correspondences, projective search on an unorganized target.
  Status init(const RegistrationTarget& target, const PointCloud& source, const Eigen::Matrix4d& T_target_source,
              const RigidIcpParams& params = {});
  // One iteration. Returns false once finished (then it does nothing).
  bool step();
  bool done() const { return done_; }
  const RigidIcpResult& result() const { return result_; }

 private:
  const RegistrationTarget* target_ = nullptr;
  RigidIcpParams params_;
  Eigen::VectorXd W_;              // per used source point, its weight (source.confidence; empty: all 1)
  MatrixX3d P_, N_;                // the source points used (finite, subsampled) and their normals (N_ may be
                                   // empty), in Morton order (rigid_icp.cpp)
  MatrixX3d X_, XN_;               // P_ and N_ moved into the target frame; kept so no step allocates them
  std::vector<int32_t> hints_;     // per source point, its nearest target point at the last step (-1: none)
  RigidIcpResult result_;
  bool done_ = true;
  double elapsed_ = 0.0;
};

// One-shot ICP; progress reports the iteration fraction and may cancel (then converged is false).
RigidIcpResult align_rigid(const RegistrationTarget& target, const PointCloud& source,
                           const Eigen::Matrix4d& init_T_target_source, const RigidIcpParams& params = {},
                           const ProgressFn& progress = {});

// ---- Coarse starts -------------------------------------------------------------------------------------

// Translation that moves the source centroid onto the target centroid (scans arrive in camera coordinates,
// about a metre from the model's origin).
Eigen::Matrix4d centroid_alignment(const MatrixX3f& target_points, const MatrixX3f& source_points,
                                   const Eigen::Matrix3d& R_target_source = Eigen::Matrix3d::Identity());

// From 3 or more landmark pairs (source_i -> target_i), Kabsch or Umeyama. Errors for < 3 pairs or collinear.
Expected<Eigen::Matrix4d> transform_from_landmarks(const MatrixX3d& source_landmarks, const MatrixX3d& target_landmarks,
                                                   bool with_scale = false);

// The 24 rotations that map coordinate axes onto coordinate axes (the rotation group of the cube).
std::vector<Eigen::Matrix3d> axis_aligned_rotations();

struct AutoOrientParams {
  int source_points = 1500;        // subsample for the trial registrations
  int target_points = 1500;        // subsample for scoring
  int iterations_per_start = 25;   // short point-to-plane ICP from each start
  // Successive halving: every start gets screen_iterations first, only the keep_after_screen best by score go
  // on to iterations_per_start (0: every start runs them all). A start 90 degrees off has not found the face
  // after a few steps, and a right one has; the search was a third of a single frame's registration time.
  int screen_iterations = 6;
  int keep_after_screen = 4;
  double inlier_dist_mm = 0.0;     // scoring distance; 0: 2% of the target's largest extent
  uint64_t seed = 7;
};

struct AutoOrientResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  int best_start = -1;              // index into axis_aligned_rotations()
  double best_score = 0.0;          // lower is better: mean truncated squared distance / inlier_dist^2
  std::vector<double> scores;       // one per start
  double seconds = 0.0;
};

// Tries every axis-aligned start orientation (each after centroid alignment), runs a short ICP on subsampled
// points (all starts briefly, the best few to the end) and keeps the one whose result best covers the target: the score is, over target points, the mean of
// min(d^2, tau^2) / tau^2 to the nearest moved source point, counting a pair with normals over 60 deg apart
// as a miss.
AutoOrientResult find_initial_orientation(const RegistrationTarget& target, const PointCloud& source,
                                          const AutoOrientParams& params = {}, const ProgressFn& progress = {});

// Source normals for registration: from the mesh when it has faces, else PCA (k = 12).
PointCloud registration_source(const Mesh& mesh);

}  // namespace meshreel
