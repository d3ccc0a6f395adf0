// Playback decoding and CompressedAnimation helpers. The per-frame product is (V x n) * (n x 3): one pass
// over the coefficients, which stay in cache-friendly vertex-major order.
#include "meshreel/playback.h"

namespace meshreel {

Animation decode_animation(const CompressedAnimation& c) {
  Animation a;
  a.topology = c.topology;
  a.fps = c.fps;
  a.head_poses = c.head_poses;
  const MatrixXfR D = pca_reconstruct(c.pca);
  const int64_t F = c.pca.num_frames();
  a.frames.reserve(size_t(F));
  for (int64_t f = 0; f < F; ++f) a.frames.push_back(frame_of(D, f));
  if (F > 0) a.topology.V = a.frames[0];
  return a;
}

CompressedAnimation make_compressed(const Animation& animation, PcaBasis pca) {
  CompressedAnimation c;
  c.topology.F = animation.topology.F;
  c.topology.UV = animation.topology.UV;
  c.topology.FUV = animation.topology.FUV;
  c.topology.material = animation.topology.material;
  c.topology.source_polygon_count = animation.topology.source_polygon_count;
  c.topology.V = animation.frames.empty() ? animation.topology.V : animation.frames[0];
  c.fps = animation.fps;
  c.head_poses = animation.head_poses;
  c.pca = std::move(pca);
  return c;
}

PlaybackDecoder::PlaybackDecoder(const CompressedAnimation& c)
    : frames_(c.pca.num_frames()), Ct_(c.pca.coeffs.transpose()), basis_(c.pca.basis), mean_(c.pca.mean),
      F_(c.topology.F), split_(split_seams(c.topology)) {}

void PlaybackDecoder::decode_positions(int64_t f, MatrixX3f& V) const {
  assert(f >= 0 && f < frames_);
  const Eigen::Index n = basis_.cols();
  if (V.rows() != Ct_.rows()) V.resize(Ct_.rows(), 3);
  const Eigen::Matrix<float, Eigen::Dynamic, 3> B = basis_.middleRows(3 * f, 3).transpose();  // n x 3
  if (n > 0) {
    V.noalias() = Ct_ * B;
  } else {
    V.setZero();
  }
  V.rowwise() += mean_.segment(3 * f, 3).transpose();
}

void PlaybackDecoder::decode_split(int64_t f, MatrixX3f& positions, MatrixX3f& normals) {
  decode_positions(f, scratch_);
  const MatrixX3f N = vertex_normals(scratch_, F_);
  const Eigen::Index S = Eigen::Index(split_.source_vertex.size());
  positions.resize(S, 3);
  normals.resize(S, 3);
  for (Eigen::Index i = 0; i < S; ++i) {
    positions.row(i) = scratch_.row(split_.source_vertex[size_t(i)]);
    normals.row(i) = N.row(split_.source_vertex[size_t(i)]);
  }
}

}  // namespace meshreel
