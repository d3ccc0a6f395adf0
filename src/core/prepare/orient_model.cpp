// Scale from one measurement; orientation from three landmarks (a Gram-Schmidt frame) or automatically, from
// the face's mirror symmetry and its profile:
// - The mirror plane by "reflect, match nearest, refit", the mirror ICP of Mitra, Guibas and Pauly, "Partial
//   and approximate symmetry detection for 3D geometry", SIGGRAPH 2006, section 5, reduced to one global
//   plane; each refit takes the reflection nearest to the best improper isometry between the pairs (Kabsch,
//   "A solution for the best rotation to relate two sets of vectors", Acta Cryst. A32, 1976, with the
//   determinant -1 instead of +1).
// - On the plane's section of the surface, the soft-tissue profile landmarks of cephalometry: the nasion, and
//   the chin where Ricketts' E-line from the nose tip touches it (R. M. Ricketts, "Esthetics, environment,
//   and the law of lip relation", Am. J. Orthod. 54, 1968). The line from that chin to the nasion is taken
//   as vertical: the soft-tissue facial angle, between the Frankfurt plane and N'-Pog', is about 90 degrees
//   (R. A. Holdaway, "A soft-tissue cephalometric analysis and its use in orthodontic treatment planning",
//   Am. J. Orthod. 84, 1983). Measured on the two real heads in the tests, it is within 1.7 degrees of their
//   frames, where the whole surface's axes and mean normal (a bust's chest, a cut neck) were 18 and 63 off.
#include "meshreel/orient_model.h"

#include "meshreel/clean_mesh.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <unordered_map>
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

struct MirrorPlane {
  Eigen::Vector3d n, c;
  double error = 0.0;
  int iterations = 0;
};

// Mirror ICP from the plane (n, c): pair each sample with the nearest point to its reflection, fit the
// improper isometry that maps the samples onto their pairs best (Kabsch with determinant -1), and take the
// reflection nearest to it: its normal is the isometry's axis with eigenvalue -1, and the plane bisects the
// two centroids. (Fitting the plane to the pairs' differences instead lets it slide along the surface.)
MirrorPlane refine_mirror_plane(const std::vector<Eigen::Vector3d>& P, const std::vector<double>& W,
                                const KdTree& tree, Eigen::Vector3d n, Eigen::Vector3d c,
                                const FaceOrientParams& params) {
  MirrorPlane out;
  for (int it = 0; it < params.symmetry_iterations; ++it) {
    const MirrorPairs m = mirror_pairs(P, W, tree, n, c, params.trim_fraction);
    Eigen::Vector3d pm = Eigen::Vector3d::Zero(), qm = Eigen::Vector3d::Zero();
    double sw = 0;
    for (size_t i = 0; i < m.p.size(); ++i) {
      pm += m.w[i] * m.p[i];
      qm += m.w[i] * m.q[i];
      sw += m.w[i];
    }
    if (sw <= 0) break;
    pm /= sw;
    qm /= sw;
    Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
    for (size_t i = 0; i < m.p.size(); ++i) H += m.w[i] * (m.p[i] - pm) * (m.q[i] - qm).transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const double flip = (svd.matrixV() * svd.matrixU().transpose()).determinant() > 0 ? -1.0 : 1.0;
    const Eigen::Matrix3d A =
        svd.matrixV() * Eigen::Vector3d(1, 1, flip).asDiagonal() * svd.matrixU().transpose();
    const Eigen::JacobiSVD<Eigen::Matrix3d> axis(A + Eigen::Matrix3d::Identity(), Eigen::ComputeFullV);
    Eigen::Vector3d n_new = axis.matrixV().col(2);
    if (n_new.dot(n) < 0) n_new = -n_new;
    const Eigen::Vector3d c_new = 0.5 * (pm + qm);
    const bool settled = n_new.dot(n) > 1.0 - 1e-10 && std::abs((c_new - c).dot(n_new)) < 1e-6;
    n = n_new.normalized();
    c = c_new;
    out.iterations = it + 1;
    if (settled) break;
  }
  out.n = n;
  out.c = c;
  out.error = weighted_mean_distance(mirror_pairs(P, W, tree, n, c, params.trim_fraction));
  return out;
}

