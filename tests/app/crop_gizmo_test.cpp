// The crop gizmo's handles under the orbit camera: a drag moves what the handle says, by what the cursor
// covered at the handle's depth.
#include "meshreel/render/crop_gizmo.h"

#include <gtest/gtest.h>

namespace meshreel::render {
namespace {

constexpr float kW = 800.0f, kH = 600.0f;

OrbitCamera front_camera() {
  OrbitCamera c;  // looks along -z from +z at the origin
  c.target = {0, 0, 0};
  c.distance = 500;
  return c;
}

CropGizmo box() {
  CropGizmo g;
  g.shape = CropGizmo::Shape::Box;
  g.box_min = {-80, -100, -60};
  g.box_max = {80, 100, 60};
  return g;
}

glm::vec2 px(const OrbitCamera& c, const glm::vec3& p) {
  glm::vec2 out;
  EXPECT_TRUE(project_to_pixel(c, kW, kH, p, out));
  return out;
}

TEST(CropGizmo, AFaceHandleDraggedAlongItsAxisMovesThatFaceOnly) {
  const OrbitCamera c = front_camera();
  CropGizmo g = box();
  const auto hs = gizmo_handles(g, c);
  ASSERT_EQ(hs.size(), 7u);
  const glm::vec2 at = px(c, hs[1]);  // the +x face
  EXPECT_EQ(gizmo_hit(g, c, kW, kH, at + glm::vec2(3, -2)), 1);
  // 40 px to the right: the +x face moves out by 40 px at its depth (z = 0, 500 from the eye).
  const double mm_per_px = 2.0 * std::tan(0.5 * c.fov_y_rad) * 500.0 / kH;
  gizmo_drag(g, 1, c, kW, kH, at, at + glm::vec2(40, 0));
  EXPECT_NEAR(g.box_max.x, 80 + 40 * mm_per_px, 0.05);
  EXPECT_DOUBLE_EQ(g.box_min.x, -80);
  EXPECT_DOUBLE_EQ(g.box_max.y, 100);
  // A vertical drag says nothing about x.
  const double x = g.box_max.x;
  gizmo_drag(g, 1, c, kW, kH, at, at + glm::vec2(0, 50));
  EXPECT_NEAR(g.box_max.x, x, 1e-6);
  // Dragging the top face (+y) up on screen raises it; past the bottom face it stops min_size above it.
  const glm::vec2 top = px(c, gizmo_handles(g, c)[3]);
  gizmo_drag(g, 3, c, kW, kH, top, top + glm::vec2(0, -20));
  EXPECT_NEAR(g.box_max.y, 100 + 20 * mm_per_px, 0.05);
  gizmo_drag(g, 3, c, kW, kH, top, top + glm::vec2(0, 5000));
  EXPECT_DOUBLE_EQ(g.box_max.y, g.box_min.y + g.min_size);
  // The z faces point (nearly) at the eye from the front: their drag does nothing rather than jump.
  const glm::dvec3 before = g.box_max;
  const glm::vec2 front = px(c, gizmo_handles(g, c)[5]);
  gizmo_drag(g, 5, c, kW, kH, front, front + glm::vec2(30, 30));
  EXPECT_NEAR(g.box_max.z, before.z, 1e-3);
}

TEST(CropGizmo, FromTheSideTheDepthFaceFollowsTheCursor) {
  OrbitCamera c = front_camera();
  c.yaw_rad = float(M_PI / 2);  // from +x or -x: z now runs across the screen
  CropGizmo g = box();
  const glm::vec3 p = gizmo_handles(g, c)[5];
  const glm::vec2 a = px(c, p), b = px(c, p + glm::vec3(0, 0, 10));
  ASSERT_GT(std::abs(b.x - a.x), 1.0f);
  gizmo_drag(g, 5, c, kW, kH, a, b);  // the cursor moves where +10 mm of z projects
  EXPECT_NEAR(g.box_max.z, 70, 0.05);
}

TEST(CropGizmo, SphereCentreMovesInTheViewPlaneAndTheRadiusFollowsTheCursor) {
  const OrbitCamera c = front_camera();
  CropGizmo g;
  g.centre = {0, 0, 0};
  g.radius = 90;
  const auto hs = gizmo_handles(g, c);
  ASSERT_EQ(hs.size(), 2u);
  const glm::vec2 centre = px(c, hs[0]), rim = px(c, hs[1]);
  EXPECT_EQ(gizmo_hit(g, c, kW, kH, rim), 1);
  EXPECT_EQ(gizmo_hit(g, c, kW, kH, centre), 0);
  EXPECT_EQ(gizmo_hit(g, c, kW, kH, centre + glm::vec2(60, 60)), -1);
  gizmo_drag(g, 1, c, kW, kH, rim, rim + glm::vec2(rim.x - centre.x, 0));  // twice as far from the centre
  EXPECT_NEAR(g.radius, 180, 0.5);
  const double mm_per_px = 2.0 * std::tan(0.5 * c.fov_y_rad) * 500.0 / kH;
  gizmo_drag(g, 0, c, kW, kH, centre, centre + glm::vec2(10, -20));  // right and up on screen
  EXPECT_NEAR(g.centre.x, 10 * mm_per_px, 1e-3);
  EXPECT_NEAR(g.centre.y, 20 * mm_per_px, 1e-3);
  EXPECT_NEAR(g.centre.z, 0, 1e-3);
  gizmo_drag(g, 1, c, kW, kH, rim, px(c, glm::vec3(g.centre)));  // onto the centre: the radius stops at min_size
  EXPECT_DOUBLE_EQ(g.radius, g.min_size);
}

TEST(CropGizmo, LinesOutlineTheShape) {
  const OrbitCamera c = front_camera();
  EXPECT_EQ(gizmo_lines(box(), c).size(), 12u);
  CropGizmo s;
  s.radius = 50;
  const auto lines = gizmo_lines(s, c);
  ASSERT_EQ(lines.size(), 4u * 48u);
  for (const auto& [a, b] : lines) {
    EXPECT_NEAR(glm::length(a), 50.0f, 1e-3f);
    EXPECT_NEAR(glm::length(b), 50.0f, 1e-3f);
  }
}

}  // namespace
}  // namespace meshreel::render
