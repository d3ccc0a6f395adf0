// Exact nearest-neighbour queries over a #N x 3 point list in millimetres: ICP correspondences, normal
// estimation, RBF control points. A static k-d tree (built once, queried many times); rebuild it when the
// points move. The implementation (nanoflann) stays in src/core/geometry/kdtree.cpp so that its templates are
// compiled once and no other translation unit pays for them; docs/dependencies.md says why nanoflann and
// not FLANN.
//
// Distances are squared, in mm², as the tree computes them: comparisons need no sqrt, and ICP's residuals
// are squared anyway. All searches are exact. Queries must be finite; one so far away that its squared
// distance overflows float (beyond ~1.8e19 mm) finds nothing.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "meshreel/types.h"

namespace meshreel {

struct KdTreeParams {
  // Points per leaf before a node is split. 10 is nanoflann's (and FLANN's) default and what the benchmark
  // uses; larger leaves build faster and scan more points per query. Answers do not depend on it.
  int leaf_max_size = 10;
};

// One neighbour; index -1 and an infinite distance mean "none" (empty tree).
struct Neighbor {
  int32_t index = -1;
  float squared_distance_mm2 = std::numeric_limits<float>::infinity();
};

// #Q x k neighbour indices / squared distances, one row per query, nearest first.
using MatrixXiR = Eigen::Matrix<int32_t, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

class KdTree {
 public:
  // An empty tree: every query finds nothing.
  KdTree();
  // Builds over `points` (#N x 3, mm). The tree keeps its own copy (or takes the moved-in matrix), so it has
  // no lifetime tie to the caller's matrix and can be handed to a worker thread; a 300k-point copy costs
  // 3.6 MB and well under the build time. Indices returned are rows of `points`. N must fit in int32.
  explicit KdTree(const MatrixX3f& points, const KdTreeParams& params = {});
  explicit KdTree(MatrixX3f&& points, const KdTreeParams& params = {});
  ~KdTree();
  // Movable, not copyable: copying would mean rebuilding, which should be visible at the call site.
  KdTree(KdTree&&) noexcept;
  KdTree& operator=(KdTree&&) noexcept;
  KdTree(const KdTree&) = delete;
  KdTree& operator=(const KdTree&) = delete;

  int64_t size() const;
  bool empty() const { return size() == 0; }
  // The tree's own copy of the points (#N x 3).
  const MatrixX3f& points() const;
  // Bytes held: the tree nodes, the copy of the points and a second copy in leaf order (see kdtree.cpp).
  size_t memory_bytes() const;

  // Nearest point to `query`; {-1, inf} when the tree is empty. Ties between equidistant points go to
  // either of them.
  Neighbor nearest(const Eigen::Vector3f& query) const;

  // The same answer restricted to distance <= max_distance_mm (inclusive); {-1, inf} when no point is that
  // close. `hint` (a row, or -1) is a point believed to be close, such as an ICP pair's target from the last
  // iteration: its distance bounds the search from the start, which is what makes repeated queries from
  // slowly moving points cheap. Both only prune; the answer does not depend on them (ties aside).
  Neighbor nearest_within(const Eigen::Vector3f& query, float max_distance_mm, int32_t hint = -1) const;

  // The min(k, N) nearest points, nearest first; returns that count and resizes both outputs to it.
  // k <= 0 gives 0.
  int knn(const Eigen::Vector3f& query, int k, std::vector<int32_t>& out_indices,
          std::vector<float>& out_sq_dists_mm2) const;

  // Every point with distance <= radius_mm (inclusive, so a point exactly on the sphere is found), sorted
  // nearest first when `sorted`; returns the count. A negative radius gives 0.
  int radius(const Eigen::Vector3f& query, float radius_mm, std::vector<Neighbor>& out,
             bool sorted = true) const;

  // Batch versions over #Q x 3 queries. `threads` splits the rows into contiguous chunks, one std::thread
  // each (0 = std::thread::hardware_concurrency()); the default of 1 runs on the calling thread, because
  // callers such as ICP often already run on a worker and the machine may be shared.
  //   out_indices, out_sq_dists_mm2: #Q (nearest) or #Q x min(k, N) (knn), nearest first. An empty tree
  //   gives -1 / inf for nearest and zero columns for knn.
  void nearest(const MatrixX3f& queries, Eigen::VectorXi& out_indices, Eigen::VectorXf& out_sq_dists_mm2,
               int threads = 1) const;
  void knn(const MatrixX3f& queries, int k, MatrixXiR& out_indices, MatrixXfR& out_sq_dists_mm2,
           int threads = 1) const;
  //   out: #Q lists, each as the single-query radius() gives it.
  void radius(const MatrixX3f& queries, float radius_mm, std::vector<std::vector<Neighbor>>& out,
              bool sorted = true, int threads = 1) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// O(N) reference search for tests and for checking the tree: the nearest row of `points` (#N x 3) to
// `query`, lowest index on ties; {-1, inf} when N == 0. Distances are summed in the same order as the tree
// sums them, so equal points give bit-equal distances.
Neighbor brute_force_nearest(const MatrixX3f& points, const Eigen::Vector3f& query);

}  // namespace meshreel
