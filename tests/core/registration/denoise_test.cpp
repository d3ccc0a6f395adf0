// MLS denoising of registration targets: it must remove most of a Kinect-like frame's axial noise without
// shrinking a curved surface, and make_target must apply it to depth images by default only.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "meshreel/registration_target.h"
#include "meshreel/virtual_depth_camera.h"

namespace meshreel {
namespace {

// A UV sphere of radius r (mm) centred at c.
Mesh sphere(double r, const Eigen::Vector3d& c, int rings = 60, int segments = 120) {
  Mesh m;
  m.V.resize((rings + 1) * segments, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = M_PI * i / rings, ph = 2 * M_PI * j / segments;
      const Eigen::Vector3d p = c + r * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
      m.V.row(i * segments + j) = p.cast<float>().transpose();
    }
  m.F.resize(2 * rings * segments, 3);
  int f = 0;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * segments + j, b = i * segments + (j + 1) % segments, c2 = a + segments, d = b + segments;
      m.F.row(f++) << a, c2, b;
      m.F.row(f++) << b, c2, d;
    }
  return m;
}

struct SphereError {
  double rms_mm = 0, mean_signed_mm = 0, normal_deg = 0;
};

// Distance of every point to the true sphere (signed: outside positive) and normal angle to the true normal
// (sign-free: the test is about scatter, make_target orients towards the camera).
SphereError sphere_error(const PointCloud& pc, double r, const Eigen::Vector3d& c) {
  SphereError e;
  for (Eigen::Index i = 0; i < pc.size(); ++i) {
    const Eigen::Vector3d p = pc.P.row(i).cast<double>().transpose();
    const double d = (p - c).norm() - r;
    e.rms_mm += d * d;
    e.mean_signed_mm += d;
    const double cs = std::abs(pc.N.row(i).cast<double>().normalized().dot((p - c).normalized()));
    e.normal_deg += std::acos(std::min(1.0, cs)) * 180 / M_PI;
  }
  const double n = double(std::max<Eigen::Index>(1, pc.size()));
  e.rms_mm = std::sqrt(e.rms_mm / n);
  e.mean_signed_mm /= n;
  e.normal_deg /= n;
  return e;
}

TEST(Denoise, RemovesKinectNoiseWithoutShrinkingASphere) {
  // A 60 mm radius ball (about a face's curvature) 800 mm in front of the virtual Kinect.
  const Eigen::Vector3d c(0, 0, 860);
  const Mesh ball = sphere(60, c);
  VirtualDepthCameraParams cp;
  cp.flying_pixel_fraction = 0.0;  // flying pixels are the boundary test's business, not this one's
  const VirtualDepthResult scan = render_depth(ball.V, ball.F, Eigen::Isometry3d::Identity(), cp);
  const OrganizedPointCloud raw = back_project(scan.frame);
  ASSERT_GT(raw.cloud.size(), 3000);  // a ~39-pixel disc less its grazing rim

  TargetParams off;
  off.denoise_radius_mm = 0;
  auto t_raw = make_target(raw, off);
  auto t_auto = make_target(raw);  // automatic: on for a depth image
  ASSERT_TRUE(t_raw && t_auto);
  ASSERT_EQ(t_raw->size(), t_auto->size());  // points move, none is added or dropped
  const SphereError before = sphere_error(t_raw->cloud, 60, c), after = sphere_error(t_auto->cloud, 60, c);
  // Raw: ~1.5 mm axial noise plus whole-mm steps at 0.8 m; neighbour-pixel normals scatter by tens of degrees.
  EXPECT_GT(before.rms_mm, 1.0);
  EXPECT_GT(before.normal_deg, 15.0);
  EXPECT_LT(after.rms_mm, 0.5 * before.rms_mm);
  EXPECT_LT(after.normal_deg, 0.4 * before.normal_deg);
  // A plane fit would flatten the cap (bias ~ radius^2 / (2 R), over 0.3 mm here); the quadric must not.
  EXPECT_LT(std::abs(after.mean_signed_mm), 0.15);
  // Organized layout and boundary flags stay as they were.
  EXPECT_TRUE(t_auto->organized);
  EXPECT_EQ(t_auto->boundary, t_raw->boundary);
}

TEST(Denoise, OffByDefaultForMeshesAndOnWhenAsked) {
  Mesh ball = sphere(60, Eigen::Vector3d::Zero(), 40, 80);
  std::mt19937 rng(3);
  std::normal_distribution<float> noise(0.0f, 0.8f);
  for (Eigen::Index i = 0; i < ball.V.rows(); ++i) {
    const Eigen::Vector3f n = ball.V.row(i).normalized();
    ball.V.row(i) += noise(rng) * n;
  }
  auto plain = make_target(ball);
  ASSERT_TRUE(plain);
  EXPECT_EQ(plain->cloud.P, ball.V);  // a mesh target is taken as given unless asked
  TargetParams tp;
  tp.denoise_radius_mm = 12.0;  // ~3 vertex spacings of this sphere
  auto smooth = make_target(ball, tp);
  ASSERT_TRUE(smooth);
  const SphereError a = sphere_error(plain->cloud, 60, Eigen::Vector3d::Zero());
  const SphereError b = sphere_error(smooth->cloud, 60, Eigen::Vector3d::Zero());
  EXPECT_LT(b.rms_mm, 0.6 * a.rms_mm);
  EXPECT_LT(std::abs(b.mean_signed_mm), 0.2);
}

TEST(Denoise, SparseOrDegenerateInputIsLeftAlone) {
  MatrixX3f P(5, 3), N;
  P << 0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0.5f, 0.5f, 0.1f;
  const MatrixX3f P0 = P;
  EXPECT_EQ(denoise_surface_points(P, N, 5.0), 0);  // fewer than 10 points: nothing to fit
  EXPECT_EQ(P, P0);
  EXPECT_EQ(denoise_surface_points(P, N, 0.0), 0);
  EXPECT_EQ(denoise_surface_points(P, N, std::nan("")), 0);
  // Collinear points: no plane; the points must come back finite.
  MatrixX3f L(40, 3), NL;
  for (int i = 0; i < 40; ++i) L.row(i) << float(i) * 0.1f, 0, 0;
  denoise_surface_points(L, NL, 2.0);
  EXPECT_TRUE(L.allFinite());
}

}  // namespace
}  // namespace meshreel
