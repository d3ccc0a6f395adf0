// Depth sources behind one interface: a live OpenNI2 device, an .oni recording played through OpenNI2, a
// folder of 16-bit PNG/TIFF depth images, and MeshReel's virtual sensor (an OpenNI2 driver that renders a mesh
// or animation with Kinect-like noise, or serves an image folder). Only the capture layer sees OpenNI.
//
// Every call that waits takes a timeout and fails with a message naming the source; nothing blocks forever.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "meshreel/depth_frame.h"
#include "meshreel/status.h"

namespace meshreel::capture {

enum class SourceKind { Device, OniFile, Images, Virtual };

// What `--source` names: device[:URI], oni:FILE, images:DIR, virtual:MESH_OR_ANIM_OR_SPEC.
struct SourceSpec {
  SourceKind kind = SourceKind::Device;
  std::string location;                      // URI (empty: the first device), file or folder
  std::optional<CameraIntrinsics> intrinsics;  // overrides what the source reports (required for images)
  std::optional<double> depth_units_per_metre;  // images: default 1000 (mm); OpenNI sources know theirs
  // OpenNI sources: replaces OpenParams::color_from_depth_mm (below) when set; part of the spec so that it
  // travels with the source through live capture, recording playback and per-frame mesh generation.
  std::optional<Eigen::Isometry3d> color_from_depth_mm;
};

Expected<SourceSpec> parse_source_spec(const std::string& text);
// The depth-to-colour pose of a colour camera whose centre sits at centre_mm in the depth camera's frame,
// the two cameras' axes parallel (as on Kinect-class sensors): points move by -centre_mm.
Eigen::Isometry3d color_pose_from_offset(const Eigen::Vector3d& centre_mm);
// The colour camera's centre from "X,Y,Z" in mm, each within 1 m (`meshreel capture --color-offset-mm`,
// `--set capture.color_offset_mm`, the virtual sensor's `color_offset_mm`).
Expected<Eigen::Vector3d> parse_color_offset(const std::string& text);
// "fx,fy,cx,cy" (width and height come from the frames).
Expected<CameraIntrinsics> parse_intrinsics(const std::string& text);

struct SourceInfo {
  std::string description;        // e.g. "OpenNI2 device PrimeSense Carmine 1.09 (uri ...)"
  CameraIntrinsics intrinsics;
  double depth_units_per_metre = 1000;
  double fps = 30;
  std::optional<int64_t> frame_count;  // known for recordings and image folders
  bool has_color = false;
  // OpenNI2 sources with colour: how colour is brought onto the depth image ("the device's depth-to-colour
  // registration", "reprojected through the colour stream's intrinsics and ..."), for the description and
  // the user's log.
  std::string color_registration;
};

class DepthSource {
 public:
  virtual ~DepthSource() = default;
  virtual const SourceInfo& info() const = 0;
  // The next frame; std::nullopt at the end of a recording or folder; an Error when no frame arrived within
  // timeout_ms or the source failed (the message names the source).
  virtual Expected<std::optional<DepthFrame>> next_frame(int timeout_ms) = 0;
  virtual void close() = 0;
};

struct OpenParams {
  int timeout_ms = 3000;                       // for opening and the first frame
  std::optional<CameraIntrinsics> intrinsics;  // OpenNI sources: replaces the FOV-derived fx, fy, cx, cy
  bool color = true;                           // OpenNI sources: read the colour stream where there is one
  // OpenNI sources whose device has no depth-to-colour image registration: the colour camera's pose in the
  // depth camera's frame (depth frame to colour frame, mm), from the device's calibration. Without it colour
  // is reprojected as if the colour camera sat at the depth camera (with its own field of view), and the
  // source's colour_registration says so.
  std::optional<Eigen::Isometry3d> color_from_depth_mm;
};

// Opens whichever source the spec names.
Expected<std::unique_ptr<DepthSource>> open_depth_source(const SourceSpec& spec, const OpenParams& params = {});

// A folder of depth frames in any layout rgbd_folder.h reads (a take folder, TUM, Redwood, the PCL grabber, a
// plain folder of 16-bit PNG/TIFF depth images in natural order), with colour where the folder has it. The
// folder's own intrinsics, depth units and rate win; `intrinsics` is required for folders that state none.
Expected<std::unique_ptr<DepthSource>> open_image_sequence(const std::string& dir,
                                                           const std::optional<CameraIntrinsics>& intrinsics,
                                                           std::optional<double> depth_units_per_metre);
// The depth image files open_image_sequence would read, in order.
Expected<std::vector<std::string>> list_depth_images(const std::string& dir);

// OpenNI2: a device by URI (empty: the first one), mirroring off, depth started, and colour where the device
// has it: RGB888 at the depth image's size where offered, depth registered to colour by the device where it
// can (IMAGE_REGISTRATION_DEPTH_TO_COLOR), else reprojected (color_registration.h); each depth frame takes
// the colour frame nearest in time (within half a frame period; else none).
Expected<std::unique_ptr<DepthSource>> open_openni_device(const std::string& uri, const OpenParams& params = {});
// OpenNI2: an .oni recording, stepped manually frame by frame (no frame lost, never seek()); its colour
// stream, where it has one, paired with depth by timestamp as for a device.
Expected<std::unique_ptr<DepthSource>> open_oni_file(const std::string& path, const OpenParams& params = {});

struct DeviceEntry {
  std::string uri, vendor, name;
};
Expected<std::vector<DeviceEntry>> list_openni_devices();

// ---- the virtual sensor -----------------------------------------------------------------------------------
// The URI under which the virtual driver announces its device.
inline constexpr const char* kVirtualSensorUri = "meshreel-virtual://sensor";
// The environment variable the driver reads: the path of a sensor spec (see docs/capture.md).
inline constexpr const char* kVirtualSensorEnv = "MESHREEL_VIRTUAL_SENSOR";

// Makes the spec the virtual driver serves from `what`: a spec file (*.vsensor) is used as is; a mesh
// (OBJ/PLY/glTF) or an image folder gets a spec written next to the temporary folder. Sets the environment
// variable; must be called before OpenNI is first used in this process.
Expected<std::string> prepare_virtual_sensor(const std::string& what, const std::optional<CameraIntrinsics>& intrinsics,
                                             std::optional<double> depth_units_per_metre);

// OpenNI2 loads drivers only from <folder of the loaded libOpenNI2.so.0>/OpenNI2/Drivers, so MeshReel keeps a
// private folder (a symlink to the system libOpenNI2, links to the system drivers and to its own) and the
// process must be started with LD_LIBRARY_PATH pointing there. Call this first thing in main(): when the
// variable is not set yet it sets it and re-executes the program (same arguments); otherwise it returns.
// Returns an error only when the folder cannot be made (then OpenNI still works with the system drivers).
Status reexec_with_private_openni(int argc, char** argv);
// The private folder (made on demand), and the path of the virtual driver it links to.
Expected<std::string> private_openni_dir();
std::string virtual_driver_path();
// True when this process loaded libOpenNI2 from the private folder (the virtual driver is available).
bool virtual_driver_available();

// ---- recording ---------------------------------------------------------------------------------------------
struct RecordParams {
  int frames = 30;                          // stop after this many frames (0: until stop is set)
  const std::atomic<bool>* stop = nullptr;  // optional: set to true to stop early
  int frame_timeout_ms = 2000;              // a device that stops sending fails after this
};
struct RecordResult {
  int64_t frames_seen = 0;       // frames the sensor delivered while recording (by its frame numbers)
  int64_t frames_in_file = 0;    // frames the finished .oni holds (the recorder is asynchronous: N-1 .. N+1)
  bool color = false;            // the finished .oni holds a colour stream too
  int64_t index_gaps = 0;        // frames this loop did not read itself (OpenNI keeps only the newest unread
                                 // frame); the recorder has its own callback and still gets them
  double seconds = 0;
  double fps = 0;                // (frames_seen - 1) / time from the first frame read to the last
  double cpu_seconds = 0;        // CPU time of the whole process over `seconds` (all threads: the driver's,
                                 // the recorder's, this loop); cpu_seconds / seconds is the load on one core
  std::string description;
  // Non-empty when the device stopped mid-take (unplugged, or it stopped sending): what happened. The frames
  // it sent before are kept, in a closed .oni that plays back; callers report this as the take's error.
  std::string interruption;
};
// Records the depth stream of an OpenNI device (live or virtual) to an .oni file through openni::Recorder,
// and its colour stream where it has one (depth lossless; colour JPEG, the recorder's lossy option, which
// keeps a take ~10x smaller).
Expected<RecordResult> record_oni(const std::string& uri, const std::string& out_path, const RecordParams& params = {});

}  // namespace meshreel::capture
