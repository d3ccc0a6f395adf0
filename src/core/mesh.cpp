#include "meshreel/mesh.h"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <unordered_map>

#include "meshreel/point_cloud.h"

namespace meshreel {

MatrixX3f vertex_normals(const MatrixX3f& V, const MatrixX3i& F) {
  // The cross product's length is twice the face area, so summing unnormalised face normals weights each
  // face by its area: one pass over the faces, as the thesis's player did (listing 6.2).
  MatrixX3f N = MatrixX3f::Zero(V.rows(), 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    const int a = F(f, 0), b = F(f, 1), c = F(f, 2);
    const Eigen::RowVector3f n = Eigen::RowVector3f(V.row(b) - V.row(a)).cross(Eigen::RowVector3f(V.row(c) - V.row(a)));
    N.row(a) += n;
    N.row(b) += n;
    N.row(c) += n;
  }
  for (Eigen::Index i = 0; i < N.rows(); ++i) {
    const float len = N.row(i).norm();
    if (len > 0.0f && std::isfinite(len)) {
      N.row(i) /= len;
    } else {
      N.row(i) = Eigen::RowVector3f(0.0f, 0.0f, 1.0f);
    }
  }
  return N;
}

std::string validate_mesh(const Mesh& mesh) {
  std::ostringstream err;
  const Eigen::Index nv = mesh.V.rows();
  if (!mesh.V.allFinite()) return "vertex positions contain NaN or infinity";
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (mesh.F(f, c) < 0 || mesh.F(f, c) >= nv) {
        err << "face " << f << " refers to vertex " << mesh.F(f, c) << " but there are " << nv << " vertices";
        return err.str();
      }
    }
  }
  if (mesh.FUV.rows() != 0) {
    if (mesh.FUV.rows() != mesh.F.rows()) return "per-corner UV indices do not match the face count";
    for (Eigen::Index f = 0; f < mesh.FUV.rows(); ++f) {
      for (int c = 0; c < 3; ++c) {
        if (mesh.FUV(f, c) < 0 || mesh.FUV(f, c) >= mesh.UV.rows()) {
          err << "face " << f << " refers to texture coordinate " << mesh.FUV(f, c) << " but there are "
              << mesh.UV.rows();
          return err.str();
        }
      }
    }
  }
  if (mesh.N.rows() != 0 && mesh.N.rows() != nv) return "normal count differs from vertex count";
  if (mesh.C.rows() != 0 && mesh.C.rows() != nv) return "colour count differs from vertex count";
  if (mesh.Q.size() != 0 && mesh.Q.size() != nv) return "scalar count differs from vertex count";
  return {};
}

void scale_mesh(Mesh& mesh, double factor) {
  // In double, so that a cm -> mm -> cm round trip returns the stored floats (or their nearest neighbour).
  mesh.V = (mesh.V.cast<double>() * factor).cast<float>();
}

SeamSplit split_seams(const Mesh& mesh) {
  SeamSplit out;
  out.F.resize(mesh.F.rows(), 3);
  if (!mesh.has_uvs()) {
    out.F = mesh.F;
    out.source_vertex.resize(mesh.V.rows());
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) out.source_vertex[i] = static_cast<int32_t>(i);
    return out;
  }
  // One output vertex per distinct (vertex, uv) pair; most vertices carry one uv, seam vertices two or more.
  std::unordered_map<uint64_t, int32_t> index_of;
  index_of.reserve(static_cast<size_t>(mesh.UV.rows() + mesh.V.rows()));
  std::vector<Eigen::Vector2f> uvs;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const uint64_t key = (uint64_t(uint32_t(mesh.F(f, c))) << 32) | uint32_t(mesh.FUV(f, c));
      auto [it, inserted] = index_of.try_emplace(key, static_cast<int32_t>(out.source_vertex.size()));
      if (inserted) {
        out.source_vertex.push_back(mesh.F(f, c));
        uvs.push_back(mesh.UV.row(mesh.FUV(f, c)).transpose());
      }
      out.F(f, c) = it->second;
    }
  }
  out.UV.resize(static_cast<Eigen::Index>(uvs.size()), 2);
  for (size_t i = 0; i < uvs.size(); ++i) out.UV.row(static_cast<Eigen::Index>(i)) = uvs[i].transpose();
  return out;
}

PointCloud to_point_cloud(const Mesh& mesh) {
  PointCloud cloud;
  cloud.P = mesh.V;
  if (mesh.has_normals()) cloud.N = mesh.N;
  if (mesh.has_colors()) cloud.C = mesh.C;
  if (mesh.has_scalar()) cloud.confidence = mesh.Q;
  return cloud;
}

Mesh to_point_mesh(const PointCloud& cloud) {
  Mesh mesh;
  mesh.V = cloud.P;
  if (cloud.has_normals()) mesh.N = cloud.N;
  if (cloud.has_colors()) mesh.C = cloud.C;
  if (cloud.has_confidence()) mesh.Q = cloud.confidence;
  return mesh;
}

}  // namespace meshreel
