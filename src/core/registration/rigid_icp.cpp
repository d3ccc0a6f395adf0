// Rigid ICP.
//  P. J. Besl, N. D. McKay, "A method for registration of 3-D shapes", IEEE PAMI 14(2), 1992 (point-to-point).
//  Y. Chen, G. Medioni, "Object modeling by registration of multiple range images", ICRA 1991 (point-to-plane).
//  W. Kabsch, Acta Cryst. A32, 1976; S. Umeyama, IEEE PAMI 13(4), 1991 (closed-form rigid/similarity step).
//  R. A. Newcombe et al., "KinectFusion", ISMAR 2011 (projective data association, see registration_target.cpp).
#include "meshreel/rigid_icp.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "meshreel/kabsch.h"
#include "meshreel/normal_estimation.h"
#include "registration/correspondence.h"
#include "registration/nn_index.h"

namespace meshreel {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::vector<int32_t> random_subset(int64_t n, int64_t m, uint64_t seed) {
  std::vector<int32_t> idx(static_cast<size_t>(n));
  std::iota(idx.begin(), idx.end(), 0);
  if (m <= 0 || m >= n) return {};
  std::mt19937_64 rng(seed);
  // Partial Fisher-Yates: the first m entries are a uniform sample.
  for (int64_t i = 0; i < m; ++i) {
    std::uniform_int_distribution<int64_t> pick(i, n - 1);
    std::swap(idx[static_cast<size_t>(i)], idx[static_cast<size_t>(pick(rng))]);
  }
  idx.resize(static_cast<size_t>(m));
  std::sort(idx.begin(), idx.end());
  return idx;
}

// Spreads the low 10 bits of v so that bit k lands at bit 3k.
uint32_t spread_bits(uint32_t v) {
  v &= 0x3ffu;
  v = (v | (v << 16)) & 0x030000ffu;
  v = (v | (v << 8)) & 0x0300f00fu;
  v = (v | (v << 4)) & 0x030c30c3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

// Reorders the point indices `rows` of P along a Morton (Z-order) curve over their bounding box. The solver
// keeps its points in that order, so queries that follow one another lie close together and walk the same
// k-d tree nodes while they are still in cache, and the points, normals and hints are read in sequence:
// against input in random order (a resampled cloud), 100k-point ICP steps get markedly faster. The order
// stays good as the points move rigidly.
void spatial_order(const MatrixX3f& P, std::vector<int32_t>& rows) {
  if (rows.size() < 2) return;
  Eigen::Vector3d lo = P.row(rows[0]).cast<double>().transpose(), hi = lo;
  for (int32_t i : rows) {
    lo = lo.cwiseMin(P.row(i).cast<double>().transpose());
    hi = hi.cwiseMax(P.row(i).cast<double>().transpose());
  }
  const Eigen::Vector3d scale = (1023.0 / (hi - lo).cwiseMax(1e-12).array()).matrix();
  std::vector<std::pair<uint32_t, int32_t>> keyed(rows.size());
  for (size_t k = 0; k < rows.size(); ++k) {
    const Eigen::Vector3d c = (P.row(rows[k]).cast<double>().transpose() - lo).cwiseProduct(scale);
    keyed[k] = {spread_bits(uint32_t(c.x())) | spread_bits(uint32_t(c.y())) << 1 | spread_bits(uint32_t(c.z())) << 2,
                rows[k]};
  }
  std::sort(keyed.begin(), keyed.end());
  for (size_t k = 0; k < rows.size(); ++k) rows[k] = keyed[k].second;
}

// Solves the symmetric system A x = b, leaving directions with (near) zero curvature at zero: a plane seen by
// point-to-plane ICP constrains only 3 of the 6 degrees of freedom.
Eigen::Matrix<double, 6, 1> solve_6x6(const Eigen::Matrix<double, 6, 6>& A, const Eigen::Matrix<double, 6, 1>& b) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> es(A);
  const auto& ev = es.eigenvalues();
  const double cut = std::max(1e-12, ev.maxCoeff() * 1e-9);
  Eigen::Matrix<double, 6, 1> y = es.eigenvectors().transpose() * b;
  for (int k = 0; k < 6; ++k) y(k) = ev(k) > cut ? y(k) / ev(k) : 0.0;
  return es.eigenvectors() * y;
}

}  // namespace

