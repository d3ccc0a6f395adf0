// Depth frames: back-projection through the pinhole model and 16-bit image I/O (OpenCV imgcodecs).
#include "meshreel/depth_frame.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

namespace meshreel {

OrganizedPointCloud back_project(const DepthFrame& frame, const BackProjectParams& params) {
  OrganizedPointCloud out;
  back_project(frame, params, out);
  return out;
}

void back_project(const DepthFrame& frame, const BackProjectParams& params, OrganizedPointCloud& out) {
  out.intrinsics = frame.intrinsics;
  // Every element of these is overwritten below, so resizing (not clearing) keeps last frame's pages.
  out.cloud.C.resize(0, 3);
  out.cloud.confidence.resize(0);
  const int W = frame.width(), H = frame.height();
  const CameraIntrinsics& K = frame.intrinsics;
  if (W <= 0 || H <= 0 || frame.depth.size() != static_cast<size_t>(W) * static_cast<size_t>(H)) {
    out.cloud = PointCloud{};
    return;
  }
  const int s = std::max(1, params.stride_px);
  const size_t npix = static_cast<size_t>(W) * static_cast<size_t>(H);
  // Two passes over the image with per-column and per-row ray tables, so the inner loop is a handful of
  // float multiplies per pixel: the ≤ 2 ms per 640x480 frame that live capture needs. Pass 1 counts the
  // valid samples, pass 2 writes points, boundary flags and normals straight into their final arrays. No
  // scratch image: on this class of machine page faults on fresh megabytes cost more than the arithmetic,
  // which is also why a capture loop should pass the same `out` every frame (its buffers are reused).
  const float mm_per_unit = static_cast<float>(1000.0 / frame.depth_units_per_metre);
  const float zmin = static_cast<float>(params.min_depth_mm), zmax = static_cast<float>(params.max_depth_mm);
  std::vector<float> ray_x(static_cast<size_t>(W)), ray_y(static_cast<size_t>(H));
  for (int u = 0; u < W; ++u) ray_x[size_t(u)] = static_cast<float>((u - K.cx) / K.fx);
  for (int v = 0; v < H; ++v) ray_y[size_t(v)] = static_cast<float>((v - K.cy) / K.fy);
  auto depth_of = [&](uint16_t raw) -> float {
    const float d = raw * mm_per_unit;
    return (raw != 0 && d >= zmin && d <= zmax) ? d : 0.0f;
  };
  size_t count = 0;
  for (int v = 0; v < H; v += s) {
    const uint16_t* row = frame.depth.data() + static_cast<size_t>(v) * W;
    for (int u = 0; u < W; u += s) count += depth_of(row[u]) > 0.0f;
  }
  out.point_at_pixel.assign(npix, -1);
  out.pixel_of_point.resize(count);
  out.boundary.resize(count);
  out.cloud.P.resize(static_cast<Eigen::Index>(count), 3);
  out.cloud.N.resize(params.estimate_normals ? static_cast<Eigen::Index>(count) : 0, 3);
  const float disc = static_cast<float>(params.discontinuity_fraction);
  auto z_at = [&](int u, int v) -> float {
    return (u < 0 || v < 0 || u >= W || v >= H) ? 0.0f : depth_of(frame.depth[static_cast<size_t>(v) * W + u]);
  };
  int32_t k = 0;
  for (int v = 0; v < H; v += s) {
    for (int u = 0; u < W; u += s) {
      const float zc = depth_of(frame.depth[static_cast<size_t>(v) * W + u]);
      if (zc <= 0.0f) continue;
      out.point_at_pixel[static_cast<size_t>(v) * W + u] = k;
      out.pixel_of_point[size_t(k)] = v * W + u;
      const Eigen::Vector3f c(ray_x[size_t(u)] * zc, ray_y[size_t(v)] * zc, zc);
      out.cloud.P.row(k) = c.transpose();
      // Boundary: a missing or discontinuous neighbour at the sampling stride, or the image border.
      bool boundary = (u < s || v < s || u + s >= W || v + s >= H);
      float zn[4] = {z_at(u + s, v), z_at(u - s, v), z_at(u, v + s), z_at(u, v - s)};
      for (float& n : zn) {
        if (n <= 0.0f || std::abs(n - zc) > disc * zc) {
          n = 0.0f;
          boundary = true;
        }
      }
      out.boundary[size_t(k)] = boundary ? 1 : 0;
      if (params.estimate_normals) {
        auto pt = [&](int uu, int vv, float zz) {
          return Eigen::Vector3f(ray_x[size_t(uu)] * zz, ray_y[size_t(vv)] * zz, zz);
        };
        // Central differences where possible, one-sided otherwise.
        Eigen::Vector3f dx = Eigen::Vector3f::Zero(), dy = Eigen::Vector3f::Zero();
        if (zn[0] > 0 && zn[1] > 0) dx = pt(u + s, v, zn[0]) - pt(u - s, v, zn[1]);
        else if (zn[0] > 0) dx = pt(u + s, v, zn[0]) - c;
        else if (zn[1] > 0) dx = c - pt(u - s, v, zn[1]);
        if (zn[2] > 0 && zn[3] > 0) dy = pt(u, v + s, zn[2]) - pt(u, v - s, zn[3]);
        else if (zn[2] > 0) dy = pt(u, v + s, zn[2]) - c;
        else if (zn[3] > 0) dy = c - pt(u, v - s, zn[3]);
        Eigen::Vector3f n = dy.cross(dx);
        const float len = n.norm();
        n = len > 1e-12f ? Eigen::Vector3f(n / len) : Eigen::Vector3f(-c.normalized());  // no neighbours: face the camera
        if (n.dot(c) > 0) n = -n;  // towards the camera
        out.cloud.N.row(k) = n.transpose();
      }
      ++k;
    }
  }
}

Expected<DepthFrame> read_depth_image(const std::string& path, const CameraIntrinsics& intrinsics,
                                      double depth_units_per_metre) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) return Error{path + ": no such file"};
  if (!(depth_units_per_metre > 0.0)) return Error{path + ": depth scale must be positive"};
  cv::Mat img;
  try {
    img = cv::imread(path, cv::IMREAD_UNCHANGED | cv::IMREAD_ANYDEPTH);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot decode image: " + e.what()};
  }
  if (img.empty()) return Error{path + ": cannot decode image (not a PNG/TIFF?)"};
  if (img.channels() != 1)
    return Error{path + ": depth image must have 1 channel, found " + std::to_string(img.channels())};
  if (img.depth() != CV_16U) {
    const char* what = img.depth() == CV_8U ? "8-bit" : img.depth() == CV_32F ? "32-bit float" : "non-16-bit";
    return Error{path + ": depth image must be 16-bit unsigned, found " + what};
  }
  DepthFrame f;
  f.intrinsics = intrinsics;
  f.intrinsics.width = img.cols;
  f.intrinsics.height = img.rows;
  f.depth_units_per_metre = depth_units_per_metre;
  f.depth.resize(static_cast<size_t>(img.cols) * img.rows);
  for (int v = 0; v < img.rows; ++v) {
    const uint16_t* row = img.ptr<uint16_t>(v);
    std::copy(row, row + img.cols, f.depth.begin() + static_cast<std::ptrdiff_t>(v) * img.cols);
  }
  return f;
}

Status write_depth_png(const std::string& path, const DepthFrame& frame) {
  if (frame.depth.size() != static_cast<size_t>(frame.width()) * frame.height() || frame.width() <= 0)
    return Error{path + ": depth frame has inconsistent size"};
  cv::Mat img(frame.height(), frame.width(), CV_16UC1, const_cast<uint16_t*>(frame.depth.data()));
  const std::string tmp = path + ".tmp.png";
  bool ok = false;
  try {
    ok = cv::imwrite(tmp, img);
  } catch (const cv::Exception& e) {
    return Error{path + ": cannot write: " + e.what()};
  }
  if (!ok) return Error{path + ": cannot write"};
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{path + ": cannot rename temporary file: " + ec.message()};
  return Status::Ok();
}

}  // namespace meshreel
