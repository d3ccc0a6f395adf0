// Bilateral filtering of depth: C. Tomasi, R. Manduchi, "Bilateral Filtering for Gray and Color Images",
// ICCV 1998, applied to depth maps as in R. A. Newcombe et al., "KinectFusion: Real-Time Dense Surface
// Mapping and Tracking", ISMAR 2011 (Eq. 2: spatial and range Gaussians, invalid pixels excluded). A hard
// cutoff on the depth difference keeps a foreground object from pulling in the background behind it.
#include "meshreel/depth_bilateral_filter.h"

#include <algorithm>
#include <cmath>

namespace meshreel {

std::vector<float> bilateral_filter_depth(const std::vector<float>& depth_mm, int width, int height,
                                          const DepthBilateralParams& params) {
  std::vector<float> out(depth_mm.size(), 0.0f);
  if (width <= 0 || height <= 0 || depth_mm.size() != static_cast<size_t>(width) * height) return out;
  const int r = std::max(1, static_cast<int>(std::ceil(2.0 * params.sigma_space_px)));
  std::vector<double> w_space(static_cast<size_t>((2 * r + 1) * (2 * r + 1)));
  for (int dy = -r; dy <= r; ++dy)
    for (int dx = -r; dx <= r; ++dx)
      w_space[static_cast<size_t>((dy + r) * (2 * r + 1) + dx + r)] =
          std::exp(-(dx * dx + dy * dy) / (2.0 * params.sigma_space_px * params.sigma_space_px));
  const double inv2sr = 1.0 / (2.0 * params.sigma_depth_mm * params.sigma_depth_mm);
  const double cutoff = params.cutoff_sigmas * params.sigma_depth_mm;
  for (int v = 0; v < height; ++v)
    for (int u = 0; u < width; ++u) {
      const float zc = depth_mm[static_cast<size_t>(v) * width + u];
      if (zc <= 0.0f) continue;
      double sw = 0, sz = 0;
      for (int dy = -r; dy <= r; ++dy) {
        const int y = v + dy;
        if (y < 0 || y >= height) continue;
        const float* row = depth_mm.data() + static_cast<size_t>(y) * width;
        const double* ws = w_space.data() + static_cast<size_t>((dy + r) * (2 * r + 1) + r);
        for (int dx = -r; dx <= r; ++dx) {
          const int x = u + dx;
          if (x < 0 || x >= width) continue;
          const float z = row[x];
          if (z <= 0.0f) continue;
          const double d = z - zc;
          if (std::abs(d) > cutoff) continue;
          const double w = ws[dx] * std::exp(-d * d * inv2sr);
          sw += w;
          sz += w * z;
        }
      }
      out[static_cast<size_t>(v) * width + u] = static_cast<float>(sz / sw);
    }
  return out;
}

DepthFrame bilateral_filter_depth(const DepthFrame& frame, const DepthBilateralParams& params) {
  const size_t n = frame.depth.size();
  std::vector<float> mm(n);
  const double mm_per_unit = 1000.0 / frame.depth_units_per_metre;
  for (size_t i = 0; i < n; ++i) mm[i] = static_cast<float>(frame.depth[i] * mm_per_unit);
  const std::vector<float> f = bilateral_filter_depth(mm, frame.width(), frame.height(), params);
  DepthFrame out = frame;
  for (size_t i = 0; i < n; ++i) {
    const double r = std::round(f[i] / mm_per_unit);
    out.depth[i] = (f[i] <= 0.0f || r < 1 || r > 65535) ? uint16_t(0) : static_cast<uint16_t>(r);
  }
  return out;
}

}  // namespace meshreel