Status RigidIcpSolver::init(const RegistrationTarget& target, const PointCloud& source,
                            const Eigen::Matrix4d& T_target_source, const RigidIcpParams& params) {
  done_ = true;
  result_ = RigidIcpResult{};
  result_.T_target_source = T_target_source;
  if (!T_target_source.allFinite()) return Error{"initial transform is not finite"};
  if (source.size() == 0) return Error{"source is empty"};
  if (target.size() < 3 || !target.index) return Error{"target has fewer than 3 points"};
  if (params.correspondence.search == CorrespondenceSearch::Projective && !target.organized)
    return Error{"projective correspondences need an organized (depth image) target"};
  target_ = &target;
  params_ = params;
  // Non-finite source points are skipped by never selecting them.
  std::vector<int32_t> finite;
  for (Eigen::Index i = 0; i < source.P.rows(); ++i)
    if (source.P.row(i).allFinite()) finite.push_back(static_cast<int32_t>(i));
  if (static_cast<int64_t>(finite.size()) < std::max(3, params.min_correspondences))
    return Error{"source has " + std::to_string(finite.size()) + " finite points; needs at least " +
                 std::to_string(std::max(3, params.min_correspondences))};
  const std::vector<int32_t> pick = random_subset(static_cast<int64_t>(finite.size()), params.max_source_points, params.seed);
  std::vector<int32_t> rows;
  if (pick.empty()) {
    rows = std::move(finite);
  } else {
    for (int32_t k : pick) rows.push_back(finite[static_cast<size_t>(k)]);
  }
  spatial_order(source.P, rows);
  const bool with_normals = source.has_normals();
  const bool with_weights = source.has_confidence();
  P_.resize(static_cast<Eigen::Index>(rows.size()), 3);
  N_.resize(with_normals ? P_.rows() : 0, 3);
  W_.resize(with_weights ? P_.rows() : 0);
  for (size_t k = 0; k < rows.size(); ++k) {
    P_.row(static_cast<Eigen::Index>(k)) = source.P.row(rows[k]).cast<double>();
    if (with_normals) N_.row(static_cast<Eigen::Index>(k)) = source.N.row(rows[k]).cast<double>();
    if (with_weights) W_(static_cast<Eigen::Index>(k)) = std::max(0.0f, source.confidence(rows[k]));
  }
  const Eigen::Matrix3d M = T_target_source.topLeftCorner<3, 3>();
  result_.scale = std::cbrt(std::abs(M.determinant()));
  done_ = params.max_iterations <= 0;
  if (done_) result_.message = "max_iterations is 0";
  hints_.assign(static_cast<size_t>(P_.rows()), -1);
  elapsed_ = 0.0;
  return Status::Ok();
}

