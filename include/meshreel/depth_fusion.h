// Static scanning: combines N depth frames of a still scene pixel by pixel into one less noisy frame.
// Pure image math (no camera access): the capture layer feeds it frames from any depth source.
#pragma once

#include <cstdint>
#include <vector>

#include "meshreel/depth_frame.h"
#include "meshreel/status.h"

namespace meshreel {

enum class DepthFusionMethod {
  Median,          // the per-pixel median of the valid samples (even count: mean of the middle two)
  MeanNearMedian,  // the mean of the valid samples within band of the median: as efficient as the mean on
                   // Gaussian noise (sigma / sqrt(N)), as robust as the median against flying pixels
};

struct DepthFusionParams {
  DepthFusionMethod method = DepthFusionMethod::MeanNearMedian;
  int min_valid_samples = 3;          // fewer valid readings at a pixel: the pixel stays empty (0)
  double min_depth_mm = 0.0;          // readings outside [min, max] are not samples (0: no limit)
  double max_depth_mm = 0.0;
  // MeanNearMedian: a sample is "near" when |z - median| <= band. 0: 3 sigma of the Kinect axial noise at that
  // depth (Nguyen et al. 2012: 1.2 mm + 1.9 mm (z_m - 0.4)^2), at least 2 depth units.
  double band_mm = 0.0;
  double output_units_per_metre = 10000.0;  // the combined frame's depth scale (0.1 mm keeps the averaged precision)
};

struct DepthFusionResult {
  DepthFrame frame;                 // combined depth at output_units_per_metre, 0 where empty
  std::vector<float> depth_mm;      // width * height, the same in float millimetres (0 where empty)
  std::vector<uint16_t> valid_count;  // width * height, how many samples were valid at each pixel
  std::vector<float> stddev_mm;     // width * height, spread of the samples used (0 with one sample or empty)
  int frames = 0;                   // frames combined
  int64_t pixels_filled = 0;        // pixels with a combined value
  double seconds = 0.0;
};

// frames: 1 or more frames of the same size and intrinsics (depth scales may differ). An error names the
// first frame whose size differs.
Expected<DepthFusionResult> fuse_depth_frames(const std::vector<DepthFrame>& frames,
                                              const DepthFusionParams& params = {});

// Sigma of the Kinect v1 axial noise at depth z_mm (Nguyen, Izadi, Lovell 2012), in mm.
double kinect_axial_sigma_mm(double z_mm);

}  // namespace meshreel