// A pattern search on the mirror error itself (two tilts of the normal and the plane's offset, halving the
// steps from 8 degrees to 1), which ICP's slow sliding cannot match from a start 10 degrees off.
MirrorPlane search_mirror_plane(const std::vector<Eigen::Vector3d>& P, const std::vector<double>& W,
                                const KdTree& tree, Eigen::Vector3d n, Eigen::Vector3d c, double extent,
                                const FaceOrientParams& params) {
  auto error = [&](const Eigen::Vector3d& nn, const Eigen::Vector3d& cc) {
    return weighted_mean_distance(mirror_pairs(P, W, tree, nn, cc, params.trim_fraction));
  };
  double e = error(n, c), step = 8.0 * M_PI / 180.0, shift = 0.02 * extent;
  while (step > 0.9 * M_PI / 180.0) {
    bool moved = false;
    const Eigen::Vector3d t1 = n.unitOrthogonal(), t2 = n.cross(t1);
    const Eigen::Vector3d tries[6][2] = {{(n + std::tan(step) * t1).normalized(), c},
                                         {(n - std::tan(step) * t1).normalized(), c},
                                         {(n + std::tan(step) * t2).normalized(), c},
                                         {(n - std::tan(step) * t2).normalized(), c},
                                         {n, c + shift * n},
                                         {n, c - shift * n}};
    for (const auto& t : tries) {
      const double et = error(t[0], t[1]);
      if (et < e) {
        e = et;
        n = t[0];
        c = t[1];
        moved = true;
      }
    }
    if (!moved) {
      step *= 0.5;
      shift *= 0.5;
    }
  }
  return {n, c, e, 0};
}

// Candidate mirror normals: the principal axes, and directions spread over the sphere for a surface whose
// spreads are too alike for its axes to mean anything (a bust cut below the shoulders is about as wide as it
// is deep, and its axes mix the two). Each is scored on a small subsample, the pattern search run from the
// best two (15 degrees apart at least) on a larger one, and the winner refined by mirror ICP on all samples.
MirrorPlane find_mirror_plane(const std::vector<Eigen::Vector3d>& P, const std::vector<double>& W,
                              const KdTree& tree, const Eigen::Matrix3d& axes,
                              const Eigen::Vector3d& centroid, double extent,
                              const FaceOrientParams& params) {
  std::vector<Eigen::Vector3d> candidates = {axes.col(0), axes.col(1), axes.col(2)};
  constexpr int kSphere = 64;
  for (int k = 0; k < kSphere; ++k) {  // a Fibonacci hemisphere: one of each antipodal pair is enough
    const double zc = 1.0 - (k + 0.5) / kSphere, rho = std::sqrt(1.0 - zc * zc), phi = k * 2.399963229728653;
    candidates.emplace_back(rho * std::cos(phi), rho * std::sin(phi), zc);
  }
  auto subsample = [&](size_t count, std::vector<Eigen::Vector3d>& Ps, std::vector<double>& Ws) {
    const size_t step = std::max<size_t>(1, P.size() / count);
    for (size_t i = 0; i < P.size(); i += step) {
      Ps.push_back(P[i]);
      Ws.push_back(W[i]);
    }
  };
  std::vector<Eigen::Vector3d> Pc, Ps;
  std::vector<double> Wc, Ws;
  subsample(500, Pc, Wc);
  subsample(800, Ps, Ws);
  std::vector<std::pair<double, size_t>> coarse;
  for (size_t k = 0; k < candidates.size(); ++k) {
    coarse.emplace_back(
        weighted_mean_distance(mirror_pairs(Pc, Wc, tree, candidates[k], centroid, params.trim_fraction)), k);
  }
  std::sort(coarse.begin(), coarse.end());
  MirrorPlane best{axes.col(0), centroid, std::numeric_limits<double>::infinity(), 0};
  std::vector<Eigen::Vector3d> tried;
  for (const auto& [error, k] : coarse) {
    if (tried.size() == 2) break;
    bool seen = false;
    for (const Eigen::Vector3d& t : tried) {
      seen = seen || std::abs(t.dot(candidates[k])) > std::cos(15.0 * M_PI / 180.0);
    }
    if (seen) continue;
    tried.push_back(candidates[k]);
    const MirrorPlane m = search_mirror_plane(Ps, Ws, tree, candidates[k], centroid, extent, params);
    if (m.error < best.error) best = m;
  }
  return refine_mirror_plane(P, W, tree, best.n, best.c, params);
}

// ---- The nose tip: the most protruding point of the surface on the symmetry plane ----

struct NoseTip {
  bool found = false;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // the tip
  Eigen::Vector3d u = Eigen::Vector3d::Zero();  // the in-plane direction it stands out most along (~forward)
  double score = 0.0;                           // its protrusion / radius, averaged over the radii
  double contrast = 0.0;                        // 1 - (the best score of any other feature) / score
};