bool RigidIcpSolver::step() {
  if (done_) return false;
  const auto t0 = Clock::now();
  const RegistrationTarget& tg = *target_;
  Eigen::Matrix4d& T = result_.T_target_source;
  const Eigen::Matrix3d M = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  const Eigen::Matrix3d Rn = M / result_.scale;
  // Move the used source points (and normals) into the target frame.
  MatrixX3d& X = X_;
  MatrixX3d& XN = XN_;
  X.resize(P_.rows(), 3);
  const bool with_normals = N_.rows() == P_.rows();
  XN.resize(with_normals ? P_.rows() : 0, 3);
  auto move = [&](Eigen::Index i) {
    X.row(i) = (M * P_.row(i).transpose() + t).transpose();
    if (with_normals) XN.row(i) = (Rn * N_.row(i).transpose()).transpose();
  };
  for (Eigen::Index i = 0; i < P_.rows(); ++i) move(i);

  detail::PairStats stats;
  const std::vector<detail::Pair> pairs = detail::find_pairs(tg, X, XN, {}, params_.correspondence, &stats, &hints_);
  const int64_t used = P_.rows();
  result_.num_inliers = static_cast<int64_t>(pairs.size());
  result_.inlier_fraction = used > 0 ? double(pairs.size()) / double(used) : 0.0;
  ++result_.iterations;
  if (static_cast<int64_t>(pairs.size()) < std::max(3, params_.min_correspondences)) {
    result_.converged = false;
    result_.message = "only " + std::to_string(pairs.size()) + " correspondences survived rejection (need " +
                      std::to_string(std::max(3, params_.min_correspondences)) + ")";
    done_ = true;
    elapsed_ += seconds_since(t0);
    result_.seconds = elapsed_;
    return false;
  }
  double e = 0.0;
  for (const auto& pr : pairs) e += pr.dist2;
  const double rms = std::sqrt(e / double(pairs.size()));
  const bool use_conf = tg.cloud.has_confidence();
  const bool use_weights = W_.size() == P_.rows();
  const auto weight = [&](const detail::Pair& pr) {
    return (use_conf ? std::max(0.0f, tg.cloud.confidence(pr.target)) : 1.0) * (use_weights ? W_(pr.source) : 1.0);
  };

  Eigen::Matrix4d delta = Eigen::Matrix4d::Identity();
  if (params_.metric == IcpMetric::PointToPoint) {
    // The sums fit_rigid needs, straight from the pairs: centroids, then the moments about them.
    RigidMoments mo;
    for (const auto& pr : pairs) {
      const double w = weight(pr);
      mo.weight_sum += w;
      mo.source_centroid += w * X.row(pr.source).transpose();
      mo.target_centroid += w * tg.cloud.P.row(pr.target).cast<double>().transpose();
    }
    mo.source_centroid /= mo.weight_sum;
    mo.target_centroid /= mo.weight_sum;
    for (const auto& pr : pairs) {
      const double w = weight(pr);
      const Eigen::Vector3d p = X.row(pr.source).transpose() - mo.source_centroid;
      const Eigen::Vector3d q = tg.cloud.P.row(pr.target).cast<double>().transpose() - mo.target_centroid;
      mo.cross_covariance.noalias() += (w * p) * q.transpose();
      mo.source_variance += w * p.squaredNorm();
      mo.target_variance += w * q.squaredNorm();
    }
    const RigidFit fit = fit_rigid(mo, params_.estimate_scale);
    if (fit.valid) {
      delta = fit.T_target_source;
      result_.scale *= fit.scale;
    }
  } else {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& pr : pairs) c += X.row(pr.source).transpose();
    c /= double(pairs.size());
    Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> g = Eigen::Matrix<double, 6, 1>::Zero();
    for (const auto& pr : pairs) {
      const Eigen::Vector3d p = X.row(pr.source).transpose() - c;
      const Eigen::Vector3d q = tg.cloud.P.row(pr.target).cast<double>().transpose() - c;
      const Eigen::Vector3d n = tg.cloud.N.row(pr.target).cast<double>().transpose();
      const double w = weight(pr);
      Eigen::Matrix<double, 6, 1> J;
      J.head<3>() = p.cross(n);
      J.tail<3>() = n;
      const double r = (p - q).dot(n);
      H.noalias() += (w * J) * J.transpose();
      g += w * r * J;
    }
    const Eigen::Matrix<double, 6, 1> x = solve_6x6(H, -g);
    const Eigen::Vector3d omega = x.head<3>();
    const double angle = omega.norm();
    const Eigen::Matrix3d R = angle > 0 ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
    delta.topLeftCorner<3, 3>() = R;
    delta.topRightCorner<3, 1>() = c + x.tail<3>() - R * c;
  }
  T = delta * T;

  const double prev = result_.rms_history_mm.empty() ? std::numeric_limits<double>::infinity() : result_.rms_history_mm.back();
  result_.rms_history_mm.push_back(rms);
  result_.inlier_history.push_back(result_.inlier_fraction);
  result_.rms_mm = rms;
  const double move_mm = delta.topRightCorner<3, 1>().norm();
  const double rot = Eigen::AngleAxisd(Eigen::Matrix3d(delta.topLeftCorner<3, 3>() / std::cbrt(std::abs(delta.topLeftCorner<3, 3>().determinant())))).angle();
  if (rms < params_.rms_target_mm) {
    done_ = true;
    result_.converged = true;
    result_.message = "RMS below target";
  } else if (params_.rms_change_tolerance_mm >= 0 &&
             (std::abs(prev - rms) < params_.rms_change_tolerance_mm || (move_mm < 1e-7 && rot < 1e-9))) {
    done_ = true;
    result_.converged = true;
    result_.message = "RMS change below tolerance";
  } else if (result_.iterations >= params_.max_iterations) {
    done_ = true;
    result_.converged = false;
    result_.message = "reached max_iterations (" + std::to_string(params_.max_iterations) + ")";
  }
  elapsed_ += seconds_since(t0);
  result_.seconds = elapsed_;
  return !done_;
}

