// meshreel::detail::NnIndex: the registration solvers' raw-pointer view of the shared meshreel::KdTree
// (include/meshreel/kdtree.h), so that the project has one k-d tree and one nanoflann instantiation.
#include "registration/nn_index.h"

#include "meshreel/kdtree.h"

namespace meshreel::detail {

struct NnIndex::Impl {
  KdTree tree;
};

NnIndex::NnIndex(const MatrixX3f& points) : impl_(std::make_unique<Impl>(Impl{KdTree(points)})) {}

NnIndex::~NnIndex() = default;

int64_t NnIndex::size() const { return impl_->tree.size(); }
const MatrixX3f& NnIndex::points() const { return impl_->tree.points(); }

int32_t NnIndex::nearest(const float* query, float* dist2) const {
  const Neighbor n = impl_->tree.nearest(Eigen::Vector3f(query[0], query[1], query[2]));
  if (dist2) *dist2 = n.squared_distance_mm2;
  return n.index;
}

int32_t NnIndex::nearest_within(const float* query, float max_dist, int32_t hint, float* dist2) const {
  const Neighbor n = impl_->tree.nearest_within(Eigen::Vector3f(query[0], query[1], query[2]), max_dist, hint);
  if (dist2) *dist2 = n.squared_distance_mm2;
  return n.index;
}

int NnIndex::knn(const float* query, int k, int32_t* indices, float* dist2) const {
  thread_local std::vector<int32_t> idx;
  thread_local std::vector<float> d2;
  const int n = impl_->tree.knn(Eigen::Vector3f(query[0], query[1], query[2]), k, idx, d2);
  for (int i = 0; i < n; ++i) {
    indices[i] = idx[static_cast<size_t>(i)];
    if (dist2) dist2[i] = d2[static_cast<size_t>(i)];
  }
  return n;
}

void NnIndex::radius(const float* query, float radius, std::vector<int32_t>& indices) const {
  thread_local std::vector<Neighbor> found;
  indices.clear();
  impl_->tree.radius(Eigen::Vector3f(query[0], query[1], query[2]), radius, found, false);
  indices.reserve(found.size());
  for (const auto& m : found) indices.push_back(m.index);
}

}  // namespace meshreel::detail
