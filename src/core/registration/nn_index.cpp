// nanoflann (Blanco & Rai 2014) k-d tree behind meshreel::detail::NnIndex.
#include "registration/nn_index.h"

#include <nanoflann.hpp>

namespace meshreel::detail {

namespace {

struct CloudAdaptor {
  const MatrixX3f* P = nullptr;
  size_t kdtree_get_point_count() const { return static_cast<size_t>(P->rows()); }
  float kdtree_get_pt(size_t i, size_t d) const { return (*P)(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d)); }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, CloudAdaptor>, CloudAdaptor, 3,
                                                 uint32_t>;

}  // namespace

struct NnIndex::Impl {
  MatrixX3f P;
  CloudAdaptor adaptor;
  std::unique_ptr<Tree> tree;
};

NnIndex::NnIndex(const MatrixX3f& points) : impl_(std::make_unique<Impl>()) {
  impl_->P = points;
  impl_->adaptor.P = &impl_->P;
  if (impl_->P.rows() > 0) {
    impl_->tree = std::make_unique<Tree>(3, impl_->adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    impl_->tree->buildIndex();
  }
}

NnIndex::~NnIndex() = default;

int64_t NnIndex::size() const { return impl_->P.rows(); }
const MatrixX3f& NnIndex::points() const { return impl_->P; }

int32_t NnIndex::nearest(const float* query, float* dist2) const {
  if (!impl_->tree) return -1;
  uint32_t idx = 0;
  float d2 = 0.0f;
  nanoflann::KNNResultSet<float, uint32_t> rs(1);
  rs.init(&idx, &d2);
  impl_->tree->findNeighbors(rs, query, nanoflann::SearchParams(32, 0.0f, false));
  if (dist2) *dist2 = d2;
  return static_cast<int32_t>(idx);
}

int NnIndex::knn(const float* query, int k, int32_t* indices, float* dist2) const {
  if (!impl_->tree || k <= 0) return 0;
  std::vector<uint32_t> idx(static_cast<size_t>(k));
  std::vector<float> d2(static_cast<size_t>(k));
  const size_t n = impl_->tree->knnSearch(query, static_cast<size_t>(k), idx.data(), d2.data());
  for (size_t i = 0; i < n; ++i) {
    indices[i] = static_cast<int32_t>(idx[i]);
    if (dist2) dist2[i] = d2[i];
  }
  return static_cast<int>(n);
}

void NnIndex::radius(const float* query, float radius, std::vector<int32_t>& indices) const {
  indices.clear();
  if (!impl_->tree) return;
  std::vector<std::pair<uint32_t, float>> matches;
  impl_->tree->radiusSearch(query, radius * radius, matches, nanoflann::SearchParams(32, 0.0f, false));
  indices.reserve(matches.size());
  for (const auto& m : matches) indices.push_back(static_cast<int32_t>(m.first));
}

}  // namespace meshreel::detail
