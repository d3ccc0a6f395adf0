// Screened Poisson reconstruction through Open3D 0.16, plus density trimming.
//   M. Kazhdan, M. Bolitho, H. Hoppe, "Poisson Surface Reconstruction", SGP 2006.
//   M. Kazhdan, H. Hoppe, "Screened Poisson Surface Reconstruction", ACM TOG 32(3), 2013.
// Open3D's CreateFromPointCloudPoisson runs Kazhdan's PoissonRecon (degree-1 B-splines, Neumann boundary,
// point weight 4) and returns, per output vertex, the kernel density of the samples around it: low where
// the surface was extrapolated across missing data. Trimming by a quantile of that density is the usual fix.
#include "meshreel/poisson.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#if MESHREEL_HAVE_OPEN3D
#include <open3d/geometry/PointCloud.h>
#include <open3d/geometry/TriangleMesh.h>
#include <open3d/utility/Logging.h>
#endif

namespace meshreel {

double trim_low_density(Mesh& mesh, const VectorXf& density, double quantile) {
  if (quantile <= 0.0 || density.size() != mesh.V.rows() || mesh.V.rows() == 0) return 0.0;
  std::vector<float> sorted(density.data(), density.data() + density.size());
  const size_t q = std::min(sorted.size() - 1, size_t(std::clamp(quantile, 0.0, 1.0) * double(sorted.size())));
  std::nth_element(sorted.begin(), sorted.begin() + ptrdiff_t(q), sorted.end());
  const float threshold = sorted[q];
  std::vector<int32_t> remap(static_cast<size_t>(mesh.V.rows()), -1);
  Eigen::Index kept = 0;
  for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
    if (density(i) >= threshold) remap[size_t(i)] = int32_t(kept++);
  }
  auto compact = [&](auto& M) {
    if (M.rows() != mesh.V.rows()) return;
    for (Eigen::Index i = 0; i < M.rows(); ++i) {
      if (remap[size_t(i)] >= 0) M.row(remap[size_t(i)]) = M.row(i);
    }
    M.conservativeResize(kept, M.cols());
  };
  if (mesh.Q.size() == mesh.V.rows()) {
    for (Eigen::Index i = 0; i < mesh.Q.size(); ++i) {
      if (remap[size_t(i)] >= 0) mesh.Q(remap[size_t(i)]) = mesh.Q(i);
    }
    mesh.Q.conservativeResize(kept);
  }
  compact(mesh.N);
  compact(mesh.C);
  compact(mesh.V);
  Eigen::Index nf = 0;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    const int32_t a = remap[size_t(mesh.F(f, 0))], b = remap[size_t(mesh.F(f, 1))], c = remap[size_t(mesh.F(f, 2))];
    if (a < 0 || b < 0 || c < 0) continue;
    mesh.F.row(nf++) = Eigen::RowVector3i(a, b, c);
  }
  mesh.F.conservativeResize(nf, 3);
  mesh.source_polygon_count = nf;
  return threshold;
}

Expected<PoissonResult> reconstruct_poisson(const PointCloud& cloud, const PoissonParams& params,
                                            const ProgressFn& progress) {
  if (cloud.size() == 0) return Error{"poisson: the point cloud is empty"};
  if (!cloud.has_normals()) return Error{"poisson: the points have no normals (estimate them first)"};
  if (params.depth < 2 || params.depth > 12) {
    return Error{"poisson: depth " + std::to_string(params.depth) + " is outside 2..12"};
  }
#if !MESHREEL_HAVE_OPEN3D
  (void)progress;
  return Error{"poisson: this build of MeshReel has no Open3D (install libopen3d-dev and reconfigure)"};
#else
  const auto t0 = std::chrono::steady_clock::now();
  PoissonResult r;
  r.input_points = cloud.size();
  if (!report(progress, 0.0, "poisson: samples")) return Error{"poisson: cancelled"};

  const bool weighted = params.use_confidence && cloud.has_confidence();
  const float cmax = weighted ? cloud.confidence.maxCoeff() : 1.0f;
  const int max_copies = std::max(1, params.max_confidence_copies);
  open3d::geometry::PointCloud pcd;
  pcd.points_.reserve(size_t(cloud.size()));
  pcd.normals_.reserve(size_t(cloud.size()));
  for (Eigen::Index i = 0; i < cloud.size(); ++i) {
    int copies = 1;
    if (weighted) {
      const float c = cloud.confidence(i);
      copies = (c > 0.0f && cmax > 0.0f) ? std::max(1, int(std::lround(double(c / cmax) * max_copies))) : 0;
    }
    const Eigen::Vector3d n = cloud.N.row(i).cast<double>().transpose();
    if (copies == 0 || !n.allFinite() || n.squaredNorm() < 1e-12) {
      ++r.dropped_points;
      continue;
    }
    const Eigen::Vector3d p = cloud.P.row(i).cast<double>().transpose();
    for (int c = 0; c < copies; ++c) {
      pcd.points_.push_back(p);
      pcd.normals_.push_back(n.normalized());
    }
  }
  r.samples = int64_t(pcd.points_.size());
  if (pcd.points_.empty()) return Error{"poisson: no point has a positive confidence and a valid normal"};

  open3d::utility::SetVerbosityLevel(open3d::utility::VerbosityLevel::Error);
  if (!report(progress, 0.1, "poisson: solving")) return Error{"poisson: cancelled"};
  auto [o3d_mesh, densities] = open3d::geometry::TriangleMesh::CreateFromPointCloudPoisson(
      pcd, size_t(params.depth), 0.0f, float(params.scale), params.linear_fit, params.threads > 0 ? params.threads : -1);
  if (!report(progress, 0.9, "poisson: trimming")) return Error{"poisson: cancelled"};

  Mesh& m = r.mesh;
  const Eigen::Index nv = Eigen::Index(o3d_mesh->vertices_.size());
  m.V.resize(nv, 3);
  m.Q.resize(nv);
  for (Eigen::Index i = 0; i < nv; ++i) {
    m.V.row(i) = o3d_mesh->vertices_[size_t(i)].cast<float>().transpose();
    m.Q(i) = float(densities[size_t(i)]);
  }
  m.F.resize(Eigen::Index(o3d_mesh->triangles_.size()), 3);
  for (size_t f = 0; f < o3d_mesh->triangles_.size(); ++f) m.F.row(Eigen::Index(f)) = o3d_mesh->triangles_[f].transpose();
  m.source_polygon_count = m.F.rows();
  r.vertices_before_trim = m.V.rows();
  r.faces_before_trim = m.F.rows();
  const VectorXf density = m.Q;
  r.density_threshold = trim_low_density(m, density, params.density_trim_quantile);
  m.N = vertex_normals(m.V, m.F);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report(progress, 1.0, "poisson: done");
  return r;
#endif
}

}  // namespace meshreel
