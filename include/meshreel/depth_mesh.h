// The organized grid mesh of a depth frame: neighbouring pixels joined into triangles, with no triangle
// across a depth jump (an object's silhouette against the background) or a hole.
#pragma once

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"

namespace meshreel {

struct GridMeshParams {
  // Two neighbours are joined when their depths differ by at most this fraction of the nearer one
  // (0.03 at 600 mm is 18 mm: well above the sensor noise, well below a face-to-wall jump).
  double max_jump_fraction = 0.03;
  double max_jump_mm = 0.0;  // > 0: also an absolute limit on the depth difference
  int stride_px = 1;         // the stride the cloud was back-projected with (BackProjectParams::stride_px)
};

// cloud: from back_project, with params.stride_px equal to its stride. Returns a mesh whose
// vertices are the cloud's points (same order, normals carried over) and whose triangles face the camera
// (counter-clockwise seen from it).
Mesh grid_mesh(const OrganizedPointCloud& cloud, const GridMeshParams& params = {});

}  // namespace meshreel
