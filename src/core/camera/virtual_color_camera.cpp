// Virtual colour camera (virtual_color_camera.h): the depth camera's rasteriser, then albedo x (ambient +
// Lambert) + Blinn-Phong specular (J. F. Blinn, "Models of light reflection for computer synthesized
// pictures", SIGGRAPH 1977), then gain, Gaussian blur, noise and 8-bit rounding.
#include "meshreel/virtual_color_camera.h"

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <random>

#include "meshreel/virtual_depth_camera.h"

namespace meshreel {

Expected<AlbedoSource> load_albedo(const Mesh& mesh) {
  AlbedoSource out;
  if (!mesh.has_uvs()) return out;
  const Material& m = mesh.material;
  if (!m.texture_data.empty()) {
    auto t = decode_color_image(m.texture_data, "the mesh's embedded texture");
    if (!t) return t.error();
    out.texture = std::move(*t);
  } else if (!m.texture_path.empty()) {
    auto t = read_color_image(m.texture_path);
    if (!t) return t.error();
    out.texture = std::move(*t);
  }
  return out;
}

Eigen::Vector3f albedo_at(const Mesh& mesh, const AlbedoSource& albedo, int64_t f, float b1, float b2) {
  const float b0 = 1.0f - b1 - b2;
  if (!albedo.texture.empty() && mesh.has_uvs()) {
    const Eigen::Vector2f uv = b0 * mesh.UV.row(mesh.FUV(f, 0)).transpose() + b1 * mesh.UV.row(mesh.FUV(f, 1)).transpose() +
                               b2 * mesh.UV.row(mesh.FUV(f, 2)).transpose();
    const ColorImage& t = albedo.texture;
    // UV v runs up, image rows down; texel centres at half-integers; wrap like a texture sampler repeats.
    float x = uv.x() * float(t.width) - 0.5f, y = (1.0f - uv.y()) * float(t.height) - 0.5f;
    const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
    const float fx = x - float(x0), fy = y - float(y0);
    auto texel = [&](int xi, int yi) {
      xi = ((xi % t.width) + t.width) % t.width;
      yi = ((yi % t.height) + t.height) % t.height;
      const uint8_t* p = t.rgb.data() + (size_t(yi) * size_t(t.width) + size_t(xi)) * 3;
      return Eigen::Vector3f(p[0], p[1], p[2]);
    };
    const Eigen::Vector3f c = (1 - fy) * ((1 - fx) * texel(x0, y0) + fx * texel(x0 + 1, y0)) +
                              fy * ((1 - fx) * texel(x0, y0 + 1) + fx * texel(x0 + 1, y0 + 1));
    return c / 255.0f;
  }
  if (mesh.has_colors())
    return b0 * mesh.C.row(mesh.F(f, 0)).transpose() + b1 * mesh.C.row(mesh.F(f, 1)).transpose() +
           b2 * mesh.C.row(mesh.F(f, 2)).transpose();
  return mesh.material.diffuse;
}

VirtualColorResult render_color(const Mesh& mesh, const AlbedoSource& albedo, const MatrixX3f& V_given,
                                const Eigen::Isometry3d& T_camera_model, const VirtualColorCameraParams& params) {
  const MatrixX3f& V = V_given.rows() > 0 ? V_given : mesh.V;
  CameraIntrinsics K = params.intrinsics;
  K.cx += params.calibration_offset_px.x();
  K.cy += params.calibration_offset_px.y();
  const int W = std::max(0, K.width), H = std::max(0, K.height);
  VirtualColorResult out;
  out.image.width = W;
  out.image.height = H;
  out.image.rgb.assign(size_t(W) * size_t(H) * 3, 0);
  if (W == 0 || H == 0) return out;

  const Eigen::Index nv = V.rows();
  MatrixX3d Vc(nv, 3);
  for (Eigen::Index i = 0; i < nv; ++i) Vc.row(i) = (T_camera_model * V.row(i).cast<double>().transpose()).transpose();
  const MatrixX3f N = vertex_normals(V, mesh.F);
  const Eigen::Matrix3d R = T_camera_model.linear();
  Raster raster = rasterize(Vc, mesh.F, K);
  out.triangle = std::move(raster.triangle);

  const Eigen::Vector3d L = params.light_direction_camera.normalized();
  cv::Mat lin(H, W, CV_32FC3);
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const size_t idx = size_t(v) * size_t(W) + size_t(u);
      Eigen::Vector3f c = params.background_rgb;
      const int32_t f = out.triangle[idx];
      if (f >= 0) {
        const float b1 = raster.bary[idx].x(), b2 = raster.bary[idx].y(), b0 = 1.0f - b1 - b2;
        Eigen::Vector3d n = R * (b0 * N.row(mesh.F(f, 0)) + b1 * N.row(mesh.F(f, 1)) + b2 * N.row(mesh.F(f, 2)))
                                    .transpose()
                                    .cast<double>();
        const Eigen::Vector3d ray = Eigen::Vector3d((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0).normalized();
        if (n.dot(ray) > 0) n = -n;  // a back face seen: light it as its front
        n.normalize();
        const double diffuse = std::max(0.0, n.dot(L));
        const Eigen::Vector3d h = (L - ray).normalized();  // half vector between light and the eye (-ray)
        const double spec = diffuse > 0 ? params.specular * std::pow(std::max(0.0, n.dot(h)), params.shininess) : 0.0;
        const Eigen::Vector3f a = albedo_at(mesh, albedo, f, b1, b2);
        c = a * float(params.ambient + params.light_intensity * diffuse) + Eigen::Vector3f::Constant(float(params.light_intensity * spec));
      }
      lin.at<cv::Vec3f>(v, u) = cv::Vec3f(c.x(), c.y(), c.z()) * float(params.gain * 255.0);
    }
  }
  if (params.blur_sigma_px > 0) cv::GaussianBlur(lin, lin, cv::Size(0, 0), params.blur_sigma_px, params.blur_sigma_px, cv::BORDER_REPLICATE);
  std::mt19937_64 rng(params.seed);
  std::normal_distribution<float> gauss(0.0f, 1.0f);
  const float sigma = float(std::max(0.0, params.noise_sigma));
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const cv::Vec3f c = lin.at<cv::Vec3f>(v, u);
      uint8_t* p = out.image.rgb.data() + (size_t(v) * size_t(W) + size_t(u)) * 3;
      for (int k = 0; k < 3; ++k) {
        const float x = c[k] + (sigma > 0 ? sigma * gauss(rng) : 0.0f);
        p[k] = uint8_t(std::clamp(std::lround(x), 0L, 255L));
      }
    }
  }
  return out;
}

}  // namespace meshreel
