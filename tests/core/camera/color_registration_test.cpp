// Colour registered to depth through the colour camera's own pinhole and pose: against the colour the depth
// camera itself would have seen (the virtual colour camera rendered from the depth camera's pose).
#include "meshreel/color_registration.h"

#include <gtest/gtest.h>

#include <cstdlib>

#include "meshreel/virtual_color_camera.h"
#include "meshreel/virtual_depth_camera.h"

namespace meshreel {
namespace {

// A 300 mm checkered wall at z = 600 mm and a 60 mm plain square floating in front of it at z = 400 mm
// (camera frame of the depth camera = model frame).
Mesh scene() {
  Mesh m;
  m.V.resize(8, 3);
  m.V << -150, -150, 600, 150, -150, 600, 150, 150, 600, -150, 150, 600,  //
      -30, -30, 400, 30, -30, 400, 30, 30, 400, -30, 30, 400;
  m.F.resize(4, 3);
  m.F << 0, 2, 1, 0, 3, 2, 4, 6, 5, 4, 7, 6;
  m.UV.resize(8, 2);
  m.UV << 0, 1, 1, 1, 1, 0, 0, 0,  //
      0.01, 0.01, 0.02, 0.01, 0.02, 0.02, 0.01, 0.02;  // the square samples one (dark) texel area
  m.FUV = m.F;
  return m;
}

AlbedoSource checker() {
  AlbedoSource a;
  a.texture.width = a.texture.height = 64;
  a.texture.rgb.resize(64 * 64 * 3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      const bool on = ((x / 8) + (y / 8)) % 2 == 0;
      uint8_t* p = &a.texture.rgb[(size_t(y) * 64 + size_t(x)) * 3];
      p[0] = on ? 230 : 20, p[1] = on ? 200 : 40, p[2] = on ? 60 : 160;
    }
  return a;
}

VirtualColorCameraParams exact(const CameraIntrinsics& k) {
  VirtualColorCameraParams p;
  p.intrinsics = k;
  p.blur_sigma_px = 0;
  p.noise_sigma = 0;
  p.specular = 0;
  return p;
}

// The scene seen by the depth camera (exact depth) and the colour it would see itself: the truth.
struct DepthView {
  Mesh mesh = scene();
  AlbedoSource albedo = checker();
  CameraIntrinsics K{160, 120, 200.0, 200.0, 79.5, 59.5};
  VirtualDepthResult depth;
  ColorImage truth;
  DepthView() {
    VirtualDepthCameraParams dp;
    dp.intrinsics = K;
    dp.noise = false;
    dp.min_range_mm = 100;
    depth = render_depth(mesh.V, mesh.F, Eigen::Isometry3d::Identity(), dp);
    truth = render_color(mesh, albedo, {}, Eigen::Isometry3d::Identity(), exact(K)).image;
  }
};

struct Agreement {
  int64_t compared = 0, close = 0;
};
Agreement agree(const ColorImage& got, const ColorImage& truth, const DepthFrame& depth) {
  Agreement a;
  for (size_t i = 0; i < depth.depth.size(); ++i) {
    if (depth.depth[i] == 0) continue;
    const uint8_t* g = &got.rgb[i * 3];
    if (g[0] == 0 && g[1] == 0 && g[2] == 0) continue;  // no colour (occluded or outside)
    const uint8_t* t = &truth.rgb[i * 3];
    ++a.compared;
    a.close += std::abs(int(g[0]) - int(t[0])) + std::abs(int(g[1]) - int(t[1])) + std::abs(int(g[2]) - int(t[2])) < 60;
  }
  return a;
}

TEST(ColorRegistration, ReprojectsAnOffsetColourCameraOntoTheDepthImage) {
  const DepthView view;

  // The colour camera: 25 mm to the right of the depth camera (a PrimeSense's baseline), twice the resolution.
  const CameraIntrinsics Kc{320, 240, 400.0, 400.0, 159.5, 119.5};
  Eigen::Isometry3d color_from_depth = Eigen::Isometry3d::Identity();
  color_from_depth.translation() = Eigen::Vector3d(-25, 0, 0);
  const ColorImage seen = render_color(view.mesh, view.albedo, {}, color_from_depth, exact(Kc)).image;

  ColorRegistrationParams p;
  p.color_intrinsics = Kc;
  p.color_from_depth_mm = color_from_depth;
  auto r = register_color_to_depth(view.depth.frame, seen, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->image.width, 160);
  ASSERT_EQ(r->image.height, 120);
  const Agreement a = agree(r->image, view.truth, view.depth.frame);
  ASSERT_GT(a.compared, 8000);
  EXPECT_GT(double(a.close) / double(a.compared), 0.97) << a.close << " of " << a.compared;
  // The wall just left of the square is seen by depth but hidden from the colour camera, which looks from the
  // right: the parallax at 400 vs 600 mm is 25 * (1/400 - 1/600) * 200 = 4.2 depth pixels wide.
  EXPECT_GT(r->pixels_occluded, 4 * 12 * 2 / 2);
  EXPECT_EQ(r->pixels_colored + r->pixels_occluded + r->pixels_outside,
            std::count_if(view.depth.frame.depth.begin(), view.depth.frame.depth.end(), [](uint16_t z) { return z != 0; }));

  // Ignoring the baseline puts the checker's edges 8 to 12 depth pixels off: clearly worse.
  ColorRegistrationParams naive = p;
  naive.color_from_depth_mm = Eigen::Isometry3d::Identity();
  auto n = register_color_to_depth(view.depth.frame, seen, naive);
  ASSERT_TRUE(n.ok());
  const Agreement b = agree(n->image, view.truth, view.depth.frame);
  EXPECT_LT(double(b.close) / double(b.compared), 0.8) << b.close << " of " << b.compared;
}

TEST(ColorRegistration, ResamplesARegisteredColourImageOfAnotherSize) {
  const DepthView view;
  const CameraIntrinsics Kc = scale_intrinsics(view.K, 320, 240);
  EXPECT_DOUBLE_EQ(Kc.fx, 400.0);
  EXPECT_DOUBLE_EQ(Kc.cx, 159.5);
  const ColorImage seen = render_color(view.mesh, view.albedo, {}, Eigen::Isometry3d::Identity(), exact(Kc)).image;
  ColorRegistrationParams p;
  p.color_intrinsics = Kc;
  auto r = register_color_to_depth(view.depth.frame, seen, p);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->pixels_occluded, 0);
  const Agreement a = agree(r->image, view.truth, view.depth.frame);
  EXPECT_GT(double(a.close) / double(a.compared), 0.97) << a.close << " of " << a.compared;
}

TEST(ColorRegistration, AColourImageOfTheWrongSizeIsAnError) {
  DepthFrame d;
  d.intrinsics = CameraIntrinsics{16, 12, 20.0, 20.0, 7.5, 5.5};
  d.depth.assign(16 * 12, 500);
  ColorImage c;
  c.width = 10;
  c.height = 10;
  c.rgb.assign(300, 128);
  ColorRegistrationParams p;
  p.color_intrinsics = CameraIntrinsics{32, 24, 40.0, 40.0, 15.5, 11.5};
  auto r = register_color_to_depth(d, c, p, "take/color/000001.png");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("take/color/000001.png"), std::string::npos);
  EXPECT_NE(r.error().message.find("10x10"), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace meshreel
