#pragma once

#include "meshreel/mesh.h"
#include "meshreel/types.h"

namespace meshreel {

// Points in millimetres with optional per-point normals (unit), colours in [0, 1] and confidence (>= 0,
// larger is more trusted; used as a weight by reconstruction and registration).
struct PointCloud {
  MatrixX3f P;
  MatrixX3f N;
  MatrixX3f C;
  VectorXf confidence;

  int64_t size() const { return P.rows(); }
  bool has_normals() const { return N.rows() == P.rows() && P.rows() > 0; }
  bool has_colors() const { return C.rows() == P.rows() && P.rows() > 0; }
  bool has_confidence() const { return confidence.size() == P.rows() && P.rows() > 0; }
};

// The vertices of a mesh as a point cloud (normals, colours and the scalar as confidence carried over).
PointCloud to_point_cloud(const Mesh& mesh);
// A point cloud as a mesh with no faces, so it can be written by the mesh writers.
Mesh to_point_mesh(const PointCloud& cloud);

}  // namespace meshreel
