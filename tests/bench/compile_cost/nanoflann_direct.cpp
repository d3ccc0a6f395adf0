// nanoflann used directly: build a 3-D tree over float points and run a k-NN query.
#include <nanoflann.hpp>

#include <cstdint>
#include <vector>

namespace {
struct Rows {
  const float* data;
  size_t count;
  size_t kdtree_get_point_count() const { return count; }
  float kdtree_get_pt(uint32_t i, size_t d) const { return data[3 * size_t(i) + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const { return false; }
};
using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Rows>, Rows, 3, uint32_t>;
}  // namespace

size_t knn(const std::vector<float>& pts, const float* q, uint32_t* idx, float* d2) {
  Rows rows{pts.data(), pts.size() / 3};
  Index index(3, rows, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  return index.knnSearch(q, 10, idx, d2);
}
