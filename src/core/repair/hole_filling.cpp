// Hole filling by triangulation, refinement and fairing.
//   P. Liepa, "Filling Holes in Meshes", Eurographics Symposium on Geometry Processing 2003.
//   G. Barequet, M. Sharir, "Filling gaps in the boundary of a polyhedron", CAGD 12(2), 1995 (the
//   O(n^3) dynamic programme over the hole polygon).
//   M. Botsch, L. Kobbelt et al., "Polygon Mesh Processing", 2010, ch. 4 (cotangent Laplacian; fairing as
//   L^(k+1) x = 0 on the free vertices).
// CGAL's triangulate_refine_and_fair_hole follows the same paper; tests/bench/repair_bench.cpp compares.
#include "meshreel/hole_filling.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseLU>
#include <algorithm>
#include <array>
#include <chrono>
#include <limits>
#include <unordered_map>
#include <unordered_set>

#include "meshreel/boundary_loops.h"

namespace meshreel {

namespace {

using Vec3 = Eigen::Vector3d;
using Tri = std::array<int32_t, 3>;

uint64_t ukey(int32_t a, int32_t b) {
  if (a > b) std::swap(a, b);
  return (uint64_t(uint32_t(a)) << 32) | uint32_t(b);
}

// Liepa's weight: the largest dihedral angle (radians, between face normals) first, then the area.
struct Weight {
  double angle = 0.0;
  double area = 0.0;
  static Weight infinite() { return {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()}; }
  bool is_infinite() const { return !std::isfinite(angle); }
  Weight operator+(const Weight& o) const { return {std::max(angle, o.angle), area + o.area}; }
  bool operator<(const Weight& o) const {
    // Angles within 1e-9 rad count as equal so that area decides between near-ties, as with exact arithmetic.
    if (angle < o.angle - 1e-9) return true;
    if (angle > o.angle + 1e-9) return false;
    return area < o.area;
  }
};

Vec3 tri_normal(const Vec3& a, const Vec3& b, const Vec3& c) { return (b - a).cross(c - a); }

double angle_between(const Vec3& n1, const Vec3& n2) {
  const double l = n1.norm() * n2.norm();
  if (l <= 0.0) return M_PI;  // a degenerate triangle: the worst dihedral angle
  return std::acos(std::clamp(n1.dot(n2) / l, -1.0, 1.0));
}

// Minimum-weight triangulation of one hole polygon. `p` are the loop positions, `opp[i]` the third vertex of
// the mesh face on rim edge (i, i+1), `forbidden(i, k)` says that diagonal (i, k) is already a mesh edge.
// Returns triangles as polygon indices, oriented (i, k, m) for i < m < k so that they continue the
// surrounding faces' orientation; empty if every triangulation uses a forbidden edge.
template <class Forbidden>
std::vector<Tri> triangulate_polygon(const std::vector<Vec3>& p, const std::vector<Vec3>& opp, Forbidden forbidden) {
  const int n = int(p.size());
  std::vector<Weight> W(size_t(n) * size_t(n));
  std::vector<int32_t> L(size_t(n) * size_t(n), -1);
  auto at = [n](int i, int k) { return size_t(i) * size_t(n) + size_t(k); };
  // Normal of the triangle chosen for (i, k), or of the mesh face for a rim edge.
  auto neighbour_normal = [&](int i, int k) -> Vec3 {
    if (k == i + 1) return tri_normal(p[size_t(i)], p[size_t(k)], opp[size_t(i)]);
    const int m = L[at(i, k)];
    return tri_normal(p[size_t(i)], p[size_t(k)], p[size_t(m)]);
  };
  for (int len = 2; len < n; ++len) {
    for (int i = 0; i + len < n; ++i) {
      const int k = i + len;
      if (!(i == 0 && k == n - 1) && forbidden(i, k)) {
        W[at(i, k)] = Weight::infinite();
        continue;
      }
      Weight best = Weight::infinite();
      int best_m = -1;
      for (int m = i + 1; m < k; ++m) {
        const Weight& a = W[at(i, m)];
        const Weight& b = W[at(m, k)];
        if (a.is_infinite() || b.is_infinite()) continue;
        const Vec3 nt = tri_normal(p[size_t(i)], p[size_t(k)], p[size_t(m)]);
        double ang = std::max(angle_between(nt, neighbour_normal(i, m)), angle_between(nt, neighbour_normal(m, k)));
        if (i == 0 && k == n - 1) ang = std::max(ang, angle_between(nt, tri_normal(p[size_t(n - 1)], p[0], opp[size_t(n - 1)])));
        const Weight w = a + b + Weight{ang, 0.5 * nt.norm()};
        if (w < best) {
          best = w;
          best_m = m;
        }
      }
      W[at(i, k)] = best;
      L[at(i, k)] = best_m;
    }
  }
  std::vector<Tri> tris;
  if (L[at(0, n - 1)] < 0) return tris;
  std::vector<std::pair<int, int>> stack = {{0, n - 1}};
  while (!stack.empty()) {
    const auto [i, k] = stack.back();
    stack.pop_back();
    if (k - i < 2) continue;
    const int m = L[at(i, k)];
    tris.push_back({i, k, m});
    stack.push_back({i, m});
    stack.push_back({m, k});
  }
  return tris;
}

// The patch over one hole during refinement: global vertex ids (mesh vertices for the rim, ids from
// `first_new` for added ones) and its own edge-to-triangle map.
struct Patch {
  std::vector<Tri> tris;
  std::unordered_map<uint64_t, std::vector<int32_t>> edge_tris;

