// The Import tab's crop region in the viewport, with handles to drag: pure math over the orbit camera (GLM),
// no GL, so it is unit-tested headless. The viewport draws it and routes drags here; the Import tab owns
// the values (the same ones its fields and `--set import.crop_*` edit).
//
// A box has a handle at the centre of each face (dragged along that face's axis, as in Blender's and
// MeshLab's box gizmos: the drag is projected onto the axis' direction on screen) and one at its centre
// (moves the box in the view plane). A sphere has a handle at its centre (moves it in the view plane) and one
// on its silhouette to the right of the centre (the radius: the cursor's distance from the centre on screen,
// at the centre's depth). Units are the scene's (mm); pixels have y growing down.
#pragma once

#include <utility>
#include <vector>

#include <glm/glm.hpp>

#include "meshreel/render/camera.h"

namespace meshreel::render {

struct CropGizmo {
  enum class Shape { Sphere, Box };
  Shape shape = Shape::Sphere;
  glm::dvec3 box_min{0.0}, box_max{0.0};
  glm::dvec3 centre{0.0};
  double radius = 100.0;
  double min_size = 1.0;  // a drag never makes a box side or the radius smaller than this
};

// Handle ids. Box: 0..5 the faces -x, +x, -y, +y, -z, +z; 6 the centre. Sphere: 0 the centre, 1 the radius.
std::vector<glm::vec3> gizmo_handles(const CropGizmo& g, const OrbitCamera& camera);

// The handle within tolerance_px of the cursor (the nearest; handles behind the eye never), or -1.
int gizmo_hit(const CropGizmo& g, const OrbitCamera& camera, float viewport_w_px, float viewport_h_px,
              const glm::vec2& cursor_px, float tolerance_px = 8.0f);

// Drags handle `id` as the cursor moves from `from_px` to `to_px`.
void gizmo_drag(CropGizmo& g, int id, const OrbitCamera& camera, float viewport_w_px, float viewport_h_px,
                const glm::vec2& from_px, const glm::vec2& to_px);

// Line segments to draw, in world units: a box's 12 edges; a sphere's silhouette circle and its three great
// circles (48 segments each).
std::vector<std::pair<glm::vec3, glm::vec3>> gizmo_lines(const CropGizmo& g, const OrbitCamera& camera);

// A world point in pixels (origin at the viewport's top-left); false when it is behind the eye.
bool project_to_pixel(const OrbitCamera& camera, float viewport_w_px, float viewport_h_px, const glm::vec3& p,
                      glm::vec2& out_px);

}  // namespace meshreel::render
