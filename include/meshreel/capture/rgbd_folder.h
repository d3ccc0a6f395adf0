// RGB-D frames in folders: MeshReel's take folder (what `meshreel capture --mode dynamic --out DIR/` writes) and
// the public layouts MeshReel reads, one reader for all of them:
//   take folder   intrinsics.json, depth/NNNNNN.png (16-bit), optional color/NNNNNN.png or .jpg (8-bit RGB
//                 registered to the depth image: same size and intrinsics); docs/formats.md
//   TUM RGB-D     rgb.txt and depth.txt (timestamp, file), or an associations file; depth at 5000 units per
//                 metre; pairs associated by nearest timestamp within 20 ms, as TUM's associate.py does
//                 (Sturm et al. 2012, "A benchmark for the evaluation of RGB-D SLAM systems")
//   Redwood       depth/ (or the folder itself) NNNNN.png + color/NNNNN.jpg, intrinsics in camera*.json
//                 (Open3D's PinholeCameraIntrinsic, column-major 3x3)
//   PCL grabber   NAME_depth.tiff + NAME_rgb.tiff + NAME.xml (focal lengths, principal point, z factor), the
//                 time in NAME (frame_20121214T142255.814212)
//   depth images  any folder of 16-bit PNG/TIFF; a file whose name holds "depth" pairs with the same name
//                 holding "color", "colour" or "rgb" (TUM_depth.png + TUM_color.png)
// A folder that states its intrinsics, depth units or rate is read with them; the caller's are for folders
// that do not (the way a recording knows its own).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "meshreel/depth_frame.h"
#include "meshreel/status.h"

namespace meshreel::capture {

enum class RgbdLayout { TakeFolder, Tum, Redwood, PclGrabber, DepthImages };
const char* rgbd_layout_name(RgbdLayout layout);

struct RgbdFrameFiles {
  std::string depth;
  std::string color;                  // empty: this frame has no colour
  std::optional<double> timestamp_s;  // where the layout says (TUM's lists, the grabber's names)
};

struct RgbdFolder {
  RgbdLayout layout = RgbdLayout::DepthImages;
  std::string dir;
  std::optional<CameraIntrinsics> intrinsics;   // as the folder states them (width/height: 0 when unstated)
  std::optional<double> depth_units_per_metre;  // as the folder states it (TUM: 5000)
  std::optional<double> fps;                    // as stated, or from the frames' timestamps
  std::vector<RgbdFrameFiles> frames;           // in take order
  std::string note;                             // what was left out (TUM depth frames with no colour in 20 ms)
  bool has_color() const { return !frames.empty() && !frames.front().color.empty(); }
};

// Which layout the folder holds and its frames, without reading an image. Errors name the folder or file:
// not a folder, no depth images, an intrinsics file that does not parse, a take folder or Redwood folder
// whose colour frames do not pair one to one with its depth frames.
Expected<RgbdFolder> scan_rgbd_folder(const std::string& dir);

// Frame i: its depth with its colour attached (DepthFrame::color), read with `intrinsics` and
// `depth_units_per_metre` (width and height from the image). A colour image of another size than the depth
// image is an error naming both files (colour must be registered to depth).
Expected<DepthFrame> read_rgbd_frame(const RgbdFolder& folder, size_t i, const CameraIntrinsics& intrinsics,
                                     double depth_units_per_metre);

// What a take folder's intrinsics.json holds.
struct TakeFolderInfo {
  CameraIntrinsics intrinsics;
  double depth_units_per_metre = 1000;
  double fps = 30;
};
Expected<TakeFolderInfo> parse_take_intrinsics(const std::string& json_text, const std::string& path);
std::string format_take_intrinsics(const TakeFolderInfo& info);

// Writes a take folder frame by frame. The folder must be new or empty (an existing take is never written
// over); each image is written atomically, and intrinsics.json last, so a folder without it is a take that
// did not finish (scan_rgbd_folder says so). Colour is written when the first frame has it, and then every
// frame must.
class TakeFolderWriter {
 public:
  static Expected<TakeFolderWriter> create(const std::string& dir, const TakeFolderInfo& info);
  Status add(const DepthFrame& frame);
  Status finish();
  int64_t frames() const { return frames_; }
  const std::string& dir() const { return dir_; }

 private:
  TakeFolderWriter() = default;
  std::string dir_;
  TakeFolderInfo info_;
  int64_t frames_ = 0;
  bool color_ = false;
};

}  // namespace meshreel::capture
