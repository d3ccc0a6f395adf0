// Registration targets (normals, boundary, index) and the shared correspondence search with rejection of
// unreliable pairs: distance (fixed, or adaptive from the median and MAD of the residuals, after Zhang 1994),
// normal compatibility, and target boundary (Turk & Levoy 1994). Projective association after Newcombe et al.,
// "KinectFusion: Real-time dense surface mapping and tracking", ISMAR 2011.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "meshreel/depth_target.h"
#include "meshreel/normal_estimation.h"
#include "registration/correspondence.h"
#include "registration/nn_index.h"

namespace meshreel {

namespace {

void finish(RegistrationTarget& t) {
  t.index = std::make_shared<detail::NnIndex>(t.cloud.P);
  t.largest_extent_mm = bounding_box(t.cloud.P).largest_extent();
}

// Keeps finite points; returns the kept indices.
std::vector<int32_t> finite_rows(const MatrixX3f& P) {
  std::vector<int32_t> keep;
  keep.reserve(static_cast<size_t>(P.rows()));
  for (Eigen::Index i = 0; i < P.rows(); ++i)
    if (P.row(i).allFinite()) keep.push_back(static_cast<int32_t>(i));
  return keep;
}

template <class M>
M take_rows(const M& X, const std::vector<int32_t>& rows) {
  if (X.rows() == 0) return X;
  M out(static_cast<Eigen::Index>(rows.size()), X.cols());
  for (size_t k = 0; k < rows.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = X.row(rows[k]);
  return out;
}

std::vector<uint8_t> cloud_boundary(const MatrixX3f& P, const MatrixX3f& N, const detail::NnIndex& index, int k,
                                    double gap_deg) {
  std::vector<uint8_t> b(static_cast<size_t>(P.rows()), 0);
  std::vector<int32_t> nb(static_cast<size_t>(k));
  std::vector<float> d2(static_cast<size_t>(k));
  std::vector<double> ang;
  const double gap = gap_deg * M_PI / 180.0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const int n = index.knn(P.row(i).data(), k, nb.data(), d2.data());
    const Eigen::Vector3d p = P.row(i).cast<double>(), nrm = N.row(i).cast<double>();
    Eigen::Vector3d u = nrm.unitOrthogonal(), v = nrm.cross(u);
    ang.clear();
    for (int j = 0; j < n; ++j) {
      if (nb[static_cast<size_t>(j)] == i) continue;
      const Eigen::Vector3d d = P.row(nb[static_cast<size_t>(j)]).cast<double>().transpose() - p;
      ang.push_back(std::atan2(d.dot(v), d.dot(u)));
    }
    if (ang.size() < 3) {
      b[static_cast<size_t>(i)] = 1;
      continue;
    }
    std::sort(ang.begin(), ang.end());
    double max_gap = ang.front() + 2 * M_PI - ang.back();
    for (size_t j = 1; j < ang.size(); ++j) max_gap = std::max(max_gap, ang[j] - ang[j - 1]);
    b[static_cast<size_t>(i)] = max_gap > gap ? 1 : 0;
  }
  return b;
}

// Per point, an unbiased estimate of the noise variance along its normal N (the denoised one): a quadric
// height field h(u, v) over the tangent plane through the measured point, fitted to the measured neighbours
// with Gaussian weights of their tangent-plane distance. The point's own residual r0 = h_0 - sum_k a_k h_k is
// linear in the heights, so with independent noise of variance s^2 it has variance s^2 (1 - 2 a_0 + sum a_k^2),
// and r0^2 over that factor estimates s^2. Neighbours are chosen and weighted by tangent-plane distance, not
// 3D distance as in the fit above: a 3D ball drops the neighbours whose noise lies opposite the point's,
// which made the spread look ~10% smaller at Kinect noise and 40% smaller at twice that (tracking_bench).
void estimate_point_noise(const MatrixX3f& P0, const detail::NnIndex& index, const MatrixX3f& N, double radius_mm,
                          std::vector<float>& var) {
  const double sigma2 = 0.25 * radius_mm * radius_mm;
  std::vector<int32_t> nb;
  std::vector<Eigen::Matrix<double, 6, 1>> ms;
  std::vector<double> ws, hs;
  for (Eigen::Index i = 0; i < P0.rows(); ++i) {
    const Eigen::Vector3d n = N.row(i).cast<double>().transpose();
    if (!(n.squaredNorm() > 0.5)) continue;
    const Eigen::Vector3d p = P0.row(i).cast<double>().transpose();
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    index.radius(P0.row(i).data(), static_cast<float>(1.5 * radius_mm), nb);
    ms.clear();
    ws.clear();
    hs.clear();
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    size_t self = SIZE_MAX;
    for (int32_t k : nb) {
      const Eigen::Vector3d d = P0.row(k).cast<double>().transpose() - p;
      const double u = d.dot(t1), v = d.dot(t2), s2 = u * u + v * v;
      if (s2 > radius_mm * radius_mm) continue;
      Eigen::Matrix<double, 6, 1> m;
      m << 1, u, v, u * u, u * v, v * v;
      const double w = std::exp(-s2 / (2 * sigma2));
      if (k == static_cast<int32_t>(i)) self = ms.size();
      ms.push_back(m);
      ws.push_back(w);
      hs.push_back(d.dot(n));
      A += w * m * m.transpose();
    }
    if (ms.size() < 12 || self == SIZE_MAX) continue;
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
    if (ldlt.info() != Eigen::Success || ldlt.rcond() < 1e-9) continue;
    Eigen::Matrix<double, 6, 1> m0 = Eigen::Matrix<double, 6, 1>::Zero();
    m0(0) = 1;
    const Eigen::Matrix<double, 6, 1> sv = ldlt.solve(m0);
    double fit = 0, a_self = 0, a2 = 0;
    for (size_t k = 0; k < ms.size(); ++k) {
      const double ak = ws[k] * ms[k].dot(sv);
      fit += ak * hs[k];
      a2 += ak * ak;
      if (k == self) a_self = ak;
    }
    const double factor = 1.0 - 2.0 * a_self + a2;
    const double r0 = hs[self] - fit;
    if (factor > 0.05 && std::isfinite(r0)) var[static_cast<size_t>(i)] = static_cast<float>(r0 * r0 / factor);
  }
}

}  // namespace

int64_t denoise_surface_points(MatrixX3f& P, MatrixX3f& N, double radius_mm, std::vector<float>* noise_var_mm2) {
  if (noise_var_mm2) noise_var_mm2->assign(static_cast<size_t>(P.rows()), std::numeric_limits<float>::quiet_NaN());
  if (!(radius_mm > 0) || P.rows() < 10) return 0;
  const detail::NnIndex index(P);
  const MatrixX3f P0 = P;
  const double sigma2 = 0.25 * radius_mm * radius_mm;  // Gaussian weight, sigma = radius / 2
  const bool have_normals = N.rows() == P.rows();
  std::vector<int32_t> nb;
  int64_t moved = 0;
  for (Eigen::Index i = 0; i < P0.rows(); ++i) {
    index.radius(P0.row(i).data(), static_cast<float>(radius_mm), nb);
    if (nb.size() < 10) continue;  // too sparse to fit a quadric: leave the point as measured
    const Eigen::Vector3d p = P0.row(i).cast<double>().transpose();
    // Weighted plane (centroid and smallest principal direction).
    double ws = 0;
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    thread_local std::vector<double> w;
    w.resize(nb.size());
    for (size_t k = 0; k < nb.size(); ++k) {
      const Eigen::Vector3d q = P0.row(nb[k]).cast<double>().transpose();
      w[k] = std::exp(-(q - p).squaredNorm() / (2 * sigma2));
      ws += w[k];
      c += w[k] * q;
    }
    c /= ws;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (size_t k = 0; k < nb.size(); ++k) {
      const Eigen::Vector3d d = P0.row(nb[k]).cast<double>().transpose() - c;
      C += w[k] * d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C);
    Eigen::Vector3d n = es.eigenvectors().col(0);
    if (have_normals && n.dot(N.row(i).cast<double>()) < 0) n = -n;
    const Eigen::Vector3d t1 = es.eigenvectors().col(2), t2 = n.cross(t1);
    // Height field over the plane, h = a0 + a1 u + a2 v + a3 u^2 + a4 uv + a5 v^2, by weighted least squares.
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    for (size_t k = 0; k < nb.size(); ++k) {
      const Eigen::Vector3d d = P0.row(nb[k]).cast<double>().transpose() - c;
      const double u = d.dot(t1), v = d.dot(t2), h = d.dot(n);
      Eigen::Matrix<double, 6, 1> m;
      m << 1, u, v, u * u, u * v, v * v;
      A += w[k] * m * m.transpose();
      b += w[k] * h * m;
    }
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(A);
    Eigen::Matrix<double, 6, 1> a = ldlt.solve(b);
    if (ldlt.info() != Eigen::Success || !a.allFinite() || ldlt.rcond() < 1e-9) a.setZero();  // plane only
    const Eigen::Vector3d d = p - c;
    const double u = d.dot(t1), v = d.dot(t2);
    const double h = a(0) + a(1) * u + a(2) * v + a(3) * u * u + a(4) * u * v + a(5) * v * v;
    const Eigen::Vector3d q = c + u * t1 + v * t2 + h * n;
    Eigen::Vector3d nq = n - (a(1) + 2 * a(3) * u + a(4) * v) * t1 - (a(2) + a(4) * u + 2 * a(5) * v) * t2;
    if (!q.allFinite() || !(nq.squaredNorm() > 0) || (q - p).norm() > radius_mm) continue;
    P.row(i) = q.cast<float>().transpose();
    if (have_normals) N.row(i) = nq.normalized().cast<float>().transpose();
    ++moved;
  }
  if (noise_var_mm2 && have_normals) estimate_point_noise(P0, index, N, radius_mm, *noise_var_mm2);
  return moved;
}

std::vector<uint8_t> mesh_boundary_vertices(const MatrixX3i& F, int64_t num_vertices) {
  std::vector<std::pair<int64_t, int64_t>> edges;
  edges.reserve(static_cast<size_t>(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      int64_t a = F(f, k), b = F(f, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      edges.emplace_back(a, b);
    }
  std::sort(edges.begin(), edges.end());
  std::vector<uint8_t> out(static_cast<size_t>(num_vertices), 0);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j] == edges[i]) ++j;
    if (j - i == 1) {
      const auto [a, b] = edges[i];
      if (a >= 0 && a < num_vertices) out[static_cast<size_t>(a)] = 1;
      if (b >= 0 && b < num_vertices) out[static_cast<size_t>(b)] = 1;
    }
    i = j;
  }
  return out;
}

