#include "meshreel/poisson.h"

#include <gtest/gtest.h>

#include "meshreel/boundary_loops.h"
#include "meshreel/normal_estimation.h"
#include "test_shapes.h"

using namespace meshreel;

namespace {

double signed_volume(const Mesh& m) {
  double v = 0.0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d a = m.V.row(m.F(f, 0)).cast<double>(), b = m.V.row(m.F(f, 1)).cast<double>(),
                          c = m.V.row(m.F(f, 2)).cast<double>();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

}  // namespace

#if MESHREEL_HAVE_OPEN3D

TEST(Poisson, ClosesASphereWithHoles) {
  const double R = 80.0;
  PointCloud cloud;
  // Two holes of 20 degrees radius: no points there at all.
  test::sphere_points(20000, R, {{0, 0, 1}, {1, 0, 0}}, 20.0 * M_PI / 180.0, cloud.P, cloud.N, 11, 0.1);
  PoissonParams p;
  p.depth = 7;
  p.threads = 1;  // the test machines are shared: PoissonRecon's thread pool spins when oversubscribed
  p.density_trim_quantile = 0.0;
  auto r = reconstruct_poisson(cloud, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Mesh& m = r->mesh;
  EXPECT_EQ(count_boundary_edges(m.F), 0) << "not watertight";
  EXPECT_EQ(count_nonmanifold_edges(m.F), 0);
  EXPECT_TRUE(boundary_loops(m.V, m.F).empty());
  EXPECT_GT(signed_volume(m), 0.0) << "faces point inwards";
  EXPECT_NEAR(signed_volume(m), 4.0 / 3.0 * M_PI * R * R * R, 0.03 * 4.0 / 3.0 * M_PI * R * R * R);
  double worst = 0.0, mean = 0.0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    const double e = std::abs(double(m.V.row(i).norm()) - R);
    worst = std::max(worst, e);
    mean += e;
  }
  mean /= double(m.V.rows());
  EXPECT_LT(mean, 0.5) << "mm";
  EXPECT_LT(worst, 4.0) << "mm (over the holes the surface is extrapolated)";
  // The holes are covered: vertices exist near both hole centres.
  for (const Eigen::RowVector3f& c : {Eigen::RowVector3f(0, 0, float(R)), Eigen::RowVector3f(float(R), 0, 0)}) {
    float best = 1e9f;
    for (Eigen::Index i = 0; i < m.V.rows(); ++i) best = std::min(best, (m.V.row(i) - c).norm());
    EXPECT_LT(best, 4.0f);
  }
}

TEST(Poisson, TrimmingKeepsAnOpenScanFromBallooning) {
  // One depth frame's worth of a hemisphere facing the sensor, normals estimated towards the sensor.
  const double R = 80.0;
  PointCloud cloud;
  MatrixX3f N;
  test::sphere_points(30000, R, {}, 0.0, cloud.P, N, 5);
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < cloud.P.rows(); ++i) {
    if (cloud.P(i, 2) > 10.0f) keep.push_back(i);
  }
  MatrixX3f P(Eigen::Index(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) P.row(Eigen::Index(i)) = cloud.P.row(keep[i]);
  cloud.P = P;
  NormalParams np;
  np.viewpoint_mm = Eigen::Vector3d(0, 0, 500);
  cloud.N = estimate_normals(cloud.P, np).N;

  PoissonParams p;
  p.depth = 7;
  p.threads = 1;  // the test machines are shared: PoissonRecon's thread pool spins when oversubscribed
  p.density_trim_quantile = 0.0;
  auto untrimmed = reconstruct_poisson(cloud, p);
  ASSERT_TRUE(untrimmed.ok()) << untrimmed.error().message;
  p.density_trim_quantile = 0.1;
  auto trimmed = reconstruct_poisson(cloud, p);
  ASSERT_TRUE(trimmed.ok());
  const float data_zmin = cloud.P.col(2).minCoeff();
  EXPECT_LT(untrimmed->mesh.V.col(2).minCoeff(), data_zmin - 20.0f) << "Poisson closes the back: the balloon";
  EXPECT_GT(trimmed->mesh.V.col(2).minCoeff(), data_zmin - 8.0f) << "trimming removes it";
  EXPECT_LT(trimmed->mesh.V.rows(), untrimmed->mesh.V.rows());
  EXPECT_GT(trimmed->density_threshold, 0.0);
  EXPECT_EQ(trimmed->vertices_before_trim, untrimmed->mesh.V.rows());
}

TEST(Poisson, ConfidenceWeightsSamples) {
  const double R = 60.0;
  PointCloud cloud;
  MatrixX3f P, N;
  test::sphere_points(15000, R, {}, 0.0, P, N, 3);
  // A sheet of bogus points 30 mm outside the sphere, confidence 0: it must not shape the result.
  const int bogus = 3000;
  cloud.P.resize(P.rows() + bogus, 3);
  cloud.N.resize(P.rows() + bogus, 3);
  cloud.confidence = VectorXf::Ones(P.rows() + bogus);
  cloud.P.topRows(P.rows()) = P;
  cloud.N.topRows(P.rows()) = N;
  for (int i = 0; i < bogus; ++i) {
    const float u = float(i % 60) - 30.0f, v = float(i / 60) - 25.0f;
    cloud.P.row(P.rows() + i) = Eigen::RowVector3f(u, v, float(R) + 30.0f);
    cloud.N.row(P.rows() + i) = Eigen::RowVector3f(0, 0, 1);
    cloud.confidence(P.rows() + i) = 0.0f;
  }
  PoissonParams p;
  p.depth = 7;
  p.threads = 1;  // the test machines are shared: PoissonRecon's thread pool spins when oversubscribed
  p.density_trim_quantile = 0.0;
  auto weighted = reconstruct_poisson(cloud, p);
  ASSERT_TRUE(weighted.ok()) << weighted.error().message;
  EXPECT_EQ(weighted->dropped_points, bogus);
  EXPECT_LT(weighted->mesh.V.col(2).maxCoeff(), float(R) + 3.0f);
  p.use_confidence = false;
  auto unweighted = reconstruct_poisson(cloud, p);
  ASSERT_TRUE(unweighted.ok());
  EXPECT_GT(unweighted->mesh.V.col(2).maxCoeff(), float(R) + 20.0f);
}

#endif

TEST(Poisson, ErrorsAndTrimming) {
  PointCloud empty;
  EXPECT_FALSE(reconstruct_poisson(empty).ok());
  PointCloud no_normals;
  no_normals.P = MatrixX3f::Random(10, 3);
  auto r = reconstruct_poisson(no_normals);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("normals"), std::string::npos);

  Mesh m = test::icosphere(10.0, 2);
  VectorXf d(m.V.rows());
  for (Eigen::Index i = 0; i < d.size(); ++i) d(i) = m.V(i, 2) > 8.0f ? 0.0f : 1.0f;  // low density on a cap
  m.Q = d;
  const double t = trim_low_density(m, d, 0.15);
  EXPECT_EQ(t, 1.0);
  EXPECT_LE(m.V.col(2).maxCoeff(), 8.0f);
  EXPECT_TRUE(validate_mesh(m).empty()) << validate_mesh(m);
  EXPECT_EQ(m.Q.size(), m.V.rows());
}
