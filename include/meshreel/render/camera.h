// Turntable orbit camera for the 3D viewport: pure math (GLM), no GL, so it is unit-tested headless.
//
// The camera looks at `target` from `distance` away; `yaw` turns about the world up axis (+Y) and `pitch`
// tilts towards it. A turntable (Blender's default, MeshLab's with Y locked) never rolls, which keeps a face
// upright while orbiting; a free trackball is easy to get lost in when inspecting a head.
// Units are the scene's (millimetres in MeshReel); screen quantities are in pixels with y growing down.
#pragma once

#include <glm/glm.hpp>

namespace meshreel::render {

struct OrbitCamera {
  glm::vec3 target{0.0f, 0.0f, 0.0f};
  float distance = 500.0f;    // eye to target
  float yaw_rad = 0.0f;       // 0 looks along -Z (from +Z), the usual "front" of a scanned face
  float pitch_rad = 0.0f;     // positive looks down from above; clamped short of the poles
  float fov_y_rad = 0.6981317f;  // 40 degrees: little perspective distortion on a face
  float scene_radius = 250.0f;   // sets the clip planes so the whole scene stays between them

  glm::vec3 eye() const;
  glm::vec3 forward() const;  // unit, eye towards target
  glm::vec3 right() const;    // unit, screen +x
  glm::vec3 up() const;       // unit, screen +y (up on screen)
  glm::mat4 view() const;
  glm::mat4 projection(float aspect) const;
  float near_plane() const;
  float far_plane() const;

  // World units covered by one pixel at the target's depth, for a viewport `viewport_h_px` tall.
  float world_per_pixel(float viewport_h_px) const;

  // Mouse gestures; dx, dy are the cursor movement in pixels (y down).
  void orbit(float dx_px, float dy_px);
  void pan(float dx_px, float dy_px, float viewport_h_px);
  // Positive steps zoom in. Zooms towards the point under the cursor on the plane through the target facing
  // the camera, so what is under the cursor stays under it (Blender's "zoom to mouse position").
  // cursor_* are in pixels relative to the viewport's top-left corner.
  void zoom(float steps, float cursor_x_px, float cursor_y_px, float viewport_w_px, float viewport_h_px);

  // Looks at the box (centre and full extent) from the current direction so it fills the view with a margin.
  void frame(const glm::vec3& box_min, const glm::vec3& box_max, float aspect);

  // World point where the cursor's ray meets the plane through `target` facing the camera.
  glm::vec3 cursor_on_target_plane(float cursor_x_px, float cursor_y_px, float viewport_w_px,
                                   float viewport_h_px) const;
};

}  // namespace meshreel::render
