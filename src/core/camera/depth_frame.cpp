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
  out.intrinsics = frame.intrinsics;
  const int W = frame.width(), H = frame.height();
  const CameraIntrinsics& K = frame.intrinsics;
  if (W <= 0 || H <= 0 || frame.depth.size() != static_cast<size_t>(W) * static_cast<size_t>(H)) return out;
  const int s = std::max(1, params.stride_px);
  const double mm_per_unit = 1000.0 / frame.depth_units_per_metre;
  auto z_at = [&](int u, int v) -> double {
    if (u < 0 || v < 0 || u >= W || v >= H) return 0.0;
    const double z = frame.raw(u, v) * mm_per_unit;
    return (z >= params.min_depth_mm && z <= params.max_depth_mm) ? z : 0.0;
  };
  auto point = [&](int u, int v, double z) {
    return Eigen::Vector3d((u - K.cx) * z / K.fx, (v - K.cy) * z / K.fy, z);
  };
  out.point_at_pixel.assign(static_cast<size_t>(W) * H, -1);
  std::vector<Eigen::Vector3f> P, N;
  for (int v = 0; v < H; v += s)
    for (int u = 0; u < W; u += s) {
      const double z = z_at(u, v);
      if (z <= 0.0) continue;
      out.point_at_pixel[static_cast<size_t>(v) * W + u] = static_cast<int32_t>(P.size());
      out.pixel_of_point.push_back(v * W + u);
      P.push_back(point(u, v, z).cast<float>());
      // Boundary: a missing or discontinuous neighbour at the sampling stride, or the image border.
      bool boundary = (u < s || v < s || u + s >= W || v + s >= H);
      const int du[4] = {s, -s, 0, 0}, dv[4] = {0, 0, s, -s};
      double zn[4];
      for (int k = 0; k < 4; ++k) {
        zn[k] = z_at(u + du[k], v + dv[k]);
        if (zn[k] <= 0.0 || std::abs(zn[k] - z) > params.discontinuity_fraction * z) {
          zn[k] = 0.0;
          boundary = true;
        }
      }
      out.boundary.push_back(boundary ? 1 : 0);
      if (params.estimate_normals) {
        const Eigen::Vector3d c = point(u, v, z);
        // Central differences where possible, one-sided otherwise.
        Eigen::Vector3d dx = Eigen::Vector3d::Zero(), dy = Eigen::Vector3d::Zero();
        if (zn[0] > 0 && zn[1] > 0) dx = point(u + s, v, zn[0]) - point(u - s, v, zn[1]);
        else if (zn[0] > 0) dx = point(u + s, v, zn[0]) - c;
        else if (zn[1] > 0) dx = c - point(u - s, v, zn[1]);
        if (zn[2] > 0 && zn[3] > 0) dy = point(u, v + s, zn[2]) - point(u, v - s, zn[3]);
        else if (zn[2] > 0) dy = point(u, v + s, zn[2]) - c;
        else if (zn[3] > 0) dy = c - point(u, v - s, zn[3]);
        Eigen::Vector3d n = dy.cross(dx);
        if (n.norm() < 1e-12) n = -c;  // no neighbours: face the camera
        n.normalize();
        if (n.dot(c) > 0) n = -n;  // towards the camera
        N.push_back(n.cast<float>());
      }
    }
  out.cloud.P.resize(static_cast<Eigen::Index>(P.size()), 3);
  for (size_t i = 0; i < P.size(); ++i) out.cloud.P.row(static_cast<Eigen::Index>(i)) = P[i].transpose();
  if (params.estimate_normals) {
    out.cloud.N.resize(static_cast<Eigen::Index>(N.size()), 3);
    for (size_t i = 0; i < N.size(); ++i) out.cloud.N.row(static_cast<Eigen::Index>(i)) = N[i].transpose();
  }
  return out;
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