Expected<RegistrationTarget> make_target(const PointCloud& cloud, const TargetParams& params) {
  const std::vector<int32_t> keep = finite_rows(cloud.P);
  if (keep.size() < 3)
    return Error{"target has " + std::to_string(keep.size()) + " finite points; registration needs at least 3"};
  RegistrationTarget t;
  t.cloud.P = take_rows(cloud.P, keep);

  if (cloud.has_normals()) t.cloud.N = take_rows(cloud.N, keep);
  if (cloud.has_confidence()) {
    t.cloud.confidence.resize(static_cast<Eigen::Index>(keep.size()));
    for (size_t k = 0; k < keep.size(); ++k) t.cloud.confidence(static_cast<Eigen::Index>(k)) = cloud.confidence(keep[k]);
  }
  bool normals_ok = t.cloud.has_normals() && t.cloud.N.allFinite();
  if (normals_ok)
    for (Eigen::Index i = 0; i < t.cloud.N.rows(); ++i)
      if (t.cloud.N.row(i).squaredNorm() < 0.25f) normals_ok = false;
  if (!normals_ok) {
    // A known viewpoint orients towards the scanner; without one, a point set is taken to surround its centroid.
    NormalParams np{.k_neighbours = params.normal_neighbours};
    if (params.viewpoint_mm.allFinite()) {
      np.viewpoint_mm = params.viewpoint_mm;
    } else {
      np.orientation = NormalOrientation::AwayFromCentroid;
    }
    t.cloud.N = estimate_normals(t.cloud.P, np).N;
  }
  else t.cloud.N.rowwise().normalize();
  // The given (or estimated) normals orient the fit, whose normals then replace them.
  if (params.denoise_radius_mm > 0) {
    t.raw_P = t.cloud.P;
    denoise_surface_points(t.cloud.P, t.cloud.N, params.denoise_radius_mm, &t.noise_var_mm2);
  }
  finish(t);
  if (params.detect_boundary)
    t.boundary = cloud_boundary(t.cloud.P, t.cloud.N, *t.index, params.boundary_neighbours, params.boundary_gap_deg);
  return t;
}

