// The Open3D side of registration_bench's side-by-side ICP run (c); see open3d_icp.h.
#include "open3d_icp.h"

#include <omp.h>

#include <chrono>
#include <cstdlib>
#include <ctime>
#include <open3d/geometry/PointCloud.h>
#include <open3d/pipelines/registration/Registration.h>
#include <open3d/pipelines/registration/TransformationEstimation.h>

namespace meshreel::bench {

namespace {

using Clock = std::chrono::steady_clock;
namespace reg = open3d::pipelines::registration;

std::vector<Eigen::Vector3d> to_open3d(const MatrixX3f& P) {
  std::vector<Eigen::Vector3d> out(static_cast<size_t>(P.rows()));
  for (Eigen::Index i = 0; i < P.rows(); ++i) out[static_cast<size_t>(i)] = P.row(i).cast<double>().transpose();
  return out;
}

}  // namespace

int open3d_use_one_thread() {
  // Open3D sizes some loops with utility::EstimateMaxThreads(), which reads OMP_NUM_THREADS when it is set
  // and otherwise counts physical cores; the rest follow the OpenMP default that omp_set_num_threads sets.
  setenv("OMP_NUM_THREADS", "1", 1);
  omp_set_num_threads(1);
  return omp_get_max_threads();
}

Open3dIcpRun open3d_icp(const MatrixX3f& target_points, const MatrixX3f& target_normals, const MatrixX3f& source_points,
                        const Eigen::Matrix4d& init_T_target_source, bool point_to_plane,
                        double max_correspondence_dist_mm, int iterations) {
  open3d::geometry::PointCloud target, source;
  target.points_ = to_open3d(target_points);
  target.normals_ = to_open3d(target_normals);
  source.points_ = to_open3d(source_points);
  const reg::TransformationEstimationPointToPoint p2p(false);
  const reg::TransformationEstimationPointToPlane p2plane;
  const reg::TransformationEstimation& estimation =
      point_to_plane ? static_cast<const reg::TransformationEstimation&>(p2plane) : p2p;
  // relative_fitness = relative_rmse = 0: Open3D stops when both changes are below them, which never happens,
  // so it runs exactly max_iteration iterations.
  struct Timed {
    reg::RegistrationResult result;
    double cpu_ms = 0, wall_ms = 0;
  };
  auto timed = [&](int n) {
    const std::clock_t c0 = std::clock();
    const auto t0 = Clock::now();
    reg::RegistrationResult r = reg::RegistrationICP(source, target, max_correspondence_dist_mm, init_T_target_source,
                                                     estimation, reg::ICPConvergenceCriteria(0.0, 0.0, n));
    const double wall_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
    return Timed{std::move(r), 1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC, wall_ms};
  };
  // RegistrationICP builds its k-d tree and pairs once before iterating: the 0-iteration call measures that.
  const Timed setup = timed(0);
  const Timed full = timed(iterations);
  const reg::RegistrationResult& r = full.result;
  Open3dIcpRun out;
  out.T_target_source = r.transformation_;
  out.iterations = iterations;
  out.setup_cpu_ms = setup.cpu_ms;
  if (iterations > 0) {
    out.cpu_ms_per_iteration = (full.cpu_ms - setup.cpu_ms) / iterations;
    out.wall_ms_per_iteration = (full.wall_ms - setup.wall_ms) / iterations;
  }
  out.cpu_per_wall = full.wall_ms > 0 ? full.cpu_ms / full.wall_ms : 0.0;
  out.fitness = r.fitness_;
  out.inlier_rmse_mm = r.inlier_rmse_;
  return out;
}

}  // namespace meshreel::bench