  void add(int32_t t) {
    for (int c = 0; c < 3; ++c) edge_tris[ukey(tris[size_t(t)][c], tris[size_t(t)][(c + 1) % 3])].push_back(t);
  }
  void remove(int32_t t) {
    for (int c = 0; c < 3; ++c) {
      auto& v = edge_tris[ukey(tris[size_t(t)][c], tris[size_t(t)][(c + 1) % 3])];
      v.erase(std::remove(v.begin(), v.end(), t), v.end());
    }
  }
};

class Refiner {
 public:
  Refiner(std::vector<Vec3>& pos, std::vector<double>& sigma, const std::unordered_set<uint64_t>& mesh_edges, double alpha)
      : pos_(pos), sigma_(sigma), mesh_edges_(mesh_edges), alpha_(alpha) {}

  void run(Patch& patch) {
    for (int pass = 0; pass < 64; ++pass) {  // Liepa's loop ends by itself; the cap guards odd inputs
      bool split_any = false;
      const size_t count = patch.tris.size();
      for (size_t t = 0; t < count; ++t) {
        const Tri tri = patch.tris[t];
        const Vec3 c = (pos_[size_t(tri[0])] + pos_[size_t(tri[1])] + pos_[size_t(tri[2])]) / 3.0;
        const double sc = (sigma_[size_t(tri[0])] + sigma_[size_t(tri[1])] + sigma_[size_t(tri[2])]) / 3.0;
        bool split = true;
        for (int m = 0; m < 3; ++m) {
          const double d = alpha_ * (c - pos_[size_t(tri[m])]).norm();
          if (!(d > sc && d > sigma_[size_t(tri[m])])) split = false;
        }
        if (!split) continue;
        const int32_t vc = int32_t(pos_.size());
        pos_.push_back(c);
        sigma_.push_back(sc);
        patch.remove(int32_t(t));
        patch.tris[t] = {vc, tri[1], tri[2]};
        patch.add(int32_t(t));
        patch.tris.push_back({tri[0], vc, tri[2]});
        patch.add(int32_t(patch.tris.size() - 1));
        patch.tris.push_back({tri[0], tri[1], vc});
        patch.add(int32_t(patch.tris.size() - 1));
        for (int e = 0; e < 3; ++e) relax(patch, tri[e], tri[(e + 1) % 3]);
        split_any = true;
      }
      if (!split_any) break;
      relax_all(patch);
    }
    relax_all(patch);
  }

  void relax_all(Patch& patch) {
    for (int round = 0; round < 32; ++round) {
      bool swapped = false;
      std::vector<std::pair<int32_t, int32_t>> edges;
      for (const Tri& t : patch.tris) {
        for (int c = 0; c < 3; ++c) {
          if (t[c] < t[(c + 1) % 3]) edges.emplace_back(t[c], t[(c + 1) % 3]);
        }
      }
      for (const auto& [a, b] : edges) swapped |= relax(patch, a, b);
      if (!swapped) break;
    }
  }