Expected<RegistrationTarget> make_target(const Mesh& mesh, const TargetParams& params) {
  if (mesh.num_faces() == 0) return make_target(to_point_cloud(mesh), params);
  if (!mesh.V.allFinite()) {
    TargetParams p = params;
    return make_target(to_point_cloud(mesh), p);  // drop the bad vertices; normals from neighbours
  }
  if (mesh.V.rows() < 3) return Error{"target has " + std::to_string(mesh.V.rows()) + " points; registration needs at least 3"};
  RegistrationTarget t;
  t.cloud.P = mesh.V;
  t.cloud.N = vertex_normals(mesh.V, mesh.F);
  if (params.denoise_radius_mm > 0) {
    // A raw per-frame grid mesh is as noisy as its depth image; the faces' normals orient the fit.
    t.raw_P = t.cloud.P;
    denoise_surface_points(t.cloud.P, t.cloud.N, params.denoise_radius_mm, &t.noise_var_mm2);
  }
  if (mesh.has_scalar()) t.cloud.confidence = mesh.Q;
  t.boundary = mesh_boundary_vertices(mesh.F, mesh.V.rows());
  finish(t);
  return t;
}

Expected<RegistrationTarget> make_target(const OrganizedPointCloud& org, const TargetParams& params) {
  if (org.cloud.size() < 3)
    return Error{"depth target has " + std::to_string(org.cloud.size()) + " valid pixels; registration needs at least 3"};
  RegistrationTarget t;
  t.cloud = org.cloud;
  // A depth image is in camera coordinates: the sensor is at the origin.
  if (!t.cloud.has_normals()) t.cloud.N = estimate_normals(t.cloud.P, {.k_neighbours = params.normal_neighbours}).N;
  double radius = params.denoise_radius_mm;
  if (radius < 0) radius = params.denoise_radius_auto_mm;  // automatic (TargetParams::denoise_radius_auto_mm)
  if (radius > 0) {
    t.raw_P = t.cloud.P;
    denoise_surface_points(t.cloud.P, t.cloud.N, radius, &t.noise_var_mm2);
  }
  t.boundary = org.boundary;
  t.organized = true;
  t.intrinsics = org.intrinsics;
  t.point_at_pixel = org.point_at_pixel;
  finish(t);
  return t;
}

