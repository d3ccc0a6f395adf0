// Source specs and the image-sequence source over any RGB-D folder (no OpenNI here).
#include "meshreel/capture/depth_source.h"

#include "meshreel/capture/rgbd_folder.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace meshreel::capture {

namespace fs = std::filesystem;

Expected<CameraIntrinsics> parse_intrinsics(const std::string& text) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      return Error{"intrinsics '" + text + "': '" + item + "' is not a number (expected fx,fy,cx,cy in pixels)"};
    }
  }
  if (v.size() != 4) return Error{"intrinsics '" + text + "': expected 4 numbers fx,fy,cx,cy, got " + std::to_string(v.size())};
  if (!(v[0] > 0 && v[1] > 0)) return Error{"intrinsics '" + text + "': focal lengths must be positive"};
  CameraIntrinsics K;
  K.fx = v[0];
  K.fy = v[1];
  K.cx = v[2];
  K.cy = v[3];
  return K;
}

Eigen::Isometry3d color_pose_from_offset(const Eigen::Vector3d& centre_mm) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = -centre_mm;
  return T;
}

Expected<Eigen::Vector3d> parse_color_offset(const std::string& text) {
  double x = 0, y = 0, z = 0;
  char tail = 0;
  if (std::sscanf(text.c_str(), "%lf,%lf,%lf%c", &x, &y, &z, &tail) != 3 || !std::isfinite(x) || !std::isfinite(y) ||
      !std::isfinite(z) || std::abs(x) > 1000 || std::abs(y) > 1000 || std::abs(z) > 1000)
    return Error{"colour camera offset: expected X,Y,Z in mm (each within 1 m), got '" + text + "'"};
  return Eigen::Vector3d(x, y, z);
}

Expected<SourceSpec> parse_source_spec(const std::string& text) {
  SourceSpec s;
  auto rest = [&](size_t n) { return text.substr(std::min(n, text.size())); };
  if (text == "device" || text.rfind("device:", 0) == 0) {
    s.kind = SourceKind::Device;
    s.location = rest(7);
  } else if (text.rfind("oni:", 0) == 0) {
    s.kind = SourceKind::OniFile;
    s.location = rest(4);
  } else if (text.rfind("images:", 0) == 0) {
    s.kind = SourceKind::Images;
    s.location = rest(7);
  } else if (text.rfind("virtual:", 0) == 0) {
    s.kind = SourceKind::Virtual;
    s.location = rest(8);
  } else {
    return Error{"source '" + text + "': expected device[:URI], oni:FILE, images:DIR or virtual:MESH_OR_ANIM"};
  }
  if (s.kind != SourceKind::Device && s.location.empty()) return Error{"source '" + text + "': names no file or folder"};
  return s;
}

Expected<std::vector<std::string>> list_depth_images(const std::string& dir) {
  auto folder = scan_rgbd_folder(dir);
  if (!folder) return folder.error();
  std::vector<std::string> out;
  for (const RgbdFrameFiles& f : folder->frames) out.push_back(f.depth);
  return out;
}

namespace {

// Any RGB-D folder (rgbd_folder.h) frame by frame, with its colour where the folder has it.
class ImageSequenceSource final : public DepthSource {
 public:
  ImageSequenceSource(RgbdFolder folder, SourceInfo info, double scale)
      : folder_(std::move(folder)), info_(std::move(info)), scale_(scale) {}
  const SourceInfo& info() const override { return info_; }
  Expected<std::optional<DepthFrame>> next_frame(int) override {
    if (next_ >= folder_.frames.size()) return std::optional<DepthFrame>();
    auto f = read_rgbd_frame(folder_, next_, info_.intrinsics, scale_);
    if (!f) return f.error();
    if (f->width() != info_.intrinsics.width || f->height() != info_.intrinsics.height)
      return Error{folder_.frames[next_].depth + ": is " + std::to_string(f->width()) + "x" + std::to_string(f->height()) +
                   ", the first image is " + std::to_string(info_.intrinsics.width) + "x" +
                   std::to_string(info_.intrinsics.height)};
    if (!folder_.frames[next_].timestamp_s) f->timestamp_s = static_cast<double>(next_) / info_.fps;
    ++next_;
    return std::optional<DepthFrame>(std::move(f.value()));
  }
  void close() override { next_ = folder_.frames.size(); }

 private:
  RgbdFolder folder_;
  SourceInfo info_;
  double scale_;
  size_t next_ = 0;
};

}  // namespace

Expected<std::unique_ptr<DepthSource>> open_image_sequence(const std::string& dir,
                                                           const std::optional<CameraIntrinsics>& intrinsics,
                                                           std::optional<double> depth_units_per_metre) {
  auto folder = scan_rgbd_folder(dir);
  if (!folder) return folder.error();
  // What the folder states wins (rgbd_folder.h); the caller's values are for folders that say nothing.
  std::optional<CameraIntrinsics> k = folder->intrinsics ? folder->intrinsics : intrinsics;
  if (!k)
    return Error{dir + ": intrinsics missing: this " + std::string(rgbd_layout_name(folder->layout)) +
                 " folder does not state them; give --intrinsics fx,fy,cx,cy (e.g. 525,525,319.5,239.5 for a Kinect v1 / "
                 "PrimeSense at 640x480)"};
  const double scale = folder->depth_units_per_metre.value_or(depth_units_per_metre.value_or(1000.0));
  // The first frame fixes the size and tells early whether the folder holds 16-bit depth at all.
  auto first = read_rgbd_frame(*folder, 0, *k, scale);
  if (!first) return first.error();
  if (folder->intrinsics && folder->intrinsics->width > 0 &&
      (folder->intrinsics->width != first->width() || folder->intrinsics->height != first->height()))
    return Error{folder->frames[0].depth + ": is " + std::to_string(first->width()) + "x" + std::to_string(first->height()) +
                 ", the folder's intrinsics say " + std::to_string(folder->intrinsics->width) + "x" +
                 std::to_string(folder->intrinsics->height)};
  SourceInfo info;
  info.intrinsics = first->intrinsics;
  info.depth_units_per_metre = scale;
  info.fps = folder->fps.value_or(30.0);
  info.frame_count = static_cast<int64_t>(folder->frames.size());
  info.has_color = folder->has_color();
  info.description = std::string(rgbd_layout_name(folder->layout)) + " " + dir + " (" + std::to_string(folder->frames.size()) +
                     " frames, " + std::to_string(first->width()) + "x" + std::to_string(first->height()) +
                     (info.has_color ? ", with colour" : "") + ")" + (folder->note.empty() ? "" : "; " + folder->note);
  return std::unique_ptr<DepthSource>(new ImageSequenceSource(std::move(folder.value()), info, scale));
}

}  // namespace meshreel::capture
