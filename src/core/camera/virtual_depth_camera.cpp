// Virtual depth camera: z-buffer rasterisation of a triangle mesh plus a Kinect v1 sensor model.
// Noise model: C. V. Nguyen, S. Izadi, D. Lovell, "Modeling Kinect Sensor Noise for Improved 3D Reconstruction
// and Tracking", 3DIMPVT 2012: axial sigma_z(z) = 0.0012 + 0.0019 (z - 0.4)^2 m; readings fail near grazing
// angles (theta > ~70 deg).
#include "meshreel/virtual_depth_camera.h"

#include <algorithm>
#include <cmath>
#include <random>

namespace meshreel {

Raster rasterize(const MatrixX3d& Vc, const MatrixX3i& F, const CameraIntrinsics& K) {
  Raster r;
  const int W = std::max(0, K.width), H = std::max(0, K.height);
  r.width = W;
  r.height = H;
  r.z_mm.assign(static_cast<size_t>(W) * H, 0.0f);
  r.triangle.assign(static_cast<size_t>(W) * H, -1);
  r.bary.assign(static_cast<size_t>(W) * H, Eigen::Vector2f::Zero());
  const Eigen::Index nv = Vc.rows();
  constexpr double kNear = 10.0;
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    Eigen::Vector3d p[3];
    double px[3], py[3];
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const int32_t vi = F(f, k);
      if (vi < 0 || vi >= nv) {
        ok = false;
        break;
      }
      p[k] = Vc.row(vi).transpose();
      if (!(p[k].z() > kNear)) ok = false;
      px[k] = K.fx * p[k].x() / p[k].z() + K.cx;
      py[k] = K.fy * p[k].y() / p[k].z() + K.cy;
    }
    if (!ok) continue;
    const double area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
    if (std::abs(area) < 1e-12) continue;
    const int u0 = std::max(0, static_cast<int>(std::ceil(std::min({px[0], px[1], px[2]}))));
    const int u1 = std::min(W - 1, static_cast<int>(std::floor(std::max({px[0], px[1], px[2]}))));
    const int v0 = std::max(0, static_cast<int>(std::ceil(std::min({py[0], py[1], py[2]}))));
    const int v1 = std::min(H - 1, static_cast<int>(std::floor(std::max({py[0], py[1], py[2]}))));
    for (int v = v0; v <= v1; ++v)
      for (int u = u0; u <= u1; ++u) {
        const double w0 = ((px[1] - u) * (py[2] - v) - (px[2] - u) * (py[1] - v)) / area;
        const double w1 = ((px[2] - u) * (py[0] - v) - (px[0] - u) * (py[2] - v)) / area;
        const double w2 = 1.0 - w0 - w1;
        if (w0 < 0 || w1 < 0 || w2 < 0) continue;
        // Perspective-correct depth: 1/z is affine in screen space (and so are w_k / z_k).
        const double iz = w0 / p[0].z() + w1 / p[1].z() + w2 / p[2].z();
        const double z = 1.0 / iz;
        const size_t idx = static_cast<size_t>(v) * W + u;
        if (r.z_mm[idx] == 0.0f || z < r.z_mm[idx]) {
          r.z_mm[idx] = static_cast<float>(z);
          r.triangle[idx] = static_cast<int32_t>(f);
          r.bary[idx] = Eigen::Vector2f(float(w1 / p[1].z() * z), float(w2 / p[2].z() * z));
        }
      }
  }
  return r;
}

