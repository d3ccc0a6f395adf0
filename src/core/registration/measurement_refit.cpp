// The maximum-likelihood refinement of a rigid pose on a depth sensor's measurements (noise model after
// Nguyen, Izadi and Lovell 2012; Huber 1964 for the kernel; closest point on a triangle after Ericson 2005).
// See measurement_refit.h for what it fixes and the figures.
#include "meshreel/measurement_refit.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "meshreel/kdtree.h"

namespace meshreel {

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Voronoi regions of the corners, then the edges, then the face.
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double den = va + vb + vc;
  if (!(std::abs(den) > 0)) return a;  // a degenerate triangle: its corner will do
  return a + ab * (vb / den) + ac * (vc / den);
}

namespace {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat6 = Eigen::Matrix<double, 6, 6>;

struct Pair {
  Vec6 a;              // d residual / d (omega, t), the motion applied to the measured point in the source frame
  double r = 0;        // signed residual along the triangle's normal (mm)
  double dist = 0;     // distance to the closest point (mm), for the gate
  double sigma = 1;    // the model's sigma along the normal (relative)
  double weight = 1;   // the caller's vertex weight
};

double median_of(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(m), v.end());
  return v[m];
}

}  // namespace

MeasurementRefitResult refine_pose_on_measurements(const RegistrationTarget& target, const Mesh& source,
                                                   const Eigen::Matrix4d& T_target_source,
                                                   const MeasurementRefitParams& params,
                                                   const Eigen::VectorXf* vertex_weight) {
  MeasurementRefitResult out;
  out.T_target_source = T_target_source;
  const Eigen::Index nv = source.V.rows();
  if (nv < 3 || source.F.rows() < 1 || !source.V.allFinite()) {
    out.message = "the source needs 3 or more finite vertices and a triangle";
    return out;
  }
  if (!T_target_source.allFinite()) {
    out.message = "the start pose is not finite";
    return out;
  }
  // A rigid motion only (a scaled or affine start would be inverted wrongly below).
  const Eigen::Matrix3d R0 = T_target_source.topLeftCorner<3, 3>();
  if (!(R0.transpose() * R0).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R0.determinant() < 0) {
    out.message = "the start pose is not a rotation and translation";
    return out;
  }
  if (vertex_weight && vertex_weight->size() != nv) {
    out.message = "vertex weights: " + std::to_string(vertex_weight->size()) + " for " + std::to_string(nv) +
                  " vertices";
    return out;
  }
  const MatrixX3f& Q = target.has_noise_model() ? target.raw_P : target.cloud.P;
  if (Q.rows() < params.min_pairs) {
    out.message = "too few measured points (" + std::to_string(Q.rows()) + ")";
    return out;
  }

  // The one ring of faces around each vertex (CSR), the faces' normals, the source's open border.
  std::vector<int32_t> ring_start(static_cast<size_t>(nv) + 1, 0), ring;
  for (Eigen::Index f = 0; f < source.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t v = source.F(f, k);
      if (v < 0 || v >= nv) {
        out.message = "face " + std::to_string(f) + " names vertex " + std::to_string(v) + " of " + std::to_string(nv);
        return out;
      }
      ++ring_start[static_cast<size_t>(v) + 1];
    }
  for (size_t i = 1; i < ring_start.size(); ++i) ring_start[i] += ring_start[i - 1];
  ring.resize(static_cast<size_t>(ring_start.back()));
  {
    std::vector<int32_t> fill(ring_start.begin(), ring_start.end() - 1);
    for (Eigen::Index f = 0; f < source.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) ring[static_cast<size_t>(fill[static_cast<size_t>(source.F(f, k))]++)] = int32_t(f);
  }
  const MatrixX3d V = source.V.cast<double>();
  MatrixX3d Nf(source.F.rows(), 3);
  for (Eigen::Index f = 0; f < source.F.rows(); ++f) {
    const Eigen::Vector3d n = (V.row(source.F(f, 1)) - V.row(source.F(f, 0)))
                                  .cross(V.row(source.F(f, 2)) - V.row(source.F(f, 0)));
    const double len = n.norm();
    Nf.row(f) = len > 0 ? Eigen::RowVector3d(n.transpose() / len) : Eigen::RowVector3d::Zero();
  }
  const std::vector<uint8_t> border = mesh_boundary_vertices(source.F, nv);
  const Eigen::Vector3d centre = V.colwise().mean().transpose();
  const double radius = std::sqrt((V.rowwise() - centre.transpose()).rowwise().squaredNorm().mean());
  const KdTree tree(source.V);

  std::vector<Pair> pairs;
  pairs.reserve(static_cast<size_t>(Q.rows()));
  std::vector<double> scratch;
  Eigen::Matrix4d T = T_target_source;
  for (int it = 0; it < params.max_iterations; ++it) {
    const Eigen::Matrix3d Rt = T.topLeftCorner<3, 3>().transpose();
    const Eigen::Vector3d ti = -Rt * T.topRightCorner<3, 1>();  // source_from_target
    const Eigen::Vector3d camera = ti;                            // the target frame's origin, in the source's
    pairs.clear();
    for (Eigen::Index i = 0; i < Q.rows(); ++i) {
      const Eigen::Vector3d qt = Q.row(i).cast<double>();
      if (!qt.allFinite()) continue;
      const Eigen::Vector3d q = Rt * qt + ti;
      const Neighbor nb = tree.nearest(q.cast<float>());
      if (nb.index < 0 || border[static_cast<size_t>(nb.index)]) continue;
      const double wv = vertex_weight ? double((*vertex_weight)[nb.index]) : 1.0;
      if (!(wv > 0)) continue;
      double best = std::numeric_limits<double>::infinity();
      Eigen::Vector3d cp = V.row(nb.index).transpose();
      int32_t face = -1;
      for (int32_t k = ring_start[static_cast<size_t>(nb.index)]; k < ring_start[static_cast<size_t>(nb.index) + 1]; ++k) {
        const int32_t f = ring[static_cast<size_t>(k)];
        const Eigen::Vector3d c = closest_point_on_triangle(q, V.row(source.F(f, 0)).transpose(),
                                                            V.row(source.F(f, 1)).transpose(),
                                                            V.row(source.F(f, 2)).transpose());
        const double d2 = (q - c).squaredNorm();
        if (d2 < best && Nf.row(f).squaredNorm() > 0) best = d2, cp = c, face = f;
      }
      if (face < 0 || best > params.max_pair_dist_mm * params.max_pair_dist_mm) continue;
      const Eigen::Vector3d n = Nf.row(face).transpose();
      Pair p;
      p.sigma = 1.0;
      if (target.organized) {
        const double c = std::abs(n.dot((q - camera).normalized()));
        if (c < params.min_incidence_cos) continue;
        const double zm = qt.z() / 1000.0 - 0.4;
        p.sigma = (params.axial_sigma_base_mm + params.axial_sigma_quadratic_mm * zm * zm) * c;
      }
      p.r = (q - cp).dot(n);
      p.dist = std::sqrt(best);
      p.a << q.cross(n), n;
      p.weight = wv;
      pairs.push_back(p);
    }
    // The gate from the distances, then the noise's scale from what passed it.
    scratch.clear();
    for (const Pair& p : pairs) scratch.push_back(p.dist);
    const double med = median_of(scratch);
    for (double& d : scratch) d = std::abs(d - med);
    const double gate = std::max(params.min_gate_mm, med + params.gate_sigma * 1.4826 * median_of(scratch));
    scratch.clear();
    for (const Pair& p : pairs)
      if (p.dist <= gate) scratch.push_back(std::abs(p.r) / p.sigma);
    if (static_cast<int64_t>(scratch.size()) < params.min_pairs) {
      out.message = "too few pairs on the source (" + std::to_string(scratch.size()) + ")";
      out.T_target_source = T_target_source;
      out.converged = false;
      return out;
    }
    const double s = std::max(1e-6, 1.4826 * median_of(scratch));
    Mat6 A = Mat6::Zero();
    Vec6 b = Vec6::Zero();
    double sum_r2 = 0;
    int64_t used = 0;
    for (const Pair& p : pairs) {
      if (p.dist > gate) continue;
      const double k = params.huber_k * s * p.sigma;
      double w = p.weight / (p.sigma * p.sigma);
      if (std::abs(p.r) > k) w *= k / std::abs(p.r);
      A.noalias() += w * p.a * p.a.transpose();
      b.noalias() -= w * p.a * p.r;
      sum_r2 += p.r * p.r;
      ++used;
    }
    // Solved in units where a rotation moves the source's rim as far as a translation moves it, over the
    // directions the measurements determine: a flat or a round part leaves some motions free (sliding along a
    // plane, turning about a sphere's centre), and those keep the start's value rather than the noise's.
    Vec6 unit;
    unit << Eigen::Vector3d::Constant(1.0 / radius), Eigen::Vector3d::Ones();
    const Mat6 As = unit.asDiagonal() * A * unit.asDiagonal();
    const Eigen::SelfAdjointEigenSolver<Mat6> eig(As);
    const Vec6 ev = eig.eigenvalues();
    if (eig.info() != Eigen::Success || !(ev.maxCoeff() > 0) || !ev.allFinite()) {
      out.message = "the measurements do not determine the pose";
      out.T_target_source = T_target_source;
      return out;
    }
    Vec6 inv = Vec6::Zero();
    int free_directions = 0;
    for (int k = 0; k < 6; ++k) {
      if (ev[k] > params.min_eigenvalue_ratio * ev.maxCoeff()) inv[k] = 1.0 / ev[k];
      else ++free_directions;
    }
    const Vec6 xi = unit.asDiagonal() * (eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose()) *
                    (unit.asDiagonal() * b);
    out.free_directions = free_directions;
    out.iterations = it + 1;
    out.pairs = used;
    out.noise_scale = s;
    out.rms_mm = std::sqrt(sum_r2 / double(used));
    const Eigen::Vector3d omega = xi.head<3>();
    Eigen::Matrix4d D = Eigen::Matrix4d::Identity();
    if (omega.norm() > 0) D.topLeftCorner<3, 3>() = Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix();
    D.topRightCorner<3, 1>() = xi.tail<3>();
    // D moves the measured points in the source frame; the source moves by its inverse.
    Eigen::Matrix4d Dinv = Eigen::Matrix4d::Identity();
    Dinv.topLeftCorner<3, 3>() = D.topLeftCorner<3, 3>().transpose();
    Dinv.topRightCorner<3, 1>() = -D.topLeftCorner<3, 3>().transpose() * D.topRightCorner<3, 1>();
    T = T * Dinv;
    if (omega.norm() * radius + xi.tail<3>().norm() < params.tolerance_mm) {
      out.converged = true;
      break;
    }
  }
  out.T_target_source = T;
  const MatrixX3d moved = (V * (T - T_target_source).topLeftCorner<3, 3>().transpose()).rowwise() +
                          (T - T_target_source).topRightCorner<3, 1>().transpose();
  out.moved_mm = std::sqrt(moved.rowwise().squaredNorm().mean());
  char buf[200];
  std::snprintf(buf, sizeof buf, "refined on %lld measured points in %d iterations%s (noise x%.2f, moved %.3f mm%s)",
                static_cast<long long>(out.pairs), out.iterations, out.converged ? "" : ", not settled",
                out.noise_scale, out.moved_mm,
                out.free_directions ? (", " + std::to_string(out.free_directions) + " of 6 motions undetermined, kept").c_str() : "");
  out.message = buf;
  return out;
}

}  // namespace meshreel