// For each in-plane direction u, the extreme point s of the surface along u, if it lies on the plane; its
// protrusion is how far s stands out along u from everything more than a radius away from it. The nose
// tip stands out in all directions around it; a bust's base corner or a cut neck's rim is an edge, so the
// surface along the edge stays level with it; the crown and the chin are broad. Several radii (shares of
// the size) so that neither a small nose nor a large head decides alone.
NoseTip find_nose_tip(const std::vector<Eigen::Vector3d>& P, const Eigen::Vector3d& n,
                      const Eigen::Vector3d& c, double extent, const FaceOrientParams& params) {
  NoseTip tip;
  if (P.empty() || !(extent > 0)) return tip;
  const Eigen::Vector3d e1 = n.unitOrthogonal(), e2 = n.cross(e1);
  constexpr int kDirections = 180;
  const double radius[3] = {params.nose_radius_fraction * extent * (2.0 / 3.0),
                            params.nose_radius_fraction * extent,
                            params.nose_radius_fraction * extent * (4.0 / 3.0)};
  const double band = params.plane_band_fraction * extent;
  std::vector<double> score(kDirections, -1.0);
  std::vector<size_t> support(kDirections, 0);
  for (int k = 0; k < kDirections; ++k) {
    const double a = 2.0 * M_PI * k / kDirections;
    const Eigen::Vector3d u = std::cos(a) * e1 + std::sin(a) * e2;
    size_t s = 0;
    for (size_t i = 1; i < P.size(); ++i) {
      if (P[i].dot(u) > P[s].dot(u)) s = i;
    }
    support[size_t(k)] = s;
    if (std::abs((P[s] - c).dot(n)) > band) continue;
    double rest[3] = {-std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity(),
                      -std::numeric_limits<double>::infinity()};
    for (const Eigen::Vector3d& q : P) {
      const double d2 = (q - P[s]).squaredNorm(), v = q.dot(u);
      for (int j = 0; j < 3; ++j) {
        if (d2 > radius[j] * radius[j]) rest[j] = std::max(rest[j], v);
      }
    }
    double sum = 0;
    for (int j = 0; j < 3; ++j) sum += std::isfinite(rest[j]) ? (P[s].dot(u) - rest[j]) / radius[j] : 0.0;
    score[size_t(k)] = sum / 3.0;
  }
  const int best = int(std::max_element(score.begin(), score.end()) - score.begin());
  if (!(score[size_t(best)] > 0)) return tip;
  tip.found = true;
  tip.p = P[support[size_t(best)]];
  const double a = 2.0 * M_PI * best / kDirections;
  tip.u = std::cos(a) * e1 + std::sin(a) * e2;
  tip.score = score[size_t(best)];
  double other = 0;
  for (int k = 0; k < kDirections; ++k) {
    if ((P[support[size_t(k)]] - tip.p).norm() > radius[2]) other = std::max(other, score[size_t(k)]);
  }
  tip.contrast = std::clamp(1.0 - other / tip.score, 0.0, 1.0);
  return tip;
}

// ---- The profile: the surface cut by the symmetry plane ----

struct Polyline {
  std::vector<Eigen::Vector3d> p;
  bool closed = false;
};

