// Small synthetic animations for the codec tests.
#pragma once

#include <cmath>
#include <random>

#include "meshreel/animation.h"

namespace meshreel::test {

// A (n+1) x (n+1) grid of vertices (mm) with triangles and per-vertex UVs.
inline Mesh grid_mesh(int n, float spacing_mm = 2.0f) {
  Mesh m;
  const int w = n + 1;
  m.V.resize(w * w, 3);
  m.UV.resize(w * w, 2);
  for (int y = 0; y < w; ++y)
    for (int x = 0; x < w; ++x) {
      m.V.row(y * w + x) = Eigen::RowVector3f(x * spacing_mm, y * spacing_mm, 0.0f);
      m.UV.row(y * w + x) = Eigen::RowVector2f(float(x) / n, float(y) / n);
    }
  m.F.resize(2 * n * n, 3);
  int f = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int a = y * w + x, b = a + 1, c = a + w, d = c + 1;
      m.F.row(f++) = Eigen::RowVector3i(a, b, d);
      m.F.row(f++) = Eigen::RowVector3i(a, d, c);
    }
  m.FUV = m.F;
  m.source_polygon_count = m.F.rows();
  return m;
}

// An animation whose 3F x V trajectory matrix has rank `rank` (>= 2): D = U * W with W's first two rows the
// grid's x and y (so it still looks like a grid) and smooth wave fields after them, U smooth in time.
inline Animation rank_k_animation(int grid, int frames, int rank, uint32_t seed = 7) {
  Animation a;
  a.topology = grid_mesh(grid);
  std::mt19937 rng(seed);
  std::normal_distribution<float> nd;
  const Eigen::Index V = a.topology.V.rows();
  Eigen::MatrixXf W(rank, V);
  W.row(0) = a.topology.V.col(0).transpose();
  if (rank > 1) W.row(1) = a.topology.V.col(1).transpose();
  for (int k = 2; k < rank; ++k) {
    const float fx = 0.05f + 0.1f * std::abs(nd(rng)), fy = 0.05f + 0.1f * std::abs(nd(rng)), ph = nd(rng);
    for (Eigen::Index v = 0; v < V; ++v) {
      W(k, v) = 3.0f * std::sin(fx * a.topology.V(v, 0) + ph) * std::cos(fy * a.topology.V(v, 1));
    }
  }
  Eigen::MatrixXf U(3 * frames, rank);
  std::vector<float> ph(size_t(3 * rank));
  for (float& p : ph) p = nd(rng);
  for (int f = 0; f < frames; ++f)
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < rank; ++k) {
        const float wave = std::sin(0.1f * float(f) * float(k + 1) + ph[size_t(3 * k + c)]);
        U(3 * f + c, k) = (k == c && k < 2 ? 1.0f : 0.0f) + (k < 2 ? 0.05f : 1.0f) * wave;
      }
  const Eigen::MatrixXf D = U * W;
  for (int f = 0; f < frames; ++f) a.frames.push_back(D.middleRows(3 * f, 3).transpose());
  return a;
}

inline std::string shared_data(const std::string& rel) { return std::string(MESHREEL_SHARED_DATA_DIR) + "/" + rel; }

}  // namespace meshreel::test
