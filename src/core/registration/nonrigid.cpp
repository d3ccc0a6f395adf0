// Affine ICP and the thesis RBF method (dense Eigen; kept in one translation unit for build time).
//  J. Feldmar, N. Ayache, "Rigid, affine and locally affine registration of free-form surfaces", IJCV 18(2),
//  1996 (affine ICP; locally affine maps interpolated over the surface).
//  Radial basis functions: Gaussian and thin-plate spline interpolation (Duchon 1977; Carr et al. 2001), and
//  least-squares approximation on fewer centres.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>
#include <unordered_map>

#include "meshreel/affine_icp.h"
#include "meshreel/normal_estimation.h"
#include "meshreel/rbf_deform.h"
#include "meshreel/rigid_icp.h"
#include "registration/correspondence.h"
#include "registration/nn_index.h"

namespace meshreel {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

MatrixX3d apply(const Eigen::Matrix4d& T, const MatrixX3d& P) {
  return ((P * T.topLeftCorner<3, 3>().transpose()).rowwise() + T.topRightCorner<3, 1>().transpose()).eval();
}

}  // namespace

// ---- Affine ICP ------------------------------------------------------------------------------------------

Status AffineIcpSolver::init(const RegistrationTarget& target, const PointCloud& source,
                             const Eigen::Matrix4d& T_target_source, const AffineIcpParams& params) {
  done_ = true;
  result_ = AffineIcpResult{};
  result_.T_target_source = T_target_source;
  if (source.size() < 4) return Error{"affine ICP needs at least 4 source points, got " + std::to_string(source.size())};
  if (target.size() < 3 || !target.index) return Error{"target has fewer than 3 points"};
  if (!T_target_source.allFinite()) return Error{"initial transform is not finite"};
  target_ = &target;
  params_ = params;
  P_ = source.P.cast<double>();
  N_ = source.has_normals() ? MatrixX3d(source.N.cast<double>()) : MatrixX3d();
  result_.V = apply(T_target_source, P_).cast<float>();
  done_ = params.max_iterations <= 0;
  return Status::Ok();
}

bool AffineIcpSolver::step() {
  if (done_) return false;
  const auto t0 = Clock::now();
  Eigen::Matrix4d& T = result_.T_target_source;
  const MatrixX3d X = apply(T, P_);
  MatrixX3d XN;
  if (N_.rows() == P_.rows()) {
    const Eigen::Matrix3d Ninv = T.topLeftCorner<3, 3>().inverse().transpose();
    XN = (N_ * Ninv.transpose()).rowwise().normalized();
  }
  const auto pairs = detail::find_pairs(*target_, X, XN, {}, params_.correspondence);
  ++result_.iterations;
  result_.inlier_fraction = double(pairs.size()) / double(std::max<Eigen::Index>(1, P_.rows()));
  if (pairs.size() < 12) {
    result_.message = "only " + std::to_string(pairs.size()) + " correspondences survived rejection (need 12)";
    result_.converged = false;
    done_ = true;
    return false;
  }
  double e = 0.0;
  Eigen::Matrix4d H = Eigen::Matrix4d::Zero();
  Eigen::Matrix<double, 4, 3> rhs = Eigen::Matrix<double, 4, 3>::Zero();
  for (const auto& pr : pairs) {
    e += pr.dist2;
    Eigen::Vector4d ph;
    ph << P_.row(pr.source).transpose(), 1.0;
    H += ph * ph.transpose();
    rhs += ph * target_->cloud.P.row(pr.target).cast<double>();
  }
  // A small ridge towards the current map keeps planar sources (rank-deficient H) well posed.
  const double mu = 1e-9 * H.trace();
  Eigen::Matrix<double, 4, 3> cur;
  cur.topRows<3>() = T.topLeftCorner<3, 3>().transpose();
  cur.row(3) = T.topRightCorner<3, 1>().transpose();
  const Eigen::Matrix<double, 4, 3> X_new = (H + mu * Eigen::Matrix4d::Identity()).ldlt().solve(rhs + mu * cur);
  if (X_new.allFinite()) {
    T.topLeftCorner<3, 3>() = X_new.topRows<3>().transpose();
    T.topRightCorner<3, 1>() = X_new.row(3).transpose();
  }
  const double rms = std::sqrt(e / double(pairs.size()));
  const double prev = result_.rms_history_mm.empty() ? std::numeric_limits<double>::infinity() : result_.rms_history_mm.back();
  result_.rms_history_mm.push_back(rms);
  result_.rms_mm = rms;
  if (std::abs(prev - rms) < params_.rms_change_tolerance_mm) {
    done_ = true;
    result_.converged = true;
    result_.message = "RMS change below tolerance";
  } else if (result_.iterations >= params_.max_iterations) {
    done_ = true;
    result_.message = "reached max_iterations (" + std::to_string(params_.max_iterations) + ")";
  }
  result_.V = apply(T, P_).cast<float>();
  result_.seconds += seconds_since(t0);
  return !done_;
}

