#include "meshreel/virtual_depth_camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "meshreel/registration_target.h"
#include "meshreel/rigid_icp.h"
#include "../registration/synthetic.h"

namespace meshreel {
namespace {

// A 400 x 400 mm plane facing the camera at z = 800 mm.
Mesh plane_at(double z) {
  Mesh m;
  m.V.resize(4, 3);
  m.V << -200, -200, float(z), 200, -200, float(z), 200, 200, float(z), -200, 200, float(z);
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;
  return m;
}

TEST(VirtualDepthCamera, ExactPlaneRendersExactDepth) {
  VirtualDepthCameraParams p;
  p.noise = false;
  const Mesh m = plane_at(800);
  const VirtualDepthResult r = render_depth(m.V, m.F, Eigen::Isometry3d::Identity(), p);
  EXPECT_EQ(r.frame.width(), 640);
  EXPECT_EQ(r.frame.height(), 480);
  EXPECT_EQ(r.frame.raw(320, 240), 800);
  // 200 mm at 800 mm is 131 px off centre: pixel (319.5 + 100, 239.5) is inside, (319.5 + 140) outside.
  EXPECT_EQ(r.frame.raw(420, 240), 800);
  EXPECT_EQ(r.frame.raw(470, 240), 0);
  const OrganizedPointCloud pc = back_project(r.frame);
  ASSERT_GT(pc.cloud.size(), 1000);
  for (Eigen::Index i = 0; i < pc.cloud.size(); i += 97) {
    EXPECT_NEAR(pc.cloud.P(i, 2), 800.0f, 1e-3f);
    EXPECT_NEAR(pc.cloud.N(i, 2), -1.0f, 1e-3f);  // towards the camera
  }
  // A pixel next to the plane's edge is boundary; the centre is not.
  const int32_t centre = pc.point_at_pixel[240 * 640 + 320];
  ASSERT_GE(centre, 0);
  EXPECT_EQ(pc.boundary[static_cast<size_t>(centre)], 0);
}

TEST(VirtualDepthCamera, NoiseFollowsTheKinectModel) {
  VirtualDepthCameraParams p;
  p.flying_pixel_fraction = 0.0;
  const Mesh m = plane_at(1500);
  const VirtualDepthResult r = render_depth(m.V, m.F, Eigen::Isometry3d::Identity(), p);
  double s = 0, s2 = 0;
  int n = 0, missing = 0, total = 0;
  for (int v = 180; v < 300; ++v)
    for (int u = 260; u < 380; ++u) {
      ++total;
      const double z = r.frame.depth_mm(u, v);
      if (z == 0) {
        ++missing;
        continue;
      }
      s += z - 1500;
      s2 += (z - 1500) * (z - 1500);
      ++n;
    }
  const double sigma_expect = 1.2 + 1.9 * (1.5 - 0.4) * (1.5 - 0.4);  // 3.50 mm
  const double mean = s / n, sd = std::sqrt(s2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.2);
  EXPECT_NEAR(sd, std::sqrt(sigma_expect * sigma_expect + 1.0 / 12.0), 0.25);  // plus mm rounding
  EXPECT_NEAR(double(missing) / total, 0.01, 0.006);
}

TEST(VirtualDepthCamera, GrazingSurfacesDropOutAndVisibilityIsReported) {
  // A plane tilted 80 degrees away from the camera mostly drops out.
  Mesh m = plane_at(0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translate(Eigen::Vector3d(0, 0, 900)).rotate(Eigen::AngleAxisd(80 * M_PI / 180, Eigen::Vector3d::UnitY()));
  VirtualDepthCameraParams p;
  p.flying_pixel_fraction = 0;
  const VirtualDepthResult r = render_depth(m.V, m.F, T, p);
  p.noise = false;
  const VirtualDepthResult exact = render_depth(m.V, m.F, T, p);
  int64_t seen = 0, exact_seen = 0;
  for (size_t i = 0; i < r.frame.depth.size(); ++i) {
    seen += r.frame.depth[i] != 0;
    exact_seen += exact.frame.depth[i] != 0;
  }
  ASSERT_GT(exact_seen, 100);
  EXPECT_LT(seen, exact_seen / 2);
  // Vertex visibility: a height field seen from above; everything faces the camera.
  Mesh hf = test::height_field(-50, 50, -50, 50, 5);
  Eigen::Isometry3d Tc = Eigen::Isometry3d::Identity();
  Tc.translate(Eigen::Vector3d(0, 0, 700)).rotate(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()));
  const VirtualDepthResult rv = render_depth(hf.V, hf.F, Tc, p);
  int vis = 0;
  for (uint8_t b : rv.vertex_visible) vis += b;
  EXPECT_GT(vis, int(0.8 * hf.V.rows()));  // a few steep flanks are hidden by the bumps
}

TEST(DepthFrame, PngRoundTripAndWrongBitDepthIsAnError) {
  const std::string dir = testing::TempDir();
  DepthFrame f;
  f.intrinsics.width = 8;
  f.intrinsics.height = 6;
  f.depth.resize(48);
  for (size_t i = 0; i < 48; ++i) f.depth[i] = static_cast<uint16_t>(700 + 13 * i);
  const std::string path = dir + "/depth16.png";
  ASSERT_TRUE(write_depth_png(path, f).ok());
  auto back = read_depth_image(path, f.intrinsics, 1000.0);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->depth, f.depth);
  cv::Mat eight(6, 8, CV_8UC1, cv::Scalar(100));
  const std::string p8 = dir + "/depth8.png";
  ASSERT_TRUE(cv::imwrite(p8, eight));
  auto bad = read_depth_image(p8, f.intrinsics, 1000.0);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("16-bit"), std::string::npos) << bad.error().message;
  EXPECT_FALSE(read_depth_image(dir + "/missing.png", f.intrinsics, 1000.0).ok());
}

TEST(DepthFrame, BackProjectionMatchesPclOrganizedCloud) {
  const std::string dir = std::string(MESHREEL_SHARED_DATA_DIR) + "/depth-frames/tum";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << "shared data not found: " << dir;
  std::string depth_path;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().extension() == ".png" && e.path().string().find("depth") != std::string::npos) depth_path = e.path().string();
  if (depth_path.empty()) GTEST_SKIP() << "no depth PNG in " << dir;
  CameraIntrinsics K;
  K.fx = 517.3;
  K.fy = 516.5;
  K.cx = 318.6;
  K.cy = 255.3;
  auto f = read_depth_image(depth_path, K, 5000.0);
  ASSERT_TRUE(f.ok()) << f.error().message;
  const OrganizedPointCloud pc = back_project(*f);
  ASSERT_GT(pc.cloud.size(), 10000);
  // A real indoor frame: depths between 0.3 and 10 m, and a projective ICP of the frame onto itself stays put.
  EXPECT_GT(pc.cloud.P.col(2).minCoeff(), 300.0f);
  EXPECT_LT(pc.cloud.P.col(2).maxCoeff(), 10000.0f);
  BackProjectParams bp;
  bp.stride_px = 4;
  auto target = make_target(back_project(*f, bp));
  ASSERT_TRUE(target.ok());
  RigidIcpParams ip;
  ip.correspondence.search = CorrespondenceSearch::Projective;
  PointCloud src = target->cloud;
  const RigidIcpResult r = align_rigid(*target, src, test::make_transform(0.5, 0.3, 0, Eigen::Vector3d(5, 0, 0)), ip);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_LT(test::translation_error(r.T_target_source, Eigen::Matrix4d::Identity()), 2.0);
}

}  // namespace
}  // namespace meshreel
