// Per-pixel combination of depth frames of a still scene.
// The noise the combination averages out is the Kinect v1 axial noise of C. V. Nguyen, S. Izadi, D. Lovell,
// "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012
// (sigma_z = 1.2 mm + 1.9 mm (z_m - 0.4)^2); the band around the median is 3 sigma of it, so flying pixels and
// dropouts that survive the median are not averaged in. The mean of the samples near the median keeps the
// 1/sqrt(N) reduction of the mean (the median alone only reaches ~1.25/sqrt(N) on Gaussian noise).
#include "meshreel/depth_fusion.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

namespace meshreel {

double kinect_axial_sigma_mm(double z_mm) {
  const double dz = z_mm / 1000.0 - 0.4;
  return 1.2 + 1.9 * dz * dz;
}

Expected<DepthFusionResult> fuse_depth_frames(const std::vector<DepthFrame>& frames, const DepthFusionParams& params) {
  const auto t0 = std::chrono::steady_clock::now();
  if (frames.empty()) return Error{"depth fusion: no frames to combine"};
  const int W = frames[0].width(), H = frames[0].height();
  const size_t n_px = static_cast<size_t>(W) * static_cast<size_t>(H);
  for (size_t i = 0; i < frames.size(); ++i) {
    const DepthFrame& f = frames[i];
    if (f.width() != W || f.height() != H || f.depth.size() != n_px)
      return Error{"depth fusion: frame " + std::to_string(i) + " is " + std::to_string(f.width()) + "x" +
                   std::to_string(f.height()) + ", frame 0 is " + std::to_string(W) + "x" + std::to_string(H)};
    if (!(f.depth_units_per_metre > 0)) return Error{"depth fusion: frame " + std::to_string(i) + " has no depth scale"};
  }
  if (!(params.output_units_per_metre > 0)) return Error{"depth fusion: output depth scale must be positive"};

  DepthFusionResult out;
  out.frames = static_cast<int>(frames.size());
  out.frame.intrinsics = frames[0].intrinsics;
  out.frame.timestamp_s = frames[0].timestamp_s;
  out.frame.depth_units_per_metre = params.output_units_per_metre;
  out.frame.depth.assign(n_px, 0);
  out.depth_mm.assign(n_px, 0.0f);
  out.valid_count.assign(n_px, 0);
  out.stddev_mm.assign(n_px, 0.0f);

  const size_t N = frames.size();
  std::vector<double> mm_per_unit(N);
  bool same_scale = true;
  for (size_t i = 0; i < N; ++i) {
    mm_per_unit[i] = 1000.0 / frames[i].depth_units_per_metre;
    same_scale = same_scale && mm_per_unit[i] == mm_per_unit[0];
  }
  const double lo = params.min_depth_mm > 0 ? params.min_depth_mm : 0.0;
  const double hi = params.max_depth_mm > 0 ? params.max_depth_mm : 1e12;
  const int min_valid = std::max(1, params.min_valid_samples);
  const double out_units_per_mm = params.output_units_per_metre / 1000.0;
  std::vector<double> s;
  s.reserve(N);
  for (size_t p = 0; p < n_px; ++p) {
    s.clear();
    for (size_t i = 0; i < N; ++i) {
      const uint16_t raw = frames[i].depth[p];
      if (raw == 0) continue;
      const double z = raw * (same_scale ? mm_per_unit[0] : mm_per_unit[i]);
      if (z >= lo && z <= hi) s.push_back(z);
    }
    out.valid_count[p] = static_cast<uint16_t>(std::min<size_t>(s.size(), 65535));
    if (static_cast<int>(s.size()) < min_valid) continue;
    const size_t m = s.size() / 2;
    std::nth_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(m), s.end());
    double median = s[m];
    if (s.size() % 2 == 0) median = 0.5 * (median + *std::max_element(s.begin(), s.begin() + static_cast<std::ptrdiff_t>(m)));
    double z = median, var = 0.0;
    if (params.method == DepthFusionMethod::MeanNearMedian) {
      const double band = params.band_mm > 0
                              ? params.band_mm
                              : std::max(3.0 * kinect_axial_sigma_mm(median), 2.0 * mm_per_unit[0]);
      double sum = 0, sum2 = 0;
      int k = 0;
      for (double x : s)
        if (std::abs(x - median) <= band) {
          sum += x;
          sum2 += x * x;
          ++k;
        }
      if (k < min_valid) continue;
      z = sum / k;
      var = k > 1 ? std::max(0.0, (sum2 - sum * z) / (k - 1)) : 0.0;
    } else {
      double sum = 0, sum2 = 0;
      for (double x : s) {
        sum += x;
        sum2 += x * x;
      }
      const double mean = sum / static_cast<double>(s.size());
      var = s.size() > 1 ? std::max(0.0, (sum2 - sum * mean) / static_cast<double>(s.size() - 1)) : 0.0;
    }
    const double r = std::round(z * out_units_per_mm);
    if (r < 1 || r > 65535) continue;
    out.frame.depth[p] = static_cast<uint16_t>(r);
    out.depth_mm[p] = static_cast<float>(z);
    out.stddev_mm[p] = static_cast<float>(std::sqrt(var));
    ++out.pixels_filled;
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace meshreel
