// A take: the frames a performance was captured in, read one at a time as registration targets, so that a
// long take is never all in memory. What `meshreel track --targets` and the Register tab's take field name:
//   an .oni recording                      (played through OpenNI2, frame by frame)
//   a folder or glob of 16-bit PNG/TIFF depth images (needs intrinsics and the depth units per metre), or
//   an RGB-D folder in a layout of its own (rgbd_folder.h: a take folder, TUM, Redwood, the PCL grabber),
//   which states them; colour, where the folder has it, reaches the targets' points
//   a folder or glob of PLY/OBJ scans      (meshes or point clouds; unit guessed unless given)
// Frames from depth data are in the camera frame (x right, y down, z away from the camera), millimetres;
// scans are in their own frame, millimetres.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "meshreel/depth_frame.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"
#include "meshreel/units.h"

namespace meshreel::capture {

enum class TakeKind { Recording, DepthImages, Scans };
const char* take_kind_name(TakeKind kind);

struct TakeParams {
  std::optional<Unit> units;                   // scans: their unit (else guessed from each file's size)
  std::optional<CameraIntrinsics> intrinsics;  // depth images: required; recordings: replaces the stream's
  double depth_units_per_metre = 1000.0;       // depth images (TUM: 5000)
  double min_depth_mm = 0.0;                   // depth data: points nearer than this are dropped
  double max_depth_mm = 1.0e7;                 // ... and farther (a wall behind the face)
  // Depth data: the subject ends at the first empty depth interval this deep behind the nearest surface
  // (subject_far_depth_mm, per frame), and what lies behind it, a wall or the room, is dropped; 0: kept.
  // The bundled recording's wall 250 mm behind the face: kept, 13 of its 29 frames failed to track.
  double background_gap_mm = 50.0;
  TargetParams target;                         // denoising (automatic: on for depth data, off for scans)
  double fps = 30.0;                           // the rate of image and scan takes (recordings know theirs)
  // Recordings: the colour camera's pose in the depth camera's frame (OpenParams::color_from_depth_mm), as
  // the source spec that made a take in the workbench's store gave it; empty: the recording's default.
  std::optional<Eigen::Isometry3d> color_from_depth_mm;
};

struct TakeFrame {
  int64_t index = 0;            // 0-based, in take order
  std::string name;             // the file's stem, or "frame_0007" for a recording
  RegistrationTarget target;
  double mm_per_unit = 1.0;     // of the frame's file (scans), 1 for depth data
};

class TakeReader {
 public:
  virtual ~TakeReader() = default;
  virtual TakeKind kind() const = 0;
  virtual int64_t frame_count() const = 0;
  virtual double fps() const = 0;
  virtual const std::string& description() const = 0;
  // The next frame, std::nullopt after the last. An error names the file (or the recording and frame) and
  // the problem: unreadable, empty, or a depth frame whose size differs from the take's first frame.
  virtual Expected<std::optional<TakeFrame>> next() = 0;
  // Passes over the next frame without making its target (a resumed run); false after the last.
  virtual Expected<bool> skip() = 0;
  // The name frame i will have (known before it is read, so a resumed run can look for its output).
  virtual std::string frame_name(int64_t i) const = 0;
};

// Opens a take: a path ending in .oni, a folder, or a glob ("scans/*.ply"). Errors: nothing matches, the
// matches mix depth images and scans, depth images without intrinsics.
Expected<std::unique_ptr<TakeReader>> open_take(const std::string& spec, const TakeParams& params = {});

// The files a folder or glob names that a take can hold (.png .tif .tiff .ply .obj), in natural order.
std::vector<std::string> list_take_files(const std::string& spec);

}  // namespace meshreel::capture
