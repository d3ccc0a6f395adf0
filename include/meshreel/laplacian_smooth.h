// Laplacian mesh smoothing: v <- v + lambda L(v), L the uniform or cotangent Laplacian (normalised by the
// weight sum). Taubin's lambda|mu scheme (G. Taubin, "A signal processing approach to fair surface design",
// SIGGRAPH 1995) alternates a shrinking step (lambda > 0) with an inflating one (mu < -lambda), so the mesh
// does not shrink. The one smoother for every caller: `meshreel smooth`, and `meshreel repair --smooth`
// (Taubin, uniform weights, boundary fixed so that hole rims and scan borders stay where they were measured).
#pragma once

#include "meshreel/types.h"

namespace meshreel {

struct LaplacianSmoothParams {
  int iterations = 10;     // lambda steps (lambda|mu pairs when taubin_mu != 0)
  double lambda = 0.5;     // step towards the neighbour average, in (0, 1]
  double taubin_mu = 0.0;  // 0: plain Laplacian; else the inflating step (e.g. -0.53), applied after each lambda
  bool cotangent = false;  // cotangent weights (clamped non-negative) instead of uniform
  bool fix_boundary = true;  // vertices on an edge used by one triangle stay put
};

// V: #V x 3, F: #F x 3. Returns the smoothed positions; vertices on no face (and faces with an index outside
// V) are left alone.
MatrixX3f laplacian_smooth(const MatrixX3f& V, const MatrixX3i& F, const LaplacianSmoothParams& params = {});

}  // namespace meshreel
