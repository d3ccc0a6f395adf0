// W. Kabsch, "A solution for the best rotation to relate two sets of vectors", Acta Cryst. A32, 1976.
// S. Umeyama, "Least-squares estimation of transformation parameters between two point patterns", IEEE PAMI
// 13(4), 1991 (uniform scale and the reflection case).
#include "meshreel/kabsch.h"

#include <Eigen/Dense>
#include <cmath>

namespace meshreel {

Eigen::Matrix3d kabsch_rotation(const Eigen::Matrix3d& H) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  D(2, 2) = (V * U.transpose()).determinant() < 0 ? -1.0 : 1.0;  // a reflection would fit better: forbid it
  return V * D * U.transpose();
}

RigidFit fit_rigid(const MatrixX3d& source, const MatrixX3d& target, const Eigen::VectorXd& weights, bool with_scale) {
  RigidFit fit;
  const Eigen::Index n = source.rows();
  if (n < 3 || target.rows() != n || (weights.size() != 0 && weights.size() != n)) return fit;
  Eigen::VectorXd w = weights.size() ? weights : Eigen::VectorXd::Ones(n);
  const double wsum = w.sum();
  if (!(wsum > 0.0) || !source.allFinite() || !target.allFinite() || !w.allFinite()) return fit;
  const Eigen::RowVector3d ps = (w.transpose() * source) / wsum;
  const Eigen::RowVector3d qs = (w.transpose() * target) / wsum;
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  double var_p = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = (source.row(i) - ps).transpose();
    const Eigen::Vector3d q = (target.row(i) - qs).transpose();
    H += w(i) * p * q.transpose();
    var_p += w(i) * p.squaredNorm();
  }
  // Collinear (or coincident) source points leave the rotation about their line undetermined.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(var_p > 0.0) || sv(1) <= 1e-12 * std::max(1.0, sv(0))) return fit;
  const Eigen::Matrix3d R = kabsch_rotation(H);
  double s = 1.0;
  if (with_scale) {
    // Umeyama: s = trace(S D) / var_p, equivalently trace(R H) / var_p.
    s = (R * H).trace() / var_p;
    if (!(s > 0.0)) return fit;
  }
  const Eigen::Vector3d t = qs.transpose() - s * R * ps.transpose();
  fit.T_target_source.setIdentity();
  fit.T_target_source.topLeftCorner<3, 3>() = s * R;
  fit.T_target_source.topRightCorner<3, 1>() = t;
  fit.scale = s;
  double e = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    e += w(i) * (s * R * source.row(i).transpose() + t - target.row(i).transpose()).squaredNorm();
  fit.rms_mm = std::sqrt(e / wsum);
  fit.valid = true;
  return fit;
}

}  // namespace meshreel
