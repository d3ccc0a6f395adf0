// The virtual colour camera against pixels computed by hand, its texture orientation, and its registration
// to the depth camera.
#include "meshreel/virtual_color_camera.h"

#include <gtest/gtest.h>

#include "meshreel/virtual_depth_camera.h"

namespace meshreel {
namespace {

// A 100 x 100 mm square facing the camera at z = 500 mm (camera frame = model frame), UVs over [0, 1]^2.
Mesh square() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << -50, -50, 500, 50, -50, 500, 50, 50, 500, -50, 50, 500;
  m.F.resize(2, 3);
  m.F << 0, 2, 1, 0, 3, 2;
  m.UV.resize(4, 2);
  // Camera y runs down: the top of the image (y = -50) is the top of the texture (v = 1).
  m.UV << 0, 1, 1, 1, 1, 0, 0, 0;
  m.FUV = m.F;
  return m;
}

VirtualColorCameraParams exact(CameraIntrinsics k = {64, 48, 200.0, 200.0, 31.5, 23.5}) {
  VirtualColorCameraParams p;
  p.intrinsics = k;
  p.blur_sigma_px = 0;
  p.noise_sigma = 0;
  return p;
}

const uint8_t* pixel(const ColorImage& im, int u, int v) { return im.rgb.data() + (size_t(v) * size_t(im.width) + size_t(u)) * 3; }

TEST(VirtualColorCamera, ShadesAPixelAsComputedByHand) {
  Mesh m = square();
  m.C = MatrixX3f::Zero(4, 3);
  m.C.rowwise() = Eigen::RowVector3f(0.5f, 0.25f, 0.125f);
  VirtualColorCameraParams p = exact({64, 48, 200.0, 200.0, 32.0, 24.0});
  // Light straight from the camera: n.L = 1; at the centre pixel the view ray is the axis, so n.h = 1 too.
  // c = a (ambient 0.3 + 0.8 * 1) + 0.8 * 0.04 * 1^24 = 1.1 a + 0.032, times 255, rounded.
  p.light_direction_camera = Eigen::Vector3d(0, 0, -1);
  VirtualColorResult r = render_color(m, AlbedoSource{}, {}, Eigen::Isometry3d::Identity(), p);
  const uint8_t* c = pixel(r.image, 32, 24);
  EXPECT_EQ(c[0], 148);  // (0.55 + 0.032) * 255 = 148.4
  EXPECT_EQ(c[1], 78);   // (0.275 + 0.032) * 255 = 78.3
  EXPECT_EQ(c[2], 43);   // (0.1375 + 0.032) * 255 = 43.2
  // A light 36.9 degrees off the normal, from above: n.L = 0.8; h = normalize(L + eye) = (0, -0.316, -0.949).
  // red = (0.5 (0.3 + 0.8 * 0.8) + 0.8 * 0.04 * 0.9487^24) * 255 = (0.47 + 0.00904) * 255 = 122.2
  p.light_direction_camera = Eigen::Vector3d(0, -0.6, -0.8);
  r = render_color(m, AlbedoSource{}, {}, Eigen::Isometry3d::Identity(), p);
  EXPECT_EQ(pixel(r.image, 32, 24)[0], 122);
  // Gain scales everything; the background is the background colour.
  p.gain = 0.5;
  r = render_color(m, AlbedoSource{}, {}, Eigen::Isometry3d::Identity(), p);
  EXPECT_EQ(pixel(r.image, 32, 24)[0], 61);
  EXPECT_EQ(pixel(r.image, 0, 0)[0], uint8_t(std::lround(0.25 * 0.5 * 255)));
  EXPECT_EQ(r.triangle[0], -1);
}

TEST(VirtualColorCamera, TextureIsSampledTheWayTheUvsSay) {
  Mesh m = square();
  // 8 x 8 texture in quadrants, rows top to bottom: red, green / blue, white (bilinear lookups inside a
  // quadrant see its colour only).
  AlbedoSource a;
  a.texture.width = a.texture.height = 8;
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) {
      const int q = (y < 4 ? 0 : 2) + (x < 4 ? 0 : 1);
      const uint8_t rgb[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}};
      a.texture.rgb.insert(a.texture.rgb.end(), rgb[q], rgb[q] + 3);
    }
  VirtualColorCameraParams p = exact();
  p.light_direction_camera = Eigen::Vector3d(0, 0, -1);
  p.specular = 0;
  p.ambient = 0.25;
  p.light_intensity = 0.75;  // full scale on white facing the light
  const VirtualColorResult r = render_color(m, a, {}, Eigen::Isometry3d::Identity(), p);
  // The square covers u 11.5..51.5, v 3.5..43.5 (40 px per 100 mm at 500 mm); sample inside each quadrant.
  const uint8_t* tl = pixel(r.image, 18, 10);
  const uint8_t* tr = pixel(r.image, 45, 10);
  const uint8_t* bl = pixel(r.image, 18, 37);
  const uint8_t* br = pixel(r.image, 45, 37);
  EXPECT_GT(tl[0], 200);
  EXPECT_LT(tl[1], 60);
  EXPECT_GT(tr[1], 200);
  EXPECT_LT(tr[0], 60);
  EXPECT_GT(bl[2], 200);
  EXPECT_LT(bl[0], 60);
  EXPECT_GT(br[0], 200);
  EXPECT_GT(br[1], 200);
  EXPECT_GT(br[2], 200);
}

TEST(VirtualColorCamera, RegisteredToTheDepthCameraUnlessCalibrationIsOff) {
  Mesh m = square();
  m.C = MatrixX3f::Ones(4, 3);
  const CameraIntrinsics k{64, 48, 200.0, 200.0, 31.5, 23.5};
  VirtualDepthCameraParams dp;
  dp.intrinsics = k;
  dp.noise = false;
  dp.min_range_mm = 100;
  const VirtualDepthResult d = render_depth(m.V, m.F, Eigen::Isometry3d::Identity(), dp);
  VirtualColorCameraParams p = exact(k);
  const VirtualColorResult c = render_color(m, AlbedoSource{}, {}, Eigen::Isometry3d::Identity(), p);
  int same = 0, total = 0;
  for (size_t i = 0; i < d.frame.depth.size(); ++i) {
    total += 1;
    same += (d.frame.depth[i] != 0) == (c.triangle[i] >= 0);
  }
  EXPECT_EQ(same, total) << "every pixel with depth has colour of the surface, and no other";
  p.calibration_offset_px = Eigen::Vector2d(3, 0);
  const VirtualColorResult off = render_color(m, AlbedoSource{}, {}, Eigen::Isometry3d::Identity(), p);
  // The square spans u 11.5..51.5; with the principal point 3 px right it spans 14.5..54.5.
  EXPECT_GE(c.triangle[size_t(23) * 64 + 12], 0);
  EXPECT_LT(off.triangle[size_t(23) * 64 + 12], 0) << "the square's left column moved 3 px right";
  EXPECT_LT(c.triangle[size_t(23) * 64 + 53], 0);
  EXPECT_GE(off.triangle[size_t(23) * 64 + 53], 0);
}

}  // namespace
}  // namespace meshreel
