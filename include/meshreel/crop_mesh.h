// Cropping a scan to the region that matters (the head, without shoulders, hair behind it or the floor): a
// sphere or a box. A triangle stays only when all three corners are inside, so no face reaches out of the
// region; vertices and texture coordinates no kept face uses are dropped (clean_mesh.h's keep_faces).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "meshreel/mesh.h"
#include "meshreel/status.h"

namespace meshreel {

enum class CropShape { Sphere, Box };

struct CropParams {
  CropShape shape = CropShape::Sphere;
  Eigen::Vector3d center_mm = Eigen::Vector3d::Zero();  // sphere
  double radius_mm = 0.0;                                // sphere, > 0
  Eigen::Vector3d box_min_mm = Eigen::Vector3d::Zero();  // box corners, min < max on every axis
  Eigen::Vector3d box_max_mm = Eigen::Vector3d::Zero();
  // Maps mesh coordinates into the frame the region is given in (a rigid motion, or a similarity: the CLI
  // gives regions in the input file's frame after the mesh was scaled and turned). Identity: the mesh's own.
  Eigen::Matrix4d T_region_mesh = Eigen::Matrix4d::Identity();
  bool keep_inside = true;  // false removes the region instead (cut away a piece of floor)
};

struct CropResult {
  int64_t vertices_before = 0, faces_before = 0;
  int64_t vertices_removed = 0, faces_removed = 0;
};

// Crops `mesh` in place. An Error (and the mesh unchanged) when the region is malformed or nothing would
// remain.
Expected<CropResult> crop_mesh(Mesh& mesh, const CropParams& params);

}  // namespace meshreel
