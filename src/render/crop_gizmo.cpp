// The crop gizmo's handles, hit test and drags (crop_gizmo.h).
#include "meshreel/render/crop_gizmo.h"

#include <algorithm>
#include <cmath>

namespace meshreel::render {

namespace {

// World units per pixel at the depth of p (the view's perspective: farther points move more per pixel).
double world_per_pixel_at(const OrbitCamera& c, float viewport_h_px, const glm::vec3& p) {
  const double depth = std::max(1e-6, double(glm::dot(p - c.eye(), c.forward())));
  return 2.0 * std::tan(0.5 * double(c.fov_y_rad)) * depth / std::max(1.0, double(viewport_h_px));
}

// The screen movement moved into the view plane at p.
glm::dvec3 view_plane_move(const OrbitCamera& c, float viewport_h_px, const glm::vec3& p, const glm::vec2& d_px) {
  const double s = world_per_pixel_at(c, viewport_h_px, p);
  return (glm::dvec3(c.right()) * double(d_px.x) - glm::dvec3(c.up()) * double(d_px.y)) * s;
}

}  // namespace

bool project_to_pixel(const OrbitCamera& camera, float w, float h, const glm::vec3& p, glm::vec2& out) {
  const glm::vec4 clip = camera.projection(w / std::max(1.0f, h)) * camera.view() * glm::vec4(p, 1.0f);
  if (clip.w <= 1e-6f) return false;
  out = glm::vec2((0.5f + 0.5f * clip.x / clip.w) * w, (0.5f - 0.5f * clip.y / clip.w) * h);
  return true;
}

std::vector<glm::vec3> gizmo_handles(const CropGizmo& g, const OrbitCamera& camera) {
  std::vector<glm::vec3> out;
  if (g.shape == CropGizmo::Shape::Box) {
    const glm::dvec3 c = 0.5 * (g.box_min + g.box_max);
    for (int k = 0; k < 6; ++k) {
      glm::dvec3 p = c;
      p[k / 2] = (k % 2 == 0) ? g.box_min[k / 2] : g.box_max[k / 2];
      out.emplace_back(p);
    }
    out.emplace_back(c);
  } else {
    out.emplace_back(g.centre);
    out.emplace_back(g.centre + glm::dvec3(camera.right()) * g.radius);
  }
  return out;
}

int gizmo_hit(const CropGizmo& g, const OrbitCamera& camera, float w, float h, const glm::vec2& cursor, float tol) {
  const std::vector<glm::vec3> hs = gizmo_handles(g, camera);
  int best = -1;
  float best_d = tol;
  for (size_t i = 0; i < hs.size(); ++i) {
    glm::vec2 px;
    if (!project_to_pixel(camera, w, h, hs[i], px)) continue;
    const float d = glm::length(px - cursor);
    if (d <= best_d) best_d = d, best = int(i);
  }
  return best;
}

void gizmo_drag(CropGizmo& g, int id, const OrbitCamera& camera, float w, float h, const glm::vec2& from, const glm::vec2& to) {
  const std::vector<glm::vec3> hs = gizmo_handles(g, camera);
  if (id < 0 || id >= int(hs.size())) return;
  const glm::vec3 p = hs[size_t(id)];
  if (g.shape == CropGizmo::Shape::Box) {
    if (id == 6) {
      const glm::dvec3 m = view_plane_move(camera, h, p, to - from);
      g.box_min += m;
      g.box_max += m;
      return;
    }
    const int axis = id / 2;
    // The axis' direction on screen, in pixels per world unit, at the handle: the drag's component along it.
    glm::vec3 q = p;
    q[axis] += 1.0f;
    glm::vec2 a, b;
    if (!project_to_pixel(camera, w, h, p, a) || !project_to_pixel(camera, w, h, q, b)) return;
    const glm::vec2 s = b - a;
    const float s2 = glm::dot(s, s);
    // An axis within ~70 deg of the view direction moves by under a third of a lateral one on screen: a
    // drag along it would make the face jump, so it says nothing (turn the view to drag that face).
    if (double(std::sqrt(s2)) < 0.35 / world_per_pixel_at(camera, h, p)) return;
    const double delta = double(glm::dot(to - from, s) / s2);
    if (id % 2 == 0) g.box_min[axis] = std::min(g.box_min[axis] + delta, g.box_max[axis] - g.min_size);
    else g.box_max[axis] = std::max(g.box_max[axis] + delta, g.box_min[axis] + g.min_size);
    return;
  }
  if (id == 0) {
    g.centre += view_plane_move(camera, h, p, to - from);
    return;
  }
  glm::vec2 c;
  if (!project_to_pixel(camera, w, h, glm::vec3(g.centre), c)) return;
  g.radius = std::max(g.min_size, double(glm::length(to - c)) * world_per_pixel_at(camera, h, glm::vec3(g.centre)));
}

std::vector<std::pair<glm::vec3, glm::vec3>> gizmo_lines(const CropGizmo& g, const OrbitCamera& camera) {
  std::vector<std::pair<glm::vec3, glm::vec3>> out;
  if (g.shape == CropGizmo::Shape::Box) {
    auto corner = [&](int k) {
      return glm::vec3(float((k & 1) ? g.box_max.x : g.box_min.x), float((k & 2) ? g.box_max.y : g.box_min.y),
                       float((k & 4) ? g.box_max.z : g.box_min.z));
    };
    for (int k = 0; k < 8; ++k)
      for (int bit : {1, 2, 4})
        if (!(k & bit)) out.emplace_back(corner(k), corner(k | bit));
    return out;
  }
  constexpr int kSegments = 48;
  const glm::vec3 c(g.centre);
  const float r = float(g.radius);
  const glm::vec3 frames[4][2] = {{camera.right(), camera.up()},
                                  {{1, 0, 0}, {0, 1, 0}},
                                  {{0, 1, 0}, {0, 0, 1}},
                                  {{0, 0, 1}, {1, 0, 0}}};
  for (const auto& f : frames)
    for (int i = 0; i < kSegments; ++i) {
      const float t0 = 2.0f * float(M_PI) * float(i) / kSegments, t1 = 2.0f * float(M_PI) * float(i + 1) / kSegments;
      out.emplace_back(c + r * (std::cos(t0) * f[0] + std::sin(t0) * f[1]), c + r * (std::cos(t1) * f[0] + std::sin(t1) * f[1]));
    }
  return out;
}

}  // namespace meshreel::render
