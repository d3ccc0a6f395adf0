// Closed-form least-squares rigid (or similarity) transform between paired point sets:
// minimises sum_i w_i |s R p_i + t - q_i|^2 over rotations R (det R = +1), translations t and, optionally, a
// uniform scale s. Kabsch (1976) by SVD of the cross-covariance, with the reflection fix; Umeyama (1991) for s.
#pragma once

#include <Eigen/Core>

#include "meshreel/types.h"

namespace meshreel {

struct RigidFit {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();  // maps source points p onto target points q
  double scale = 1.0;       // s (1 unless with_scale)
  double rms_mm = 0.0;      // weighted RMS of the residuals after the fit
  bool valid = false;       // false for fewer than 3 pairs, zero total weight or collinear points
};

// source, target: #N x 3 paired points; weights: #N non-negative, or empty for all ones.
RigidFit fit_rigid(const MatrixX3d& source, const MatrixX3d& target, const Eigen::VectorXd& weights = {},
                   bool with_scale = false);

// What fit_rigid needs from the pairs: their weighted sums, taken about the weighted centroids. A solver that
// has the pairs as indices (ICP) accumulates these directly instead of copying the pairs into matrices.
struct RigidMoments {
  double weight_sum = 0.0;                                         // sum_i w_i
  Eigen::Vector3d source_centroid = Eigen::Vector3d::Zero();       // sum_i w_i p_i / sum_i w_i
  Eigen::Vector3d target_centroid = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cross_covariance = Eigen::Matrix3d::Zero();      // H = sum_i w_i p'_i q'_i^T (centred)
  double source_variance = 0.0;                                    // sum_i w_i |p'_i|^2
  double target_variance = 0.0;                                    // sum_i w_i |q'_i|^2
};

// The same fit from the sums; rms_mm comes from them too (clamped at 0 against rounding).
RigidFit fit_rigid(const RigidMoments& moments, bool with_scale = false);

// The rotation closest to aligning the centred sets whose cross-covariance is H = sum_i w_i p_i q_i^T
// (p source, q target): R = V diag(1, 1, det(V U^T)) U^T for H = U S V^T.
Eigen::Matrix3d kabsch_rotation(const Eigen::Matrix3d& H);

}  // namespace meshreel
