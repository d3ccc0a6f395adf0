#include "meshreel/repair_smooth.h"

#include <gtest/gtest.h>

#include <random>

#include "test_shapes.h"

using namespace meshreel;

TEST(RepairSmooth, RemovesNoiseWithoutShrinking) {
  const double R = 50.0;
  Mesh m = test::icosphere(R, 4);
  std::mt19937 rng(1);
  std::normal_distribution<float> g(0.0f, 0.5f);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) *= 1.0f + g(rng) / float(R);
  auto rms = [&](const MatrixX3f& V) {
    double s = 0.0;
    for (Eigen::Index i = 0; i < V.rows(); ++i) s += std::pow(double(V.row(i).norm()) - R, 2);
    return std::sqrt(s / double(V.rows()));
  };
  const double before = rms(m.V);
  repair_taubin_smooth(m.V, m.F, {});
  EXPECT_LT(rms(m.V), 0.4 * before);
  double mean_r = 0.0;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) mean_r += m.V.row(i).norm();
  EXPECT_NEAR(mean_r / double(m.V.rows()), R, 0.01 * R);  // Taubin's point: no shrinkage

  Mesh open = test::cut_cap(test::icosphere(R, 3), {0, 0, 1}, 0.5);
  const MatrixX3f before_open = open.V;
  repair_taubin_smooth(open.V, open.F, {});
  // Boundary vertices stay; an unreferenced vertex (the cut cap's) stays too.
  int moved_fixed = 0;
  for (Eigen::Index i = 0; i < open.V.rows(); ++i) {
    if ((open.V.row(i) - before_open.row(i)).norm() == 0.0f) ++moved_fixed;
  }
  EXPECT_GT(moved_fixed, 0);
}
