// A virtual colour camera beside the virtual depth camera: the same pinhole, the same pose, so its image is
// registered to the depth image pixel for pixel (as a Kinect's registered colour stream is), up to an
// optional colour-to-depth calibration error. What registration's texture term and its tests see.
//
// Image model: the surface's albedo (the mesh's texture through its UVs, else its vertex colours, else its
// material's diffuse colour) under one directional light plus ambient light, Lambert diffuse and a weak
// Blinn-Phong specular (skin's sheen), then the sensor: a gain, a little optical blur (Gaussian), additive
// noise, rounding to 8 bits. The light may differ from frame to frame (the caller passes it per frame), which
// is why the texture term must be robust to shading changes.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Geometry>

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"
#include "meshreel/status.h"

namespace meshreel {

struct VirtualColorCameraParams {
  CameraIntrinsics intrinsics;  // the depth camera's (same size)
  // Unit vector from the surface towards the light, camera frame (x right, y down, z forward): default from
  // above, left and in front of the face.
  Eigen::Vector3d light_direction_camera = Eigen::Vector3d(-0.35, -0.55, -0.76).normalized();
  double light_intensity = 0.8;  // diffuse light, as a fraction of full scale on white albedo facing it
  double ambient = 0.3;
  double specular = 0.04;        // Blinn-Phong specular strength ...
  double shininess = 24.0;       // ... and exponent
  double gain = 1.0;             // the sensor's exposure / gain
  double blur_sigma_px = 0.6;    // optical blur; 0: none
  double noise_sigma = 1.5;      // additive noise, in 8-bit levels; 0: none
  // Colour-to-depth calibration error: the colour image is rendered as if its principal point were off by this.
  Eigen::Vector2d calibration_offset_px = Eigen::Vector2d::Zero();
  Eigen::Vector3f background_rgb = Eigen::Vector3f(0.25f, 0.25f, 0.27f);  // where no surface is seen, [0, 1]
  uint64_t seed = 1;
};

struct VirtualColorResult {
  ColorImage image;
  std::vector<int32_t> triangle;  // width * height: the triangle seen at each pixel, -1 where none
};

// The mesh's albedo, ready to sample: its texture decoded once (texture_data, else texture_path), or nothing.
struct AlbedoSource {
  ColorImage texture;  // empty: use vertex colours (mesh.C), else the material's diffuse colour
};
Expected<AlbedoSource> load_albedo(const Mesh& mesh);

// The albedo at barycentric point (b1, b2) of triangle f, in [0, 1] (bilinear texture lookup; UV v up).
Eigen::Vector3f albedo_at(const Mesh& mesh, const AlbedoSource& albedo, int64_t f, float b1, float b2);

// Renders `mesh` with vertex positions `V` (mm, model frame; the mesh's own V when empty) posed by
// T_camera_model. Back faces are seen as front faces (normals flipped towards the camera).
VirtualColorResult render_color(const Mesh& mesh, const AlbedoSource& albedo, const MatrixX3f& V,
                                const Eigen::Isometry3d& T_camera_model, const VirtualColorCameraParams& params = {});

}  // namespace meshreel
