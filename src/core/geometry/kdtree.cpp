// k-d tree nearest-neighbour search: J. H. Friedman, J. L. Bentley, R. A. Finkel, "An Algorithm for Finding
// Best Matches in Logarithmic Expected Time", ACM TOMS 3(3), 1977. Built with nanoflann (J. L. Blanco,
// P. K. Rai, https://github.com/jlblancoc/nanoflann, BSD), the header-only descendant of FLANN's
// KDTreeSingleIndex (Muja & Lowe). Why nanoflann and not FLANN: docs/dependencies.md and docs/benchmarks.md.
//
// nanoflann.hpp is included here and nowhere else: it is ~2,000 lines of templates, and the pimpl keeps it
// out of every file that includes kdtree.h (build time on a 2-core machine is a stated goal).
#include "meshreel/kdtree.h"

#include <nanoflann.hpp>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <thread>
#include <type_traits>

namespace meshreel {

namespace {

// nanoflann reads points through this adaptor. Row-major #N x 3 means point i is data[3i .. 3i+2].
struct PointRows {
  const float* data = nullptr;
  size_t count = 0;
  size_t kdtree_get_point_count() const { return count; }
  float kdtree_get_pt(uint32_t i, size_t dim) const { return data[3 * size_t(i) + dim]; }
  // false: let nanoflann compute the bounding box itself.
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const { return false; }
};

// L2_Simple (not L2) because in 3-D the plain sum beats L2's 4-way unrolled loop; DIM = 3 fixes the loop
// length at compile time.
using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, PointRows>, PointRows, 3,
                                                  uint32_t>;

// Collects every point with squared distance <= r2. nanoflann only offers a point whose distance is
// strictly below worstDist(), and it prunes subtrees with a lower bound accumulated in float; the slightly
// enlarged worstDist() keeps points exactly on the sphere (and their subtrees) in play, and addPoint then
// applies the exact inclusive test. `original` maps leaf-order positions back to input rows.
class InclusiveRadiusSet {
 public:
  InclusiveRadiusSet(float r2, const int32_t* original, std::vector<Neighbor>& out)
      : r2_(r2),
        slack_(std::nextafter(r2 * (1.0f + 1e-5f), std::numeric_limits<float>::infinity())),
        original_(original),
        out_(out) {
    out_.clear();
  }
  size_t size() const { return out_.size(); }
  bool full() const { return true; }
  bool addPoint(float dist, uint32_t position) {
    if (dist <= r2_) out_.push_back({original_[position], dist});
    return true;
  }
  float worstDist() const { return slack_; }

 private:
  float r2_;
  float slack_;
  const int32_t* original_;
  std::vector<Neighbor>& out_;
};

// The nearest point with squared distance <= r2, seeded with a candidate already known (the hint) so that
// nanoflann prunes with its distance from the first node on. worstDist() is the current candidate's
// distance, as in nanoflann's own 1-NN search; before a candidate exists it is r2 enlarged as in
// InclusiveRadiusSet, so that a point exactly at the cap is still found.
class NearestWithinSet {
 public:
  NearestWithinSet(float r2, Neighbor seed)
      : r2_(r2),
        worst_(seed.index >= 0 ? seed.squared_distance_mm2
                               : std::nextafter(r2 * (1.0f + 1e-5f), std::numeric_limits<float>::infinity())),
        seed_(seed) {}
  size_t size() const { return 1; }
  bool full() const { return true; }
  bool addPoint(float dist, uint32_t position) {
    if (dist < worst_ && dist <= r2_) {
      worst_ = dist;
      position_ = int64_t(position);
    }
    return true;
  }
  float worstDist() const { return worst_; }
  // The answer as a leaf-order position (>= 0), or the seed when nothing closer turned up.
  int64_t position() const { return position_; }
  const Neighbor& seed() const { return seed_; }

