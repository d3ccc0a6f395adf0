// W. Kabsch, "A solution for the best rotation to relate two sets of vectors", Acta Cryst. A32, 1976.
// S. Umeyama, "Least-squares estimation of transformation parameters between two point patterns", IEEE PAMI
// 13(4), 1991 (uniform scale and the reflection case).
#include "meshreel/kabsch.h"

#include <Eigen/Dense>
#include <algorithm>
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

RigidFit fit_rigid(const RigidMoments& m, bool with_scale) {
  RigidFit fit;
  if (!(m.weight_sum > 0.0) || !m.cross_covariance.allFinite() || !m.source_centroid.allFinite() ||
      !m.target_centroid.allFinite())
    return fit;
  const Eigen::Matrix3d& H = m.cross_covariance;
  // Collinear (or coincident) source points leave the rotation about their line undetermined.
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(m.source_variance > 0.0) || sv(1) <= 1e-12 * std::max(1.0, sv(0))) return fit;
  const Eigen::Matrix3d R = kabsch_rotation(H);
  double s = 1.0;
  if (with_scale) {
    // Umeyama: s = trace(S D) / var_p, equivalently trace(R H) / var_p.
    s = (R * H).trace() / m.source_variance;
    if (!(s > 0.0)) return fit;
  }
  fit.T_target_source.setIdentity();
  fit.T_target_source.topLeftCorner<3, 3>() = s * R;
  fit.T_target_source.topRightCorner<3, 1>() = m.target_centroid - s * R * m.source_centroid;
  fit.scale = s;
  // sum_i w_i |s R p'_i - q'_i|^2 expanded; trace(R H) = sum_i w_i q'_i . R p'_i.
  const double e = s * s * m.source_variance - 2.0 * s * (R * H).trace() + m.target_variance;
  fit.rms_mm = std::sqrt(std::max(0.0, e) / m.weight_sum);
  fit.valid = true;
  return fit;
}

RigidFit fit_rigid(const MatrixX3d& source, const MatrixX3d& target, const Eigen::VectorXd& weights, bool with_scale) {
  const Eigen::Index n = source.rows();
  if (n < 3 || target.rows() != n || (weights.size() != 0 && weights.size() != n)) return {};
  Eigen::VectorXd w = weights.size() ? weights : Eigen::VectorXd::Ones(n);
  if (!source.allFinite() || !target.allFinite() || !w.allFinite()) return {};
  RigidMoments m;
  m.weight_sum = w.sum();
  if (!(m.weight_sum > 0.0)) return {};
  m.source_centroid = (w.transpose() * source).transpose() / m.weight_sum;
  m.target_centroid = (w.transpose() * target).transpose() / m.weight_sum;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Vector3d p = source.row(i).transpose() - m.source_centroid;
    const Eigen::Vector3d q = target.row(i).transpose() - m.target_centroid;
    m.cross_covariance += w(i) * p * q.transpose();
    m.source_variance += w(i) * p.squaredNorm();
    m.target_variance += w(i) * q.squaredNorm();
  }
  RigidFit fit = fit_rigid(m, with_scale);
  if (!fit.valid) return fit;
  // The residuals themselves, not the expanded sum: exact for near-perfect fits.
  const Eigen::Matrix3d sR = fit.T_target_source.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = fit.T_target_source.topRightCorner<3, 1>();
  double e = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) e += w(i) * (sR * source.row(i).transpose() + t - target.row(i).transpose()).squaredNorm();
  fit.rms_mm = std::sqrt(e / m.weight_sum);
  return fit;
}

}  // namespace meshreel
