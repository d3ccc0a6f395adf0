// Plain geometry values passed between stages. No algorithms live here as member functions.
#pragma once

#include <string>
#include <vector>

#include "meshreel/types.h"

namespace meshreel {

struct Material {
  std::string name;
  std::string texture_path;  // absolute or relative to the working directory; empty when untextured
  // Encoded image bytes (PNG or JPEG) when the texture came embedded in the file (GLB, data URI, .3ba v1);
  // takes precedence over texture_path when both are set.
  std::vector<unsigned char> texture_data;
  Eigen::Vector3f diffuse = Eigen::Vector3f(0.8f, 0.8f, 0.8f);
};

// A triangle mesh in millimetres.
//  V   #V x 3 vertex positions
//  F   #F x 3 triangles, indices into V (counter-clockwise seen from outside)
//  UV  #UV x 2 texture coordinates (optional); FUV #F x 3 per-corner indices into UV. UVs have their own
//      indices because a photogrammetry model splits its texture along seams that the geometry does not have.
//  N   #V x 3 per-vertex normals (optional, unit length)
//  C   #V x 3 per-vertex colours in [0, 1] (optional)
//  Q   #V per-vertex scalar (optional): PLY quality/confidence, or an error value to show as a heatmap
// A mesh with no triangles is a point set.
struct Mesh {
  MatrixX3f V;
  MatrixX3i F;
  MatrixX2f UV;
  MatrixX3i FUV;
  MatrixX3f N;
  MatrixX3f C;
  VectorXf Q;
  Material material;
  // Polygons in the file before triangulation (a quad counts once); equals F.rows() for triangle files.
  int64_t source_polygon_count = 0;

  int64_t num_vertices() const { return V.rows(); }
  int64_t num_faces() const { return F.rows(); }
  bool has_uvs() const { return UV.rows() > 0 && FUV.rows() == F.rows(); }
  bool has_normals() const { return N.rows() == V.rows() && V.rows() > 0; }
  bool has_colors() const { return C.rows() == V.rows() && V.rows() > 0; }
  bool has_scalar() const { return Q.size() == V.rows() && V.rows() > 0; }
};

// Area-weighted per-vertex normals, accumulated from face normals in O(#F). Vertices on no face get (0,0,1).
MatrixX3f vertex_normals(const MatrixX3f& V, const MatrixX3i& F);

// Checks the invariants every stage relies on; the message names what is wrong. Used by readers and tests.
std::string validate_mesh(const Mesh& mesh);

// Multiplies positions by `factor` (normals are unchanged).
void scale_mesh(Mesh& mesh, double factor);

// The texture-seam split done once for drawing: every (vertex, uv) pair becomes one output vertex, so each
// GPU vertex has one UV. `source_vertex[k]` is the input vertex of output vertex k, so per-frame positions
// can be gathered without redoing the split.
struct SeamSplit {
  MatrixX3i F;                        // #F x 3 triangles over the split vertices
  MatrixX2f UV;                       // #S x 2, one per split vertex (empty when the mesh has no UVs)
  std::vector<int32_t> source_vertex; // #S
};
SeamSplit split_seams(const Mesh& mesh);

}  // namespace meshreel
