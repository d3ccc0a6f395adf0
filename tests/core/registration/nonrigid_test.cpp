#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "meshreel/affine_icp.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/rbf_deform.h"
#include "synthetic.h"

namespace meshreel {
namespace {

TEST(Rbf, InterpolationReproducesControlValuesExactly) {
  MatrixX3d sites = MatrixX3d::Random(60, 3) * 50.0;
  MatrixX3d values = MatrixX3d::Random(60, 3);
  for (RbfKernel k : {RbfKernel::Gaussian, RbfKernel::ThinPlate}) {
    RbfFitParams p;
    p.kernel = k;
    auto f = fit_rbf(sites, values, p);
    ASSERT_TRUE(f.ok()) << f.error().message;
    EXPECT_LT((f->evaluate(sites) - values).cwiseAbs().maxCoeff(), 1e-6);
  }
  RbfFitParams lsq;
  lsq.num_centres = 20;
  auto f = fit_rbf(sites, values, lsq);
  ASSERT_TRUE(f.ok());
  EXPECT_EQ(f->centres.rows(), 20);
  EXPECT_FALSE(fit_rbf(MatrixX3d(0, 3), MatrixX3d(0, 3)).ok());
}

TEST(Rbf, ThinPlateReproducesAffineFieldsAndDeformFollowsAShift) {
  MatrixX3d sites = MatrixX3d::Random(30, 3) * 40.0;
  Eigen::Matrix3d A;
  A << 0.1, 0, 0.02, 0, -0.05, 0, 0.03, 0, 0.01;
  MatrixX3d values = sites * A.transpose();
  RbfFitParams p;
  p.kernel = RbfKernel::ThinPlate;
  auto f = fit_rbf(sites, values, p);
  ASSERT_TRUE(f.ok());
  MatrixX3d q = MatrixX3d::Random(10, 3) * 40.0;
  EXPECT_LT((f->evaluate(q) - q * A.transpose()).cwiseAbs().maxCoeff(), 1e-6);
  // The source is the target shifted 1.5 mm along z: the RBF method moves it back.
  Mesh t = test::height_field(0, 80, 0, 80, 2.0);
  Mesh s = t;
  s.V.col(2).array() += 1.5f;
  auto target = make_target(t);
  ASSERT_TRUE(target.ok());
  const RbfDeformResult r = rbf_deform(*target, s);
  EXPECT_TRUE(r.converged) << r.message;
  EXPECT_GT(r.num_control_points, 50);
  const double err = (r.V - t.V).rowwise().norm().maxCoeff();
  EXPECT_LT(err, 1.0);  // measured 0.76 mm worst case for a 1.5 mm shift (3 outer iterations)
}

TEST(DeformationGraph, RecoversASyntheticBend) {
  // A strip bent about the y axis: z = 0.004 (x - 60)^2, up to 14 mm.
  Mesh flat = test::height_field(0, 120, 0, 40, 2.0);
  flat.V.col(2).setZero();
  Mesh bent = flat;
  for (Eigen::Index i = 0; i < bent.V.rows(); ++i) {
    const double x = flat.V(i, 0) - 60.0;
    bent.V(i, 2) = float(0.004 * x * x);
  }
  auto target = make_target(bent);
  ASSERT_TRUE(target.ok());
  DeformationGraphParams p;
  p.node_spacing_mm = 10.0;
  p.max_iterations = 60;
  const DeformationGraphResult r = deformation_graph_register(*target, flat, p);
  EXPECT_GT(r.num_nodes, 20);
  // Distance of every deformed vertex to the bent surface (its height at that x).
  double worst = 0.0;
  for (Eigen::Index i = 0; i < r.V.rows(); ++i) {
    const double x = r.V(i, 0) - 60.0;
    worst = std::max(worst, std::abs(r.V(i, 2) - 0.004 * x * x));
  }
  EXPECT_LT(worst, 1.0) << r.message << " after " << r.iterations;
  EXPECT_LT(r.rms_mm, 0.3);
  EXPECT_FALSE(r.rms_history_mm.empty());
}

TEST(DeformationGraph, UnseenPartFollowsWithoutCollapsing) {
  // The target is only the bent left half of the strip; the right half has no data and must keep its shape
  // (edge lengths) and stay attached, not shrink onto the seen part.
  Mesh flat = test::height_field(0, 120, 0, 40, 2.0);
  flat.V.col(2).setZero();
  std::vector<Eigen::Vector3f> pts;
  for (Eigen::Index i = 0; i < flat.V.rows(); ++i)
    if (flat.V(i, 0) <= 60.0f) {
      const double x = flat.V(i, 0) - 60.0;
      pts.emplace_back(flat.V(i, 0), flat.V(i, 1), float(0.003 * x * x));
    }
  PointCloud pc;
  pc.P.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) pc.P.row(static_cast<Eigen::Index>(i)) = pts[i].transpose();
  TargetParams tp;
  tp.viewpoint_mm = Eigen::Vector3d(60, 20, 500);
  auto target = make_target(pc, tp);
  ASSERT_TRUE(target.ok());
  const DeformationGraphResult r = deformation_graph_register(*target, flat, {});
  ASSERT_TRUE(r.V.allFinite());
  double worst_stretch = 0.0, seen_err = 0.0;
  for (Eigen::Index f = 0; f < flat.F.rows(); ++f)
    for (int e = 0; e < 3; ++e) {
      const int a = flat.F(f, e), b = flat.F(f, (e + 1) % 3);
      const double l0 = (flat.V.row(a) - flat.V.row(b)).norm(), l1 = (r.V.row(a) - r.V.row(b)).norm();
      worst_stretch = std::max(worst_stretch, std::abs(l1 / l0 - 1.0));
    }
  for (Eigen::Index i = 0; i < r.V.rows(); ++i)
    if (flat.V(i, 0) < 50.0f) {
      const double x = r.V(i, 0) - 60.0;
      seen_err = std::max(seen_err, std::abs(r.V(i, 2) - 0.003 * x * x));
    }
  EXPECT_LT(worst_stretch, 0.25) << r.message;
  EXPECT_LT(seen_err, 1.0);
  // The unseen end keeps the strip's length: its far corner is still ~60 mm from the middle.
  const double span = r.V.col(0).maxCoeff() - r.V.col(0).minCoeff();
  EXPECT_GT(span, 100.0);
}

TEST(DeformationGraph, WarmStartAndComposeRigidAreExact) {
  Mesh flat = test::height_field(0, 60, 0, 40, 2.0);
  auto target = make_target(flat);
  ASSERT_TRUE(target.ok());
  DeformationGraphSolver s;
  ASSERT_TRUE(s.init(*target, flat).ok());
  const int m = s.result().num_nodes;
  Eigen::VectorXd x = Eigen::VectorXd::Random(12 * m) * 0.05;
  for (int j = 0; j < m; ++j) x(12 * j) += 1, x(12 * j + 4) += 1, x(12 * j + 8) += 1;
  DeformationGraphSolver a;
  ASSERT_TRUE(a.init(*target, flat, {}, x).ok());
  const Eigen::Matrix4d T = test::make_transform(10, -5, 20, Eigen::Vector3d(3, -2, 7));
  DeformationGraphSolver b;
  ASSERT_TRUE(b.init(*target, flat, {}, compose_rigid(T, s.node_positions(), x)).ok());
  const MatrixX3f expect = test::transform_points(a.result().V, T);
  EXPECT_LT((b.result().V - expect).cwiseAbs().maxCoeff(), 1e-3);
  EXPECT_FALSE(b.init(*target, flat, {}, Eigen::VectorXd::Zero(5)).ok());
}

TEST(AffineIcp, RecoversAGlobalStretch) {
  Mesh t = test::height_field(0, 100, 0, 100, 2.0);
  Mesh s = t;
  s.V.col(0) *= 1.04f;
  s.V.col(1) *= 0.97f;
  auto target = make_target(t);
  ASSERT_TRUE(target.ok());
  PointCloud sp;
  sp.P = s.V;
  sp.N = vertex_normals(s.V, s.F);
  const AffineIcpResult r = align_affine(*target, sp, Eigen::Matrix4d::Identity());
  EXPECT_NEAR(r.T_target_source(0, 0), 1 / 1.04, 0.03);
  EXPECT_NEAR(r.T_target_source(1, 1), 1 / 0.97, 0.03);
  EXPECT_LT(r.rms_mm, 1.0);
}

}  // namespace
}  // namespace meshreel