 private:
  float r2_;
  float worst_;
  Neighbor seed_;
  int64_t position_ = -1;
};

bool closer(const Neighbor& a, const Neighbor& b) {
  return a.squared_distance_mm2 < b.squared_distance_mm2 ||
         (a.squared_distance_mm2 == b.squared_distance_mm2 && a.index < b.index);
}

// Runs body(begin, end) over [0, rows) in `threads` contiguous chunks. Chunks rather than interleaving so
// neighbouring queries (scan order is spatially coherent) share cache on one thread.
template <class Body>
void parallel_rows(int64_t rows, int threads, const Body& body) {
  if (threads <= 0) threads = int(std::max(1u, std::thread::hardware_concurrency()));
  // Below ~1k queries per thread, starting threads costs more than it saves.
  const int64_t useful = std::max<int64_t>(1, rows / 1024);
  threads = int(std::min<int64_t>(threads, useful));
  if (threads <= 1) {
    body(int64_t(0), rows);
    return;
  }
  std::vector<std::thread> pool;
  pool.reserve(size_t(threads));
  const int64_t chunk = (rows + threads - 1) / threads;
  for (int t = 0; t < threads; ++t) {
    const int64_t begin = t * chunk;
    const int64_t end = std::min(rows, begin + chunk);
    if (begin >= end) break;
    pool.emplace_back([&body, begin, end] { body(begin, end); });
  }
  for (auto& th : pool) th.join();
}

}  // namespace

struct KdTree::Impl {
  MatrixX3f points;  // as given, for points()
  // The points again, permuted into the tree's leaf order, and original[i] = the input row of leaf_points
  // row i. FLANN's KDTreeSingleIndex does the same (`reorder`): a leaf's points become one contiguous block
  // instead of N scattered rows. Without it FLANN answered 300k-point queries ~1.5x faster in one run;
  // with it the two are level within this machine's noise (docs/dependencies.md). Costs 16 B a point.
  MatrixX3f leaf_points;
  std::vector<int32_t> original;
  PointRows rows;
  // nanoflann keeps a reference to `rows`, which points into `leaf_points`: all live in this heap object,
  // so moving the KdTree (moving the unique_ptr) never invalidates them.
  std::unique_ptr<Index> index;

  Impl(MatrixX3f&& p, const KdTreeParams& params) : points(std::move(p)) {
    assert(points.rows() <= std::numeric_limits<int32_t>::max());
    assert(params.leaf_max_size >= 1);
    const size_t n = size_t(points.rows());
    if (n == 0) return;
    rows = {points.data(), n};
    index = std::make_unique<Index>(
        3, rows, nanoflann::KDTreeSingleIndexAdaptorParams(size_t(std::max(1, params.leaf_max_size))));
    // Reorder: nodes hold split values and offsets into vAcc, never point data, so after permuting the
    // points into vAcc order, vAcc becomes the identity and the tree is unchanged.
    original.resize(n);
    leaf_points.resize(points.rows(), 3);
    for (size_t i = 0; i < n; ++i) {
      const uint32_t row = index->vAcc[i];
      original[i] = int32_t(row);
      leaf_points.row(int64_t(i)) = points.row(int64_t(row));
      index->vAcc[i] = uint32_t(i);
    }
    rows.data = leaf_points.data();
  }

  int knn(const float* q, int k, int32_t* idx, float* d2) const {
    const int n = int(std::min<int64_t>(k, points.rows()));
    if (n <= 0 || !index) return 0;
    nanoflann::KNNResultSet<float, int32_t, size_t> set{static_cast<size_t>(n)};
    set.init(idx, d2);
    index->findNeighbors(set, q, nanoflann::SearchParams());
    const int found = int(set.size());
    for (int j = 0; j < found; ++j) idx[j] = original[size_t(idx[j])];
    return found;
  }

  Neighbor nearest_within(const float* q, float max_distance_mm, int32_t hint) const {
    if (!index || !(max_distance_mm >= 0.0f)) return {};
    const float r2 = max_distance_mm * max_distance_mm;
    Neighbor seed;
    if (hint >= 0 && hint < points.rows()) {
      // Summed in L2_Simple_Adaptor's order, so the seed compares bit-equal with the tree's own distances.
      float d2 = 0.0f;
      for (int c = 0; c < 3; ++c) {
        const float diff = q[c] - points(hint, c);
        d2 += diff * diff;
      }
      if (d2 <= r2) seed = {hint, d2};
    }
    NearestWithinSet set(r2, seed);
    index->findNeighbors(set, q, nanoflann::SearchParams());
    if (set.position() >= 0) return {original[size_t(set.position())], set.worstDist()};
    return set.seed();
  }