// The plane's section of the surface as chained polylines, one point per cut edge. Vertices are matched by
// position, so a glTF's split seams (one vertex per UV) do not break a chain.
std::vector<Polyline> plane_section(const Mesh& mesh, const Eigen::Vector3d& n, const Eigen::Vector3d& c) {
  const Eigen::Index nv = mesh.V.rows();
  std::vector<int32_t> order(static_cast<size_t>(nv));
  for (Eigen::Index i = 0; i < nv; ++i) order[size_t(i)] = int32_t(i);
  auto less = [&](int32_t a, int32_t b) {
    for (int k = 0; k < 3; ++k) {
      if (mesh.V(a, k) != mesh.V(b, k)) return mesh.V(a, k) < mesh.V(b, k);
    }
    return false;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int32_t> canon(static_cast<size_t>(nv));
  for (size_t k = 0; k < order.size(); ++k) {
    canon[size_t(order[k])] = k > 0 && !less(order[k - 1], order[k]) ? canon[size_t(order[k - 1])] : order[k];
  }
  std::vector<double> d(static_cast<size_t>(nv));
  for (Eigen::Index i = 0; i < nv; ++i) d[size_t(i)] = (mesh.V.row(i).cast<double>().transpose() - c).dot(n);

  std::unordered_map<uint64_t, int32_t> node_of_edge;
  std::vector<Eigen::Vector3d> pos;
  // Each section segment (one per cut face) joins two nodes; adj holds, per node, its segments' numbers.
  std::vector<std::array<int32_t, 2>> seg;
  std::vector<std::vector<int32_t>> adj;
  auto node = [&](int32_t a, int32_t b) {
    a = canon[size_t(a)];
    b = canon[size_t(b)];
    if (a > b) std::swap(a, b);
    const uint64_t key = (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
    auto [it, inserted] = node_of_edge.emplace(key, int32_t(pos.size()));
    if (inserted) {
      const Eigen::Vector3d pa = mesh.V.row(a).cast<double>().transpose(),
                            pb = mesh.V.row(b).cast<double>().transpose();
      pos.push_back(pa + (d[size_t(a)] / (d[size_t(a)] - d[size_t(b)])) * (pb - pa));
      adj.emplace_back();
    }
    return it->second;
  };
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    int32_t cut[2];
    int count = 0;
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.F(f, k), b = mesh.F(f, (k + 1) % 3);
      if ((d[size_t(canon[size_t(a)])] < 0) != (d[size_t(canon[size_t(b)])] < 0) && count < 2)
        cut[count++] = node(a, b);
    }
    if (count == 2 && cut[0] != cut[1]) {
      adj[size_t(cut[0])].push_back(int32_t(seg.size()));
      adj[size_t(cut[1])].push_back(int32_t(seg.size()));
      seg.push_back({cut[0], cut[1]});
    }
  }
  // The chains follow segments, not nodes: a node on a non-manifold edge (a pinch that decimation leaves,
  // where 4 faces share an edge) has 4 segments, and the section passes through it twice. Each walk goes on
  // along the segment that turns least; a walk that stopped at such a node instead cut the profile there (a
  // 30k-vertex decimation of the bench's head lost its nasion so, and was turned upside down).
  std::vector<char> used(seg.size(), 0);
  std::vector<int32_t> unused_count(pos.size());
  for (size_t i = 0; i < pos.size(); ++i) unused_count[i] = int32_t(adj[i].size());
  std::vector<Polyline> out;
  auto walk = [&](int32_t start) {
    Polyline pl;
    int32_t cur = start;
    pl.p.push_back(pos[size_t(start)]);
    for (;;) {
      int32_t best = -1;
      double straightest = -std::numeric_limits<double>::infinity();
      const Eigen::Vector3d in =
          pl.p.size() >= 2 ? Eigen::Vector3d(pl.p.back() - pl.p[pl.p.size() - 2]) : Eigen::Vector3d::Zero();
      for (int32_t e : adj[size_t(cur)]) {
        if (used[size_t(e)]) continue;
        const int32_t q = seg[size_t(e)][0] == cur ? seg[size_t(e)][1] : seg[size_t(e)][0];
        const Eigen::Vector3d step = pos[size_t(q)] - pos[size_t(cur)];
        const double norms = in.norm() * step.norm();
        const double straight = norms > 0 ? in.dot(step) / norms : -1.0;
        if (best < 0 || straight > straightest) {
          straightest = straight;
          best = e;
        }
      }
      if (best < 0) break;
      used[size_t(best)] = 1;
      const int32_t next = seg[size_t(best)][0] == cur ? seg[size_t(best)][1] : seg[size_t(best)][0];
      --unused_count[size_t(cur)];
      --unused_count[size_t(next)];
      cur = next;
      if (cur == start && pl.p.size() > 2) {
        pl.closed = true;
        break;
      }
      pl.p.push_back(pos[size_t(cur)]);
    }
    if (pl.p.size() > 1 || pl.closed) out.push_back(std::move(pl));
  };
  // Open chains from their ends (nodes with an odd number of segments) first, so that each comes out whole;
  // what is left are loops.
  for (size_t i = 0; i < pos.size(); ++i) {
    while (unused_count[i] > 0 && unused_count[i] % 2 == 1) walk(int32_t(i));
  }
  for (size_t i = 0; i < pos.size(); ++i) {
    while (unused_count[i] > 0) walk(int32_t(i));
  }
  return out;
}

// Gaussian smoothing along the polyline's arc length (sigma in mm), so that a scan's noise makes no dips of
// its own in the profile; it shrinks the nose tip's rounding a little, not the lines between landmarks.
void smooth_along(Polyline& pl, double sigma) {
  const size_t n = pl.p.size();
  if (n < 3 || !(sigma > 0)) return;
  std::vector<double> s(n, 0.0);  // arc length at each point
  for (size_t i = 1; i < n; ++i) s[i] = s[i - 1] + (pl.p[i] - pl.p[i - 1]).norm();
  const double length = s[n - 1] + (pl.closed ? (pl.p[0] - pl.p[n - 1]).norm() : 0.0);
  std::vector<Eigen::Vector3d> out(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double wsum = 0;
    for (int dir : {1, -1}) {
      for (size_t k = (dir > 0 ? 0 : 1); k < n; ++k) {
        const int64_t j = int64_t(i) + dir * int64_t(k);
        if (!pl.closed && (j < 0 || j >= int64_t(n))) break;
        const size_t jj = size_t((j % int64_t(n) + int64_t(n)) % int64_t(n));
        double ds = std::abs(s[jj] - s[i]);
        if (pl.closed) ds = std::min(ds, length - ds);
        if (ds > 3 * sigma || (pl.closed && k > n / 2)) break;
        const double w = std::exp(-0.5 * ds * ds / (sigma * sigma));
        sum += w * pl.p[jj];
        wsum += w;
      }
    }
    out[i] = sum / wsum;
  }
  pl.p = std::move(out);
}

