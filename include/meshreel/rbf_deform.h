// The thesis RBF method: sparse control points, each registered locally, interpolated by radial basis functions.
//  1. alpha control points are drawn at random from the source points that have a reliable correspondence
//     (default 10% of the source points), each owning a radius beta (default 1% of the largest extent) in which
//     no other control point may lie;
//  2. the neighbourhood of each control point is registered rigidly to the target (point-to-plane ICP), and the
//     control point's displacement under that local transform is its correction vector f_c;
//  3. the correction vectors are interpolated over all source points: with phi(r) a radial basis function,
//     solve Phi lambda = f (Phi_ij = phi(|c_i - c_j|)) and move every point x by sum_j lambda_j phi(|x - c_j|).
// Kernels: Gaussian phi = exp(-eps r^2) with eps from the control-point spacing; thin-plate spline
// phi = r^2 log r with an affine part; or least squares on M << N centres instead of interpolation.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"

namespace meshreel {

enum class RbfKernel { Gaussian, ThinPlate };

// A vector-valued RBF fitted to values at centres.
struct RbfInterpolant {
  RbfKernel kernel = RbfKernel::Gaussian;
  double epsilon_per_mm2 = 0.0;  // Gaussian shape parameter
  MatrixX3d centres;             // #M x 3
  MatrixX3d weights;             // #M x 3 (lambda)
  Eigen::Matrix<double, 4, 3> affine = Eigen::Matrix<double, 4, 3>::Zero();  // thin plate: [1 x y z] part
  MatrixX3d evaluate(const MatrixX3d& points) const;
};

struct RbfFitParams {
  RbfKernel kernel = RbfKernel::Gaussian;
  double epsilon_per_mm2 = 0.0;  // 0: 1 / (2 s)^2 with s the mean nearest-neighbour spacing of the sites
  double regularization = 0.0;   // added to Phi's diagonal (0: exact interpolation)
  int num_centres = 0;           // least squares on this many centres picked from the sites (0: interpolate)
};

// Fits values (#N x 3) given at sites (#N x 3). Errors: no sites, mismatched sizes, singular system.
Expected<RbfInterpolant> fit_rbf(const MatrixX3d& sites, const MatrixX3d& values, const RbfFitParams& params = {});

struct RbfDeformParams {
  CorrespondenceParams correspondence;
  double control_fraction = 0.10;        // alpha, as a fraction of the source points
  double control_radius_fraction = 0.01; // beta, as a fraction of the source's largest extent
  int neighbourhood_points = 40;         // source points around a control point registered with it
  int local_icp_iterations = 10;
  RbfFitParams rbf;                      // kernel and fit; regularization 1e-6 keeps noisy fits smooth
  int outer_iterations = 3;              // re-pair and re-fit this many times
  uint64_t seed = 1;
};

struct RbfDeformResult {
  MatrixX3f V;                          // #V x 3 deformed source (target frame, mm)
  bool converged = false;
  int iterations = 0;
  std::vector<double> rms_history_mm;   // RMS of the accepted pairs at the start of each outer iteration
  double rms_mm = 0.0;
  double inlier_fraction = 0.0;
  int num_control_points = 0;
  double seconds = 0.0;
  std::string message;
};

class RbfDeformSolver {
 public:
  // source: mesh already in the target frame (after the rigid stage); F may be empty.
  Status init(const RegistrationTarget& target, const Mesh& source, const RbfDeformParams& params = {});
  bool step();  // one outer iteration
  bool done() const { return done_; }
  const RbfDeformResult& result() const { return result_; }

 private:
  const RegistrationTarget* target_ = nullptr;
  RbfDeformParams params_;
  MatrixX3i F_;
  MatrixX3d V_;
  RbfDeformResult result_;
  bool done_ = true;
};

RbfDeformResult rbf_deform(const RegistrationTarget& target, const Mesh& source, const RbfDeformParams& params = {},
                           const ProgressFn& progress = {});

}  // namespace meshreel
