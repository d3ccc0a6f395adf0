// The vertex shader's reconstruction (reconstruct_vertex, the same arithmetic as shaders/surface.vert)
// against the core's CPU decode, on a synthetic animation. No GL needed.
#include "meshreel/render/gpu_animation.h"

#include <gtest/gtest.h>

#include <cmath>

#include "meshreel/compressed_animation.h"
#include "meshreel/pca_codec.h"

namespace meshreel::render {
namespace {

Animation wave(int n, int frames) {
  Animation anim;
  anim.topology.V.resize(n * n, 3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) anim.topology.V.row(y * n + x) << 10.0f * x, 10.0f * y, 0.0f;
  }
  for (int f = 0; f < frames; ++f) {
    MatrixX3f V = anim.topology.V;
    for (int i = 0; i < V.rows(); ++i) {
      V(i, 2) = 20.0f * std::sin(0.3f * V(i, 0) / 10.0f + 0.4f * f) + 3.0f * std::cos(0.2f * V(i, 1) / 10.0f * f);
      V(i, 0) += 2.0f * f;
    }
    anim.frames.push_back(V);
  }
  return anim;
}

TEST(GpuAnimation, ShaderFormulaEqualsTheCpuDecode) {
  const Animation anim = wave(12, 9);
  PcaParams p;
  p.components = 5;
  auto pca = pca_compress(anim, p);
  ASSERT_TRUE(pca.ok());
  const CompressedAnimation c = make_compressed(anim, pca->pca);
  const Animation decoded = decode_animation(c);
  ASSERT_EQ(decoded.num_frames(), 9);
  for (int64_t f = 0; f < decoded.num_frames(); ++f) {
    const MatrixX3f gpu = reconstruct_frame(c.pca, f);
    ASSERT_EQ(gpu.rows(), decoded.frames[static_cast<size_t>(f)].rows());
    EXPECT_LT((gpu - decoded.frames[static_cast<size_t>(f)]).cwiseAbs().maxCoeff(), 1e-3f) << "frame " << f;
  }
  // And one vertex by hand: m + sum_k C[k, v] * EVn[3f + axis, k].
  const int64_t f = 4, v = 17;
  Eigen::Vector3f by_hand(c.pca.mean[3 * f], c.pca.mean[3 * f + 1], c.pca.mean[3 * f + 2]);
  for (int k = 0; k < c.pca.basis.cols(); ++k) {
    for (int a = 0; a < 3; ++a) by_hand[a] += c.pca.coeffs(k, v) * c.pca.basis(3 * f + a, k);
  }
  EXPECT_LT((reconstruct_vertex(c.pca, f, v) - by_hand).norm(), 1e-4f);
}

}  // namespace
}  // namespace meshreel::render
