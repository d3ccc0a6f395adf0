// Concrete Eigen types shared by every stage. Row-major so that a #V x 3 block is the same bytes as an
// interleaved xyz array (what files and the GPU want), without a copy.
#pragma once

#include <Eigen/Core>
#include <cstdint>

namespace meshreel {

using MatrixX3f = Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX2f = Eigen::Matrix<float, Eigen::Dynamic, 2, Eigen::RowMajor>;
using MatrixX3i = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixX3d = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using MatrixXfR = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using VectorXf = Eigen::VectorXf;

struct AlignedBox3 {
  Eigen::Vector3f min = Eigen::Vector3f::Zero();
  Eigen::Vector3f max = Eigen::Vector3f::Zero();
  bool empty = true;
  Eigen::Vector3f size() const { return empty ? Eigen::Vector3f::Zero() : Eigen::Vector3f(max - min); }
  Eigen::Vector3f center() const { return empty ? Eigen::Vector3f::Zero() : Eigen::Vector3f(0.5f * (max + min)); }
  float largest_extent() const { return size().maxCoeff(); }
  // Grows to hold `other` too (an empty box is the identity).
  void extend(const AlignedBox3& other) {
    if (other.empty) return;
    if (empty) {
      *this = other;
      return;
    }
    min = min.cwiseMin(other.min);
    max = max.cwiseMax(other.max);
  }
};

// Bounding box of a #N x 3 list of points; empty when N == 0.
AlignedBox3 bounding_box(const MatrixX3f& points);

}  // namespace meshreel
