// Scale from one measurement; orientation from three landmarks (a Gram-Schmidt frame) or automatically:
// principal axes of the area-weighted surface, then the mirror-symmetry plane refined by iterating
// "reflect, match nearest, refit" (the mirror ICP of Mitra, Guibas and Pauly, "Partial and approximate
// symmetry detection for 3D geometry", SIGGRAPH 2006, section 5, reduced to one global plane).
#include "meshreel/orient_model.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <vector>

#include "meshreel/kdtree.h"
#include "meshreel/register_pipeline.h"

namespace meshreel {

namespace {

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

std::string fmt3(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", v.x(), v.y(), v.z());
  return buf;
}

// T_out_in for p_out = R (p_in - pivot) + pivot; R's rows are the new axes in input coordinates.
Eigen::Matrix4d rotation_about(const Eigen::Matrix3d& R, const Eigen::Vector3d& pivot) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = pivot - R * pivot;
  return T;
}

Eigen::Vector3d reflect(const Eigen::Vector3d& p, const Eigen::Vector3d& n, const Eigen::Vector3d& c) {
  return p - 2.0 * (p - c).dot(n) * n;
}

struct MirrorPairs {
  std::vector<Eigen::Vector3d> p, q;
  std::vector<double> w, dist;
};

// For every sample, its reflection's nearest surface vertex; the worst `trim` share gets weight 0.
MirrorPairs mirror_pairs(const std::vector<Eigen::Vector3d>& P, const std::vector<double>& W, const KdTree& tree,
                         const Eigen::Vector3d& n, const Eigen::Vector3d& c, double trim) {
  MirrorPairs m;
  m.p = P;
  m.w = W;
  m.q.resize(P.size());
  m.dist.resize(P.size());
  for (size_t i = 0; i < P.size(); ++i) {
    const Eigen::Vector3d r = reflect(P[i], n, c);
    const Neighbor nb = tree.nearest(r.cast<float>());
    m.q[i] = tree.points().row(nb.index).cast<double>().transpose();
    m.dist[i] = (m.q[i] - r).norm();
  }
  if (trim > 0 && P.size() > 10) {
    std::vector<double> sorted = m.dist;
    const size_t k = std::min(sorted.size() - 1, size_t(double(sorted.size()) * (1.0 - trim)));
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(k), sorted.end());
    const double cut = sorted[k];
    for (size_t i = 0; i < P.size(); ++i) {
      if (m.dist[i] > cut) m.w[i] = 0.0;
    }
  }
  return m;
}

double weighted_mean_distance(const MirrorPairs& m) {
  double s = 0, sw = 0;
  for (size_t i = 0; i < m.p.size(); ++i) {
    s += m.w[i] * m.dist[i];
    sw += m.w[i];
  }
  return sw > 0 ? s / sw : 0.0;
}

}  // namespace

Expected<ScaleResult> scale_from_points(const Eigen::Vector3d& a_mm, const Eigen::Vector3d& b_mm,
                                        double true_distance_mm) {
  if (!finite(a_mm) || !finite(b_mm)) return Error{"scale: the points must be finite numbers"};
  if (!(true_distance_mm > 0.0) || !std::isfinite(true_distance_mm)) {
    return Error{"scale: the true distance must be a positive number of mm, got " + std::to_string(true_distance_mm)};
  }
  ScaleResult r;
  r.measured_distance_mm = (a_mm - b_mm).norm();
  // Below a micrometre relative to the points' size, the ratio is noise, not a measurement.
  const double tiny = 1e-9 * std::max({1.0, a_mm.norm(), b_mm.norm()});
  if (r.measured_distance_mm <= tiny) {
    return Error{"scale: the two points coincide at " + fmt3(a_mm) + " mm; pick two distinct points"};
  }
  r.factor = true_distance_mm / r.measured_distance_mm;
  r.T_out_in.topLeftCorner<3, 3>() *= r.factor;
  return r;
}

Expected<OrientResult> orient_from_landmarks(const Eigen::Vector3d& left_eye_mm, const Eigen::Vector3d& right_eye_mm,
                                             const Eigen::Vector3d& chin_mm) {
  if (!finite(left_eye_mm) || !finite(right_eye_mm) || !finite(chin_mm)) {
    return Error{"orient: the points must be finite numbers"};
  }
  const double size = std::max({1e-9, (left_eye_mm - right_eye_mm).norm(), (left_eye_mm - chin_mm).norm()});
  const Eigen::Vector3d across = left_eye_mm - right_eye_mm;
  if (across.norm() <= 1e-9 * size) return Error{"orient: the two eye points coincide"};
  const Eigen::Vector3d x = across.normalized();
  const Eigen::Vector3d mid = 0.5 * (left_eye_mm + right_eye_mm);
  Eigen::Vector3d up = mid - chin_mm;
  up -= up.dot(x) * x;
  // 1e-3 of the size is a chin within 0.06 degrees of the eye line: no usable up direction.
  if (up.norm() <= 1e-3 * size) return Error{"orient: the chin lies on the line through the eyes"};
  const Eigen::Vector3d y = up.normalized();
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = x.cross(y).transpose();
  OrientResult r;
  r.pivot_mm = mid;
  r.T_out_in = rotation_about(R, mid);
  return r;
}