 private:
  // Swaps edge (a, b) when the vertex across it lies inside the circumsphere of the triangle on this side
  // (Liepa's relaxation: the 3D analogue of the Delaunay test). True when it swapped.
  bool relax(Patch& patch, int32_t a, int32_t b) {
    auto it = patch.edge_tris.find(ukey(a, b));
    if (it == patch.edge_tris.end() || it->second.size() != 2) return false;  // rim edge or gone
    int32_t t1 = it->second[0], t2 = it->second[1];
    // Orient: t1 holds a -> b, t2 holds b -> a.
    auto has_dir = [&](int32_t t, int32_t x, int32_t y) {
      const Tri& r = patch.tris[size_t(t)];
      for (int c = 0; c < 3; ++c) {
        if (r[c] == x && r[(c + 1) % 3] == y) return true;
      }
      return false;
    };
    if (!has_dir(t1, a, b)) std::swap(t1, t2);
    if (!has_dir(t1, a, b) || !has_dir(t2, b, a)) return false;
    auto third = [&](int32_t t) {
      const Tri& r = patch.tris[size_t(t)];
      for (int c = 0; c < 3; ++c) {
        if (r[c] != a && r[c] != b) return r[c];
      }
      return int32_t(-1);
    };
    const int32_t c = third(t1), d = third(t2);
    if (c < 0 || d < 0 || c == d) return false;
    if (patch.edge_tris.count(ukey(c, d)) && !patch.edge_tris[ukey(c, d)].empty()) return false;
    if (mesh_edges_.count(ukey(c, d))) return false;
    const Vec3 &pa = pos_[size_t(a)], &pb = pos_[size_t(b)], &pc = pos_[size_t(c)], &pd = pos_[size_t(d)];
    // Circumcentre of (a, b, c) in 3D.
    const Vec3 u = pb - pa, v = pc - pa, w = u.cross(v);
    const double w2 = w.squaredNorm();
    if (w2 <= 1e-24) return false;
    const Vec3 cc = pa + (u.squaredNorm() * v.cross(w) + v.squaredNorm() * w.cross(u)) / (2.0 * w2);
    const double r = (pa - cc).norm();
    if ((pd - cc).norm() >= r * (1.0 - 1e-9)) return false;
    // Swapping must not fold the patch over: both new triangles should face the old ones' way.
    const Vec3 n_old = tri_normal(pa, pb, pc) + tri_normal(pb, pa, pd);
    if (tri_normal(pa, pd, pc).dot(n_old) <= 0.0 || tri_normal(pd, pb, pc).dot(n_old) <= 0.0) return false;
    patch.remove(t1);
    patch.remove(t2);
    patch.tris[size_t(t1)] = {a, d, c};
    patch.tris[size_t(t2)] = {d, b, c};
    patch.add(t1);
    patch.add(t2);
    return true;
  }

