// Private nearest-neighbour index over a #N x 3 float point list: a raw-pointer view of the shared
// meshreel::KdTree (meshreel/kdtree.h), kept so that the solvers pass float pointers without copies.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "meshreel/types.h"

namespace meshreel::detail {

class NnIndex {
 public:
  // Keeps a copy of the points; the index stays valid when the caller's matrix goes away.
  explicit NnIndex(const MatrixX3f& points);
  ~NnIndex();
  NnIndex(const NnIndex&) = delete;
  NnIndex& operator=(const NnIndex&) = delete;

  int64_t size() const;
  const MatrixX3f& points() const;
  // Index of the closest point and its squared distance (mm^2); -1 when the index is empty.
  int32_t nearest(const float* query, float* dist2) const;
  // The closest within max_dist (mm, inclusive), -1 when none; hint: a point believed close, or -1
  // (KdTree::nearest_within).
  int32_t nearest_within(const float* query, float max_dist, int32_t hint, float* dist2) const;
  // The k closest (fewer when the index is smaller), sorted by distance. Returns how many were found.
  int knn(const float* query, int k, int32_t* indices, float* dist2) const;
  // Every point within `radius` (not squared), unsorted.
  void radius(const float* query, float radius, std::vector<int32_t>& indices) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace meshreel::detail