Expected<OrientResult> orient_automatically(const Mesh& mesh, const FaceOrientParams& params) {
  if (mesh.F.rows() < 3) return Error{"orient: automatic orientation needs a surface (at least 3 triangles)"};
  const Eigen::Index nv = mesh.V.rows();
  std::vector<double> w(size_t(nv), 0.0);
  Eigen::Vector3d normal_sum = Eigen::Vector3d::Zero();
  double area = 0.0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const Eigen::Vector3d a = mesh.V.row(mesh.F(f, 0)).cast<double>().transpose();
    const Eigen::Vector3d b = mesh.V.row(mesh.F(f, 1)).cast<double>().transpose();
    const Eigen::Vector3d c = mesh.V.row(mesh.F(f, 2)).cast<double>().transpose();
    const Eigen::Vector3d cr = (b - a).cross(c - a);
    normal_sum += 0.5 * cr;
    const double A = 0.5 * cr.norm();
    area += A;
    for (int k = 0; k < 3; ++k) w[size_t(mesh.F(f, k))] += A / 3.0;
  }
  if (!(area > 0.0)) return Error{"orient: the surface has no area"};

  // Area weights, so that a densely meshed face and a coarse neck count by their size, not their vertices.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < nv; ++i) centroid += w[size_t(i)] * mesh.V.row(i).cast<double>().transpose();
  centroid /= area;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (Eigen::Index i = 0; i < nv; ++i) {
    const Eigen::Vector3d d = mesh.V.row(i).cast<double>().transpose() - centroid;
    cov += w[size_t(i)] * d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov / area);
  const Eigen::Matrix3d axes = eig.eigenvectors();  // columns, ascending variance

  std::vector<Eigen::Vector3d> P;
  std::vector<double> W;
  const Eigen::Index stride = std::max<Eigen::Index>(1, nv / std::max(1, params.max_samples));
  for (Eigen::Index i = 0; i < nv; i += stride) {
    if (w[size_t(i)] <= 0) continue;
    P.push_back(mesh.V.row(i).cast<double>().transpose());
    W.push_back(w[size_t(i)]);
  }
  const KdTree tree(mesh.V);

  OrientResult r;
  Eigen::Vector3d n = axes.col(0), c = centroid;
  double best = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    const double e = weighted_mean_distance(mirror_pairs(P, W, tree, axes.col(k), centroid, params.trim_fraction));
    if (e < best) {
      best = e;
      n = axes.col(k);
    }
  }
  for (int it = 0; it < params.symmetry_iterations; ++it) {
    const MirrorPairs m = mirror_pairs(P, W, tree, n, c, params.trim_fraction);
    Eigen::Matrix3d D = Eigen::Matrix3d::Zero();
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    double sw = 0;
    for (size_t i = 0; i < m.p.size(); ++i) {
      if (m.w[i] <= 0) continue;
      const Eigen::Vector3d d = m.p[i] - m.q[i];
      D += m.w[i] * d * d.transpose();
      mid += m.w[i] * 0.5 * (m.p[i] + m.q[i]);
      sw += m.w[i];
    }
    if (sw <= 0) break;
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> de(D);
    Eigen::Vector3d n_new = de.eigenvectors().col(2);
    if (n_new.dot(n) < 0) n_new = -n_new;
    const Eigen::Vector3d c_new = mid / sw;
    const bool settled = n_new.dot(n) > 1.0 - 1e-10 && std::abs((c_new - c).dot(n_new)) < 1e-6;
    n = n_new.normalized();
    c = c_new;
    r.symmetry_iterations = it + 1;
    if (settled) break;
  }
  const MirrorPairs final_pairs = mirror_pairs(P, W, tree, n, c, params.trim_fraction);
  r.symmetry_error_mm = weighted_mean_distance(final_pairs);
  r.pivot_mm = centroid - (centroid - c).dot(n) * n;

  // Forward: the mean normal within the symmetry plane (an open face scan's normals point out of the face).
  Eigen::Vector3d fwd = normal_sum - normal_sum.dot(n) * n;
  r.forward_confidence = fwd.norm() / area;
  if (r.forward_confidence < 0.05) {
    // A closed surface: the in-plane axis of least spread is front-to-back (a head is taller than deep);
    // its sign cannot be told from the normals.
    Eigen::Vector3d best_axis = axes.col(0);
    double least = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d a = axes.col(k) - axes.col(k).dot(n) * n;
      if (a.norm() < 0.5) continue;  // (nearly) the symmetry normal itself
      const double var = a.normalized().dot(cov * a.normalized());
      if (var < least) {
        least = var;
        best_axis = a;
      }
    }
    fwd = best_axis.normalized();
    // Its sign from the nose: the front's extreme is a tip (little surface within a few per cent of it), the
    // back's a broad skull or a mask's flat back.
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Eigen::Vector3d& p : P) {
      lo = std::min(lo, p.dot(fwd));
      hi = std::max(hi, p.dot(fwd));
    }
    const double band = 0.05 * (hi - lo);
    double near_hi = 0, near_lo = 0;
    for (size_t i = 0; i < P.size(); ++i) {
      const double t = P[i].dot(fwd);
      if (t > hi - band) near_hi += W[i];
      if (t < lo + band) near_lo += W[i];
    }
    if (near_hi > near_lo) fwd = -fwd;
    r.forward_tip_contrast = near_hi + near_lo > 0 ? std::abs(near_hi - near_lo) / (near_hi + near_lo) : 0.0;
  }
  const Eigen::Vector3d z = fwd.normalized();
  Eigen::Vector3d y = z.cross(n).normalized();  // in the plane, orthogonal to forward; sign decided next
  // Up: around the nose (the most forward point near the plane), the half-width |(p - pivot) . n| grows with
  // height: temples and cheekbones above the chin, the head above the neck. Only the face counts, so
  // shoulders below a bust do not outweigh it.
  const double extent = double(bounding_box(mesh.V).largest_extent());
  Eigen::Vector3d nose = r.pivot_mm;
  double most = -std::numeric_limits<double>::infinity();
  for (const Eigen::Vector3d& p : P) {
    if (std::abs((p - r.pivot_mm).dot(n)) < 0.05 * extent && p.dot(z) > most) {
      most = p.dot(z);
      nose = p;
    }
  }
  const double face_radius = params.face_radius_fraction * extent;
  double sxy = 0, sxx = 0, syy = 0, sx = 0, sy = 0, sw = 0;
  for (size_t i = 0; i < P.size(); ++i) {
    if ((P[i] - nose).norm() > face_radius) continue;
    const double hx = std::abs((P[i] - r.pivot_mm).dot(n)), hy = (P[i] - r.pivot_mm).dot(y);
    sx += W[i] * hx;
    sy += W[i] * hy;
    sxy += W[i] * hx * hy;
    sxx += W[i] * hx * hx;
    syy += W[i] * hy * hy;
    sw += W[i];
  }
  if (sw <= 0) sw = 1;
  const double cxy = sxy / sw - (sx / sw) * (sy / sw);
  const double vx = sxx / sw - (sx / sw) * (sx / sw), vy = syy / sw - (sy / sw) * (sy / sw);
  const double corr = vx > 0 && vy > 0 ? cxy / std::sqrt(vx * vy) : 0.0;
  r.up_confidence = std::abs(corr);
  if (corr < 0) y = -y;
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  r.T_out_in = rotation_about(R, r.pivot_mm);
  return r;
}

void transform_mesh(Mesh& mesh, const Eigen::Matrix4d& T) {
  mesh.V = transform_points(mesh.V, T);
  if (mesh.has_normals()) {
    const Eigen::Matrix3f A = T.topLeftCorner<3, 3>().inverse().transpose().cast<float>();
    for (Eigen::Index i = 0; i < mesh.N.rows(); ++i) {
      const Eigen::Vector3f q = A * mesh.N.row(i).transpose();
      const float len = q.norm();
      mesh.N.row(i) = len > 0 ? Eigen::RowVector3f(q.transpose() / len) : Eigen::RowVector3f(0, 0, 1);
    }
  }
  // A mirroring transform would turn every triangle inside out; keep them facing outwards.
  if (T.topLeftCorner<3, 3>().determinant() < 0) {
    mesh.F.col(1).swap(mesh.F.col(2));
    if (mesh.FUV.rows() == mesh.F.rows()) mesh.FUV.col(1).swap(mesh.FUV.col(2));
  }
}

}  // namespace meshreel
