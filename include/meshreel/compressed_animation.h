// A PCA-compressed animation as the .3ba readers return it and the players and exporters take it.
#pragma once

#include "meshreel/animation.h"
#include "meshreel/pca_codec.h"

namespace meshreel {

struct CompressedAnimation {
  PcaBasis pca;   // in millimetres
  Mesh topology;  // F, optional UV/FUV and material (texture); V is frame 0 once decoded
  double fps = 30.0;
  std::vector<Eigen::Matrix4d> head_poses;  // Animation::head_poses (empty: none)
};

// The frames, decoded in float: EVn * C + m.
Animation decode_animation(const CompressedAnimation& compressed);

// Packs an animation's topology (triangles, UVs, material) with a PCA result.
CompressedAnimation make_compressed(const Animation& animation, PcaBasis pca);

}  // namespace meshreel
