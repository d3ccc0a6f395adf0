// Hole filling after Liepa 2003: each boundary loop with at most `max_hole_edges` edges is
//  1. triangulated by dynamic programming, minimising (lexicographically) the largest dihedral angle between
//     neighbouring triangles (the mesh's rim faces included), then the total area;
//  2. refined: triangles are split at their centroid until their size matches the density of the edges
//     around the hole (controlled by `density_control_factor`), with Delaunay-like edge swaps;
//  3. faired: the new vertices solve  L^(k+1) x = 0  with cotangent weights (k = fairing_continuity: 0 gives a
//     membrane, 1 a thin plate that meets the surrounding surface with matching tangents), the rim and the
//     surrounding ring fixed.
// The result is the reference behaviour of CGAL's triangulate_refine_and_fair_hole; docs/repair.md compares.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"

namespace meshreel {

struct HoleFillParams {
  int max_hole_edges = 200;                          // holes with more boundary edges are left open (a scan's
                                                     // outer rim is a long loop); time grows as edges^3
  bool refine = true;                                // add interior vertices to match the surrounding density
  bool fair = true;                                  // solve for smooth interior positions (needs refine)
  double density_control_factor = std::sqrt(2.0);   // Liepa's alpha: larger gives more, smaller triangles
  int fairing_continuity = 1;                        // 0: Laplacian (membrane), 1: bi-Laplacian (thin plate)
};

struct HoleInfo {
  int64_t boundary_edges = 0;
  double perimeter_mm = 0.0;
  bool filled = false;             // false: larger than max_hole_edges, or no valid triangulation
  int64_t added_vertices = 0;
  int64_t added_faces = 0;
};

struct HoleFillResult {
  int64_t holes_found = 0;
  int64_t holes_filled = 0;
  int64_t holes_skipped = 0;       // too large, or no triangulation avoiding existing edges
  int64_t added_vertices = 0;
  int64_t added_faces = 0;
  bool fairing_converged = true;   // false: the fairing system could not be solved; refined positions kept
  std::vector<HoleInfo> holes;     // one per boundary loop, in boundary_loops() order
  double seconds = 0.0;
  bool cancelled = false;
};

// Fills holes of `mesh` in place. New vertices are appended after the existing ones (existing indices
// stay valid) and new faces after the existing faces. Normals, colours and the scalar of new vertices are
// interpolated when the mesh has them; in a textured mesh the new faces get placeholder UVs (the hole's
// mean UV) so that the texture can be re-baked later.
HoleFillResult fill_holes(Mesh& mesh, const HoleFillParams& params = {}, const ProgressFn& progress = {});

}  // namespace meshreel
