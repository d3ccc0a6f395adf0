// A virtual depth camera: renders a triangle mesh into a 16-bit depth image with Kinect-like sensor effects,
// so registration can be tested against scans whose true surface is known.
//
// Noise model (Nguyen, Izadi, Lovell 2012, Kinect v1): axial sigma_z = 1.2 mm + 1.9 mm * (z - 0.4 m)^2 with z in
// metres, lateral sigma = 0.8 px; readings rounded to whole depth units; dropouts where the surface is seen at
// a grazing angle and at random; "flying pixels" (values between foreground and background) at some depth edges.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"

namespace meshreel {

struct VirtualDepthCameraParams {
  CameraIntrinsics intrinsics;          // default 640x480, fx = fy = 525
  double depth_units_per_metre = 1000;  // 16-bit mm
  bool noise = true;                    // false: exact depth (still rounded to whole units)
  double axial_sigma_base_mm = 1.2;     // sigma_z = base + quadratic * (z_m - 0.4)^2
  double axial_sigma_quadratic_mm = 1.9;
  double lateral_sigma_px = 0.0;        // jitter of the sampling position, in pixels
  double grazing_dropout_start_deg = 70;  // dropout probability rises from 0 here ...
  double grazing_dropout_full_deg = 85;   // ... to 1 here (angle between view ray and surface normal)
  double random_dropout_fraction = 0.01;
  double flying_pixel_fraction = 0.05;  // of the depth-edge pixels, this fraction gets a mixed depth
  double min_range_mm = 400;            // Kinect v1 range
  double max_range_mm = 4000;
  uint64_t seed = 1;
  double vertex_visibility_tolerance_mm = 3.0;  // a vertex is visible when within this of the z-buffer
};

struct VirtualDepthResult {
  DepthFrame frame;
  std::vector<float> true_depth_mm;     // width * height, exact z-buffer before noise (0 = background)
  std::vector<uint8_t> vertex_visible;  // #V: 1 when the vertex faces the camera and is not occluded
};

// Which triangle each pixel sees and where on it: a z-buffer rasterisation of V (camera frame, mm) through
// the pinhole `intrinsics`, pixel centres at integer coordinates. `bary` holds the perspective-correct
// barycentric weights of corners 1 and 2 (corner 0's is 1 - both). Shared by the depth and colour renders.
struct Raster {
  int width = 0, height = 0;
  std::vector<float> z_mm;          // width * height, 0 where no triangle
  std::vector<int32_t> triangle;    // width * height, -1 where none
  std::vector<Eigen::Vector2f> bary;  // width * height
};
Raster rasterize(const MatrixX3d& V_camera, const MatrixX3i& F, const CameraIntrinsics& intrinsics);

// Renders mesh (V, F in mm, model frame) seen by a camera whose pose is T_camera_model (maps model points to
// camera coordinates: x right, y down, z forward). Back faces are rendered too (a depth camera sees them).
VirtualDepthResult render_depth(const MatrixX3f& V, const MatrixX3i& F, const Eigen::Isometry3d& T_camera_model,
                                const VirtualDepthCameraParams& params = {});

}  // namespace meshreel
