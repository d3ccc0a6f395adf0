// The frames MeshReel's virtual depth sensor serves, independent of OpenNI: a mesh or an animation rendered
// by the virtual depth camera (Kinect-like noise), or a folder of depth images. Used by the OpenNI2 driver
// (libMeshReelVirtual.so.0) and, without OpenNI, by tests and benchmarks.
//
// Spec file (key = value, '#' starts a comment; relative paths are relative to the spec file):
//   mesh = head.obj                 the subject (OBJ/PLY/glTF); mesh_unit = mm|cm|m overrides the guess
//   keyframes = a.obj, b.obj        optional: poses with the mesh's topology, visited neutral -> a -> neutral -> b ...
//   blendshapes = shapes_f32.bin    optional: float32 [shape][vertex][xyz] absolute positions in the mesh's unit
//   shapes = 14, 24                 the blendshapes to visit (indices), like keyframes
//   hold_frames = 10                frames the neutral pose is held at the start of the loop
//   frames_per_key = 8              frames from one key pose to the next
//   distance_mm = 700               camera to the centre of the mesh's bounding box
//   yaw_deg = 0, pitch_deg = 0      head pose
//   background_mm = 0               > 0: a wall this far behind the bounding-box centre
//   images = DIR                    instead of a mesh: the depth images of DIR in natural order
//   depth_scale = 1000              the images' units per metre (TUM: 5000)
//   width = 640, height = 480, fx = 525, fy = 525, cx = 319.5, cy = 239.5, fps = 30
//   noise = true, seed = 1
//   color = auto                    a colour stream too: auto (when the mesh has a texture or vertex colours), on, off;
//                                   rendered by the virtual colour camera from the depth camera's pinhole, so it is
//                                   registered to the depth image pixel for pixel
//   color_offset_mm = 0,0,0         the colour camera's centre in the depth camera's frame; not zero: colour is
//                                   rendered from there and the device offers no depth-to-colour registration
//   frames = 0                      frames in one loop (0: hold + keys, or the image count; a still mesh: endless)
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"
#include "meshreel/status.h"
#include "meshreel/virtual_color_camera.h"
#include "meshreel/virtual_depth_camera.h"

namespace meshreel::capture {

struct VirtualSensorSpec {
  std::string spec_path;
  std::string mesh, mesh_unit, blendshapes, images;
  std::vector<std::string> keyframes;
  std::vector<int> shapes;
  int hold_frames = 10, frames_per_key = 8, frames = 0;
  double distance_mm = 700, yaw_deg = 0, pitch_deg = 0, background_mm = 0;
  double depth_scale = 1000;
  CameraIntrinsics intrinsics;
  double fps = 30;
  bool noise = true;
  uint64_t seed = 1;
  enum class Color { Auto, On, Off } color = Color::Auto;
  // Where the colour camera's centre sits in the depth camera's frame (mm; axes parallel). Zero: at the depth
  // camera, so colour is registered to depth by construction and the device offers depth-to-colour
  // registration. Otherwise colour is rendered from there, and the device offers no registration: a sensor
  // whose colour the reader must reproject itself (OpenParams::color_from_depth_mm).
  Eigen::Vector3d color_offset_mm = Eigen::Vector3d::Zero();
};

Expected<VirtualSensorSpec> parse_virtual_sensor_spec(const std::string& text, const std::string& spec_path);
Expected<VirtualSensorSpec> read_virtual_sensor_spec(const std::string& path);
std::string format_virtual_sensor_spec(const VirtualSensorSpec& spec);

// Where the subject truly is in one frame, for measuring a registration against it.
struct VirtualSensorTruth {
  // The mesh's vertices posed for the frame, mm, in the camera frame (x right, y down, z forward: the frame
  // back_project gives a depth image's points); the background wall's corners are not included.
  MatrixX3f V_camera_mm;
  std::vector<uint8_t> visible;  // #V: 1 when the camera sees the vertex (render_depth's vertex_visible)
};

class VirtualSensor {
 public:
  static Expected<VirtualSensor> load(const VirtualSensorSpec& spec);
  const VirtualSensorSpec& spec() const { return spec_; }
  // Frames in one loop; 0 for a still mesh (every frame differs only by its noise).
  int loop_length() const { return loop_; }
  // True when the sensor serves colour (a mesh sensor whose spec asks for it, or auto and the mesh has albedo).
  bool has_color() const { return color_; }
  // True when colour comes from the depth camera's own pinhole (no colour_offset_mm).
  bool color_registered() const { return spec_.color_offset_mm.isZero(); }
  // Frame i (0-based, wraps around the loop) in millimetres (1000 units per metre), with its registered
  // colour image when has_color() and with_color.
  Expected<DepthFrame> frame(int64_t i, bool with_color = true) const;
  // The exact depth of frame i (no noise, float mm, 0 = nothing), for tests.
  std::vector<float> true_depth_mm(int64_t i) const;
  // The true vertex positions and visibility of frame i; empty for an image-folder sensor.
  VirtualSensorTruth true_vertices(int64_t i) const;

 private:
  MatrixX3f pose(int64_t i) const;
  VirtualDepthCameraParams camera(int64_t i) const;
  VirtualSensorSpec spec_;
  bool color_ = false;
  Mesh subject_;        // the mesh as read (mm), without the wall: what the colour camera renders
  AlbedoSource albedo_;
  Mesh mesh_;                          // mm, triangles; the wall's 4 corners appended when background_mm > 0
  Eigen::Index subject_vertices_ = 0;  // the mesh's own vertices (before the wall's)
  std::vector<MatrixX3f> keys_;        // mm
  std::vector<std::string> image_files_;
  Eigen::Isometry3d T_camera_model_ = Eigen::Isometry3d::Identity();
  int loop_ = 0;
};

}  // namespace meshreel::capture