VirtualDepthResult render_depth(const MatrixX3f& V, const MatrixX3i& F, const Eigen::Isometry3d& T_camera_model,
                                const VirtualDepthCameraParams& params) {
  const CameraIntrinsics& K = params.intrinsics;
  const int W = K.width, H = K.height;
  VirtualDepthResult out;
  out.frame.intrinsics = K;
  out.frame.depth_units_per_metre = params.depth_units_per_metre;
  out.frame.depth.assign(static_cast<size_t>(W) * H, 0);
  out.true_depth_mm.assign(static_cast<size_t>(W) * H, 0.0f);
  out.vertex_visible.assign(static_cast<size_t>(V.rows()), 0);
  if (W <= 0 || H <= 0) return out;

  const Eigen::Index nv = V.rows();
  MatrixX3d Vc(nv, 3);
  for (Eigen::Index i = 0; i < nv; ++i) Vc.row(i) = (T_camera_model * V.row(i).cast<double>().transpose()).transpose();

  Raster raster = rasterize(Vc, F, K);
  std::vector<float>& zbuf = out.true_depth_mm;
  zbuf = std::move(raster.z_mm);
  const std::vector<int32_t>& tri_at = raster.triangle;
  constexpr double kNear = 10.0;  // as rasterize's near plane

  std::mt19937_64 rng(params.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double units_per_mm = params.depth_units_per_metre / 1000.0;
  const double deg = M_PI / 180.0;
  auto encode = [&](double z_mm) -> uint16_t {
    if (z_mm < params.min_range_mm || z_mm > params.max_range_mm) return 0;
    const double r = std::round(z_mm * units_per_mm);
    return r < 1 || r > 65535 ? uint16_t(0) : static_cast<uint16_t>(r);
  };
  for (int v = 0; v < H; ++v)
    for (int u = 0; u < W; ++u) {
      const size_t idx = static_cast<size_t>(v) * W + u;
      if (tri_at[idx] < 0) continue;
      double z = zbuf[idx];
      if (params.noise) {
        const Eigen::Index f = tri_at[idx];
        const Eigen::Vector3d a = Vc.row(F(f, 0)), b = Vc.row(F(f, 1)), c = Vc.row(F(f, 2));
        const Eigen::Vector3d n = (b - a).cross(c - a).normalized();
        const Eigen::Vector3d ray = Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0).normalized();
        const double theta = std::acos(std::min(1.0, std::abs(n.dot(ray))));
        const double t = (theta - params.grazing_dropout_start_deg * deg) /
                         std::max(1e-9, (params.grazing_dropout_full_deg - params.grazing_dropout_start_deg) * deg);
        if (uni(rng) < std::clamp(t, 0.0, 1.0)) continue;
        if (uni(rng) < params.random_dropout_fraction) continue;
        const double zm = z / 1000.0 - 0.4;
        const double sigma = params.axial_sigma_base_mm + params.axial_sigma_quadratic_mm * zm * zm;
        z += sigma * gauss(rng);
      }
      out.frame.depth[idx] = encode(z);
    }

  if (params.noise && params.flying_pixel_fraction > 0) {
    // Flying pixels: at a depth edge the sensor blends foreground and background; put such a mixed reading on
    // the far side of the edge.
    std::vector<uint16_t> src = out.frame.depth;
    for (int v = 1; v + 1 < H; ++v)
      for (int u = 1; u + 1 < W; ++u) {
        const size_t idx = static_cast<size_t>(v) * W + u;
        if (src[idx] != 0) continue;
        const int du[4] = {1, -1, 0, 0}, dv[4] = {0, 0, 1, -1};
        for (int k = 0; k < 4; ++k) {
          const uint16_t zn = src[static_cast<size_t>(v + dv[k]) * W + u + du[k]];
          if (zn == 0 || tri_at[static_cast<size_t>(v + dv[k]) * W + u + du[k]] < 0) continue;
          if (uni(rng) < params.flying_pixel_fraction) {
            const double z_fg = zn / units_per_mm;
            out.frame.depth[idx] = encode(z_fg + uni(rng) * 100.0);
          }
          break;
        }
      }
  }

  const MatrixX3f Nm = vertex_normals(V, F);
  const Eigen::Matrix3d R = T_camera_model.linear();
  for (Eigen::Index i = 0; i < nv; ++i) {
    const Eigen::Vector3d p = Vc.row(i);
    if (!(p.z() > kNear)) continue;
    const Eigen::Vector3d n = R * Nm.row(i).cast<double>().transpose();
    if (n.dot(-p) <= 0.0) continue;
    const int u = static_cast<int>(std::lround(K.fx * p.x() / p.z() + K.cx));
    const int v = static_cast<int>(std::lround(K.fy * p.y() / p.z() + K.cy));
    if (u < 0 || v < 0 || u >= W || v >= H) continue;
    const float zb = zbuf[static_cast<size_t>(v) * W + u];
    if (zb > 0.0f && p.z() <= zb + params.vertex_visibility_tolerance_mm) out.vertex_visible[static_cast<size_t>(i)] = 1;
  }
  return out;
}

}  // namespace meshreel
