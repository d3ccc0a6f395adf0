// One depth image from a (real or virtual) depth camera, and its back-projection to points.
// Camera frame: x right, y down, z forward along the optical axis (OpenCV / Kinect convention), millimetres.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "meshreel/point_cloud.h"
#include "meshreel/status.h"

namespace meshreel {

// The view frame: the camera frame turned 180 degrees about x, (x, -y, -z): y up and the subject facing +z, the
// way models are built, so a scan is seen from the front beside its model instead of upside down from behind.
// The workbench draws depth data in it; the demo writes its scan in it. A rotation: windings stay consistent.
inline Eigen::Matrix4d view_from_camera() { return Eigen::Vector4d(1, -1, -1, 1).asDiagonal(); }
void camera_to_view(MatrixX3f& rows);     // positions or normals, in place
void camera_to_view(Mesh& mesh);          // V and N
void camera_to_view(PointCloud& cloud);   // P and N

// Pinhole intrinsics in pixels; pixel (u, v) has its centre at (u, v), so a 640x480 sensor has cx ~ 319.5.
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 525.0;
  double fy = 525.0;
  double cx = 319.5;
  double cy = 239.5;
};

// An 8-bit RGB image, row-major, 3 bytes a pixel.
struct ColorImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;
  bool empty() const { return rgb.empty(); }
};

struct DepthFrame {
  CameraIntrinsics intrinsics;
  std::vector<uint16_t> depth;          // width * height, row-major; 0 means "no measurement"
  double depth_units_per_metre = 1000;  // depth scale: 1000 for mm PNGs (Kinect/OpenNI), 5000 for TUM
  double timestamp_s = 0.0;
  // The colour image registered to this depth image (same size and intrinsics: pixel (u, v) of both sees the
  // same point), or empty. back_project gives each point its colour.
  ColorImage color;

  int width() const { return intrinsics.width; }
  int height() const { return intrinsics.height; }
  uint16_t raw(int u, int v) const { return depth[static_cast<size_t>(v) * static_cast<size_t>(width()) + u]; }
  // Depth in millimetres, 0 when missing.
  double depth_mm(int u, int v) const { return raw(u, v) * (1000.0 / depth_units_per_metre); }
};

struct BackProjectParams {
  int stride_px = 1;             // take every stride-th pixel in x and y (subsampling)
  double min_depth_mm = 1.0;     // readings outside [min, max] are dropped
  double max_depth_mm = 1.0e7;
  bool estimate_normals = true;  // from image neighbours, oriented towards the camera
  // A neighbour whose depth differs by more than this fraction of the centre depth is a depth discontinuity:
  // it is not used for the normal, and the point is flagged as boundary.
  double discontinuity_fraction = 0.03;
  // Threads the rows are split over, the result the same for any count. 1: this thread only, which meets
  // 2 ms per 640x480 frame with normals by itself (docs/benchmarks.md). N > 1: bands of rows on N threads,
  // started per call: faster on an idle multi-core machine, slower on a loaded one. 0: one per hardware
  // thread for frames of 100k samples or more.
  int threads = 1;
};

// The points of a depth frame plus what the organized layout tells: which pixel each point came from, the
// point at each pixel, and which points lie on the boundary of the measured region (next to a hole, the
// image border or a depth jump) -- registration rejects pairs that land there.
struct OrganizedPointCloud {
  PointCloud cloud;                   // mm, camera frame
  std::vector<int32_t> pixel_of_point;  // #P, v * width + u (in the full-resolution image)
  std::vector<int32_t> point_at_pixel;  // width * height, -1 where no point
  std::vector<uint8_t> boundary;      // #P, 1 on the boundary
  CameraIntrinsics intrinsics;
};

OrganizedPointCloud back_project(const DepthFrame& frame, const BackProjectParams& params = {});
// The same into `out`, reusing its buffers: what a capture loop calls every frame.
void back_project(const DepthFrame& frame, const BackProjectParams& params, OrganizedPointCloud& out);

// Reads a single-channel 16-bit PNG or TIFF. 8-bit, colour or float images are an error naming the file and
// what was found.
Expected<DepthFrame> read_depth_image(const std::string& path, const CameraIntrinsics& intrinsics,
                                      double depth_units_per_metre);
// An 8-bit colour image (PNG, JPEG or TIFF; a file, or encoded bytes such as an embedded texture) as RGB;
// grey is widened, alpha dropped, EXIF orientation ignored. 16-bit or float colour is an error naming it.
Expected<ColorImage> read_color_image(const std::string& path);
Expected<ColorImage> decode_color_image(const std::vector<unsigned char>& bytes, const std::string& what);
// Writes a 16-bit PNG (temporary file then rename).
Status write_depth_png(const std::string& path, const DepthFrame& frame);
// Writes an 8-bit RGB PNG or JPEG (by the extension; temporary file then rename).
Status write_color_image(const std::string& path, const ColorImage& image);

}  // namespace meshreel
