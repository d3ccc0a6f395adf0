// Small text files for registration: 4x4 transforms and landmark pairs.
#pragma once

#include <string>

#include <Eigen/Core>

#include "meshreel/status.h"
#include "meshreel/types.h"

namespace meshreel {

// 4 lines of 4 numbers, row-major; '#' starts a comment. The last row must be 0 0 0 1 (within 1e-6).
Expected<Eigen::Matrix4d> read_transform(const std::string& path);
Status write_transform(const std::string& path, const Eigen::Matrix4d& T, const std::string& comment = {});

struct LandmarkPairs {
  MatrixX3d source;  // #L x 3
  MatrixX3d target;  // #L x 3
};
// One pair per line: "sx sy sz tx ty tz"; '#' starts a comment.
Expected<LandmarkPairs> read_landmarks(const std::string& path);

// A transform between files in other units, T_mm = S_target T_file S_source^-1 with S = diag(s, s, s, 1) and
// s the millimetres per file unit; and back.
Eigen::Matrix4d transform_to_mm(const Eigen::Matrix4d& T_file, double mm_per_source_unit, double mm_per_target_unit);
Eigen::Matrix4d transform_from_mm(const Eigen::Matrix4d& T_mm, double mm_per_source_unit, double mm_per_target_unit);

}  // namespace meshreel