RigidIcpResult align_rigid(const RegistrationTarget& target, const PointCloud& source,
                           const Eigen::Matrix4d& init_T_target_source, const RigidIcpParams& params,
                           const ProgressFn& progress) {
  RigidIcpSolver solver;
  if (Status st = solver.init(target, source, init_T_target_source, params); !st) {
    RigidIcpResult r;
    r.T_target_source = init_T_target_source;
    r.message = st.error().message;
    return r;
  }
  while (solver.step()) {
    if (!report(progress, double(solver.result().iterations) / std::max(1, params.max_iterations), "rigid ICP")) {
      RigidIcpResult r = solver.result();
      r.converged = false;
      r.message = "cancelled";
      return r;
    }
  }
  return solver.result();
}

Eigen::Matrix4d centroid_alignment(const MatrixX3f& target_points, const MatrixX3f& source_points,
                                   const Eigen::Matrix3d& R_target_source) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R_target_source;
  auto centroid = [](const MatrixX3f& P) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    int64_t n = 0;
    for (Eigen::Index i = 0; i < P.rows(); ++i)
      if (P.row(i).allFinite()) {
        c += P.row(i).cast<double>().transpose();
        ++n;
      }
    return n ? Eigen::Vector3d(c / double(n)) : c;
  };
  T.topRightCorner<3, 1>() = centroid(target_points) - R_target_source * centroid(source_points);
  return T;
}

Expected<Eigen::Matrix4d> transform_from_landmarks(const MatrixX3d& source_landmarks, const MatrixX3d& target_landmarks,
                                                   bool with_scale) {
  if (source_landmarks.rows() != target_landmarks.rows())
    return Error{"landmarks: " + std::to_string(source_landmarks.rows()) + " source points but " +
                 std::to_string(target_landmarks.rows()) + " target points"};
  if (source_landmarks.rows() < 3)
    return Error{"landmarks: need at least 3 pairs, got " + std::to_string(source_landmarks.rows())};
  const RigidFit fit = fit_rigid(source_landmarks, target_landmarks, {}, with_scale);
  if (!fit.valid) return Error{"landmarks: points are collinear or not finite; the rotation is undetermined"};
  return fit.T_target_source;
}

std::vector<Eigen::Matrix3d> axis_aligned_rotations() {
  std::vector<Eigen::Matrix3d> out;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms)
    for (int s = 0; s < 8; ++s) {
      Eigen::Matrix3d R = Eigen::Matrix3d::Zero();
      for (int r = 0; r < 3; ++r) R(r, p[r]) = (s >> r) & 1 ? -1.0 : 1.0;
      if (R.determinant() > 0) out.push_back(R);
    }
  // Identity first, so that ties keep the given orientation.
  std::stable_partition(out.begin(), out.end(), [](const Eigen::Matrix3d& R) { return R.isIdentity(); });
  return out;
}

