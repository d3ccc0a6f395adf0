// laplacian_smooth: plain, Taubin and cotangent smoothing, and what stays fixed. The Taubin cases are the
// settings `meshreel repair --smooth` uses (lambda 0.5, mu -0.53, uniform weights, boundary fixed).
#include "meshreel/laplacian_smooth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "meshreel/registration_target.h"
#include "repair/test_shapes.h"
#include "synthetic.h"

namespace meshreel {
namespace {

LaplacianSmoothParams repair_taubin() {
  LaplacianSmoothParams p;
  p.lambda = 0.5;
  p.taubin_mu = -0.53;
  p.fix_boundary = true;
  return p;
}

TEST(LaplacianSmooth, TaubinShrinksLessThanPlain) {
  Mesh m = test::height_field(0, 60, 0, 60, 3.0);
  LaplacianSmoothParams p;
  p.iterations = 20;
  p.fix_boundary = false;
  const MatrixX3f plain = laplacian_smooth(m.V, m.F, p);
  p.taubin_mu = -0.53;
  const MatrixX3f taubin = laplacian_smooth(m.V, m.F, p);
  p.taubin_mu = 0;
  p.cotangent = true;
  const MatrixX3f cot = laplacian_smooth(m.V, m.F, p);
  auto extent = [](const MatrixX3f& V) { return bounding_box(V).size().head<2>().norm(); };
  EXPECT_LT(extent(plain), extent(m.V) - 1.0f);
  EXPECT_GT(extent(taubin), extent(plain));
  EXPECT_TRUE(cot.allFinite());
  // Smoothing lowers the bumps' roughness.
  EXPECT_LT(plain.col(2).maxCoeff(), m.V.col(2).maxCoeff());
}

TEST(LaplacianSmooth, TaubinRemovesNoiseWithoutShrinking) {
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
  const MatrixX3f S = laplacian_smooth(m.V, m.F, repair_taubin());
  EXPECT_LT(rms(S), 0.4 * rms(m.V));
  double mean_r = 0.0;
  for (Eigen::Index i = 0; i < S.rows(); ++i) mean_r += S.row(i).norm();
  EXPECT_NEAR(mean_r / double(S.rows()), R, 0.01 * R);  // Taubin's point: no shrinkage

  // Plain Laplacian smoothing of the same sphere does shrink it: the reason for the mu step.
  LaplacianSmoothParams plain = repair_taubin();
  plain.taubin_mu = 0.0;
  const MatrixX3f P = laplacian_smooth(m.V, m.F, plain);
  double plain_r = 0.0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) plain_r += P.row(i).norm();
  EXPECT_LT(plain_r / double(P.rows()), mean_r / double(S.rows()));
}

TEST(LaplacianSmooth, BoundaryAndUnreferencedVerticesStay) {
  // A sphere with a round hole; the cut cap's vertices stay in V, referenced by no face.
  const Mesh open = test::cut_cap(test::icosphere(50.0, 3), {0, 0, 1}, 0.5);
  const std::vector<uint8_t> rim = mesh_boundary_vertices(open.F, open.V.rows());
  std::vector<uint8_t> used(static_cast<size_t>(open.V.rows()), 0);
  for (Eigen::Index f = 0; f < open.F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[static_cast<size_t>(open.F(f, k))] = 1;
  const MatrixX3f S = laplacian_smooth(open.V, open.F, repair_taubin());
  int64_t rim_count = 0, unused_count = 0, interior_moved = 0;
  for (Eigen::Index i = 0; i < open.V.rows(); ++i) {
    const bool same = (S.row(i) - open.V.row(i)).norm() == 0.0f;
    if (rim[static_cast<size_t>(i)]) {
      ++rim_count;
      EXPECT_TRUE(same) << "rim vertex " << i << " moved";
    } else if (!used[static_cast<size_t>(i)]) {
      ++unused_count;
      EXPECT_TRUE(same) << "unreferenced vertex " << i << " moved";
    } else if (!same) {
      ++interior_moved;
    }
  }
  EXPECT_GT(rim_count, 0);
  EXPECT_GT(unused_count, 0);
  EXPECT_GT(interior_moved, 0);

  // Unfixed, the rim moves too.
  LaplacianSmoothParams loose = repair_taubin();
  loose.fix_boundary = false;
  const MatrixX3f L = laplacian_smooth(open.V, open.F, loose);
  int64_t rim_moved = 0;
  for (Eigen::Index i = 0; i < open.V.rows(); ++i)
    if (rim[static_cast<size_t>(i)] && (L.row(i) - open.V.row(i)).norm() > 0.0f) ++rim_moved;
  EXPECT_GT(rim_moved, 0);
}

TEST(LaplacianSmooth, ZeroIterationsAndBadFacesChangeNothing) {
  const Mesh m = test::height_field(0, 30, 0, 30, 3.0);
  LaplacianSmoothParams p;
  p.iterations = 0;
  EXPECT_EQ(laplacian_smooth(m.V, m.F, p), m.V);
  // A face with an index outside V is skipped, not read.
  MatrixX3i bad(1, 3);
  bad << 0, 1, int32_t(m.V.rows());
  p.iterations = 5;
  EXPECT_EQ(laplacian_smooth(m.V, bad, p), m.V);
}

}  // namespace
}  // namespace meshreel
