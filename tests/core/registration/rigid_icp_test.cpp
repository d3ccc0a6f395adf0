#include "meshreel/rigid_icp.h"

#include <gtest/gtest.h>

#include <random>

#include "synthetic.h"

namespace meshreel {
namespace {

using test::height_field;
using test::make_transform;
using test::rotation_error_deg;
using test::transform_points;
using test::translation_error;

struct Case {
  IcpMetric metric;
  bool inverse;       // register target onto source instead
  bool hard;          // 50% partial overlap and 30% outliers in the target
};

std::string name(const testing::TestParamInfo<Case>& info) {
  return std::string(info.param.metric == IcpMetric::PointToPoint ? "P2P" : "P2Plane") +
         (info.param.inverse ? "Inverse" : "Forward") + (info.param.hard ? "PartialOutliers" : "Clean");
}

class RigidIcpRecovers : public testing::TestWithParam<Case> {};

TEST_P(RigidIcpRecovers, KnownTransform) {
  const Case c = GetParam();
  // Clean: 14 deg / 9 mm. With outliers and half overlap: 5.6 deg / 3.6 mm (point-to-point ICP, being pulled by
  // the outliers that pass the normal test, does not come back from the larger start).
  const double s = c.hard ? 0.4 : 1.0;
  const Eigen::Matrix4d T_true = make_transform(8 * s, -6 * s, 10 * s, Eigen::Vector3d(6, -4, 5) * s);
  // Source and target are sampled differently (2 mm and 0.7 mm): with identical grids point-to-point ICP stalls
  // in sampling minima.
  Mesh a = height_field(0, 100, 0, 100, 2.0);
  Mesh b = c.hard ? height_field(50, 150, 0, 100, 0.7) : height_field(0, 100, 0, 100, 0.7);  // b overlaps half of a
  // b lives in the moved frame: b_moved = T_true * b.
  Mesh b_moved = b;
  b_moved.V = transform_points(b.V, T_true);
  Mesh src = c.inverse ? b_moved : a;
  Mesh tgt = c.inverse ? a : b_moved;
  const Eigen::Matrix4d T_expect = c.inverse ? Eigen::Matrix4d(T_true.inverse()) : T_true;

  PointCloud tc;
  tc.P = tgt.V;
  tc.N = vertex_normals(tgt.V, tgt.F);
  TargetParams tp;
  if (c.hard) {
    // 30% of the target are outliers scattered around the surface, with random normals.
    const Eigen::Index n_out = static_cast<Eigen::Index>(0.3 / 0.7 * tc.P.rows());
    std::mt19937 rng(3);
    const AlignedBox3 box = bounding_box(tc.P);
    std::uniform_real_distribution<float> u(0.f, 1.f);
    MatrixX3f P(tc.P.rows() + n_out, 3), N(tc.P.rows() + n_out, 3);
    P.topRows(tc.P.rows()) = tc.P;
    N.topRows(tc.P.rows()) = tc.N;
    for (Eigen::Index i = 0; i < n_out; ++i) {
      for (int k = 0; k < 3; ++k) P(tc.P.rows() + i, k) = box.min(k) - 20 + (box.max(k) - box.min(k) + 40) * u(rng);
      Eigen::Vector3f n(u(rng) - 0.5f, u(rng) - 0.5f, u(rng) - 0.5f);
      N.row(tc.P.rows() + i) = n.normalized().transpose();
    }
    tc.P = P;
    tc.N = N;
  } else {
    tp.detect_boundary = false;
  }
  auto target = make_target(tc, tp);
  ASSERT_TRUE(target.ok()) << target.error().message;
  if (c.hard) {
    // The boundary of the scan is known from its mesh (as from a depth image).
    std::vector<uint8_t> bd = mesh_boundary_vertices(tgt.F, tgt.V.rows());
    target->boundary.assign(static_cast<size_t>(target->size()), 0);
    std::copy(bd.begin(), bd.end(), target->boundary.begin());
  }
  RigidIcpParams p;
  p.metric = c.metric;
  const RigidIcpResult r = align_rigid(*target, registration_source(src), Eigen::Matrix4d::Identity(), p);
  EXPECT_TRUE(r.converged) << r.message;
  const bool p2p = c.metric == IcpMetric::PointToPoint;
  const double tol_deg = c.hard || p2p ? 0.3 : 0.05, tol_mm = c.hard || p2p ? 0.3 : 0.05;
  EXPECT_LT(rotation_error_deg(r.T_target_source, T_expect), tol_deg) << r.message << " it " << r.iterations;
  EXPECT_LT(translation_error(r.T_target_source, T_expect), tol_mm) << r.message << " it " << r.iterations;
  EXPECT_EQ(int(r.rms_history_mm.size()), r.iterations);
  EXPECT_GT(r.inlier_fraction, c.hard ? 0.3 : 0.9);
}

INSTANTIATE_TEST_SUITE_P(All, RigidIcpRecovers,
                         testing::Values(Case{IcpMetric::PointToPoint, false, false}, Case{IcpMetric::PointToPoint, true, false},
                                         Case{IcpMetric::PointToPlane, false, false}, Case{IcpMetric::PointToPlane, true, false},
                                         Case{IcpMetric::PointToPoint, false, true}, Case{IcpMetric::PointToPoint, true, true},
                                         Case{IcpMetric::PointToPlane, false, true}, Case{IcpMetric::PointToPlane, true, true}),
                         name);

TEST(RigidIcp, BruteForceMatchesKdTree) {
  Mesh a = height_field(0, 60, 0, 60, 3.0);
  const Eigen::Matrix4d T_true = make_transform(3, 2, -4, Eigen::Vector3d(2, 1, -1));
  Mesh b = a;
  b.V = transform_points(a.V, T_true);
  auto target = make_target(b);
  ASSERT_TRUE(target.ok());
  RigidIcpParams p;
  p.max_iterations = 5;
  const RigidIcpResult kd = align_rigid(*target, registration_source(a), Eigen::Matrix4d::Identity(), p);
  p.correspondence.search = CorrespondenceSearch::BruteForce;
  const RigidIcpResult bf = align_rigid(*target, registration_source(a), Eigen::Matrix4d::Identity(), p);
  ASSERT_EQ(kd.rms_history_mm.size(), bf.rms_history_mm.size());
  for (size_t i = 0; i < kd.rms_history_mm.size(); ++i) EXPECT_NEAR(kd.rms_history_mm[i], bf.rms_history_mm[i], 1e-4);
  EXPECT_TRUE(kd.T_target_source.isApprox(bf.T_target_source, 1e-6));
}

TEST(RigidIcp, SteppableSolverMatchesOneShot) {
  Mesh a = height_field(0, 60, 0, 60, 3.0);
  Mesh b = a;
  b.V = transform_points(a.V, make_transform(4, 0, 3, Eigen::Vector3d(1, 2, 0)));
  auto target = make_target(b);
  ASSERT_TRUE(target.ok());
  RigidIcpSolver s;
  ASSERT_TRUE(s.init(*target, registration_source(a), Eigen::Matrix4d::Identity()).ok());
  int steps = 0;
  while (s.step()) ++steps;
  const RigidIcpResult r = align_rigid(*target, registration_source(a), Eigen::Matrix4d::Identity());
  EXPECT_EQ(s.result().iterations, r.iterations);
  EXPECT_TRUE(s.result().T_target_source.isApprox(r.T_target_source));
  EXPECT_TRUE(s.done());
  EXPECT_FALSE(s.step());
}

TEST(RigidIcp, LandmarksAndCentroidStarts) {
  const Eigen::Matrix4d T = make_transform(30, 40, -50, Eigen::Vector3d(100, 200, 800));
  MatrixX3d src(4, 3);
  src << 0, 0, 0, 50, 0, 0, 0, 60, 0, 10, 10, 40;
  MatrixX3d tgt(4, 3);
  for (int i = 0; i < 4; ++i) tgt.row(i) = (T.topLeftCorner<3, 3>() * src.row(i).transpose() + T.topRightCorner<3, 1>()).transpose();
  auto L = transform_from_landmarks(src, tgt);
  ASSERT_TRUE(L.ok());
  EXPECT_TRUE(L->isApprox(T, 1e-9));
  EXPECT_FALSE(transform_from_landmarks(src.topRows(2), tgt.topRows(2)).ok());
  const Eigen::Matrix4d C = centroid_alignment(tgt.cast<float>(), src.cast<float>());
  EXPECT_NEAR((C.topRightCorner<3, 1>() - (tgt.colwise().mean() - src.colwise().mean()).transpose()).norm(), 0.0, 1e-3);
  EXPECT_EQ(axis_aligned_rotations().size(), 24u);
}

TEST(RigidIcp, AutoOrientationFindsAFlippedModel) {
  // The target is the source turned upside down (180 deg about x) and a metre away, plus a 12 deg tilt.
  Mesh a = height_field(0, 150, 0, 100, 3.0);
  const Eigen::Matrix4d T_true = make_transform(180 + 12, 5, -8, Eigen::Vector3d(30, -50, 900));
  Mesh b = a;
  b.V = transform_points(a.V, T_true);
  auto target = make_target(b);
  ASSERT_TRUE(target.ok());
  const AutoOrientResult o = find_initial_orientation(*target, registration_source(a));
  ASSERT_EQ(o.scores.size(), 24u);
  const RigidIcpResult r = align_rigid(*target, registration_source(a), o.T_target_source);
  EXPECT_LT(rotation_error_deg(r.T_target_source, T_true), 0.1);
  EXPECT_LT(translation_error(r.T_target_source, T_true), 0.2);
}

TEST(RigidIcp, BadInputGivesMessagesNotCrashes) {
  Mesh a = height_field(0, 30, 0, 30, 3.0);
  auto target = make_target(a);
  ASSERT_TRUE(target.ok());
  // Empty source.
  RigidIcpResult r = align_rigid(*target, PointCloud{}, Eigen::Matrix4d::Identity());
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("empty"), std::string::npos);
  // Empty and 3-point targets.
  EXPECT_FALSE(make_target(PointCloud{}).ok());
  PointCloud three;
  three.P = a.V.topRows(3);
  auto t3 = make_target(three);
  ASSERT_TRUE(t3.ok());
  r = align_rigid(*t3, registration_source(a), Eigen::Matrix4d::Identity());
  EXPECT_FALSE(r.converged);
  EXPECT_FALSE(r.message.empty());
  // NaNs in the scan are dropped; NaNs in the source are skipped.
  PointCloud nan_scan;
  nan_scan.P = a.V;
  nan_scan.P(5, 1) = std::numeric_limits<float>::quiet_NaN();
  auto tn = make_target(nan_scan);
  ASSERT_TRUE(tn.ok());
  EXPECT_EQ(tn->size(), a.V.rows() - 1);
  PointCloud src = registration_source(a);
  src.P(7, 0) = std::numeric_limits<float>::quiet_NaN();
  r = align_rigid(*tn, src, Eigen::Matrix4d::Identity());
  EXPECT_TRUE(r.T_target_source.allFinite());
  EXPECT_TRUE(r.converged) << r.message;
  // Projective search on an unorganized target.
  RigidIcpParams p;
  p.correspondence.search = CorrespondenceSearch::Projective;
  r = align_rigid(*target, registration_source(a), Eigen::Matrix4d::Identity(), p);
  EXPECT_FALSE(r.converged);
  EXPECT_NE(r.message.find("organized"), std::string::npos);
}

}  // namespace
}  // namespace meshreel