  std::vector<Vec3>& pos_;
  std::vector<double>& sigma_;
  const std::unordered_set<uint64_t>& mesh_edges_;
  double alpha_;
};

// Solves L^(k+1) x = 0 for the vertices flagged `free_v` (cotangent weights, barycentric areas), every other
// vertex fixed. Returns false when the solve fails (positions then unchanged).
bool fair(MatrixX3f& V, const MatrixX3i& F, const std::vector<char>& free_v, int continuity) {
  const Eigen::Index nv = V.rows();
  std::vector<char> ring(static_cast<size_t>(nv), 0);  // free vertices and their neighbours
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    if (free_v[size_t(F(f, 0))] || free_v[size_t(F(f, 1))] || free_v[size_t(F(f, 2))]) {
      for (int c = 0; c < 3; ++c) ring[size_t(F(f, c))] = 1;
    }
  }
  std::vector<Eigen::Triplet<double>> trip;
  Eigen::VectorXd area = Eigen::VectorXd::Zero(nv);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int32_t vi[3] = {F(f, 0), F(f, 1), F(f, 2)};
    if (!ring[size_t(vi[0])] && !ring[size_t(vi[1])] && !ring[size_t(vi[2])]) continue;
    const Vec3 p[3] = {V.row(vi[0]).cast<double>(), V.row(vi[1]).cast<double>(), V.row(vi[2]).cast<double>()};
    const double a2 = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    for (int c = 0; c < 3; ++c) area(vi[c]) += a2 / 6.0;
    for (int c = 0; c < 3; ++c) {
      // The angle at corner c is opposite edge (c+1, c+2). Negative cotangents (obtuse angles) are clamped
      // to keep the operator positive ("secure" cotangent weights).
      const Vec3 e1 = p[(c + 1) % 3] - p[c], e2 = p[(c + 2) % 3] - p[c];
      const double cot = a2 > 1e-30 ? e1.dot(e2) / a2 : 0.0;
      const double w = 0.5 * std::clamp(cot, 1e-3, 1e3);
      const int32_t i = vi[(c + 1) % 3], j = vi[(c + 2) % 3];
      trip.emplace_back(i, j, w);
      trip.emplace_back(j, i, w);
      trip.emplace_back(i, i, -w);
      trip.emplace_back(j, j, -w);
    }
  }
  Eigen::SparseMatrix<double> C(nv, nv);
  C.setFromTriplets(trip.begin(), trip.end());
  std::vector<int32_t> unknown(static_cast<size_t>(nv), -1);
  std::vector<Eigen::Triplet<double>> sel;
  int32_t nu = 0;
  for (Eigen::Index i = 0; i < nv; ++i) {
    if (free_v[size_t(i)]) {
      unknown[size_t(i)] = nu;
      sel.emplace_back(nu++, i, 1.0);
    }
  }
  if (nu == 0) return true;
  Eigen::SparseMatrix<double> S(nu, nv);
  S.setFromTriplets(sel.begin(), sel.end());
  Eigen::SparseMatrix<double> K = S * C;  // rows of the free vertices
  for (int k = 0; k < continuity; ++k) {
    Eigen::VectorXd minv = Eigen::VectorXd::Zero(nv);
    for (Eigen::Index i = 0; i < nv; ++i) minv(i) = area(i) > 0.0 ? 1.0 / area(i) : 0.0;
    Eigen::SparseMatrix<double> Kn = K * minv.asDiagonal();
    K = Kn * C;
  }
  const Eigen::SparseMatrix<double> A = K * S.transpose();
  Eigen::MatrixXd Vf = V.cast<double>();
  for (Eigen::Index i = 0; i < nv; ++i) {
    if (free_v[size_t(i)]) Vf.row(i).setZero();
  }
  const Eigen::MatrixXd b = -(K * Vf);
  Eigen::MatrixXd x;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(A);
  if (ldlt.info() == Eigen::Success) x = ldlt.solve(b);
  if (ldlt.info() != Eigen::Success || !x.allFinite()) {
    Eigen::SparseLU<Eigen::SparseMatrix<double>> lu;
    lu.compute(A);
    if (lu.info() != Eigen::Success) return false;
    x = lu.solve(b);
    if (lu.info() != Eigen::Success || !x.allFinite()) return false;
  }
  for (Eigen::Index i = 0; i < nv; ++i) {
    if (free_v[size_t(i)]) V.row(i) = x.row(unknown[size_t(i)]).cast<float>();
  }
  return true;
}

}  // namespace

