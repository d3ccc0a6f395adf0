// Affine ICP: one global map x' = A x + b (12 unknowns) fitted to reliable closest points, alternating pairing
// and the linear least-squares fit min sum_i |A p_i + b - q_i|^2 (Feldmar & Ayache 1996 restricted to one
// affine map). Runs after the rigid stage: the source is expected roughly in place.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/point_cloud.h"
#include "meshreel/progress.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"

namespace meshreel {

struct AffineIcpParams {
  CorrespondenceParams correspondence;
  int max_iterations = 100;
  double rms_change_tolerance_mm = 1e-6;  // closest-point affine steps are small: a loose tolerance stops early
};

struct AffineIcpResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();  // [A b; 0 1]
  MatrixX3f V;                          // #V x 3 source points mapped into the target frame (mm)
  bool converged = false;
  int iterations = 0;
  std::vector<double> rms_history_mm;
  double rms_mm = 0.0;
  double inlier_fraction = 0.0;
  double seconds = 0.0;
  std::string message;
};

class AffineIcpSolver {
 public:
  Status init(const RegistrationTarget& target, const PointCloud& source, const Eigen::Matrix4d& T_target_source,
              const AffineIcpParams& params = {});
  bool step();
  bool done() const { return done_; }
  const AffineIcpResult& result() const { return result_; }

 private:
  const RegistrationTarget* target_ = nullptr;
  AffineIcpParams params_;
  MatrixX3d P_, N_;
  AffineIcpResult result_;
  bool done_ = true;
};

AffineIcpResult align_affine(const RegistrationTarget& target, const PointCloud& source,
                             const Eigen::Matrix4d& init_T_target_source, const AffineIcpParams& params = {},
                             const ProgressFn& progress = {});

}  // namespace meshreel
