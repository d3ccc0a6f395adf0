// Mesh cleaning: position welding by hashing (exact bits, or a grid of weld_tolerance_mm cells), then
// connected parts by union-find over the vertices of each triangle (Tarjan 1975, with path halving and
// union by size), then compaction.
#include "meshreel/clean_mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <numeric>
#include <unordered_map>
#include <unordered_set>

#include "meshreel/boundary_loops.h"

namespace meshreel {

namespace {

struct Key3 {
  std::array<int64_t, 3> k;
  bool operator==(const Key3& o) const { return k == o.k; }
};
struct Key3Hash {
  size_t operator()(const Key3& x) const {
    uint64_t h = 1469598103934665603ull;
    for (int64_t v : x.k) h = (h ^ uint64_t(v)) * 1099511628211ull;
    return size_t(h ^ (h >> 29));
  }
};

Key3 position_key(const Eigen::RowVector3f& p, double tolerance_mm) {
  Key3 key;
  for (int a = 0; a < 3; ++a) {
    if (tolerance_mm > 0) {
      key.k[size_t(a)] = int64_t(std::floor(double(p(a)) / tolerance_mm));
    } else {
      // +0.0f turns -0 into +0, so the two zeros weld.
      const float f = p(a) + 0.0f;
      uint32_t bits;
      std::memcpy(&bits, &f, 4);
      key.k[size_t(a)] = bits;
    }
  }
  return key;
}

class DisjointSets {
 public:
  explicit DisjointSets(int64_t n) : parent_(size_t(n)), size_(size_t(n), 1) {
    std::iota(parent_.begin(), parent_.end(), 0);
  }
  int32_t find(int32_t x) {
    while (parent_[size_t(x)] != x) {
      parent_[size_t(x)] = parent_[size_t(parent_[size_t(x)])];
      x = parent_[size_t(x)];
    }
    return x;
  }
  void unite(int32_t a, int32_t b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size_[size_t(a)] < size_[size_t(b)]) std::swap(a, b);
    parent_[size_t(b)] = a;
    size_[size_t(a)] += size_[size_t(b)];
  }

 private:
  std::vector<int32_t> parent_;
  std::vector<int64_t> size_;
};

double face_area(const MatrixX3f& V, const MatrixX3i& F, Eigen::Index f) {
  const Eigen::Vector3d a = V.row(F(f, 0)).cast<double>().transpose();
  const Eigen::Vector3d b = V.row(F(f, 1)).cast<double>().transpose();
  const Eigen::Vector3d c = V.row(F(f, 2)).cast<double>().transpose();
  return 0.5 * (b - a).cross(c - a).norm();
}

}  // namespace

std::vector<int32_t> face_parts(const MatrixX3i& F, int64_t num_vertices, int64_t* num_parts) {
  DisjointSets sets(num_vertices);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    sets.unite(F(f, 0), F(f, 1));
    sets.unite(F(f, 0), F(f, 2));
  }
  std::unordered_map<int32_t, int32_t> part_of_root;
  std::vector<int32_t> part(size_t(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const auto [it, added] = part_of_root.emplace(sets.find(F(f, 0)), int32_t(part_of_root.size()));
    part[size_t(f)] = it->second;
  }
  if (num_parts) *num_parts = int64_t(part_of_root.size());
  return part;
}

CompactCounts keep_faces(Mesh& mesh, const std::vector<char>& keep_face) {
  assert(keep_face.size() == size_t(mesh.F.rows()));
  CompactCounts counts;
  const bool uvs = mesh.has_uvs();
  Eigen::Index kept = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    if (!keep_face[size_t(f)]) continue;
    mesh.F.row(kept) = mesh.F.row(f);
    if (uvs) mesh.FUV.row(kept) = mesh.FUV.row(f);
    ++kept;
  }
  counts.faces_removed = mesh.F.rows() - kept;
  mesh.F.conservativeResize(kept, 3);
  if (uvs) mesh.FUV.conservativeResize(kept, 3);

  // Renumber in the old order so a mesh with nothing to drop comes back unchanged.
  auto compact_rows = [](MatrixX3i& idx, int64_t n, std::vector<int32_t>& new_index) -> int32_t {
    new_index.assign(size_t(n), -1);
    for (Eigen::Index i = 0; i < idx.size(); ++i) new_index[size_t(idx.data()[i])] = 0;
    int32_t next = 0;
    for (int32_t& x : new_index) x = x < 0 ? -1 : next++;
    for (Eigen::Index i = 0; i < idx.size(); ++i) idx.data()[i] = new_index[size_t(idx.data()[i])];
    return next;
  };
  std::vector<int32_t> nv;
  const int64_t V0 = mesh.V.rows();
  const bool N = mesh.has_normals(), C = mesh.has_colors(), Q = mesh.has_scalar();
  const int32_t nV = compact_rows(mesh.F, V0, nv);
  for (int64_t i = 0; i < V0; ++i) {
    const int32_t j = nv[size_t(i)];
    if (j < 0) continue;
    mesh.V.row(j) = mesh.V.row(i);
    if (N) mesh.N.row(j) = mesh.N.row(i);
    if (C) mesh.C.row(j) = mesh.C.row(i);
    if (Q) mesh.Q(j) = mesh.Q(i);
  }
  mesh.V.conservativeResize(nV, 3);
  if (N) mesh.N.conservativeResize(nV, 3);
  if (C) mesh.C.conservativeResize(nV, 3);
  if (Q) mesh.Q.conservativeResize(nV);
  counts.vertices_removed = V0 - nV;
  if (uvs) {
    std::vector<int32_t> nu;
    const int64_t U0 = mesh.UV.rows();
    const int32_t nU = compact_rows(mesh.FUV, U0, nu);
    for (int64_t i = 0; i < U0; ++i) {
      if (nu[size_t(i)] >= 0) mesh.UV.row(nu[size_t(i)]) = mesh.UV.row(i);
    }
    mesh.UV.conservativeResize(nU, 2);
    counts.uvs_removed = U0 - nU;
  }
  if (mesh.source_polygon_count > mesh.F.rows()) mesh.source_polygon_count = mesh.F.rows();
  return counts;
}