// Moves each section point onto the plane fitted to the surface within `radius` of it (area-weighted, so
// the same for any triangle density: a moving-least-squares projection), then back into the symmetry plane.
// Scanner noise is per vertex and across the plane as much as along it, which smoothing along the profile
// alone does not average out where the profile has a point per edge or two.
void denoise_section(std::vector<Polyline>& chains, const Mesh& mesh, const KdTree& tree, const std::vector<double>& w,
                     const Eigen::Vector3d& n, const Eigen::Vector3d& c, double radius) {
  if (!(radius > 0)) return;
  std::vector<Neighbor> near;
  for (Polyline& pl : chains) {
    for (Eigen::Vector3d& p : pl.p) {
      tree.radius(p.cast<float>(), float(radius), near, false);
      if (near.size() < 6) continue;
      Eigen::Vector3d mean = Eigen::Vector3d::Zero();
      double sw = 0;
      for (const Neighbor& nb : near) {
        const double wi = w[size_t(nb.index)];
        mean += wi * mesh.V.row(nb.index).cast<double>().transpose();
        sw += wi;
      }
      if (!(sw > 0)) continue;
      mean /= sw;
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      for (const Neighbor& nb : near) {
        const Eigen::Vector3d d = mesh.V.row(nb.index).cast<double>().transpose() - mean;
        cov += w[size_t(nb.index)] * d * d.transpose();
      }
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
      eig.computeDirect(cov / sw);
      const Eigen::Vector3d normal = eig.eigenvectors().col(0);
      Eigen::Vector3d q = p - (p - mean).dot(normal) * normal;
      q -= (q - c).dot(n) * n;
      p = q;
    }
  }
}

// ---- Landmarks on the profile: the nasion above the nose and the chin below it ----

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Indices of the convex hull's corners, counter-clockwise (Andrew's monotone chain).
std::vector<int32_t> convex_hull(const std::vector<Eigen::Vector2d>& Q) {
  std::vector<int32_t> idx(Q.size());
  for (size_t i = 0; i < Q.size(); ++i) idx[i] = int32_t(i);
  std::sort(idx.begin(), idx.end(), [&](int32_t a, int32_t b) {
    return Q[size_t(a)].x() < Q[size_t(b)].x() ||
           (Q[size_t(a)].x() == Q[size_t(b)].x() && Q[size_t(a)].y() < Q[size_t(b)].y());
  });
  if (idx.size() < 3) return idx;
  std::vector<int32_t> H(2 * idx.size());
  size_t k = 0;
  auto turn = [&](int32_t o, int32_t a, int32_t b) {
    return cross2(Q[size_t(a)] - Q[size_t(o)], Q[size_t(b)] - Q[size_t(o)]);
  };
  for (int32_t i : idx) {
    while (k >= 2 && turn(H[k - 2], H[k - 1], i) <= 0) --k;
    H[k++] = i;
  }
  for (size_t j = idx.size() - 1, lower = k + 1; j-- > 0;) {
    const int32_t i = idx[j];
    while (k >= lower && turn(H[k - 2], H[k - 1], i) <= 0) --k;
    H[k++] = i;
  }
  H.resize(k - 1);
  return H;
}

// A pocket: the stretch of the profile between two neighbouring hull corners a and b, which the hull's edge
// bridges (the nasion under the line from the nose tip to the forehead, the mouth under the one to the chin).
struct Pocket {
  bool found = false;
  int32_t a = -1, b = -1;        // the hull corners, a on the nose tip's side
  std::vector<int32_t> between;  // the profile's points from a to b, in order
  int32_t deepest = -1;          // the one farthest from the edge
  double depth = 0.0;
};

// The profile's points from hull corner a to its neighbour b, or none where the edge spans an open chain's
// gap (another corner lies on the way).
std::vector<int32_t> points_between(int32_t a, int32_t b, size_t count, bool closed,
                                    const std::vector<char>& corner) {
  std::vector<int32_t> out;
  for (int dir : {1, -1}) {
    if (!closed && (b - a) * dir < 0) continue;
    out.clear();
    for (int64_t i = a;; i += dir) {
      if (closed) i = (i + int64_t(count)) % int64_t(count);
      if (i < 0 || i >= int64_t(count)) break;
      out.push_back(int32_t(i));
      if (i == b) return out;
      if (i != a && corner[size_t(i)]) break;
    }
  }
  return {};
}

