// Per-point normals of a point cloud by local plane fitting (principal component analysis of the k nearest
// neighbours): the normal at p_i minimises sum_j ((p_j - c_i) . n)^2 over its k neighbours p_j with centroid
// c_i, and is then oriented (towards a sensor, consistently over the surface, or away from the centroid).
// The project's one estimator of point normals: repair, Poisson input, registration targets and sources
// all call it. A mesh's vertex normals come from its faces instead (vertex_normals in mesh.h); a depth
// image's from its pixel neighbours (back_project in depth_frame.h).
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "meshreel/progress.h"
#include "meshreel/types.h"

namespace meshreel {

enum class NormalOrientation {
  TowardsViewpoint,            // each normal on its own: n . (viewpoint - p) >= 0 (one depth frame)
  ConsistentFromViewpoint,     // Hoppe et al. 1992: propagate along a minimum spanning tree of the k-NN graph
                               // (edge cost 1 - |n_i . n_j|) from the point nearest the viewpoint, itself facing
                               // it; one tree per connected part. For merged scans and closed objects.
  AwayFromCentroid,            // n . (p - centroid of all points) >= 0: a closed or convex-ish shape seen from
                               // no known sensor (a model's vertices, a point set given without normals)
  None,                        // the eigenvector's arbitrary sign
};

struct NormalParams {
  int k_neighbours = 16;                                           // points in each local plane fit (>= 3)
  NormalOrientation orientation = NormalOrientation::TowardsViewpoint;
  Eigen::Vector3d viewpoint_mm = Eigen::Vector3d::Zero();          // the sensor in the cloud's frame (a depth
                                                                   // frame in camera coordinates: the origin)
};

struct NormalResult {
  MatrixX3f N;                      // #P x 3 unit normals
  int64_t facing_viewpoint = 0;     // normals with n . (viewpoint_mm - p) >= 0 after orientation (any mode)
  int64_t components = 0;           // spanning trees grown (ConsistentFromViewpoint only)
  int64_t degenerate = 0;           // points with fewer than 3 distinct neighbours: normal (0, 0, 1) oriented
  double seconds = 0.0;
  bool cancelled = false;           // the progress callback asked to stop; N is then incomplete
};

// P: #P x 3 points in millimetres.
NormalResult estimate_normals(const MatrixX3f& P, const NormalParams& params = {}, const ProgressFn& progress = {});

}  // namespace meshreel
