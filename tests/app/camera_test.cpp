#include "meshreel/render/camera.h"

#include <gtest/gtest.h>

#include <glm/gtc/matrix_transform.hpp>

namespace meshreel::render {
namespace {

constexpr float kW = 800.0f, kH = 600.0f;

// World point to pixel (origin top-left, y down) in a kW x kH viewport.
glm::vec2 to_pixel(const OrbitCamera& c, const glm::vec3& p) {
  const glm::vec4 clip = c.projection(kW / kH) * c.view() * glm::vec4(p, 1.0f);
  const glm::vec3 ndc = glm::vec3(clip) / clip.w;
  return {(ndc.x * 0.5f + 0.5f) * kW, (0.5f - ndc.y * 0.5f) * kH};
}

TEST(OrbitCamera, DefaultLooksDownMinusZAtTheTarget) {
  OrbitCamera c;
  c.target = {10, 20, 30};
  c.distance = 100;
  EXPECT_NEAR(c.eye().z, 130.0f, 1e-4f);
  const glm::vec4 t = c.view() * glm::vec4(c.target, 1.0f);
  EXPECT_NEAR(t.x, 0.0f, 1e-4f);
  EXPECT_NEAR(t.y, 0.0f, 1e-4f);
  EXPECT_NEAR(t.z, -100.0f, 1e-3f);
  const glm::vec2 px = to_pixel(c, c.target);
  EXPECT_NEAR(px.x, kW / 2, 1e-2f);
  EXPECT_NEAR(px.y, kH / 2, 1e-2f);
}

TEST(OrbitCamera, FrameFitsEveryCornerInsideTheView) {
  OrbitCamera c;
  c.yaw_rad = 0.7f;
  c.pitch_rad = -0.3f;
  const glm::vec3 lo(-80, -120, -60), hi(90, 130, 110);
  c.frame(lo, hi, kW / kH);
  for (int k = 0; k < 8; ++k) {
    const glm::vec3 p((k & 1) ? hi.x : lo.x, (k & 2) ? hi.y : lo.y, (k & 4) ? hi.z : lo.z);
    const glm::vec2 px = to_pixel(c, p);
    EXPECT_GT(px.x, 0.0f);
    EXPECT_LT(px.x, kW);
    EXPECT_GT(px.y, 0.0f);
    EXPECT_LT(px.y, kH);
    const float depth = -(c.view() * glm::vec4(p, 1.0f)).z;
    EXPECT_GT(depth, c.near_plane());
    EXPECT_LT(depth, c.far_plane());
  }
  // Not absurdly far either: the box's height takes a good part of the view.
  EXPECT_GT(std::abs(to_pixel(c, {0, hi.y, 0}).y - to_pixel(c, {0, lo.y, 0}).y), 0.4f * kH);
}

TEST(OrbitCamera, OrbitKeepsDistanceAndClampsPitch) {
  OrbitCamera c;
  c.distance = 250;
  c.orbit(120, 40);
  EXPECT_NEAR(glm::length(c.eye() - c.target), 250.0f, 1e-3f);
  c.orbit(0, 100000);
  EXPECT_LT(c.pitch_rad, 1.5708f);
  EXPECT_GT(glm::dot(c.up(), glm::vec3(0, 1, 0)), 0.0f);  // never upside down
  // Dragging right turns the model right, as if grabbing its front: the camera moves to the model's -X
  // side, so a point there comes closer. Dragging down shows the model from above.
  OrbitCamera d;
  const float before = glm::length(d.eye() - glm::vec3(-100, 0, 0));
  d.orbit(50, 0);
  EXPECT_LT(glm::length(d.eye() - glm::vec3(-100, 0, 0)), before);
  d.orbit(0, 50);
  EXPECT_GT(d.eye().y, d.target.y);
}

TEST(OrbitCamera, PanMovesTheSceneWithTheCursor) {
  OrbitCamera c;
  c.yaw_rad = 0.4f;
  const glm::vec3 p = c.target;
  const glm::vec2 before = to_pixel(c, p);
  c.pan(30, -20, kH);
  const glm::vec2 after = to_pixel(c, p);
  EXPECT_NEAR(after.x - before.x, 30.0f, 0.05f);
  EXPECT_NEAR(after.y - before.y, -20.0f, 0.05f);
}

TEST(OrbitCamera, ZoomKeepsThePointUnderTheCursor) {
  OrbitCamera c;
  c.pitch_rad = 0.2f;
  const glm::vec2 cursor(620, 150);
  const glm::vec3 anchor = c.cursor_on_target_plane(cursor.x, cursor.y, kW, kH);
  const glm::vec2 px = to_pixel(c, anchor);
  EXPECT_NEAR(px.x, cursor.x, 0.05f);
  EXPECT_NEAR(px.y, cursor.y, 0.05f);
  const float d0 = c.distance;
  c.zoom(2.0f, cursor.x, cursor.y, kW, kH);
  EXPECT_LT(c.distance, d0);
  const glm::vec2 after = to_pixel(c, anchor);
  EXPECT_NEAR(after.x, cursor.x, 0.05f);
  EXPECT_NEAR(after.y, cursor.y, 0.05f);
  c.zoom(-2.0f, cursor.x, cursor.y, kW, kH);
  EXPECT_NEAR(c.distance, d0, 1e-2f);
}

TEST(OrbitCamera, ZoomIsBoundedByTheSceneSize) {
  OrbitCamera c;
  c.scene_radius = 100;
  c.zoom(1000.0f, kW / 2, kH / 2, kW, kH);
  EXPECT_GE(c.distance, 0.1f * 0.999f);
  EXPECT_GT(c.near_plane(), 0.0f);
  c.zoom(-2000.0f, kW / 2, kH / 2, kW, kH);
  EXPECT_LE(c.distance, 1e5f * 1.001f);
}

}  // namespace
}  // namespace meshreel::render