// Walks the hull from the tip's corner in direction dir to the first edge that bridges a pocket deeper than
// eps: the tip's own rounding lies on the hull, so the edges before it bridge nothing.
Pocket first_pocket(const std::vector<Eigen::Vector2d>& Q, const std::vector<int32_t>& H, size_t tip_corner,
                    int dir, bool closed, double eps) {
  std::vector<char> corner(Q.size(), 0);
  for (int32_t h : H) corner[size_t(h)] = 1;
  size_t k = tip_corner;
  for (size_t step = 0; step < H.size(); ++step) {
    const size_t k2 = (k + H.size() + size_t(dir)) % H.size();
    Pocket p;
    p.a = H[k];
    p.b = H[k2];
    p.between = points_between(p.a, p.b, Q.size(), closed, corner);
    const Eigen::Vector2d e = (Q[size_t(p.b)] - Q[size_t(p.a)]).normalized();
    for (int32_t i : p.between) {
      const double dd = std::abs(cross2(e, Q[size_t(i)] - Q[size_t(p.a)]));
      if (dd > p.depth) {
        p.depth = dd;
        p.deepest = i;
      }
    }
    if (p.depth > eps) {
      p.found = true;
      return p;
    }
    k = k2;
  }
  return {};
}

// The first dip of the profile in a pocket, walking away from the nose tip: the first point whose depth under
// the hull edge is not exceeded before the profile comes back out to within (1 - kRise) of it. Above the tip
// that is the nasion, at the top of the nasal bridge, 40-50 mm from the tip; below it the subnasale, where
// the columella meets the upper lip, 15-25 mm from it (on the two real heads the lip comes back out by 40-50%
// of the subnasale's depth; any kRise from 0.1 to 0.45 picks the same sides). The side whose first dip is
// farther is up.
double first_dip_distance(const std::vector<Eigen::Vector2d>& Q, const Pocket& p, double floor) {
  constexpr double kRise = 0.25;
  const Eigen::Vector2d A = Q[size_t(p.a)], e = (Q[size_t(p.b)] - A).normalized();
  double most = 0.0;
  int32_t at = p.deepest;
  for (int32_t i : p.between) {
    const double depth = std::abs(cross2(e, Q[size_t(i)] - A));
    if (depth > most) {
      most = depth;
      at = i;
    } else if (most > floor && depth < (1.0 - kRise) * most) {
      break;
    }
  }
  return Q[size_t(at)].norm();
}

struct ProfileLandmarks {
  bool found = false;
  Eigen::Vector3d nasion = Eigen::Vector3d::Zero(), chin = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();  // the profile's most forward point
  double up_contrast = 0.0;  // 1 - (distance to the subnasale) / (distance to the nasion), from the tip
};

