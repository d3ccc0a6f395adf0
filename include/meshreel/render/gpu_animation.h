// GPU playback of a PCA-compressed animation (pca_codec.h): frame f of vertex v is
//   x_v(f) = m[3f..3f+2] + sum_k C[k, v] * (EVn[3f, k], EVn[3f+1, k], EVn[3f+2, k]).
// The coefficients C (n x V) and the whole basis EVn (3F x n) are uploaded once, as two buffer textures;
// a frame change sets one uniform int and the frame's mean, so playback uploads nothing per frame. The
// vertex shader (shaders/surface.vert, u_animated) evaluates the sum above; reconstruct_vertex() is the same
// arithmetic on the CPU, for tests and for the comparison path.
//
// Normals: the GPU path shades with screen-space derivative normals (dFdx/dFdy of the view-space position in
// surface.frag): nothing per frame on the CPU, faceted look. The CPU path (PlaybackDecoder-style decode plus
// GpuMesh::update_positions) gives smooth per-vertex normals at O(#F) per frame.
#pragma once

#include <cstdint>

#include "meshreel/pca_codec.h"
#include "meshreel/types.h"

namespace meshreel::render {

// The shader's reconstruction for one vertex, in the same order of operations (float).
Eigen::Vector3f reconstruct_vertex(const PcaBasis& pca, int64_t frame, int64_t vertex);
// All vertices of a frame (#V x 3) by reconstruct_vertex.
MatrixX3f reconstruct_frame(const PcaBasis& pca, int64_t frame);

class GpuAnimation {
 public:
  GpuAnimation() = default;
  ~GpuAnimation();
  GpuAnimation(const GpuAnimation&) = delete;
  GpuAnimation& operator=(const GpuAnimation&) = delete;

  // Uploads C and EVn; needs a current GL context.
  void upload(const PcaBasis& pca);
  // Binds the coefficient and basis buffer textures to the given texture units.
  void bind(int coefficient_unit, int basis_unit) const;

  bool empty() const { return components_ == 0; }
  int components() const { return components_; }
  int64_t frames() const { return frames_; }
  int64_t vertices() const { return vertices_; }
  // Frame f's mean (the translation part of the trajectory), for the u_mean uniform.
  Eigen::Vector3f mean(int64_t frame) const;

  uint64_t revision = 0;

 private:
  void release();
  unsigned coeff_buffer_ = 0, coeff_texture_ = 0, basis_buffer_ = 0, basis_texture_ = 0;
  int components_ = 0;
  int64_t frames_ = 0, vertices_ = 0;
  VectorXf mean_;
};

}  // namespace meshreel::render
