#include "meshreel/normal_estimation.h"

#include <gtest/gtest.h>

#include <random>

#include "test_shapes.h"

using namespace meshreel;

namespace {

// A noisy, gently curved depth-frame-like patch 400-500 mm in front of a sensor at the origin looking down +z.
MatrixX3f depth_patch(int side) {
  MatrixX3f P(side * side, 3);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.2f);
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      const float u = float(x) * 2.0f - float(side), v = float(y) * 2.0f - float(side);
      P.row(y * side + x) = Eigen::RowVector3f(u, v, 450.0f + 0.002f * (u * u + v * v) + noise(rng));
    }
  }
  return P;
}

}  // namespace

TEST(NormalEstimation, DepthFrameNormalsFaceTheSensor) {
  const MatrixX3f P = depth_patch(60);
  NormalParams p;
  p.k_neighbours = 12;
  const NormalResult r = estimate_normals(P, p);
  ASSERT_EQ(r.N.rows(), P.rows());
  EXPECT_EQ(r.facing_viewpoint, P.rows());
  EXPECT_EQ(r.degenerate, 0);
  // The surface faces -z (towards the sensor); normals agree with the analytic one.
  double worst = 1.0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    const float u = P(i, 0), v = P(i, 1);
    const Eigen::RowVector3f truth = Eigen::RowVector3f(0.004f * u, 0.004f * v, -1.0f).normalized();
    worst = std::min(worst, double(r.N.row(i).dot(truth)));
    EXPECT_NEAR(r.N.row(i).norm(), 1.0f, 1e-4f);
  }
  EXPECT_GT(worst, std::cos(12.0 * M_PI / 180.0)) << "normal off by more than 12 degrees";
}

TEST(NormalEstimation, ConsistentOrientationOnAClosedSphere) {
  // A sensor outside the sphere sees only half of it; propagation must still orient every normal outwards.
  MatrixX3f P, Ntrue;
  test::sphere_points(6000, 80.0, {}, 0.0, P, Ntrue);
  NormalParams p;
  p.orientation = NormalOrientation::ConsistentFromViewpoint;
  p.viewpoint_mm = Eigen::Vector3d(0, 0, 600);
  const NormalResult r = estimate_normals(P, p);
  EXPECT_EQ(r.components, 1);
  int64_t outward = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) outward += r.N.row(i).dot(Ntrue.row(i)) > 0.9f ? 1 : 0;
  EXPECT_EQ(outward, P.rows());

  // Per-point orientation towards the same sensor flips the far side inwards: the reason for propagation.
  p.orientation = NormalOrientation::TowardsViewpoint;
  const NormalResult naive = estimate_normals(P, p);
  int64_t naive_out = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) naive_out += naive.N.row(i).dot(Ntrue.row(i)) > 0.9f ? 1 : 0;
  EXPECT_LT(naive_out, P.rows() * 3 / 4);
}

TEST(NormalEstimation, AwayFromCentroidNeedsNoViewpoint) {
  // Registration's default for a point set with no known sensor: a closed sphere comes out facing outwards
  // everywhere, whatever viewpoint_mm holds.
  MatrixX3f P, Ntrue;
  test::sphere_points(3000, 60.0, {}, 0.0, P, Ntrue);
  NormalParams p;
  p.k_neighbours = 12;
  p.orientation = NormalOrientation::AwayFromCentroid;
  p.viewpoint_mm = Eigen::Vector3d(0, 0, 500);
  const NormalResult r = estimate_normals(P, p);
  ASSERT_EQ(r.N.rows(), P.rows());
  EXPECT_EQ(r.degenerate, 0);
  int64_t outward = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) outward += r.N.row(i).dot(Ntrue.row(i)) > 0.9f ? 1 : 0;
  EXPECT_EQ(outward, P.rows());
  // Only the half towards the viewpoint faces it.
  EXPECT_GT(r.facing_viewpoint, 0);
  EXPECT_LT(r.facing_viewpoint, P.rows());
}

TEST(NormalEstimation, CollinearAndTinyInputsAreDegenerate) {
  MatrixX3f line(20, 3);
  for (int i = 0; i < 20; ++i) line.row(i) = Eigen::RowVector3f(float(i), 2.0f * float(i), 0.0f);
  const NormalResult r = estimate_normals(line, {});
  EXPECT_EQ(r.degenerate, line.rows());
  EXPECT_TRUE(r.N.allFinite());
  const NormalResult two = estimate_normals(line.topRows(2), {});
  EXPECT_EQ(two.degenerate, 2);
  EXPECT_EQ(estimate_normals(MatrixX3f(0, 3), {}).N.rows(), 0);
}

TEST(NormalEstimation, CancelStops) {
  const MatrixX3f P = depth_patch(100);
  const NormalResult r = estimate_normals(P, {}, [](double, std::string_view) { return false; });
  EXPECT_TRUE(r.cancelled);
}
