// CPU playback decoding as the thesis viewer did it: frame f is EVn rows 3f..3f+2 times C plus the mean,
// per-frame vertex normals accumulated from face normals in O(#F), and the texture-seam split done once so
// that each frame only gathers positions and normals onto the split vertices.
#pragma once

#include "meshreel/compressed_animation.h"

namespace meshreel {

class PlaybackDecoder {
 public:
  explicit PlaybackDecoder(const CompressedAnimation& compressed);

  int64_t num_frames() const { return frames_; }
  int64_t num_vertices() const { return Ct_.rows(); }
  const SeamSplit& split() const { return split_; }

  // Frame f's positions (#V x 3, mm). `V` is resized only when its shape differs.
  void decode_positions(int64_t f, MatrixX3f& V) const;
  // Positions and normals on the split vertices (#S x 3 each), ready to upload.
  void decode_split(int64_t f, MatrixX3f& positions, MatrixX3f& normals);

 private:
  int64_t frames_ = 0;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> Ct_;  // V x n: C transposed
  MatrixXfR basis_;
  VectorXf mean_;
  MatrixX3i F_;
  SeamSplit split_;
  MatrixX3f scratch_;
};

}  // namespace meshreel
