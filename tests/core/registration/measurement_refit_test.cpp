// The pose refined on a depth frame's measured points (measurement_refit.h): it must keep the motions a surface
// does not determine and refuse bad input with a message, never a crash. How near the true pose it lands on a
// noisy frame of a face is TrackingQuality.RigidStageRecoversTheHeadPoseOnANoisyScan's.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "meshreel/depth_frame.h"
#include "meshreel/measurement_refit.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/virtual_depth_camera.h"
#include "synthetic.h"

namespace meshreel {
namespace {

// The bumpy height field (synthetic.h) over 160 x 160 mm, 2 mm grid, seen from 800 mm: enough relief to fix
// all six motions.
Mesh patch() { return test::height_field(0, 160, 0, 160, 2.0); }
const Eigen::Matrix4d kFacing = test::make_transform(0, 0, 0, Eigen::Vector3d(-80, -80, 800));

RegistrationTarget scan(const Mesh& m, const Eigen::Matrix4d& T_camera_model, uint64_t seed) {
  VirtualDepthCameraParams cp;
  cp.seed = seed;
  const VirtualDepthResult r = render_depth(m.V, m.F, Eigen::Isometry3d(T_camera_model), cp);
  auto t = make_target(back_project(r.frame));
  EXPECT_TRUE(t.ok());
  return t ? std::move(*t) : RegistrationTarget{};
}

TEST(MeasurementRefit, KeepsTheMotionsAPlaneDoesNotDetermine) {
  // A flat patch: sliding along it and turning about its normal are free; the refit must leave them where the
  // start put them and recover only the three it can (depth, two tilts).
  Mesh m = patch();
  m.V.col(2).setZero();
  const Eigen::Matrix4d T_true = kFacing;
  const RegistrationTarget target = scan(m, T_true, 5);
  Eigen::Matrix4d start = T_true;
  start.topRightCorner<3, 1>() += Eigen::Vector3d(3, -2, 1.5);  // 3 and 2 mm of sliding, 1.5 mm of depth
  const MeasurementRefitResult r = refine_pose_on_measurements(target, m, start);
  ASSERT_GT(r.iterations, 0) << r.message;
  EXPECT_EQ(r.free_directions, 3) << r.message;
  const Eigen::Vector3d t = r.T_target_source.topRightCorner<3, 1>();
  EXPECT_NEAR(t.x(), -80 + 3.0, 1e-3) << "the slide was kept";
  EXPECT_NEAR(t.y(), -80 - 2.0, 1e-3);
  EXPECT_NEAR(t.z(), 800.0, 0.05) << "the depth was recovered";
}

TEST(MeasurementRefit, BadInputIsAMessageAndTheStartPose) {
  const Mesh m = patch();
  const Eigen::Matrix4d T_true = kFacing;
  const RegistrationTarget target = scan(m, T_true, 1);
  const Eigen::VectorXf wrong(3);
  MeasurementRefitResult r = refine_pose_on_measurements(target, m, T_true, {}, &wrong);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_NE(r.message.find("vertex weights"), std::string::npos) << r.message;
  EXPECT_TRUE(r.T_target_source.isApprox(T_true));
  Mesh bad = m;
  bad.F(0, 0) = int32_t(m.V.rows());
  r = refine_pose_on_measurements(target, bad, T_true);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_NE(r.message.find("names vertex"), std::string::npos) << r.message;
  Eigen::Matrix4d nan = T_true;
  nan(0, 3) = std::numeric_limits<double>::quiet_NaN();
  r = refine_pose_on_measurements(target, m, nan);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
  Eigen::Matrix4d scaled = T_true;
  scaled.topLeftCorner<3, 3>() *= 1.1;
  r = refine_pose_on_measurements(target, m, scaled);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_NE(r.message.find("not a rotation"), std::string::npos) << r.message;
  // The source far from every measurement: no pairs, the start kept.
  Eigen::Matrix4d away = T_true;
  away(2, 3) += 500;
  r = refine_pose_on_measurements(target, m, away);
  EXPECT_EQ(r.iterations, 0) << r.message;
  EXPECT_TRUE(r.T_target_source.isApprox(away));
  // All weights zero: nothing to fit.
  const Eigen::VectorXf zero = Eigen::VectorXf::Zero(m.V.rows());
  r = refine_pose_on_measurements(target, m, T_true, {}, &zero);
  EXPECT_EQ(r.iterations, 0) << r.message;
}

TEST(MeasurementRefit, ClosestPointOnATriangleMatchesASearch) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2, 2);
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0.2, 1.3, 0.4);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    const Eigen::Vector3d q = closest_point_on_triangle(p, a, b, c);
    double best = 1e30;
    const int n = 200;
    for (int i = 0; i <= n; ++i)
      for (int j = 0; i + j <= n; ++j) {
        const Eigen::Vector3d s = a + (b - a) * (double(i) / n) + (c - a) * (double(j) / n);
        best = std::min(best, (p - s).norm());
      }
    EXPECT_LE((p - q).norm(), best + 1e-9);
    EXPECT_GT((p - q).norm(), best - 0.01) << "the point found is on the triangle's plane and inside it";
  }
  // Degenerate: all three corners the same.
  EXPECT_TRUE(closest_point_on_triangle(Eigen::Vector3d(1, 2, 3), a, a, a).isApprox(a));
}

}  // namespace
}  // namespace meshreel
