// FLANN used directly: build an exact single k-d tree over float points and run a k-NN query.
#include <flann/flann.hpp>

#include <vector>

int knn(std::vector<float>& pts, float* q, size_t* idx, float* d2) {
  flann::Matrix<float> data(pts.data(), pts.size() / 3, 3), query(q, 1, 3);
  flann::Matrix<size_t> I(idx, 1, 10);
  flann::Matrix<float> D(d2, 1, 10);
  flann::Index<flann::L2_Simple<float>> index(data, flann::KDTreeSingleIndexParams(10));
  index.buildIndex();
  return index.knnSearch(query, I, D, 10, flann::SearchParams(-1));
}