AffineIcpResult align_affine(const RegistrationTarget& target, const PointCloud& source,
                             const Eigen::Matrix4d& init_T_target_source, const AffineIcpParams& params,
                             const ProgressFn& progress) {
  AffineIcpSolver s;
  if (Status st = s.init(target, source, init_T_target_source, params); !st) {
    AffineIcpResult r;
    r.T_target_source = init_T_target_source;
    r.message = st.error().message;
    return r;
  }
  while (s.step())
    if (!report(progress, double(s.result().iterations) / std::max(1, params.max_iterations), "affine ICP")) {
      AffineIcpResult r = s.result();
      r.message = "cancelled";
      return r;
    }
  return s.result();
}

// ---- RBF interpolation ------------------------------------------------------------------------------------

namespace {

double rbf_kernel_value(RbfKernel k, double eps, double r2) {
  if (k == RbfKernel::Gaussian) return std::exp(-eps * r2);
  return r2 > 0 ? 0.5 * r2 * std::log(r2) : 0.0;  // r^2 log r = 0.5 r^2 log r^2
}

// Farthest-point sampling: spread-out centres, deterministic.
std::vector<int> farthest_points(const MatrixX3d& P, int m) {
  std::vector<int> out;
  const Eigen::Index n = P.rows();
  if (n == 0 || m <= 0) return out;
  Eigen::VectorXd d = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  int cur = 0;
  for (int k = 0; k < std::min<Eigen::Index>(m, n); ++k) {
    out.push_back(cur);
    d = d.cwiseMin((P.rowwise() - P.row(cur)).rowwise().squaredNorm());
    Eigen::Index best = 0;
    d.maxCoeff(&best);
    cur = static_cast<int>(best);
  }
  return out;
}

}  // namespace

MatrixX3d RbfInterpolant::evaluate(const MatrixX3d& points) const {
  MatrixX3d out = MatrixX3d::Zero(points.rows(), 3);
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    Eigen::RowVector3d acc = Eigen::RowVector3d::Zero();
    for (Eigen::Index j = 0; j < centres.rows(); ++j)
      acc += rbf_kernel_value(kernel, epsilon_per_mm2, (points.row(i) - centres.row(j)).squaredNorm()) * weights.row(j);
    if (kernel == RbfKernel::ThinPlate) {
      acc += affine.row(0);
      acc += points.row(i) * affine.bottomRows<3>();
    }
    out.row(i) = acc;
  }
  return out;
}