namespace detail {

std::vector<Pair> find_pairs(const RegistrationTarget& target, const MatrixX3d& points, const MatrixX3d& normals,
                             const std::vector<int32_t>& subset, const CorrespondenceParams& params,
                             PairStats* stats, std::vector<int32_t>* hints) {
  std::vector<Pair> pairs;
  const int64_t nq = subset.empty() ? points.rows() : static_cast<int64_t>(subset.size());
  pairs.reserve(static_cast<size_t>(nq));
  const bool have_normals = normals.rows() == points.rows() && params.max_normal_angle_deg < 180.0;
  const double cos_max = std::cos(params.max_normal_angle_deg * M_PI / 180.0);
  const MatrixX3f& TP = target.cloud.P;
  const MatrixX3f& TN = target.cloud.N;
  const bool use_boundary = params.reject_target_boundary && target.boundary.size() == static_cast<size_t>(TP.rows());
  const bool projective = params.search == CorrespondenceSearch::Projective && target.organized;
  const double cap2 = params.max_correspondence_dist_mm > 0 ? params.max_correspondence_dist_mm * params.max_correspondence_dist_mm
                                                            : std::numeric_limits<double>::infinity();
  const CameraIntrinsics& K = target.intrinsics;
  // The tree search stops at the fixed cap, so a point with no target that close costs a few nodes, not a
  // search of the whole tree. Widened by a float rounding so that the exact test below still decides.
  const float search_cap = std::isfinite(cap2) && cap2 < 1e30 ? static_cast<float>(std::sqrt(cap2)) * (1.0f + 1e-6f)
                                                              : std::numeric_limits<float>::infinity();
  if (hints && hints->size() != static_cast<size_t>(points.rows())) hints->assign(static_cast<size_t>(points.rows()), -1);
  int64_t found = 0;
  for (int64_t q = 0; q < nq; ++q) {
    const int32_t i = subset.empty() ? static_cast<int32_t>(q) : subset[static_cast<size_t>(q)];
    const Eigen::Vector3d p = points.row(i).transpose();
    if (!p.allFinite()) continue;
    int32_t j = -1;
    float d2 = 0.0f;
    if (projective) {
      if (p.z() <= 0) continue;
      const int u0 = static_cast<int>(std::lround(K.fx * p.x() / p.z() + K.cx));
      const int v0 = static_cast<int>(std::lround(K.fy * p.y() / p.z() + K.cy));
      const int w = std::max(0, params.projective_window_px);
      double best = std::numeric_limits<double>::infinity();
      for (int v = v0 - w; v <= v0 + w; ++v)
        for (int u = u0 - w; u <= u0 + w; ++u) {
          if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
          const int32_t k = target.point_at_pixel[static_cast<size_t>(v) * K.width + u];
          if (k < 0) continue;
          const double dd = (TP.row(k).cast<double>().transpose() - p).squaredNorm();
          if (dd < best) {
            best = dd;
            j = k;
          }
        }
      d2 = static_cast<float>(best);
    } else if (params.search == CorrespondenceSearch::BruteForce) {
      double best = std::numeric_limits<double>::infinity();
      for (Eigen::Index k = 0; k < TP.rows(); ++k) {
        const double dd = (TP.row(k).cast<double>().transpose() - p).squaredNorm();
        if (dd < best) {
          best = dd;
          j = static_cast<int32_t>(k);
        }
      }
      d2 = static_cast<float>(best);
    } else {
      const float pf[3] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())};
      const int32_t hint = hints ? (*hints)[static_cast<size_t>(i)] : -1;
      j = target.index->nearest_within(pf, search_cap, hint, &d2);
      if (hints) (*hints)[static_cast<size_t>(i)] = j;
    }
    if (j < 0) continue;
    ++found;
    if (d2 > cap2) continue;
    if (use_boundary && target.boundary[static_cast<size_t>(j)]) continue;
    if (have_normals && normals.row(i).dot(TN.row(j).cast<double>()) < cos_max) continue;
    pairs.push_back({i, j, d2});
  }
  double thr = std::isfinite(cap2) ? std::sqrt(cap2) : 0.0;
  if (params.adaptive_rejection_sigma > 0 && pairs.size() >= 8) {
    std::vector<float> d(pairs.size());
    for (size_t k = 0; k < pairs.size(); ++k) d[k] = std::sqrt(pairs[k].dist2);
    auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
    std::nth_element(d.begin(), mid, d.end());
    const double med = *mid;
    for (float& x : d) x = std::abs(x - static_cast<float>(med));
    std::nth_element(d.begin(), mid, d.end());
    const double mad = *mid;
    double a = std::max(params.min_rejection_dist_mm, med + params.adaptive_rejection_sigma * 1.4826 * mad);
    if (thr > 0) a = std::min(a, thr);
    thr = a;
    const float a2 = static_cast<float>(a * a);
    pairs.erase(std::remove_if(pairs.begin(), pairs.end(), [a2](const Pair& pr) { return pr.dist2 > a2; }), pairs.end());
  }
  if (stats) {
    stats->queried = nq;
    stats->found = found;
    stats->threshold_mm = thr;
  }
  return pairs;
}

}  // namespace detail
std::optional<double> subject_far_depth_mm(const DepthFrame& frame, double min_depth_mm, double max_depth_mm,
                                           double gap_mm, double min_subject_share) {
  constexpr double kBinMm = 5.0;
  if (!(gap_mm > 0) || !(max_depth_mm > min_depth_mm) || frame.depth.empty() || !(frame.depth_units_per_metre > 0))
    return std::nullopt;
  // Bins over the readings' own span (a 1e7 mm far limit must not make 2 million bins).
  const double mm_per_unit = 1000.0 / frame.depth_units_per_metre;
  double lo = std::numeric_limits<double>::infinity(), hi = 0;
  for (uint16_t d : frame.depth) {
    const double z = d * mm_per_unit;
    if (d == 0 || z < min_depth_mm || z > max_depth_mm) continue;
    lo = std::min(lo, z);
    hi = std::max(hi, z);
  }
  if (!(hi > lo)) return std::nullopt;
  const auto nbins = static_cast<size_t>((hi - lo) / kBinMm) + 1;  // <= 65536 * mm_per_unit / 5
  std::vector<int64_t> count(nbins, 0);
  int64_t total = 0;
  for (uint16_t d : frame.depth) {
    const double z = d * mm_per_unit;
    if (d == 0 || z < min_depth_mm || z > max_depth_mm) continue;
    ++count[std::min(nbins - 1, static_cast<size_t>((z - lo) / kBinMm))];
    ++total;
  }
  const double empty_below = 2e-4 * double(total);
  const auto gap_bins = static_cast<size_t>(std::ceil(gap_mm / kBinMm));
  // Surfaces in turn from the nearest: a run of occupied bins ends at the first gap; the first whose share
  // of the readings is large enough is the subject (a speck of dust or a stray hair in front is not).
  size_t b = 0;
  while (b < nbins) {
    while (b < nbins && double(count[b]) < empty_below) ++b;
    int64_t in_surface = 0;
    size_t empty_run = 0, end = b;
    for (; end < nbins && empty_run < gap_bins; ++end) {
      if (double(count[end]) < empty_below) {
        ++empty_run;
      } else {
        empty_run = 0;
      }
      in_surface += count[end];
    }
    if (empty_run < gap_bins) return std::nullopt;  // this surface reaches the far limit
    // The background starts where the bins fill again. The near-empty bins before it stay: the subject's
    // grazing rim is thin in depth too, and the few mixed pixels there are what registration rejects anyway.
    size_t background = end;
    while (background < nbins && double(count[background]) < empty_below) ++background;
    // Just short of the bin's near edge: back-projection keeps a reading at its far limit.
    if (double(in_surface) >= min_subject_share * double(total)) return lo + kBinMm * double(background) - 1e-3;
    b = end;
  }
  return std::nullopt;
}

Expected<RegistrationTarget> make_depth_target(const DepthFrame& frame, const BackProjectParams& back_projection,
                                               const TargetParams& params) {
  auto t = make_target(back_project(frame, back_projection), params);
  if (t) t->color = frame.color;
  return t;
}

}  // namespace meshreel
