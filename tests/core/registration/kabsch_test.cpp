#include "meshreel/kabsch.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>

namespace meshreel {
namespace {

TEST(Kabsch, RecoversClosedFormRotationAndTranslation) {
  // 90 degrees about z: (1,0,0)->(0,1,0), (0,1,0)->(-1,0,0), then +(1,2,3).
  MatrixX3d P(4, 3), Q(4, 3);
  P << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Q << 1, 2, 3, 1, 3, 3, 0, 2, 3, 1, 2, 4;
  const RigidFit fit = fit_rigid(P, Q);
  ASSERT_TRUE(fit.valid);
  Eigen::Matrix4d expect = Eigen::Matrix4d::Identity();
  expect.topLeftCorner<3, 3>() << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  expect.topRightCorner<3, 1>() << 1, 2, 3;
  EXPECT_TRUE(fit.T_target_source.isApprox(expect, 1e-9)) << fit.T_target_source;
  EXPECT_NEAR(fit.rms_mm, 0.0, 1e-9);
}

TEST(Kabsch, ReflectionCaseStillGivesAProperRotation) {
  // The target is the source mirrored in z: the best orthogonal map is a reflection, which Kabsch must refuse.
  MatrixX3d P(4, 3);
  P << 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 1, 1;
  MatrixX3d Q = P;
  Q.col(2) *= -1.0;
  const RigidFit fit = fit_rigid(P, Q);
  ASSERT_TRUE(fit.valid);
  EXPECT_NEAR((fit.T_target_source.topLeftCorner<3, 3>().determinant()), 1.0, 1e-9);
  EXPECT_GT(fit.rms_mm, 0.1);
  // And the un-fixed SVD solution would be det -1: check that the reflection fix is what kept it proper.
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  const Eigen::RowVector3d pc = P.colwise().mean(), qc = Q.colwise().mean();
  for (int i = 0; i < 4; ++i) H += (P.row(i) - pc).transpose() * (Q.row(i) - qc);
  EXPECT_NEAR(kabsch_rotation(H).determinant(), 1.0, 1e-12);
}

TEST(Kabsch, UmeyamaRecoversScale) {
  MatrixX3d P = MatrixX3d::Random(20, 3);
  Eigen::Matrix3d R = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  MatrixX3d Q(20, 3);
  for (int i = 0; i < 20; ++i) Q.row(i) = (2.5 * R * P.row(i).transpose() + Eigen::Vector3d(4, -1, 2)).transpose();
  const RigidFit fit = fit_rigid(P, Q, {}, true);
  ASSERT_TRUE(fit.valid);
  EXPECT_NEAR(fit.scale, 2.5, 1e-9);
  EXPECT_NEAR(fit.rms_mm, 0.0, 1e-9);
}

TEST(Kabsch, MomentsGiveTheSameFitAsThePoints) {
  MatrixX3d P = MatrixX3d::Random(30, 3) * 50.0;
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(-1, 2, 1).normalized()).toRotationMatrix();
  MatrixX3d Q(30, 3);
  for (int i = 0; i < 30; ++i) Q.row(i) = (R * P.row(i).transpose() + Eigen::Vector3d(10, 0, -5)).transpose();
  Q += MatrixX3d::Random(30, 3) * 0.5;  // noise, so that the RMS is not zero
  const Eigen::VectorXd w = Eigen::VectorXd::Random(30).cwiseAbs();
  RigidMoments m;
  m.weight_sum = w.sum();
  m.source_centroid = (w.transpose() * P).transpose() / m.weight_sum;
  m.target_centroid = (w.transpose() * Q).transpose() / m.weight_sum;
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d p = P.row(i).transpose() - m.source_centroid, q = Q.row(i).transpose() - m.target_centroid;
    m.cross_covariance += w(i) * p * q.transpose();
    m.source_variance += w(i) * p.squaredNorm();
    m.target_variance += w(i) * q.squaredNorm();
  }
  for (bool scale : {false, true}) {
    const RigidFit a = fit_rigid(P, Q, w, scale), b = fit_rigid(m, scale);
    ASSERT_TRUE(a.valid && b.valid);
    EXPECT_TRUE(a.T_target_source.isApprox(b.T_target_source, 1e-12));
    EXPECT_NEAR(a.rms_mm, b.rms_mm, 1e-9);
  }
  EXPECT_FALSE(fit_rigid(RigidMoments{}).valid);
}

TEST(Kabsch, DegenerateInputIsInvalidNotACrash) {
  MatrixX3d P(3, 3);
  P << 0, 0, 0, 1, 1, 1, 2, 2, 2;  // collinear
  EXPECT_FALSE(fit_rigid(P, P).valid);
  EXPECT_FALSE(fit_rigid(MatrixX3d(2, 3), MatrixX3d(2, 3)).valid);
  MatrixX3d Pn = MatrixX3d::Random(5, 3);
  Pn(2, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(fit_rigid(Pn, Pn).valid);
}

}  // namespace
}  // namespace meshreel