Expected<RbfInterpolant> fit_rbf(const MatrixX3d& sites, const MatrixX3d& values, const RbfFitParams& params) {
  const Eigen::Index n = sites.rows();
  if (n == 0) return Error{"RBF fit: no sites"};
  if (values.rows() != n) return Error{"RBF fit: " + std::to_string(n) + " sites but " + std::to_string(values.rows()) + " values"};
  if (!sites.allFinite() || !values.allFinite()) return Error{"RBF fit: non-finite sites or values"};
  RbfInterpolant f;
  f.kernel = params.kernel;
  f.epsilon_per_mm2 = params.epsilon_per_mm2;
  if (f.kernel == RbfKernel::Gaussian && !(f.epsilon_per_mm2 > 0)) {
    double s = 0.0;
    if (n > 1) {
      MatrixX3f Pf = sites.cast<float>();
      detail::NnIndex idx(Pf);
      int32_t nb[2];
      float d2[2];
      for (Eigen::Index i = 0; i < n; ++i) {
        const int k = idx.knn(Pf.row(i).data(), 2, nb, d2);
        s += k == 2 ? std::sqrt(double(d2[1])) : 0.0;
      }
      s /= double(n);
    }
    if (!(s > 0)) s = 1.0;
    f.epsilon_per_mm2 = 1.0 / (4.0 * s * s);  // phi = exp(-r^2 / (2s)^2): a neighbour at s gets 0.78
  }
  const bool tps = f.kernel == RbfKernel::ThinPlate;
  const bool lsq = params.num_centres > 0 && params.num_centres < n;
  std::vector<int> cidx;
  if (lsq) cidx = farthest_points(sites, params.num_centres);
  else {
    cidx.resize(static_cast<size_t>(n));
    std::iota(cidx.begin(), cidx.end(), 0);
  }
  const Eigen::Index m = static_cast<Eigen::Index>(cidx.size());
  f.centres.resize(m, 3);
  for (Eigen::Index j = 0; j < m; ++j) f.centres.row(j) = sites.row(cidx[static_cast<size_t>(j)]);
  const Eigen::Index na = tps ? 4 : 0;
  Eigen::MatrixXd Phi(n, m + na);
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < m; ++j) Phi(i, j) = rbf_kernel_value(f.kernel, f.epsilon_per_mm2, (sites.row(i) - f.centres.row(j)).squaredNorm());
    if (tps) {
      Phi(i, m) = 1.0;
      Phi.block(i, m + 1, 1, 3) = sites.row(i);
    }
  }
  Eigen::MatrixXd sol;
  if (!lsq) {
    // Square interpolation system; the thin plate adds the side conditions P^T lambda = 0.
    Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n + na, n + na);
    A.topLeftCorner(n, n + na) = Phi;
    if (tps) A.bottomLeftCorner(na, n) = Phi.rightCols(na).transpose();
    A.topLeftCorner(n, n).diagonal().array() += params.regularization;
    Eigen::MatrixXd b = Eigen::MatrixXd::Zero(n + na, 3);
    b.topRows(n) = values;
    if (tps) sol = A.partialPivLu().solve(b);
    else {
      Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
      if (ldlt.info() != Eigen::Success) return Error{"RBF fit: interpolation matrix is singular"};
      sol = ldlt.solve(b);
    }
    if (!sol.allFinite() || (A * sol - b).norm() > 1e-6 * (1.0 + b.norm()))
      return Error{"RBF fit: interpolation system is singular (duplicate sites?)"};
  } else {
    Eigen::MatrixXd N = Phi.transpose() * Phi;
    N.diagonal().array() += std::max(params.regularization, 1e-12 * N.trace() / double(N.rows()));
    sol = N.ldlt().solve(Phi.transpose() * values);
    if (!sol.allFinite()) return Error{"RBF fit: least-squares system is singular"};
  }
  f.weights = sol.topRows(m);
  if (tps) f.affine = sol.middleRows(m, 4);
  return f;
}

// ---- The thesis RBF method -------------------------------------------------------------------------------

Status RbfDeformSolver::init(const RegistrationTarget& target, const Mesh& source, const RbfDeformParams& params) {
  done_ = true;
  result_ = RbfDeformResult{};
  if (source.V.rows() < 4) return Error{"RBF deformation needs at least 4 source points"};
  if (!source.V.allFinite()) return Error{"source has non-finite vertices"};
  if (target.size() < 3 || !target.index) return Error{"target has fewer than 3 points"};
  target_ = &target;
  params_ = params;
  V_ = source.V.cast<double>();
  F_ = source.F;
  result_.V = source.V;
  done_ = params.outer_iterations <= 0;
  return Status::Ok();
}

