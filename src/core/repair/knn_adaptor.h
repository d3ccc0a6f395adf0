// Private k-nearest-neighbour search over a #N x 3 float point list, through nanoflann. Kept behind this
// small interface so that the project's own k-d tree wrapper (another branch) can replace it in one place.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include <nanoflann.hpp>

#include "meshreel/types.h"

namespace meshreel::repair_detail {

class KnnIndex {
 public:
  // `points` must outlive the index (it is referenced, not copied).
  explicit KnnIndex(const MatrixX3f& points) : adaptor_{&points}, tree_(3, adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(16)) {}

  // Up to k nearest points to `q` (the point itself included when it is in the set), nearest first.
  // Returns how many were found; `idx` and `dist2` (squared distances) are resized to that.
  size_t knn(const float* q, size_t k, std::vector<uint32_t>& idx, std::vector<float>& dist2) const {
    idx.resize(k);
    dist2.resize(k);
    const size_t n = tree_.knnSearch(q, k, idx.data(), dist2.data());
    idx.resize(n);
    dist2.resize(n);
    return n;
  }

  // Squared distance to the nearest point.
  float nearest_dist2(const float* q) const {
    uint32_t i = 0;
    float d2 = 0.0f;
    tree_.knnSearch(q, 1, &i, &d2);
    return d2;
  }

 private:
  struct Adaptor {
    const MatrixX3f* P;
    size_t kdtree_get_point_count() const { return size_t(P->rows()); }
    float kdtree_get_pt(size_t i, size_t d) const { return (*P)(Eigen::Index(i), Eigen::Index(d)); }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
  };
  using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>, Adaptor, 3, uint32_t>;
  Adaptor adaptor_;
  Tree tree_;
};

}  // namespace meshreel::repair_detail
