// Boundary loops from half-edges: a half-edge (a, b) is on the boundary when no face has (b, a).
#include "meshreel/boundary_loops.h"

#include <algorithm>
#include <unordered_map>
#include <unordered_set>

namespace meshreel {

namespace {

uint64_t key(int32_t a, int32_t b) { return (uint64_t(uint32_t(a)) << 32) | uint32_t(b); }

std::unordered_set<uint64_t> half_edges(const MatrixX3i& F) {
  std::unordered_set<uint64_t> h;
  h.reserve(size_t(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) h.insert(key(F(f, c), F(f, (c + 1) % 3)));
  }
  return h;
}

}  // namespace

std::vector<BoundaryLoop> boundary_loops(const MatrixX3f& V, const MatrixX3i& F) {
  const std::unordered_set<uint64_t> h = half_edges(F);
  // Outgoing boundary half-edges per vertex, in face order so that the result is deterministic.
  std::unordered_map<int32_t, std::vector<int32_t>> out;
  std::vector<std::pair<int32_t, int32_t>> starts;
  std::unordered_set<uint64_t> seen;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = F(f, c), b = F(f, (c + 1) % 3);
      if (a == b || h.count(key(b, a)) || !seen.insert(key(a, b)).second) continue;
      out[a].push_back(b);
      starts.emplace_back(a, b);
    }
  }
  std::unordered_set<uint64_t> used;
  std::vector<BoundaryLoop> loops;
  auto emit = [&](std::vector<int32_t> verts) {
    if (verts.size() < 3) return;
    BoundaryLoop loop;
    for (size_t i = 0; i < verts.size(); ++i) {
      loop.perimeter_mm += double((V.row(verts[i]) - V.row(verts[(i + 1) % verts.size()])).norm());
    }
    loop.vertices = std::move(verts);
    loops.push_back(std::move(loop));
  };
  for (const auto& [a0, b0] : starts) {
    if (used.count(key(a0, b0))) continue;
    std::vector<int32_t> path = {a0};
    std::unordered_map<int32_t, size_t> pos = {{a0, 0}};
    used.insert(key(a0, b0));
    int32_t cur = b0;
    bool closed = false;
    while (true) {
      auto it = pos.find(cur);
      if (it != pos.end()) {
        // Back at a vertex of the path: the part since then is a simple loop (the whole path at the start).
        const size_t start = it->second;  // read before the erase below invalidates `it`
        std::vector<int32_t> cycle(path.begin() + ptrdiff_t(start), path.end());
        for (size_t i = start; i < path.size(); ++i) pos.erase(path[i]);
        path.resize(start);
        emit(std::move(cycle));
        if (path.empty()) {
          closed = true;
          break;
        }
      }
      pos[cur] = path.size();
      path.push_back(cur);
      int32_t next = -1;
      auto o = out.find(cur);
      if (o != out.end()) {
        for (int32_t b : o->second) {
          if (!used.count(key(cur, b))) {
            next = b;
            break;
          }
        }
      }
      if (next < 0) break;  // an open chain (non-manifold rim): not a hole
      used.insert(key(cur, next));
      cur = next;
    }
    (void)closed;
  }
  return loops;
}

// Both counts sort the 3F half-edge keys instead of hashing them: a multi-million-triangle scan has ~6 million
// half-edges, and sorting a flat array is several times faster than filling hash maps of that size (the
// prepare benchmark's clean step spent 10 s here with two unordered_maps).
namespace {

std::vector<uint64_t> sorted_half_edges(const MatrixX3i& F) {
  std::vector<uint64_t> h;
  h.reserve(size_t(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int c = 0; c < 3; ++c) h.push_back(key(F(f, c), F(f, (c + 1) % 3)));
  std::sort(h.begin(), h.end());
  return h;
}

int64_t multiplicity(const std::vector<uint64_t>& sorted, uint64_t k) {
  const auto r = std::equal_range(sorted.begin(), sorted.end(), k);
  return int64_t(r.second - r.first);
}

}  // namespace

int64_t count_boundary_edges(const MatrixX3i& F) {
  std::vector<uint64_t> h = sorted_half_edges(F);
  h.erase(std::unique(h.begin(), h.end()), h.end());
  int64_t n = 0;
  for (uint64_t k : h) {
    const int32_t a = int32_t(k >> 32), b = int32_t(k & 0xffffffffu);
    if (!std::binary_search(h.begin(), h.end(), key(b, a))) ++n;
  }
  return n;
}

int64_t count_nonmanifold_edges(const MatrixX3i& F) {
  const std::vector<uint64_t> directed = sorted_half_edges(F);
  std::vector<uint64_t> undirected;
  undirected.reserve(directed.size());
  for (uint64_t k : directed) {
    const int32_t a = int32_t(k >> 32), b = int32_t(k & 0xffffffffu);
    undirected.push_back(key(std::min(a, b), std::max(a, b)));
  }
  std::sort(undirected.begin(), undirected.end());
  int64_t n = 0;
  for (size_t i = 0; i < undirected.size();) {
    size_t j = i + 1;
    while (j < undirected.size() && undirected[j] == undirected[i]) ++j;
    const int64_t c = int64_t(j - i);
    const int32_t a = int32_t(undirected[i] >> 32), b = int32_t(undirected[i] & 0xffffffffu);
    if (c > 2 || multiplicity(directed, key(a, b)) > 1 || multiplicity(directed, key(b, a)) > 1) ++n;
    i = j;
  }
  return n;
}

}  // namespace meshreel
