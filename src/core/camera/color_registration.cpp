// Colour to depth registration (color_registration.h): back-project, move, project, z-test, sample.
#include "meshreel/color_registration.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace meshreel {

CameraIntrinsics scale_intrinsics(const CameraIntrinsics& K, int width, int height) {
  CameraIntrinsics out = K;
  const double sx = double(width) / K.width, sy = double(height) / K.height;
  out.width = width;
  out.height = height;
  out.fx = K.fx * sx;
  out.fy = K.fy * sy;
  out.cx = (K.cx + 0.5) * sx - 0.5;
  out.cy = (K.cy + 0.5) * sy - 0.5;
  return out;
}

Expected<ColorRegistrationResult> register_color_to_depth(const DepthFrame& depth, const ColorImage& color,
                                                          const ColorRegistrationParams& params, const std::string& what) {
  const CameraIntrinsics& Kd = depth.intrinsics;
  const CameraIntrinsics& Kc = params.color_intrinsics;
  if (color.width <= 0 || color.height <= 0 || color.rgb.size() != size_t(color.width) * size_t(color.height) * 3)
    return Error{what + ": empty or inconsistent colour image (" + std::to_string(color.width) + "x" +
                 std::to_string(color.height) + ", " + std::to_string(color.rgb.size()) + " bytes)"};
  if (color.width != Kc.width || color.height != Kc.height)
    return Error{what + ": is " + std::to_string(color.width) + "x" + std::to_string(color.height) +
                 " but its intrinsics say " + std::to_string(Kc.width) + "x" + std::to_string(Kc.height)};
  if (!(Kc.fx > 0 && Kc.fy > 0 && Kd.fx > 0 && Kd.fy > 0))
    return Error{what + ": focal lengths must be positive"};
  const int W = Kd.width, H = Kd.height;
  if (W <= 0 || H <= 0 || depth.depth.size() != size_t(W) * size_t(H))
    return Error{what + ": the depth image is empty or its size does not match its intrinsics"};

  ColorRegistrationResult r;
  r.image.width = W;
  r.image.height = H;
  r.image.rgb.assign(size_t(W) * size_t(H) * 3, 0);
  const double mm_per_unit = 1000.0 / depth.depth_units_per_metre;
  const Eigen::Matrix3d R = params.color_from_depth_mm.linear();
  const Eigen::Vector3d t = params.color_from_depth_mm.translation();
  const bool identity = R.isIdentity(1e-12) && t.isZero(1e-12);

  // Where each reading lands in the colour image, and the nearest depth there (the z-buffer).
  std::vector<float> cu(size_t(W) * size_t(H), -1.0f), cv(size_t(W) * size_t(H), -1.0f), cz(size_t(W) * size_t(H), 0.0f);
  std::vector<float> zbuf;
  if (!identity) zbuf.assign(size_t(Kc.width) * size_t(Kc.height), std::numeric_limits<float>::infinity());
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t i = size_t(v) * size_t(W) + size_t(u);
      const uint16_t d = depth.depth[i];
      if (d == 0) continue;
      const double z = d * mm_per_unit;
      const Eigen::Vector3d p((u - Kd.cx) / Kd.fx * z, (v - Kd.cy) / Kd.fy * z, z);
      const Eigen::Vector3d q = identity ? p : Eigen::Vector3d(R * p + t);
      if (!(q.z() > 1e-6)) {
        ++r.pixels_outside;
        continue;
      }
      const double x = Kc.fx * q.x() / q.z() + Kc.cx, y = Kc.fy * q.y() / q.z() + Kc.cy;
      if (!(x >= -0.5 && y >= -0.5 && x <= Kc.width - 0.5 && y <= Kc.height - 0.5)) {
        ++r.pixels_outside;
        continue;
      }
      cu[i] = float(x), cv[i] = float(y), cz[i] = float(q.z());
      if (!identity) {
        // The z-buffer at the nearest colour pixel; with depth pixels coarser than colour pixels a reading also
        // covers its neighbours, so mark the 2 x 2 block around the point.
        const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
        for (int yy = y0; yy <= y0 + 1; ++yy)
          for (int xx = x0; xx <= x0 + 1; ++xx)
            if (xx >= 0 && yy >= 0 && xx < Kc.width && yy < Kc.height) {
              float& zb = zbuf[size_t(yy) * size_t(Kc.width) + size_t(xx)];
              zb = std::min(zb, float(q.z()));
            }
      }
    }
  for (size_t i = 0; i < cu.size(); ++i) {
    if (cu[i] < -0.75f) continue;
    const float x = std::clamp(cu[i], 0.0f, float(Kc.width - 1)), y = std::clamp(cv[i], 0.0f, float(Kc.height - 1));
    const int x0 = std::max(0, std::min(int(x), Kc.width - 2)), y0 = std::max(0, std::min(int(y), Kc.height - 2));
    if (!identity) {
      const int xn = int(std::lround(x)), yn = int(std::lround(y));
      if (cz[i] > zbuf[size_t(yn) * size_t(Kc.width) + size_t(xn)] + float(params.occlusion_tolerance_mm)) {
        ++r.pixels_occluded;
        continue;
      }
    }
    const int x1 = std::min(x0 + 1, Kc.width - 1), y1 = std::min(y0 + 1, Kc.height - 1);
    const float fx = std::clamp(x - float(x0), 0.0f, 1.0f), fy = std::clamp(y - float(y0), 0.0f, 1.0f);
    for (int c = 0; c < 3; ++c) {
      auto at = [&](int xx, int yy) { return float(color.rgb[(size_t(yy) * size_t(Kc.width) + size_t(xx)) * 3 + size_t(c)]); };
      const float val = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x1, y0)) + fy * ((1 - fx) * at(x0, y1) + fx * at(x1, y1));
      r.image.rgb[i * 3 + size_t(c)] = uint8_t(std::clamp(std::lround(val), 0L, 255L));
    }
    ++r.pixels_colored;
  }
  return r;
}

}  // namespace meshreel
