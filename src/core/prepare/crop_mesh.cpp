// Crop by an implicit region: a per-vertex inside test, then whole triangles kept or removed.
#include "meshreel/crop_mesh.h"

#include <string>
#include <vector>

#include "meshreel/clean_mesh.h"

namespace meshreel {

Expected<CropResult> crop_mesh(Mesh& mesh, const CropParams& params) {
  if (params.shape == CropShape::Sphere && !(params.radius_mm > 0.0)) {
    return Error{"crop: the sphere's radius must be positive, got " + std::to_string(params.radius_mm)};
  }
  if (params.shape == CropShape::Box && !(params.box_min_mm.array() < params.box_max_mm.array()).all()) {
    return Error{"crop: the box's first corner must be below its second on every axis"};
  }
  CropResult r;
  r.vertices_before = mesh.V.rows();
  r.faces_before = mesh.F.rows();
  const Eigen::Matrix3d A = params.T_region_mesh.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = params.T_region_mesh.topRightCorner<3, 1>();
  std::vector<char> inside(size_t(mesh.V.rows()));
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    const Eigen::Vector3d p = A * mesh.V.row(i).cast<double>().transpose() + t;
    const bool in = params.shape == CropShape::Sphere
                        ? (p - params.center_mm).squaredNorm() <= params.radius_mm * params.radius_mm
                        : (p.array() >= params.box_min_mm.array()).all() && (p.array() <= params.box_max_mm.array()).all();
    inside[size_t(i)] = in == params.keep_inside;
  }
  std::vector<char> keep(size_t(mesh.F.rows()));
  int64_t kept = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    keep[size_t(f)] = inside[size_t(mesh.F(f, 0))] && inside[size_t(mesh.F(f, 1))] && inside[size_t(mesh.F(f, 2))];
    kept += keep[size_t(f)];
  }
  if (kept == 0) {
    return Error{"crop: the " + std::string(params.shape == CropShape::Sphere ? "sphere" : "box") + " removes all " +
                 std::to_string(mesh.F.rows()) + " triangles"};
  }
  const CompactCounts c = keep_faces(mesh, keep);
  r.faces_removed = c.faces_removed;
  r.vertices_removed = c.vertices_removed;
  return r;
}

}  // namespace meshreel
