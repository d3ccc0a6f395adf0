#include "meshreel/render/camera.h"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

namespace meshreel::render {

namespace {
// Stops short of +-90 degrees so that the view matrix' up vector never becomes parallel to the view direction.
constexpr float kMaxPitchRad = 1.55f;
constexpr float kOrbitRadPerPixel = 0.008f;
constexpr float kZoomPerStep = 0.85f;  // distance factor per wheel notch
}  // namespace

glm::vec3 OrbitCamera::forward() const {
  // From target to eye is (cos p sin y, sin p, cos p cos y); positive pitch raises the eye (looks down).
  const glm::vec3 to_eye(std::cos(pitch_rad) * std::sin(yaw_rad), std::sin(pitch_rad),
                         std::cos(pitch_rad) * std::cos(yaw_rad));
  return -to_eye;
}

glm::vec3 OrbitCamera::eye() const { return target - distance * forward(); }

glm::vec3 OrbitCamera::right() const {
  return glm::normalize(glm::cross(forward(), glm::vec3(0.0f, 1.0f, 0.0f)));
}

glm::vec3 OrbitCamera::up() const { return glm::cross(right(), forward()); }

glm::mat4 OrbitCamera::view() const { return glm::lookAt(eye(), target, glm::vec3(0.0f, 1.0f, 0.0f)); }

float OrbitCamera::near_plane() const {
  // As close to the scene as it allows, but never so close to the eye that depth precision collapses.
  return std::max(distance - 2.0f * scene_radius, distance * 0.002f);
}

float OrbitCamera::far_plane() const { return distance + 2.0f * scene_radius; }

glm::mat4 OrbitCamera::projection(float aspect) const {
  return glm::perspective(fov_y_rad, std::max(aspect, 1e-6f), near_plane(), far_plane());
}

float OrbitCamera::world_per_pixel(float viewport_h_px) const {
  return 2.0f * distance * std::tan(0.5f * fov_y_rad) / std::max(viewport_h_px, 1.0f);
}

void OrbitCamera::orbit(float dx_px, float dy_px) {
  // Dragging right turns the object right (the camera goes left), like MeshLab and Blender.
  yaw_rad -= dx_px * kOrbitRadPerPixel;
  pitch_rad = std::clamp(pitch_rad + dy_px * kOrbitRadPerPixel, -kMaxPitchRad, kMaxPitchRad);
  yaw_rad = std::remainder(yaw_rad, 2.0f * 3.14159265f);
}

void OrbitCamera::pan(float dx_px, float dy_px, float viewport_h_px) {
  // The point under the cursor follows the cursor: move the target against the drag.
  const float s = world_per_pixel(viewport_h_px);
  target += (-dx_px * s) * right() + (dy_px * s) * up();
}

glm::vec3 OrbitCamera::cursor_on_target_plane(float cursor_x_px, float cursor_y_px, float viewport_w_px,
                                              float viewport_h_px) const {
  const float s = world_per_pixel(viewport_h_px);
  const float ox = cursor_x_px - 0.5f * viewport_w_px;
  const float oy = cursor_y_px - 0.5f * viewport_h_px;
  return target + (ox * s) * right() - (oy * s) * up();
}

void OrbitCamera::zoom(float steps, float cursor_x_px, float cursor_y_px, float viewport_w_px,
                       float viewport_h_px) {
  const float wanted = std::clamp(distance * std::pow(kZoomPerStep, steps), 1e-3f * scene_radius,
                                  1e3f * scene_radius);
  const float factor = wanted / distance;
  const glm::vec3 anchor = cursor_on_target_plane(cursor_x_px, cursor_y_px, viewport_w_px, viewport_h_px);
  // Scaling the target's offset from the anchor by the same factor as the distance keeps the anchor at the same
  // pixel: both the plane's pixel size and the offset shrink together.
  target = anchor + (target - anchor) * factor;
  distance = wanted;
}

void OrbitCamera::frame(const glm::vec3& box_min, const glm::vec3& box_max, float aspect) {
  target = 0.5f * (box_min + box_max);
  const float radius = std::max(0.5f * glm::length(box_max - box_min), 1e-3f);
  // The bounding sphere must fit the narrower of the two fields of view.
  const float half_fov_y = 0.5f * fov_y_rad;
  const float half_fov_x = std::atan(std::tan(half_fov_y) * std::max(aspect, 1e-6f));
  const float half_fov = std::min(half_fov_x, half_fov_y);
  distance = 1.05f * radius / std::sin(half_fov);
  scene_radius = radius;
}

}  // namespace meshreel::render
