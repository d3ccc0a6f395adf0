// Open3D 0.16's quadric decimation (TriangleMesh::SimplifyQuadricDecimation) behind a plain Eigen interface,
// for prepare_bench's side-by-side decimate step. Only open3d_decimate.cpp includes Open3D, and it is compiled
// into prepare_bench only when CMake finds Open3D: no product library links it.
#pragma once

#include <cstdint>

#include "meshreel/types.h"

namespace meshreel::bench {

struct Open3dDecimateRun {
  int64_t vertices = 0, faces = 0;  // of the result
  double wall_s = 0.0;              // SimplifyQuadricDecimation alone (building Open3D's mesh is left out)
  double cpu_s = 0.0;               // the process's CPU time over the same call
  int threads = 0;                  // omp_get_max_threads() during the call
};

// V: #V x 3 positions (mm), F: #F x 3 triangles. Positions only: Open3D's decimation keeps no texture
// coordinates. Runs on one OpenMP thread (ours is single-threaded too), with Open3D's defaults for the
// other arguments (no error bound, boundary weight 1).
Open3dDecimateRun open3d_decimate(const MatrixX3f& V, const MatrixX3i& F, int64_t target_faces);

}  // namespace meshreel::bench
