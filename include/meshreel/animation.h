#pragma once

#include <vector>

#include "meshreel/mesh.h"

namespace meshreel {

// One topology plus F frames of vertex positions (each #V x 3, millimetres) at `fps` frames per second.
// The topology's own V is the rest pose and need not equal any frame.
struct Animation {
  Mesh topology;
  std::vector<MatrixX3f> frames;
  double fps = 30.0;

  int64_t num_frames() const { return static_cast<int64_t>(frames.size()); }
  int64_t num_vertices() const { return topology.V.rows(); }
};

}  // namespace meshreel
