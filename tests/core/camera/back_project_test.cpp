// The fast back-projection (ray tables, vectorised row loop, bands of rows on threads, reused output) against
// a straightforward per-pixel reference written the obvious way, on real Kinect-class frames.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "meshreel/depth_frame.h"

namespace meshreel {
namespace {

// One pixel at a time with bounds-checked neighbour reads and Eigen vectors: slow and plainly right.
OrganizedPointCloud reference_back_project(const DepthFrame& frame, const BackProjectParams& params) {
  OrganizedPointCloud out;
  out.intrinsics = frame.intrinsics;
  const int W = frame.width(), H = frame.height(), s = std::max(1, params.stride_px);
  const CameraIntrinsics& K = frame.intrinsics;
  auto z_at = [&](int u, int v) -> float {
    if (u < 0 || v < 0 || u >= W || v >= H) return 0.0f;
    const uint16_t raw = frame.raw(u, v);
    const float d = raw * static_cast<float>(1000.0 / frame.depth_units_per_metre);
    return (raw != 0 && d >= static_cast<float>(params.min_depth_mm) && d <= static_cast<float>(params.max_depth_mm)) ? d : 0.0f;
  };
  auto point = [&](int u, int v, float z) {
    return Eigen::Vector3f(static_cast<float>((u - K.cx) / K.fx) * z, static_cast<float>((v - K.cy) / K.fy) * z, z);
  };
  std::vector<Eigen::Vector3f> P, N;
  out.point_at_pixel.assign(static_cast<size_t>(W) * H, -1);
  const float disc = static_cast<float>(params.discontinuity_fraction);
  for (int v = 0; v < H; v += s) {
    for (int u = 0; u < W; u += s) {
      const float zc = z_at(u, v);
      if (zc <= 0.0f) continue;
      const Eigen::Vector3f c = point(u, v, zc);
      out.point_at_pixel[static_cast<size_t>(v) * W + u] = static_cast<int32_t>(P.size());
      out.pixel_of_point.push_back(v * W + u);
      float zn[4] = {z_at(u + s, v), z_at(u - s, v), z_at(u, v + s), z_at(u, v - s)};
      bool boundary = false;
      for (float& n : zn) {
        if (n <= 0.0f || std::abs(n - zc) > disc * zc) {
          n = 0.0f;
          boundary = true;
        }
      }
      out.boundary.push_back(boundary ? 1 : 0);
      P.push_back(c);
      Eigen::Vector3f dx = Eigen::Vector3f::Zero(), dy = Eigen::Vector3f::Zero();
      if (zn[0] > 0 && zn[1] > 0) dx = point(u + s, v, zn[0]) - point(u - s, v, zn[1]);
      else if (zn[0] > 0) dx = point(u + s, v, zn[0]) - c;
      else if (zn[1] > 0) dx = c - point(u - s, v, zn[1]);
      if (zn[2] > 0 && zn[3] > 0) dy = point(u, v + s, zn[2]) - point(u, v - s, zn[3]);
      else if (zn[2] > 0) dy = point(u, v + s, zn[2]) - c;
      else if (zn[3] > 0) dy = c - point(u, v - s, zn[3]);
      Eigen::Vector3f n = dy.cross(dx);
      n = n.norm() > 1e-12f ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f(-c.normalized());
      if (n.dot(c) > 0) n = -n;
      N.push_back(n);
    }
  }
  out.cloud.P.resize(static_cast<Eigen::Index>(P.size()), 3);
  out.cloud.N.resize(params.estimate_normals ? static_cast<Eigen::Index>(N.size()) : 0, 3);
  for (size_t k = 0; k < P.size(); ++k) {
    out.cloud.P.row(static_cast<Eigen::Index>(k)) = P[k].transpose();
    if (params.estimate_normals) out.cloud.N.row(static_cast<Eigen::Index>(k)) = N[k].transpose();
  }
  return out;
}

void expect_same(const OrganizedPointCloud& fast, const OrganizedPointCloud& ref, const std::string& what) {
  ASSERT_EQ(fast.cloud.size(), ref.cloud.size()) << what;
  ASSERT_GT(ref.cloud.size(), 0) << what;
  // Points are the same products of the same floats: equal to the bit.
  EXPECT_TRUE(fast.cloud.P == ref.cloud.P) << what;
  EXPECT_EQ(fast.pixel_of_point, ref.pixel_of_point) << what;
  EXPECT_EQ(fast.point_at_pixel, ref.point_at_pixel) << what;
  EXPECT_EQ(fast.boundary, ref.boundary) << what;
  ASSERT_EQ(fast.cloud.N.rows(), ref.cloud.N.rows()) << what;
  if (ref.cloud.N.rows() > 0) {
    // Normals: the same formula, summed in another order for the length (1 ulp apart at most seen).
    EXPECT_LT((fast.cloud.N - ref.cloud.N).cwiseAbs().maxCoeff(), 1e-6f) << what;
    EXPECT_LT((fast.cloud.N.rowwise().norm().array() - 1.0f).abs().maxCoeff(), 1e-5f) << what;
  }
  EXPECT_EQ(fast.cloud.C.rows(), 0) << what;
}

std::vector<std::string> real_frames() {
  const std::string dir = std::string(MESHREEL_SHARED_DATA_DIR) + "/depth-frames/pcl-grabber";
  std::vector<std::string> out;
  if (!std::filesystem::exists(dir)) return out;
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    if (e.path().string().ends_with("_depth.tiff")) out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(BackProject, FastPathEqualsReferenceOnRealFrames) {
  const std::vector<std::string> frames = real_frames();
  if (frames.empty()) GTEST_SKIP() << "shared data not found: depth-frames/pcl-grabber";
  CameraIntrinsics K;
  K.cx = 320;
  K.cy = 240;
  for (const std::string& path : frames) {
    auto f = read_depth_image(path, K, 1000);
    ASSERT_TRUE(f.ok()) << f.error().message;
    for (int stride : {1, 2, 3}) {
      for (bool normals : {true, false}) {
        BackProjectParams p;
        p.stride_px = stride;
        p.estimate_normals = normals;
        p.min_depth_mm = 500;  // cut the frame's far background: depth limits matter too
        p.max_depth_mm = 2500;
        const OrganizedPointCloud ref = reference_back_project(*f, p);
        const std::string what = path + " stride " + std::to_string(stride) + (normals ? " normals" : " no normals");
        for (int threads : {1, 2, 3, 0}) {
          p.threads = threads;
          expect_same(back_project(*f, p), ref, what + ", " + std::to_string(threads) + " threads");
        }
      }
    }
  }
}

TEST(BackProject, ReusedOutputGivesTheSameAsAFreshOne) {
  const std::vector<std::string> frames = real_frames();
  if (frames.size() < 2) GTEST_SKIP() << "shared data not found: depth-frames/pcl-grabber";
  CameraIntrinsics K;
  K.cx = 320;
  K.cy = 240;
  auto a = read_depth_image(frames[0], K, 1000);
  auto b = read_depth_image(frames[1], K, 1000);
  ASSERT_TRUE(a.ok() && b.ok());
  // Point counts differ between the frames and between the parameter sets: the reused buffers grow and
  // shrink, with and without normals, and must hold nothing of the call before.
  BackProjectParams coarse;
  coarse.stride_px = 2;
  coarse.estimate_normals = false;
  const BackProjectParams full;
  const BackProjectParams* settings[] = {&full, &coarse};
  OrganizedPointCloud reused;
  for (int round = 0; round < 2; ++round) {
    for (const DepthFrame* f : {&*a, &*b}) {
      for (const BackProjectParams* p : settings) {
        back_project(*f, *p, reused);
        expect_same(reused, reference_back_project(*f, *p), "round " + std::to_string(round));
      }
    }
  }
  ASSERT_NE(back_project(*a).cloud.size(), back_project(*b).cloud.size()) << "the frames should differ";
}

TEST(BackProject, SmallAndDegenerateFrames) {
  // A 1 x 1 frame, a frame with nothing in range, a single column and an empty one.
  for (auto [w, h] : {std::pair{1, 1}, std::pair{7, 1}, std::pair{1, 9}, std::pair{5, 4}}) {
    DepthFrame f;
    f.intrinsics.width = w;
    f.intrinsics.height = h;
    f.intrinsics.cx = (w - 1) / 2.0;
    f.intrinsics.cy = (h - 1) / 2.0;
    f.depth.assign(static_cast<size_t>(w) * h, 900);
    if (w * h > 2) f.depth[1] = 0;
    BackProjectParams p;
    p.threads = 2;
    expect_same(back_project(f, p), reference_back_project(f, p), std::to_string(w) + "x" + std::to_string(h));
    p.max_depth_mm = 100;  // nothing in range
    const OrganizedPointCloud none = back_project(f, p);
    EXPECT_EQ(none.cloud.size(), 0);
    EXPECT_EQ(none.point_at_pixel, std::vector<int32_t>(static_cast<size_t>(w) * h, -1));
  }
  DepthFrame broken;
  broken.intrinsics.width = 4;
  broken.intrinsics.height = 4;
  broken.depth.assign(3, 1000);  // wrong size
  EXPECT_EQ(back_project(broken).cloud.size(), 0);
}

}  // namespace
}  // namespace meshreel
