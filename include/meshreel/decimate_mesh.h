// Decimation of a photogrammetry mesh to a vertex budget or an error bound, through meshoptimizer's
// simplifier (edge collapses ordered by quadric error). Vertices are never moved, only removed, so every
// kept corner keeps its texture coordinate exactly; texture seams are kept because the simplifier is given
// one vertex per (position, UV) pair and collapses seam vertices only along the seam.
#pragma once

#include <cstdint>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"

namespace meshreel {

struct DecimateParams {
  int64_t target_vertices = 0;   // the vertex budget; 0: none (then target_error_mm must be set)
  double target_error_mm = 0.0;  // stop before the error passes this; 0: no bound (then the budget decides)
  bool lock_border = true;       // keep the boundary (a scan's rim, hole rims) in place
  int max_passes = 4;            // budget searches: the simplifier counts triangles, the budget vertices
  double budget_tolerance = 0.02;  // stop searching when within this share of the budget
};

struct DecimateResult {
  int64_t vertices_before = 0, faces_before = 0;
  int64_t vertices_after = 0, faces_after = 0;
  double error_mm = 0.0;         // the simplifier's error, made absolute (meshopt_simplifyScale): the largest
                                 // distance its quadrics allow between the result and the removed vertices
  int passes = 0;
  bool reached_target = true;    // false: topology (or the error bound) stopped it above the budget
  double seconds = 0.0;
};

// Decimates `mesh` in place (normals, colours and the scalar of kept vertices are kept). An Error, with the
// mesh unchanged, when neither target is set, the budget is not below the vertex count, or the error
// bound is not positive.
Expected<DecimateResult> decimate_mesh(Mesh& mesh, const DecimateParams& params, const ProgressFn& progress = {});

}  // namespace meshreel