HoleFillResult fill_holes(Mesh& mesh, const HoleFillParams& params, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  HoleFillResult r;
  const std::vector<BoundaryLoop> loops = boundary_loops(mesh.V, mesh.F);
  r.holes_found = int64_t(loops.size());
  r.holes.resize(loops.size());

  std::unordered_set<uint64_t> mesh_edges;
  std::unordered_map<uint64_t, int32_t> opposite;  // directed rim half-edge (a, b) -> third vertex
  std::vector<double> edge_len_sum(static_cast<size_t>(mesh.V.rows()), 0.0);
  std::vector<int32_t> edge_count(static_cast<size_t>(mesh.V.rows()), 0);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = mesh.F(f, c), b = mesh.F(f, (c + 1) % 3), o = mesh.F(f, (c + 2) % 3);
      if (mesh_edges.insert(ukey(a, b)).second) {
        const double l = double((mesh.V.row(a) - mesh.V.row(b)).norm());
        edge_len_sum[size_t(a)] += l;
        edge_len_sum[size_t(b)] += l;
        ++edge_count[size_t(a)];
        ++edge_count[size_t(b)];
      }
      opposite[(uint64_t(uint32_t(a)) << 32) | uint32_t(b)] = o;
    }
  }

  // All positions (existing, then new) and Liepa's scale attribute sigma per vertex.
  std::vector<Vec3> pos(static_cast<size_t>(mesh.V.rows()));
  std::vector<double> sigma(static_cast<size_t>(mesh.V.rows()), 0.0);
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    pos[size_t(i)] = mesh.V.row(i).cast<double>().transpose();
    if (edge_count[size_t(i)] > 0) sigma[size_t(i)] = edge_len_sum[size_t(i)] / edge_count[size_t(i)];
  }
  const int32_t first_new = int32_t(mesh.V.rows());
  std::vector<Tri> new_faces;
  std::vector<int32_t> face_hole;   // which hole each new face fills (for UVs)
  std::vector<int32_t> vertex_hole;  // which hole each new vertex belongs to

  for (size_t h = 0; h < loops.size(); ++h) {
    const BoundaryLoop& loop = loops[h];
    HoleInfo& info = r.holes[h];
    info.boundary_edges = loop.num_edges();
    info.perimeter_mm = loop.perimeter_mm;
    if (!report(progress, 0.8 * double(h) / double(loops.size()), "holes: triangulating")) {
      r.cancelled = true;
      return r;
    }
    if (params.max_hole_edges > 0 && loop.num_edges() > params.max_hole_edges) {
      ++r.holes_skipped;
      continue;
    }
    const int n = int(loop.vertices.size());
    std::vector<Vec3> p(static_cast<size_t>(n)), opp(static_cast<size_t>(n));
    for (int i = 0; i < n; ++i) {
      p[size_t(i)] = pos[size_t(loop.vertices[size_t(i)])];
      const int32_t a = loop.vertices[size_t(i)], b = loop.vertices[size_t((i + 1) % n)];
      auto it = opposite.find((uint64_t(uint32_t(a)) << 32) | uint32_t(b));
      // The rim face's third vertex; without one (should not happen) mirror nothing: use the midpoint.
      opp[size_t(i)] = it != opposite.end() ? pos[size_t(it->second)] : 0.5 * (p[size_t(i)] + pos[size_t(b)]);
    }
    const std::vector<Tri> local = triangulate_polygon(
        p, opp, [&](int i, int k) { return mesh_edges.count(ukey(loop.vertices[size_t(i)], loop.vertices[size_t(k)])) > 0; });
    if (local.empty()) {
      ++r.holes_skipped;
      continue;
    }
    Patch patch;
    for (const Tri& t : local) {
      patch.tris.push_back({loop.vertices[size_t(t[0])], loop.vertices[size_t(t[1])], loop.vertices[size_t(t[2])]});
      patch.add(int32_t(patch.tris.size() - 1));
    }
    const size_t before = pos.size();
    if (params.refine) {
      Refiner refiner(pos, sigma, mesh_edges, params.density_control_factor);
      refiner.run(patch);
    }
    for (const Tri& t : patch.tris) {
      new_faces.push_back(t);
      face_hole.push_back(int32_t(h));
      for (int c = 0; c < 3; ++c) mesh_edges.insert(ukey(t[c], t[(c + 1) % 3]));
    }
    vertex_hole.resize(pos.size() - size_t(first_new), int32_t(h));
    info.filled = true;
    info.added_vertices = int64_t(pos.size() - before);
    info.added_faces = int64_t(patch.tris.size());
    ++r.holes_filled;
    r.added_vertices += info.added_vertices;
    r.added_faces += info.added_faces;
  }

  // Append to the mesh.
  const Eigen::Index nv0 = mesh.V.rows(), nf0 = mesh.F.rows();
  const Eigen::Index nv = Eigen::Index(pos.size());
  const bool had_normals = mesh.has_normals(), had_colors = mesh.has_colors(), had_scalar = mesh.has_scalar();
  const bool had_uvs = mesh.has_uvs();
  mesh.V.conservativeResize(nv, 3);
  for (Eigen::Index i = nv0; i < nv; ++i) mesh.V.row(i) = pos[size_t(i)].cast<float>().transpose();
  mesh.F.conservativeResize(nf0 + Eigen::Index(new_faces.size()), 3);
  for (size_t f = 0; f < new_faces.size(); ++f) {
    for (int c = 0; c < 3; ++c) mesh.F(nf0 + Eigen::Index(f), c) = new_faces[f][size_t(c)];
  }
  mesh.source_polygon_count += int64_t(new_faces.size());

  if (params.refine && params.fair && nv > nv0) {
    if (report(progress, 0.85, "holes: fairing")) {
      std::vector<char> free_v(static_cast<size_t>(nv), 0);
      for (Eigen::Index i = nv0; i < nv; ++i) free_v[size_t(i)] = 1;
      r.fairing_converged = fair(mesh.V, mesh.F, free_v, std::clamp(params.fairing_continuity, 0, 1));
    }
  }

  // Attributes of the new vertices: the mean over each hole's rim.
  if (nv > nv0 || !new_faces.empty()) {
    std::vector<std::vector<int32_t>> rim(loops.size());
    for (size_t h = 0; h < loops.size(); ++h) {
      if (r.holes[h].filled) rim[h] = loops[h].vertices;
    }
    auto fill_attr = [&](auto& M, int cols) {
      M.conservativeResize(nv, cols);
      for (Eigen::Index i = nv0; i < nv; ++i) {
        const auto& rv = rim[size_t(vertex_hole[size_t(i - nv0)])];
        M.row(i).setZero();
        for (int32_t v : rv) M.row(i) += M.row(v);
        M.row(i) /= float(std::max<size_t>(rv.size(), 1));
      }
    };
    if (had_colors) fill_attr(mesh.C, 3);
    if (had_scalar) {
      mesh.Q.conservativeResize(nv);
      for (Eigen::Index i = nv0; i < nv; ++i) {
        const auto& rv = rim[size_t(vertex_hole[size_t(i - nv0)])];
        float s = 0.0f;
        for (int32_t v : rv) s += mesh.Q(v);
        mesh.Q(i) = s / float(std::max<size_t>(rv.size(), 1));
      }
    }
    if (had_normals) {
      const MatrixX3f N = vertex_normals(mesh.V, mesh.F);
      mesh.N.conservativeResize(nv, 3);
      for (Eigen::Index i = nv0; i < nv; ++i) mesh.N.row(i) = N.row(i);
    }
    if (had_uvs) {
      // A placeholder UV per filled hole: the mean of the UVs its rim vertices use.
      std::vector<Eigen::RowVector2f> vuv(static_cast<size_t>(nv0), Eigen::RowVector2f::Zero());
      for (Eigen::Index f = 0; f < nf0; ++f) {
        for (int c = 0; c < 3; ++c) vuv[size_t(mesh.F(f, c))] = mesh.UV.row(mesh.FUV(f, c));
      }
      const Eigen::Index uv0 = mesh.UV.rows();
      std::vector<Eigen::Index> hole_uv(loops.size(), -1);
      mesh.FUV.conservativeResize(mesh.F.rows(), 3);
      for (size_t f = 0; f < new_faces.size(); ++f) {
        const size_t h = size_t(face_hole[f]);
        if (hole_uv[h] < 0) {
          Eigen::RowVector2f m = Eigen::RowVector2f::Zero();
          for (int32_t v : rim[h]) m += vuv[size_t(v)];
          m /= float(std::max<size_t>(rim[h].size(), 1));
          hole_uv[h] = mesh.UV.rows();
          mesh.UV.conservativeResize(mesh.UV.rows() + 1, 2);
          mesh.UV.row(hole_uv[h]) = m;
        }
        for (int c = 0; c < 3; ++c) mesh.FUV(nf0 + Eigen::Index(f), c) = int32_t(hole_uv[h]);
      }
      (void)uv0;
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report(progress, 1.0, "holes: done");
  return r;
}

}  // namespace meshreel
