// Pairing and rejection shared by every registration method (internal).
#pragma once

#include <cstdint>
#include <vector>

#include "meshreel/registration_target.h"

namespace meshreel::detail {

struct Pair {
  int32_t source;  // index into the query list
  int32_t target;  // index into target.cloud
  float dist2;     // squared point-to-point distance, mm^2
};

struct PairStats {
  int64_t queried = 0;         // query points considered
  int64_t found = 0;           // with a candidate (within the fixed cap, if any) before the other rejections
  double threshold_mm = 0.0;   // the distance cap that was applied (fixed or adaptive); 0: none
};

// Pairs each query point (already in the target frame) with a target point and drops unreliable pairs.
// normals may be empty (no normal test). `subset` limits the query points (empty: all).
// hints (k-d tree search only): #points target indices from the previous call, -1 where none, updated in
// place. A solver that moves the same points a little each iteration passes the same vector every time: the
// last nearest point bounds the new search from the start. The pairs do not depend on it (ties aside).
std::vector<Pair> find_pairs(const RegistrationTarget& target, const MatrixX3d& points, const MatrixX3d& normals,
                             const std::vector<int32_t>& subset, const CorrespondenceParams& params,
                             PairStats* stats = nullptr, std::vector<int32_t>* hints = nullptr);

}  // namespace meshreel::detail