// The nasion and the chin on the profile through the nose tip (u forward, v across it in the plane). The
// first pockets of the profile's convex hull on either side of the tip: one under the line from the tip to
// the forehead, with the nasion at its deepest; the other under the line to the chin. Up is the side whose
// first dip is farther from the tip (the nasion, not the subnasale). The chin is where Ricketts' E-line, from
// the tip, touches it.
ProfileLandmarks face_profile(const std::vector<Polyline>& chains, const Polyline& chain,
                              const Eigen::Vector3d& tip_sample, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                              double extent, const FaceOrientParams& params) {
  ProfileLandmarks out;
  std::vector<Eigen::Vector2d> Q(chain.p.size());
  for (size_t i = 0; i < Q.size(); ++i) {
    Q[i] = Eigen::Vector2d((chain.p[i] - tip_sample).dot(u), (chain.p[i] - tip_sample).dot(v));
  }
  const double eps = params.pocket_fraction * extent;
  const std::vector<int32_t> H = convex_hull(Q);
  if (H.size() < 4) return out;
  size_t t = 0;  // the tip's corner: the hull's most forward one
  for (size_t k = 1; k < H.size(); ++k) {
    if (Q[size_t(H[k])].x() > Q[size_t(H[t])].x()) t = k;
  }
  // The tip from here on is that corner of the denoised profile, not the sample that stood out most (on a
  // noisy scan, that is the noise's largest outlier near the tip, 3-4 mm from it at 0.8 mm of noise).
  const Eigen::Vector2d o = Q[size_t(H[t])];
  for (Eigen::Vector2d& q : Q) q -= o;
  const Eigen::Vector3d tip = tip_sample + o.x() * u + o.y() * v;
  out.tip = tip;
  const Pocket side[2] = {first_pocket(Q, H, t, 1, chain.closed, eps),
                          first_pocket(Q, H, t, -1, chain.closed, eps)};
  if (!side[0].found || !side[1].found) return out;
  const double floor = params.dip_fraction * extent;
  const double dip[2] = {first_dip_distance(Q, side[0], floor), first_dip_distance(Q, side[1], floor)};
  const int up = dip[0] > dip[1] ? 0 : 1;
  out.up_contrast = dip[up] > 0 ? 1.0 - dip[1 - up] / dip[up] : 0.0;
  const Eigen::Vector2d nasion = Q[size_t(side[up].deepest)];
  const double nose_length = nasion.norm();
  if (!(nose_length > eps)) return out;

  // The chin: the point below the tip that the line from the tip touches first, turning it forwards from
  // straight down (away from the nasion). Nearer than a quarter of the nose length is the tip's own rounding;
  // beyond chin_reach nose lengths, or further behind the tip than the nasion, a bust's chest or the inside
  // of a modelled mouth could stand in for the chin. Every piece of the section counts: where a modelled
  // mouth is cut open, the chin is on another piece than the nose.
  const double down = nasion.y() > 0 ? -1.0 : 1.0;
  double steepest = -std::numeric_limits<double>::infinity();
  bool found_chin = false;
  Eigen::Vector2d chin;
  for (const Polyline& pl : chains) {
    for (const Eigen::Vector3d& p : pl.p) {
      const Eigen::Vector2d q((p - tip).dot(u), (p - tip).dot(v));
      const double along = down * q.y(), dist = q.norm();
      if (along <= 0 || dist < 0.25 * nose_length || dist > params.chin_reach * nose_length ||
          q.x() < -nose_length) {
        continue;
      }
      const double angle = std::atan2(q.x(), along);
      if (angle > steepest) {
        steepest = angle;
        chin = q;
        found_chin = true;
      }
    }
  }
  if (!found_chin) return out;
  out.nasion = tip + nasion.x() * u + nasion.y() * v;
  out.chin = tip + chin.x() * u + chin.y() * v;
  out.found = true;
  return out;
}

// ---- The earlier whole-surface estimate, for a surface without a recognisable profile ----

// Forward: the mean normal within the symmetry plane (an open face scan's normals point out of the face), or
// for a closed surface the in-plane axis of least spread, its sign towards the sharper end. Up: the in-plane
// direction in which the surface around the most forward point widens. Both are easily misled by a neck or
// shoulders (a bust's chest tilts the axis of least spread by 15 degrees); used only when no nose tip,
// nasion and chin were found.
void forward_up_from_whole_surface(const std::vector<Eigen::Vector3d>& P, const std::vector<double>& W,
                                   const Eigen::Matrix3d& cov, const Eigen::Matrix3d& axes,
                                   const Eigen::Vector3d& n, const Eigen::Vector3d& normal_sum, double area,
                                   OrientResult& r, Eigen::Vector3d& y_out, Eigen::Vector3d& z_out,
                                   double extent, const FaceOrientParams& params) {
  Eigen::Vector3d fwd = normal_sum - normal_sum.dot(n) * n;
  r.forward_confidence = fwd.norm() / area;
  if (r.forward_confidence < 0.05) {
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
  Eigen::Vector3d y = z.cross(n).normalized();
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
  y_out = y;
  z_out = z;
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

namespace {
Expected<OrientResult> orient_surface(const Mesh& mesh, const FaceOrientParams& params);
}  // namespace

Expected<OrientResult> orient_automatically(const Mesh& mesh, const FaceOrientParams& params) {
  if (mesh.F.rows() < 3) return Error{"orient: automatic orientation needs a surface (at least 3 triangles)"};
  if (params.largest_part_only) {
    // A raw scan still has its floaters and a piece of floor when it is oriented (orient runs before crop and
    // clean): they break the mirror symmetry and hide the profile. The head is a connected part with much
    // surface, but not always the one with the most: the bench's 2M-triangle head (52,000 mm2) stands on a
    // 240 mm square of floor (58,000 mm2), which was oriented instead (turned 104 degrees, no profile). So
    // each part with at least a fifth of the largest one's area (a few at most, largest first) is oriented,
    // and the one whose face profile is found with the most protruding nose wins; with no profile anywhere,
    // the largest part's whole-surface estimate.
    int64_t parts = 0;
    const std::vector<int32_t> part = face_parts(mesh.F, mesh.V.rows(), &parts);
    if (parts > 1) {
      std::vector<double> part_area(size_t(parts), 0.0);
      for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        const Eigen::Vector3f a = mesh.V.row(mesh.F(f, 0)), b = mesh.V.row(mesh.F(f, 1)), c = mesh.V.row(mesh.F(f, 2));
        part_area[size_t(part[size_t(f)])] += 0.5 * double((b - a).cross(c - a).norm());
      }
      std::vector<int32_t> order(static_cast<size_t>(parts));
      for (size_t k = 0; k < order.size(); ++k) order[k] = int32_t(k);
      std::sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
        return part_area[size_t(a)] > part_area[size_t(b)] || (part_area[size_t(a)] == part_area[size_t(b)] && a < b);
      });
      constexpr size_t kMaxCandidates = 4;
      constexpr double kMinAreaShare = 0.2;
      std::optional<OrientResult> chosen, largest;
      for (size_t k = 0; k < std::min(order.size(), kMaxCandidates); ++k) {
        const int32_t candidate = order[k];
        if (k > 0 && part_area[size_t(candidate)] < kMinAreaShare * part_area[size_t(order[0])]) break;
        std::vector<char> keep(size_t(mesh.F.rows()));
        for (size_t f = 0; f < keep.size(); ++f) keep[f] = part[f] == candidate;
        Mesh piece = mesh;  // the kept part keeps its coordinates, so its orientation is the whole mesh's
        keep_faces(piece, keep);
        if (piece.F.rows() < 3) continue;
        Expected<OrientResult> r = orient_surface(piece, params);
        if (!r) continue;
        if (!largest) largest = *r;
        if (r->face_profile_found && (!chosen || r->forward_confidence > chosen->forward_confidence)) chosen = *r;
      }
      if (chosen) return *chosen;
      if (largest) return *largest;
    }
  }
  return orient_surface(mesh, params);
}

