// Edge-preserving smoothing of a depth image: a bilateral filter that averages only neighbours of similar
// depth, so surfaces get smoother without rounding the jump between a face and the wall behind it.
#pragma once

#include <vector>

#include "meshreel/depth_frame.h"

namespace meshreel {

struct DepthBilateralParams {
  double sigma_space_px = 2.0;   // spatial Gaussian; the window radius is ceil(2 sigma)
  double sigma_depth_mm = 4.0;   // range Gaussian on the depth difference to the centre pixel
  // Neighbours further than this many sigma_depth_mm from the centre are ignored outright (a depth jump).
  double cutoff_sigmas = 3.0;
};

// depth_mm: width * height in mm, 0 = empty (empty pixels stay empty and contribute nothing). Returns the
// smoothed image of the same size.
std::vector<float> bilateral_filter_depth(const std::vector<float>& depth_mm, int width, int height,
                                          const DepthBilateralParams& params = {});

// Convenience for a DepthFrame: filters in mm and re-encodes at the frame's own depth scale.
DepthFrame bilateral_filter_depth(const DepthFrame& frame, const DepthBilateralParams& params = {});

}  // namespace meshreel