bool RbfDeformSolver::step() {
  if (done_) return false;
  const auto t0 = Clock::now();
  const Eigen::Index n = V_.rows();
  const MatrixX3f Vf = V_.cast<float>();
  const MatrixX3f Nf =
      F_.rows() > 0 ? vertex_normals(Vf, F_)
                    : estimate_normals(Vf, {.k_neighbours = 12, .orientation = NormalOrientation::AwayFromCentroid}).N;
  const MatrixX3d N = Nf.cast<double>();
  const auto pairs = detail::find_pairs(*target_, V_, N, {}, params_.correspondence);
  ++result_.iterations;
  result_.inlier_fraction = double(pairs.size()) / double(n);
  if (pairs.size() < 4) {
    result_.message = "only " + std::to_string(pairs.size()) + " correspondences survived rejection";
    done_ = true;
    return false;
  }
  double e = 0.0;
  for (const auto& p : pairs) e += p.dist2;
  result_.rms_mm = std::sqrt(e / double(pairs.size()));
  result_.rms_history_mm.push_back(result_.rms_mm);

  // Control points: random mapped points, none within beta of another (a hash grid of cell beta).
  const double beta = std::max(1e-6, params_.control_radius_fraction * bounding_box(Vf).largest_extent());
  const size_t want = static_cast<size_t>(std::max(1.0, params_.control_fraction * double(n)));
  std::vector<int32_t> mapped;
  for (const auto& p : pairs) mapped.push_back(p.source);
  std::mt19937_64 rng(params_.seed + static_cast<uint64_t>(result_.iterations));
  std::shuffle(mapped.begin(), mapped.end(), rng);
  auto key = [&](const Eigen::Vector3d& p) {
    const int64_t x = int64_t(std::floor(p.x() / beta)), y = int64_t(std::floor(p.y() / beta)), z = int64_t(std::floor(p.z() / beta));
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  std::unordered_multimap<int64_t, int32_t> grid;
  std::vector<int32_t> controls;
  for (int32_t i : mapped) {
    if (controls.size() >= want) break;
    const Eigen::Vector3d p = V_.row(i).transpose();
    bool free = true;
    for (int dx = -1; dx <= 1 && free; ++dx)
      for (int dy = -1; dy <= 1 && free; ++dy)
        for (int dz = -1; dz <= 1 && free; ++dz) {
          auto range = grid.equal_range(key(p + beta * Eigen::Vector3d(dx, dy, dz)));
          for (auto it = range.first; it != range.second; ++it)
            if ((V_.row(it->second).transpose() - p).norm() < beta) {
              free = false;
              break;
            }
        }
    if (!free) continue;
    controls.push_back(i);
    grid.emplace(key(p), i);
  }

  // Local rigid registration of each control point's neighbourhood.
  detail::NnIndex idx(Vf);
  const int k = std::max(6, params_.neighbourhood_points);
  std::vector<int32_t> nb(static_cast<size_t>(k));
  std::vector<float> d2(static_cast<size_t>(k));
  RigidIcpParams ip;
  // Point-to-point: a small, nearly flat patch under point-to-plane slides freely along the surface, and that
  // tangential slip would become the control point's correction.
  ip.metric = IcpMetric::PointToPoint;
  ip.max_iterations = params_.local_icp_iterations;
  ip.correspondence = params_.correspondence;
  ip.min_correspondences = 6;
  ip.rms_change_tolerance_mm = 1e-3;
  std::vector<Eigen::Vector3d> sites, values;
  PointCloud patch;
  for (int32_t c : controls) {
    const int m = idx.knn(Vf.row(c).data(), k, nb.data(), d2.data());
    patch.P.resize(m, 3);
    patch.N.resize(m, 3);
    for (int j = 0; j < m; ++j) {
      patch.P.row(j) = Vf.row(nb[static_cast<size_t>(j)]);
      patch.N.row(j) = Nf.row(nb[static_cast<size_t>(j)]);
    }
    const RigidIcpResult r = align_rigid(*target_, patch, Eigen::Matrix4d::Identity(), ip);
    if (r.iterations == 0 || r.num_inliers < 6 || !r.T_target_source.allFinite()) continue;
    const Eigen::Vector3d p = V_.row(c).transpose();
    sites.push_back(p);
    values.push_back(r.T_target_source.topLeftCorner<3, 3>() * p + r.T_target_source.topRightCorner<3, 1>() - p);
  }
  result_.num_control_points = static_cast<int>(sites.size());
  if (sites.size() < 4) {
    result_.message = "only " + std::to_string(sites.size()) + " control points could be registered";
    done_ = true;
    return false;
  }
  MatrixX3d S(static_cast<Eigen::Index>(sites.size()), 3), Fv(static_cast<Eigen::Index>(sites.size()), 3);
  for (size_t i = 0; i < sites.size(); ++i) {
    S.row(static_cast<Eigen::Index>(i)) = sites[i].transpose();
    Fv.row(static_cast<Eigen::Index>(i)) = values[i].transpose();
  }
  auto fit = fit_rbf(S, Fv, params_.rbf);
  if (!fit) {
    result_.message = fit.error().message;
    done_ = true;
    return false;
  }
  V_ += fit->evaluate(V_);
  result_.V = V_.cast<float>();
  if (result_.iterations >= params_.outer_iterations) {
    done_ = true;
    result_.converged = true;
    result_.message = "completed " + std::to_string(result_.iterations) + " outer iterations";
  }
  result_.seconds += seconds_since(t0);
  return !done_;
}

RbfDeformResult rbf_deform(const RegistrationTarget& target, const Mesh& source, const RbfDeformParams& params,
                           const ProgressFn& progress) {
  RbfDeformSolver s;
  if (Status st = s.init(target, source, params); !st) {
    RbfDeformResult r;
    r.V = source.V;
    r.message = st.error().message;
    return r;
  }
  while (s.step())
    if (!report(progress, double(s.result().iterations) / std::max(1, params.outer_iterations), "RBF")) {
      RbfDeformResult r = s.result();
      r.converged = false;
      r.message = "cancelled";
      return r;
    }
  return s.result();
}

}  // namespace meshreel
