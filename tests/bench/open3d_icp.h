// Open3D 0.16's ICP (pipelines::registration::RegistrationICP) behind a plain Eigen interface, for the
// registration benchmark's side-by-side run (c). Only open3d_icp.cpp includes Open3D, and it is compiled into
// registration_bench only when CMake finds Open3D: no product library links it.
#pragma once

#include <Eigen/Core>

#include "meshreel/types.h"

namespace meshreel::bench {

struct Open3dIcpRun {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();
  int iterations = 0;               // exactly the requested count (both relative criteria are 0)
  // (time(N iterations) - time(0 iterations)) / N, so the k-d tree build and first pairing are left out;
  // CPU is the process's CPU time, which a loaded machine inflates far less than wall time.
  double cpu_ms_per_iteration = 0.0;
  double wall_ms_per_iteration = 0.0;
  double cpu_per_wall = 0.0;        // over the N-iteration call: ~1 on one thread (less under load)
  double setup_cpu_ms = 0.0;        // time(0 iterations): k-d tree build and the first pairing
  double fitness = 0.0;             // Open3D's inlier fraction after the last iteration
  double inlier_rmse_mm = 0.0;
};

// Restricts Open3D's OpenMP loops to one thread; returns omp_get_max_threads() afterwards. Call before any
// other Open3D call.
int open3d_use_one_thread();

// target: #T x 3 points and #T x 3 unit normals (mm); source: #S x 3 points. Runs exactly `iterations`
// iterations from init_T_target_source, pairing each source point with its nearest target point when that
// is within max_correspondence_dist_mm.
Open3dIcpRun open3d_icp(const MatrixX3f& target_points, const MatrixX3f& target_normals, const MatrixX3f& source_points,
                        const Eigen::Matrix4d& init_T_target_source, bool point_to_plane,
                        double max_correspondence_dist_mm, int iterations);

}  // namespace meshreel::bench
