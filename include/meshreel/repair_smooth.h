// Taubin lambda|mu smoothing, the small one the repair command needs. Named apart from the registration
// branch's laplacian_smooth.h so that both can coexist; swap callers to that one when it lands.
//   G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995.
// Each iteration moves every free vertex by lambda * (mean of neighbours - x), then by mu * (the same),
// with mu < -lambda < 0, which smooths without the shrinking of plain Laplacian smoothing.
#pragma once

#include "meshreel/types.h"

namespace meshreel {

struct TaubinParams {
  int iterations = 10;        // lambda|mu pairs
  double lambda = 0.5;        // shrink step (0 < lambda < 1)
  double mu = -0.53;          // inflate step (mu < -lambda)
  bool fix_boundary = true;   // keep boundary (hole rim) vertices in place
};

// V: #V x 3 positions, changed in place; F: #F x 3 triangles (uniform umbrella weights over edges).
void repair_taubin_smooth(MatrixX3f& V, const MatrixX3i& F, const TaubinParams& params = {});

}  // namespace meshreel
