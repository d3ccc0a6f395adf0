// make_target: normals a point set is given when it has none (estimate_normals, oriented by TargetParams).
#include "meshreel/registration_target.h"

#include <gtest/gtest.h>

#include "repair/test_shapes.h"

namespace meshreel {
namespace {

TEST(RegistrationTarget, PointSetNormalsFaceTheViewpointOrLeaveTheCentroid) {
  PointCloud cloud;
  MatrixX3f truth;
  test::sphere_points(3000, 60.0, {}, 0.0, cloud.P, truth);
  cloud.P.rowwise() += Eigen::RowVector3f(10.0f, -20.0f, 400.0f);
  auto count_outward = [&](const RegistrationTarget& t) {
    int64_t n = 0;
    for (Eigen::Index i = 0; i < t.cloud.N.rows(); ++i)
      n += t.cloud.N.row(i).dot(truth.row(i)) > 0.9f ? 1 : 0;
    return n;
  };
  TargetParams p;
  p.detect_boundary = false;
  p.denoise_radius_mm = 0.0;
  // No viewpoint: a closed point set surrounds its centroid.
  auto outward = make_target(cloud, p);
  ASSERT_TRUE(outward.ok()) << outward.error().message;
  ASSERT_EQ(outward->cloud.N.rows(), cloud.P.rows());
  EXPECT_EQ(count_outward(*outward), cloud.P.rows());
  // A viewpoint at the centre (a scanner inside the shape, as for a room) turns every normal inwards.
  p.viewpoint_mm = Eigen::Vector3d(10.0, -20.0, 400.0);
  auto inward = make_target(cloud, p);
  ASSERT_TRUE(inward.ok()) << inward.error().message;
  EXPECT_EQ(count_outward(*inward), 0);
  for (Eigen::Index i = 0; i < inward->cloud.N.rows(); ++i)
    EXPECT_NEAR(inward->cloud.N.row(i).norm(), 1.0f, 1e-4f);
}

}  // namespace
}  // namespace meshreel