namespace {

Expected<OrientResult> orient_surface(const Mesh& mesh, const FaceOrientParams& params) {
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
  // The size every tolerance below is a share of: the largest extent along the principal axes, which (unlike
  // the bounding box's) does not change when the scan is turned.
  double extent = 0.0;
  for (int k = 0; k < 3; ++k) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Eigen::Vector3d& p : P) {
      lo = std::min(lo, p.dot(axes.col(k)));
      hi = std::max(hi, p.dot(axes.col(k)));
    }
    extent = std::max(extent, hi - lo);
  }
  const KdTree tree(mesh.V);
  OrientResult r;
  const MirrorPlane plane = find_mirror_plane(P, W, tree, axes, centroid, extent, params);
  const Eigen::Vector3d n = plane.n, c = plane.c;
  r.symmetry_iterations = plane.iterations;
  r.symmetry_error_mm = plane.error;
  r.pivot_mm = centroid - (centroid - c).dot(n) * n;

  Eigen::Vector3d y, z;
  const NoseTip nose = find_nose_tip(P, n, c, extent, params);
  ProfileLandmarks face;
  if (nose.found) {
    r.nose_tip_mm = nose.p;
    r.forward_confidence = nose.contrast;
    std::vector<Polyline> chains = plane_section(mesh, n, c);
    denoise_section(chains, mesh, tree, w, n, c, params.surface_smoothing_fraction * extent);
    for (Polyline& pl : chains) smooth_along(pl, params.profile_smoothing_fraction * extent);
    const Polyline* profile = nullptr;
    // The profile is the piece of the section that passes by the tip (which may lie off the plane by the band).
    double nearest = 2.0 * params.plane_band_fraction * extent;
    for (const Polyline& pl : chains) {
      for (const Eigen::Vector3d& p : pl.p) {
        if ((p - nose.p).norm() < nearest) {
          nearest = (p - nose.p).norm();
          profile = &pl;
        }
      }
    }
    if (profile) face = face_profile(chains, *profile, nose.p, nose.u, n.cross(nose.u), extent, params);
  }
  if (face.found) {
    // The soft-tissue facial line, nasion to chin, is vertical in the natural head position (Holdaway's
    // soft-tissue facial angle, Frankfurt plane to N'-Pog', is close to 90 degrees); forward is its
    // in-plane normal on the nose's side.
    r.face_profile_found = true;
    r.nose_tip_mm = face.tip;
    r.nasion_mm = face.nasion;
    r.chin_mm = face.chin;
    r.up_confidence = face.up_contrast;
    Eigen::Vector3d up = face.nasion - face.chin;
    up -= up.dot(n) * n;
    y = up.normalized();
    z = n.cross(y);
    if (z.dot(nose.u) < 0) z = -z;
  } else {
    forward_up_from_whole_surface(P, W, cov, axes, n, normal_sum, area, r, y, z, extent, params);
  }
  const Eigen::Vector3d x = y.cross(z);
  Eigen::Matrix3d R;
  R.row(0) = x.transpose();
  R.row(1) = y.transpose();
  R.row(2) = z.transpose();
  r.T_out_in = rotation_about(R, r.pivot_mm);
  return r;
}

}  // namespace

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