CleanResult clean_mesh(Mesh& mesh, const CleanParams& params, const ProgressFn& progress) {
  CleanResult r;
  r.vertices_before = mesh.V.rows();
  r.faces_before = mesh.F.rows();

  report(progress, 0.0, "clean: welding vertices");
  if (params.merge_duplicate_vertices) {
    std::unordered_map<Key3, int32_t, Key3Hash> first;
    first.reserve(size_t(mesh.V.rows()));
    std::vector<int32_t> target(size_t(mesh.V.rows()));
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
      const auto [it, added] = first.emplace(position_key(mesh.V.row(i), params.weld_tolerance_mm), int32_t(i));
      target[size_t(i)] = it->second;
      if (!added) ++r.duplicate_vertices_merged;
    }
    for (Eigen::Index i = 0; i < mesh.F.size(); ++i) mesh.F.data()[i] = target[size_t(mesh.F.data()[i])];
  }

  report(progress, 0.2, "clean: welding texture coordinates");
  if (params.merge_duplicate_uvs && mesh.has_uvs()) {
    // OBJ exporters often write one vt per corner; equal UVs on one vertex must be one wedge, or the
    // decimator sees a seam at every vertex and can remove none.
    std::unordered_map<Key3, int32_t, Key3Hash> first;
    first.reserve(size_t(mesh.UV.rows()));
    std::vector<int32_t> target(size_t(mesh.UV.rows()));
    for (Eigen::Index i = 0; i < mesh.UV.rows(); ++i) {
      const Eigen::RowVector3f uv(mesh.UV(i, 0), mesh.UV(i, 1), 0.0f);
      const auto [it, added] = first.emplace(position_key(uv, 0.0), int32_t(i));
      target[size_t(i)] = it->second;
      if (!added) ++r.duplicate_uvs_merged;
    }
    for (Eigen::Index i = 0; i < mesh.FUV.size(); ++i) mesh.FUV.data()[i] = target[size_t(mesh.FUV.data()[i])];
  }

  std::vector<char> keep(size_t(mesh.F.rows()), 1);
  report(progress, 0.35, "clean: degenerate and duplicate triangles");
  if (params.remove_degenerate_faces) {
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const auto t = mesh.F.row(f);
      if (t(0) == t(1) || t(1) == t(2) || t(0) == t(2) || face_area(mesh.V, mesh.F, f) <= params.min_face_area_mm2) {
        keep[size_t(f)] = 0;
        ++r.degenerate_faces_removed;
      }
    }
  }
  if (params.remove_duplicate_faces) {
    std::unordered_set<Key3, Key3Hash> seen;
    seen.reserve(size_t(mesh.F.rows()));
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      if (!keep[size_t(f)]) continue;
      std::array<int32_t, 3> t = {mesh.F(f, 0), mesh.F(f, 1), mesh.F(f, 2)};
      std::sort(t.begin(), t.end());
      if (!seen.insert(Key3{{t[0], t[1], t[2]}}).second) {
        keep[size_t(f)] = 0;
        ++r.duplicate_faces_removed;
      }
    }
  }
  // Drop them now so the parts below are counted over the faces that stay.
  CompactCounts c = keep_faces(mesh, keep);
  // A welded duplicate is no longer referenced either; it is counted once, as merged.
  r.unreferenced_vertices_removed = c.vertices_removed - r.duplicate_vertices_merged;

  const std::vector<int32_t> part = face_parts(mesh.F, mesh.V.rows(), &r.parts_found);
  report(progress, 0.6, "clean: connected parts");
  if (r.parts_found > 1 && (params.keep_largest_part || params.min_part_vertex_fraction > 0.0)) {
    std::vector<int64_t> part_vertices(size_t(r.parts_found), 0);
    std::vector<char> counted(size_t(mesh.V.rows()), 0);
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      for (int k = 0; k < 3; ++k) {
        const int32_t v = mesh.F(f, k);
        if (!counted[size_t(v)]) {
          counted[size_t(v)] = 1;
          ++part_vertices[size_t(part[size_t(f)])];
        }
      }
    }
    const int64_t largest = int64_t(std::max_element(part_vertices.begin(), part_vertices.end()) - part_vertices.begin());
    const double min_vertices = params.min_part_vertex_fraction * double(mesh.V.rows());
    std::vector<char> keep_part(size_t(r.parts_found), 1);
    for (int64_t p = 0; p < r.parts_found; ++p) {
      const bool small = double(part_vertices[size_t(p)]) < min_vertices;
      if (p != largest && (params.keep_largest_part || small)) {
        keep_part[size_t(p)] = 0;
        ++r.parts_removed;
      }
    }
    std::vector<char> keep_f(size_t(mesh.F.rows()));
    for (size_t f = 0; f < keep_f.size(); ++f) keep_f[f] = keep_part[size_t(part[f])];
    c = keep_faces(mesh, keep_f);
    r.part_faces_removed = c.faces_removed;
    r.part_vertices_removed = c.vertices_removed;
  }
  r.vertices_after = mesh.V.rows();
  r.faces_after = mesh.F.rows();
  report(progress, 0.85, "clean: counting non-manifold edges");
  r.nonmanifold_edges = count_nonmanifold_edges(mesh.F);
  report(progress, 1.0, "clean");
  return r;
}

}  // namespace meshreel