AutoOrientResult find_initial_orientation(const RegistrationTarget& target, const PointCloud& source,
                                          const AutoOrientParams& params, const ProgressFn& progress) {
  const auto t0 = Clock::now();
  AutoOrientResult out;
  if (source.size() < 3 || target.size() < 3) return out;
  // Subsampled source with normals.
  PointCloud src;
  {
    std::vector<int32_t> keep;
    for (Eigen::Index i = 0; i < source.P.rows(); ++i)
      if (source.P.row(i).allFinite()) keep.push_back(static_cast<int32_t>(i));
    std::vector<int32_t> pick = random_subset(static_cast<int64_t>(keep.size()), params.source_points, params.seed);
    if (pick.empty()) {
      pick.resize(keep.size());
      std::iota(pick.begin(), pick.end(), 0);
    }
    src.P.resize(static_cast<Eigen::Index>(pick.size()), 3);
    if (source.has_normals()) src.N.resize(static_cast<Eigen::Index>(pick.size()), 3);
    for (size_t k = 0; k < pick.size(); ++k) {
      src.P.row(static_cast<Eigen::Index>(k)) = source.P.row(keep[static_cast<size_t>(pick[k])]);
      if (source.has_normals()) src.N.row(static_cast<Eigen::Index>(k)) = source.N.row(keep[static_cast<size_t>(pick[k])]);
    }
  }
  std::vector<int32_t> tsub = random_subset(target.size(), params.target_points, params.seed + 1);
  if (tsub.empty()) {
    tsub.resize(static_cast<size_t>(target.size()));
    std::iota(tsub.begin(), tsub.end(), 0);
  }
  const double tau = params.inlier_dist_mm > 0 ? params.inlier_dist_mm : 0.02 * std::max(1.0, target.largest_extent_mm);
  RigidIcpParams ip;
  ip.metric = IcpMetric::PointToPlane;
  ip.max_iterations = params.iterations_per_start;
  ip.rms_change_tolerance_mm = 1e-3;
  const std::vector<Eigen::Matrix3d> starts = axis_aligned_rotations();
  out.best_score = std::numeric_limits<double>::infinity();
  const double cos60 = 0.5;
  auto score_of = [&](const Eigen::Matrix4d& T) {
    MatrixX3f moved(src.P.rows(), 3), moved_n;
    if (src.has_normals()) moved_n.resize(src.P.rows(), 3);
    for (Eigen::Index i = 0; i < src.P.rows(); ++i) {
      moved.row(i) = (T.topLeftCorner<3, 3>() * src.P.row(i).cast<double>().transpose() + T.topRightCorner<3, 1>())
                         .cast<float>()
                         .transpose();
      if (src.has_normals())
        moved_n.row(i) = (T.topLeftCorner<3, 3>() * src.N.row(i).cast<double>().transpose()).normalized().cast<float>().transpose();
    }
    detail::NnIndex idx(moved);
    double score = 0.0;
    for (int32_t j : tsub) {
      float d2 = 0.0f;
      const int32_t k = idx.nearest(target.cloud.P.row(j).data(), &d2);
      double c = 1.0;
      if (k >= 0) {
        c = std::min(1.0, double(d2) / (tau * tau));
        if (src.has_normals() && moved_n.row(k).dot(target.cloud.N.row(j)) < cos60) c = 1.0;
      }
      score += c;
    }
    return score / double(tsub.size());
  };
  const int total = std::max(1, params.iterations_per_start);
  const bool screen = params.keep_after_screen > 0 && params.screen_iterations > 0 && params.screen_iterations < total &&
                      size_t(params.keep_after_screen) < starts.size();
  std::vector<Eigen::Matrix4d> T(starts.size());
  // Progress: the screening counts for the share of the iterations it runs.
  const double screen_share =
      screen ? double(starts.size() * size_t(params.screen_iterations)) /
                   double(starts.size() * size_t(params.screen_iterations) +
                          size_t(params.keep_after_screen) * size_t(total - params.screen_iterations))
             : 1.0;
  ip.max_iterations = screen ? params.screen_iterations : total;
  for (size_t s = 0; s < starts.size(); ++s) {
    T[s] = align_rigid(target, src, centroid_alignment(target.cloud.P, src.P, starts[s]), ip).T_target_source;
    out.scores.push_back(score_of(T[s]));
    if (!report(progress, screen_share * double(s + 1) / double(starts.size()), "orientation search")) return out;
  }
  std::vector<size_t> order(starts.size());
  std::iota(order.begin(), order.end(), size_t(0));
  if (screen) {
    // Stable: on equal scores the earlier start (identity first) goes on.
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return out.scores[a] < out.scores[b]; });
    order.resize(size_t(params.keep_after_screen));
    ip.max_iterations = total - params.screen_iterations;
    for (size_t k = 0; k < order.size(); ++k) {
      const size_t s = order[k];
      T[s] = align_rigid(target, src, T[s], ip).T_target_source;
      out.scores[s] = score_of(T[s]);
      if (!report(progress, screen_share + (1 - screen_share) * double(k + 1) / double(order.size()), "orientation search"))
        return out;
    }
    std::sort(order.begin(), order.end());  // ties keep the earlier start
  }
  for (const size_t s : order)
    if (out.scores[s] < out.best_score) {
      out.best_score = out.scores[s];
      out.best_start = static_cast<int>(s);
      out.T_target_source = T[s];
    }
  out.seconds = seconds_since(t0);
  return out;
}

PointCloud registration_source(const Mesh& mesh) {
  PointCloud pc;
  pc.P = mesh.V;
  if (mesh.num_faces() > 0) pc.N = vertex_normals(mesh.V, mesh.F);
  else if (mesh.has_normals()) pc.N = mesh.N;
  else pc.N = estimate_normals(mesh.V, {.k_neighbours = 12, .orientation = NormalOrientation::AwayFromCentroid}).N;
  return pc;
}

}  // namespace meshreel
