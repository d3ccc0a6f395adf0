// Organized grid meshing of a back-projected depth frame: each 2x2 block of valid pixels gives two
// triangles, split along the diagonal with the smaller depth difference; an edge whose depth jump exceeds
// max_jump_fraction of its nearer depth is not bridged (the usual "range image triangulation" rule, e.g.
// Curless & Levoy, SIGGRAPH 1996, Sec. 4, which drops triangles with edges of large depth difference).
#include "meshreel/depth_mesh.h"

#include <algorithm>
#include <cmath>

namespace meshreel {

Mesh grid_mesh(const OrganizedPointCloud& cloud, const GridMeshParams& params) {
  Mesh mesh;
  mesh.V = cloud.cloud.P;
  if (cloud.cloud.has_normals()) mesh.N = cloud.cloud.N;
  if (cloud.cloud.has_colors()) mesh.C = cloud.cloud.C;
  const int W = cloud.intrinsics.width, H = cloud.intrinsics.height;
  const int s = std::max(1, params.stride_px);
  if (cloud.point_at_pixel.size() != static_cast<size_t>(W) * H || W <= s || H <= s) {
    mesh.F.resize(0, 3);
    return mesh;
  }
  auto idx = [&](int u, int v) -> int32_t {
    return (u >= W || v >= H) ? -1 : cloud.point_at_pixel[static_cast<size_t>(v) * W + u];
  };
  auto z = [&](int32_t i) { return static_cast<double>(mesh.V(i, 2)); };
  auto joined = [&](int32_t a, int32_t b) {
    const double za = z(a), zb = z(b), d = std::abs(za - zb);
    if (d > params.max_jump_fraction * std::min(za, zb)) return false;
    return !(params.max_jump_mm > 0 && d > params.max_jump_mm);
  };
  std::vector<Eigen::Vector3i> tris;
  tris.reserve(cloud.cloud.P.rows() * 2);
  // a b      camera frame: u right, v down, z away from the viewer, so (a, c, b) is counter-clockwise
  // c d      seen from the camera
  for (int v = 0; v + s < H; v += s)
    for (int u = 0; u + s < W; u += s) {
      const int32_t a = idx(u, v), b = idx(u + s, v), c = idx(u, v + s), d = idx(u + s, v + s);
      const bool ab = a >= 0 && b >= 0 && joined(a, b), ac = a >= 0 && c >= 0 && joined(a, c);
      const bool bd = b >= 0 && d >= 0 && joined(b, d), cd = c >= 0 && d >= 0 && joined(c, d);
      const bool bc = b >= 0 && c >= 0 && joined(b, c), ad = a >= 0 && d >= 0 && joined(a, d);
      const bool split_bc = !(ad && (!bc || std::abs(z(a) - z(d)) < std::abs(z(b) - z(c))));
      if (split_bc && bc) {
        if (ab && ac) tris.emplace_back(a, c, b);
        if (bd && cd) tris.emplace_back(b, c, d);
      } else if (ad) {
        if (ac && cd) tris.emplace_back(a, c, d);
        if (ab && bd) tris.emplace_back(a, d, b);
      }
    }
  mesh.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) mesh.F.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
  mesh.source_polygon_count = mesh.F.rows();
  return mesh;
}

}  // namespace meshreel
