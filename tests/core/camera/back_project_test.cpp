// The fast back-projection (ray tables, vectorised row loop, bands of rows on threads, reused output) against
// a straightforward per-pixel reference written the obvious way, on real Kinect-class frames.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

#include "meshreel/depth_frame.h"
#include "meshreel/depth_target.h"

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

namespace meshreel {
namespace {

// A head-sized dome (radius 90 mm, nearest point at 650 mm) in a 320 x 240 frame, optionally before a wall,
// with flying pixels along the dome's rim spread over the gap between them and a speck of dust in front.
DepthFrame dome_before_wall(double wall_mm, bool flying, bool speck) {
  DepthFrame f;
  f.intrinsics = CameraIntrinsics{320, 240, 262.5, 262.5, 159.5, 119.5};
  f.depth.assign(320 * 240, 0);
  const double R = 90, z0 = 650;
  uint32_t rng = 12345;
  for (int v = 0; v < 240; ++v)
    for (int u = 0; u < 320; ++u) {
      // The dome's lateral radius at this pixel, at the depth of its centre.
      const double x = (u - 159.5) / 262.5 * (z0 + R), y = (v - 119.5) / 262.5 * (z0 + R);
      const double r2 = x * x + y * y;
      double z = 0;
      if (r2 < R * R) z = z0 + R - std::sqrt(R * R - r2);
      else if (wall_mm > 0) z = wall_mm;
      if (flying && r2 >= R * R && r2 < (R + 3) * (R + 3) && wall_mm > 0) {
        rng = rng * 1664525u + 1013904223u;
        if (rng % 3 == 0) z = z0 + R + (wall_mm - z0 - R) * double(rng % 1000) / 1000.0;  // a mixed pixel
      }
      if (speck && u >= 10 && u < 12 && v >= 10 && v < 12) z = 400;
      f.depth[size_t(v) * 320 + size_t(u)] = static_cast<uint16_t>(std::lround(z));
    }
  return f;
}

TEST(SubjectDepth, TheWallBehindAFaceIsCutAtTheGap) {
  // The dome reaches 740 mm at its rim; the wall is at 990.
  const auto cut = subject_far_depth_mm(dome_before_wall(990, true, true), 1, 1e7, 50);
  ASSERT_TRUE(cut.has_value());
  EXPECT_GT(*cut, 745.0) << "the whole dome is kept";
  EXPECT_LT(*cut, 990.0) << "the wall is cut";
  // Back-projected within the cut: no wall point is left, the dome's points all are.
  BackProjectParams bp;
  bp.max_depth_mm = *cut;
  const OrganizedPointCloud all = back_project(dome_before_wall(990, false, false));
  const OrganizedPointCloud kept = back_project(dome_before_wall(990, false, false), bp);
  int64_t dome = 0;
  for (Eigen::Index i = 0; i < all.cloud.P.rows(); ++i) dome += all.cloud.P(i, 2) < 745;
  EXPECT_EQ(kept.cloud.P.rows(), dome);
  EXPECT_LT(kept.cloud.P.col(2).maxCoeff(), 745.0f);
  // With the flying pixels: they stay (a few hundred, rejected by registration), the wall does not.
  bp.max_depth_mm = *cut;
  const OrganizedPointCloud flying = back_project(dome_before_wall(990, true, true), bp);
  EXPECT_LT(flying.cloud.P.rows(), dome + 1000);
  EXPECT_LT(flying.cloud.P.col(2).maxCoeff(), 990.0f);
}

TEST(SubjectDepth, NoGapNoCutAndOffIsOff) {
  EXPECT_FALSE(subject_far_depth_mm(dome_before_wall(0, false, false), 1, 1e7, 50)) << "nothing behind: no cut";
  // A wall 30 mm behind the rim is no gap of 50 mm: the subject reaches it.
  EXPECT_FALSE(subject_far_depth_mm(dome_before_wall(770, false, false), 1, 1e7, 50));
  EXPECT_FALSE(subject_far_depth_mm(dome_before_wall(990, false, false), 1, 1e7, 0)) << "0: off";
  DepthFrame empty = dome_before_wall(0, false, false);
  std::fill(empty.depth.begin(), empty.depth.end(), uint16_t(0));
  EXPECT_FALSE(subject_far_depth_mm(empty, 1, 1e7, 50));
  // The far limit already cuts the wall: nothing more to find.
  EXPECT_FALSE(subject_far_depth_mm(dome_before_wall(990, false, false), 1, 800, 50));
}

}  // namespace
}  // namespace meshreel