  int radius(const float* q, float radius_mm, std::vector<Neighbor>& out, bool sorted) const {
    out.clear();
    if (!index || !(radius_mm >= 0.0f)) return 0;
    InclusiveRadiusSet set(radius_mm * radius_mm, original.data(), out);
    index->findNeighbors(set, q, nanoflann::SearchParams());
    if (sorted) std::sort(out.begin(), out.end(), closer);
    return int(out.size());
  }
};

KdTree::KdTree() : KdTree(MatrixX3f()) {}
KdTree::KdTree(const MatrixX3f& points, const KdTreeParams& params)
    : impl_(std::make_unique<Impl>(MatrixX3f(points), params)) {}
KdTree::KdTree(MatrixX3f&& points, const KdTreeParams& params)
    : impl_(std::make_unique<Impl>(std::move(points), params)) {}
KdTree::~KdTree() = default;
KdTree::KdTree(KdTree&&) noexcept = default;
KdTree& KdTree::operator=(KdTree&&) noexcept = default;

// A moved-from tree has no Impl; treat it as empty rather than crash.
int64_t KdTree::size() const { return impl_ ? impl_->points.rows() : 0; }

const MatrixX3f& KdTree::points() const {
  static const MatrixX3f kEmpty;
  return impl_ ? impl_->points : kEmpty;
}

size_t KdTree::memory_bytes() const {
  if (!impl_) return 0;
  size_t bytes = sizeof(Impl) + size_t(impl_->points.size() + impl_->leaf_points.size()) * sizeof(float) +
                 impl_->original.size() * sizeof(int32_t);
  if (impl_->index) bytes += sizeof(Index) + impl_->index->usedMemory(*impl_->index);
  return bytes;
}

Neighbor KdTree::nearest(const Eigen::Vector3f& query) const {
  Neighbor best;
  if (impl_) impl_->knn(query.data(), 1, &best.index, &best.squared_distance_mm2);
  return best;
}

Neighbor KdTree::nearest_within(const Eigen::Vector3f& query, float max_distance_mm, int32_t hint) const {
  return impl_ ? impl_->nearest_within(query.data(), max_distance_mm, hint) : Neighbor{};
}

int KdTree::knn(const Eigen::Vector3f& query, int k, std::vector<int32_t>& out_indices,
                std::vector<float>& out_sq_dists_mm2) const {
  const size_t n = size_t(std::max<int64_t>(0, std::min<int64_t>(k, size())));
  out_indices.resize(n);
  out_sq_dists_mm2.resize(n);
  if (n == 0) return 0;
  const int found = impl_->knn(query.data(), int(n), out_indices.data(), out_sq_dists_mm2.data());
  out_indices.resize(size_t(found));
  out_sq_dists_mm2.resize(size_t(found));
  return found;
}

int KdTree::radius(const Eigen::Vector3f& query, float radius_mm, std::vector<Neighbor>& out, bool sorted) const {
  out.clear();
  return impl_ ? impl_->radius(query.data(), radius_mm, out, sorted) : 0;
}

void KdTree::nearest(const MatrixX3f& queries, Eigen::VectorXi& out_indices, Eigen::VectorXf& out_sq_dists_mm2,
                     int threads) const {
  const int64_t q = queries.rows();
  out_indices.setConstant(q, -1);
  out_sq_dists_mm2.setConstant(q, std::numeric_limits<float>::infinity());
  if (empty()) return;
  static_assert(std::is_same_v<Eigen::VectorXi::Scalar, int32_t>);
  parallel_rows(q, threads, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      impl_->knn(queries.row(i).data(), 1, &out_indices[i], &out_sq_dists_mm2[i]);
    }
  });
}

void KdTree::knn(const MatrixX3f& queries, int k, MatrixXiR& out_indices, MatrixXfR& out_sq_dists_mm2,
                 int threads) const {
  const int64_t q = queries.rows();
  const int64_t cols = std::max<int64_t>(0, std::min<int64_t>(k, size()));
  // Pre-filled so that a row the search cannot fill (a query so far away that its squared distance
  // overflows float) reads as "none" rather than as uninitialised memory.
  out_indices.setConstant(q, cols, -1);
  out_sq_dists_mm2.setConstant(q, cols, std::numeric_limits<float>::infinity());
  if (cols == 0) return;
  parallel_rows(q, threads, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) {
      impl_->knn(queries.row(i).data(), int(cols), out_indices.row(i).data(), out_sq_dists_mm2.row(i).data());
    }
  });
}

void KdTree::radius(const MatrixX3f& queries, float radius_mm, std::vector<std::vector<Neighbor>>& out,
                    bool sorted, int threads) const {
  const int64_t q = queries.rows();
  out.assign(size_t(q), {});
  if (empty()) return;
  parallel_rows(q, threads, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) impl_->radius(queries.row(i).data(), radius_mm, out[size_t(i)], sorted);
  });
}

Neighbor brute_force_nearest(const MatrixX3f& points, const Eigen::Vector3f& query) {
  Neighbor best;
  for (int64_t i = 0; i < points.rows(); ++i) {
    // ((0 + dx²) + dy²) + dz², the order nanoflann's L2_Simple_Adaptor sums in.
    float d2 = 0.0f;
    for (int c = 0; c < 3; ++c) {
      const float diff = query[c] - points(i, c);
      d2 += diff * diff;
    }
    if (d2 < best.squared_distance_mm2) best = {int32_t(i), d2};
  }
  return best;
}

}  // namespace meshreel
