// The Open3D side of prepare_bench's decimate comparison; see open3d_decimate.h.
#include "open3d_decimate.h"

#include <omp.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <limits>
#include <open3d/geometry/TriangleMesh.h>

namespace meshreel::bench {

Open3dDecimateRun open3d_decimate(const MatrixX3f& V, const MatrixX3i& F, int64_t target_faces) {
  // As open3d_icp.cpp: some of Open3D's loops read OMP_NUM_THREADS, the rest follow omp_set_num_threads.
  setenv("OMP_NUM_THREADS", "1", 1);
  omp_set_num_threads(1);
  open3d::geometry::TriangleMesh mesh;
  mesh.vertices_.resize(size_t(V.rows()));
  for (Eigen::Index i = 0; i < V.rows(); ++i) mesh.vertices_[size_t(i)] = V.row(i).cast<double>().transpose();
  mesh.triangles_.resize(size_t(F.rows()));
  for (Eigen::Index f = 0; f < F.rows(); ++f) mesh.triangles_[size_t(f)] = F.row(f).transpose();

  Open3dDecimateRun r;
  r.threads = omp_get_max_threads();
  const std::clock_t c0 = std::clock();
  const auto t0 = std::chrono::steady_clock::now();
  const auto out = mesh.SimplifyQuadricDecimation(int(target_faces), std::numeric_limits<double>::infinity(), 1.0);
  r.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpu_s = double(std::clock() - c0) / CLOCKS_PER_SEC;
  // Open3D leaves the collapsed vertices in place; count the ones a triangle uses, as our count does.
  std::vector<char> used(out->vertices_.size(), 0);
  for (const Eigen::Vector3i& t : out->triangles_) {
    for (int k = 0; k < 3; ++k) used[size_t(t[k])] = 1;
  }
  for (char u : used) r.vertices += u;
  r.faces = int64_t(out->triangles_.size());
  return r;
}

}  // namespace meshreel::bench
