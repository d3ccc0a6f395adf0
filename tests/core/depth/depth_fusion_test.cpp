#include "meshreel/depth_fusion.h"

#include <gtest/gtest.h>

#include <cmath>

#include "meshreel/depth_bilateral_filter.h"
#include "meshreel/depth_mesh.h"
#include "meshreel/virtual_depth_camera.h"

namespace meshreel {
namespace {

// A 3 x 3 m plane facing the camera at z mm (it fills the view: no silhouette, no flying pixels).
Mesh plane(double z) {
  Mesh m;
  m.V.resize(4, 3);
  m.V << -1500, -1500, float(z), 1500, -1500, float(z), 1500, 1500, float(z), -1500, 1500, float(z);
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;
  return m;
}

std::vector<DepthFrame> noisy_frames(int n, double z) {
  const Mesh m = plane(z);
  std::vector<DepthFrame> out;
  for (int i = 0; i < n; ++i) {
    VirtualDepthCameraParams p;
    p.intrinsics.width = 160;
    p.intrinsics.height = 120;
    p.intrinsics.fx = p.intrinsics.fy = 131.25;
    p.intrinsics.cx = 79.5;
    p.intrinsics.cy = 59.5;
    p.random_dropout_fraction = 0.0;
    p.seed = 100 + static_cast<uint64_t>(i);
    out.push_back(render_depth(m.V, m.F, Eigen::Isometry3d::Identity(), p).frame);
  }
  return out;
}

// Per-pixel error spread of the combined frame against the true plane depth, in mm, away from the plane's
// silhouette (where the sensor model adds flying pixels on purpose).
double rms_error(const DepthFusionResult& r, double z) {
  double s = 0;
  int64_t n = 0;
  for (int v = 30; v < 90; ++v)
    for (int u = 40; u < 120; ++u) {
      const float d = r.depth_mm[static_cast<size_t>(v) * 160 + u];
      if (d <= 0) continue;
      s += (d - z) * (d - z);
      ++n;
    }
  return n > 1000 ? std::sqrt(s / static_cast<double>(n)) : 1e9;
}

TEST(DepthFusion, NoiseFallsAsOneOverSqrtN) {
  const double z = 1500;  // sigma_z ~ 3.5 mm: well above the 1 mm quantisation
  const auto frames = noisy_frames(25, z);
  DepthFusionParams p;
  p.min_valid_samples = 1;
  auto one = fuse_depth_frames({frames[0]}, p);
  ASSERT_TRUE(one.ok());
  const double s1 = rms_error(*one, z);
  EXPECT_NEAR(s1, kinect_axial_sigma_mm(z), 0.6);
  for (int n : {4, 9, 25}) {
    auto r = fuse_depth_frames(std::vector<DepthFrame>(frames.begin(), frames.begin() + n), p);
    ASSERT_TRUE(r.ok());
    const double ratio = rms_error(*r, z) / s1;
    EXPECT_NEAR(ratio, 1.0 / std::sqrt(n), 0.25 / std::sqrt(n)) << "N = " << n;
    EXPECT_EQ(r->frame.depth_units_per_metre, 10000);
  }
  // The median is robust but less efficient: between 1/sqrt(N) and 1.4/sqrt(N).
  p.method = DepthFusionMethod::Median;
  auto med = fuse_depth_frames(std::vector<DepthFrame>(frames.begin(), frames.begin() + 25), p);
  ASSERT_TRUE(med.ok());
  const double rm = rms_error(*med, z) / s1;
  EXPECT_GT(rm, 0.9 / 5);
  EXPECT_LT(rm, 1.5 / 5);
}

TEST(DepthFusion, OutliersAndMinimumSamples) {
  DepthFrame f;
  f.intrinsics.width = 2;
  f.intrinsics.height = 1;
  std::vector<DepthFrame> frames;
  const uint16_t a[] = {1000, 1001, 999, 1000, 3000};  // a flying pixel at 3000
  for (uint16_t v : a) {
    f.depth = {v, static_cast<uint16_t>(v == 3000 ? 0 : 0)};
    frames.push_back(f);
  }
  frames[0].depth[1] = 800;
  frames[1].depth[1] = 801;  // only two valid samples at pixel 1
  auto r = fuse_depth_frames(frames);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->depth_mm[0], 1000.0, 0.01);  // the outlier is not averaged in
  EXPECT_EQ(r->depth_mm[1], 0.0f);            // 2 < min_valid_samples = 3
  EXPECT_EQ(r->valid_count[1], 2);
  DepthFusionParams p;
  p.max_depth_mm = 900;
  p.min_valid_samples = 2;
  r = fuse_depth_frames(frames, p);
  EXPECT_EQ(r->depth_mm[0], 0.0f);
  EXPECT_NEAR(r->depth_mm[1], 800.5, 0.01);
  frames[2].intrinsics.width = 1;
  frames[2].depth = {1};
  EXPECT_FALSE(fuse_depth_frames(frames).ok());
}

TEST(DepthMesh, GridMeshFacesTheCameraAndCutsDepthJumps) {
  DepthFrame f;
  f.intrinsics.width = 20;
  f.intrinsics.height = 10;
  f.depth.assign(200, 1000);
  for (int v = 0; v < 10; ++v)
    for (int u = 10; u < 20; ++u) f.depth[static_cast<size_t>(v) * 20 + u] = 1500;  // a step
  f.depth[5 * 20 + 3] = 0;  // a hole
  const OrganizedPointCloud pc = back_project(f);
  const Mesh m = grid_mesh(pc);
  // Two halves of 10 x 10 pixels: 2 x 81 quads of 2 triangles; each of the 4 quads at the hole keeps the one
  // triangle that avoids it (the split takes the other diagonal).
  EXPECT_EQ(m.F.rows(), 2 * 2 * 81 - 4);
  for (Eigen::Index t = 0; t < m.F.rows(); ++t) {
    const Eigen::Vector3f a = m.V.row(m.F(t, 0)), b = m.V.row(m.F(t, 1)), c = m.V.row(m.F(t, 2));
    EXPECT_LT((b - a).cross(c - a).z(), 0.f);  // counter-clockwise seen from the camera: normal towards it
    EXPECT_LT(std::abs(a.z() - b.z()) + std::abs(a.z() - c.z()), 1.f);  // nothing across the step
  }
}

TEST(DepthBilateral, SmoothsSurfacesKeepsEdges) {
  const int W = 40, H = 20;
  std::vector<float> d(W * H);
  uint32_t s = 1;
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      s = s * 1664525u + 1013904223u;
      const float noise = (static_cast<float>(s >> 8) / 16777216.f - 0.5f) * 4.f;
      d[static_cast<size_t>(v * W + u)] = (u < 20 ? 800.f : 1200.f) + noise;
    }
  const std::vector<float> f = bilateral_filter_depth(d, W, H);
  double var_in = 0, var_out = 0;
  for (int v = 2; v < H - 2; ++v)
    for (int u = 2; u < 16; ++u) {
      var_in += std::pow(d[static_cast<size_t>(v * W + u)] - 800, 2);
      var_out += std::pow(f[static_cast<size_t>(v * W + u)] - 800, 2);
    }
  EXPECT_LT(var_out, 0.2 * var_in);
  for (int v = 0; v < H; ++v) {
    EXPECT_NEAR(f[static_cast<size_t>(v * W + 19)], 800, 3);   // the edge stays sharp
    EXPECT_NEAR(f[static_cast<size_t>(v * W + 20)], 1200, 3);
  }
}

}  // namespace
}  // namespace meshreel
