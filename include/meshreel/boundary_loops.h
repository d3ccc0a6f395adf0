// Boundary loops (holes) of a triangle mesh: the closed chains of half-edges that have no opposite
// half-edge. A scan's outer rim is a boundary loop too; it is usually the longest one.
#pragma once

#include <cstdint>
#include <vector>

#include "meshreel/types.h"

namespace meshreel {

struct BoundaryLoop {
  // Vertex indices in the direction of the faces' half-edges along the rim (so, seen from outside the
  // surface, clockwise around the hole). A vertex appears once; loops through a pinch vertex are split.
  std::vector<int32_t> vertices;
  double perimeter_mm = 0.0;
  int64_t num_edges() const { return int64_t(vertices.size()); }
};

// V: #V x 3 positions (for the perimeters); F: #F x 3 triangles. Loops come in order of their first
// boundary half-edge; open chains left over by non-manifold edges are not returned.
std::vector<BoundaryLoop> boundary_loops(const MatrixX3f& V, const MatrixX3i& F);

// Half-edges without an opposite half-edge: 0 for a closed (watertight) consistently oriented mesh.
int64_t count_boundary_edges(const MatrixX3i& F);

// Undirected edges used by more than two triangles, or twice in the same direction.
int64_t count_nonmanifold_edges(const MatrixX3i& F);

}  // namespace meshreel
