#pragma once

#include <vector>

#include <Eigen/Core>

#include "meshreel/mesh.h"

namespace meshreel {

// One topology plus F frames of vertex positions (each #V x 3, millimetres) at `fps` frames per second.
// The topology's own V is the rest pose and need not equal any frame.
struct Animation {
  Mesh topology;
  std::vector<MatrixX3f> frames;
  double fps = 30.0;
  // Optional head track (a stabilised take, head_stabilization.h): per frame, the head's rigid pose from the
  // model's frame, where `frames` then are, to the take's frame (mm). Empty: frames are where they were seen.
  std::vector<Eigen::Matrix4d> head_poses;

  int64_t num_frames() const { return static_cast<int64_t>(frames.size()); }
  int64_t num_vertices() const { return topology.V.rows(); }
};

}  // namespace meshreel
