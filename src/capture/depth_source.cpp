// Source specs and the image-sequence source (no OpenNI here).
#include "meshreel/capture/depth_source.h"

#include <algorithm>
#include <cctype>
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

bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      // Compare as numbers without overflow: strip leading zeros, then by length, then lexically.
      size_t ia = i, jb = j;
      while (ia + 1 < i2 && a[ia] == '0') ++ia;
      while (jb + 1 < j2 && b[jb] == '0') ++jb;
      const std::string_view na(a.data() + ia, i2 - ia), nb(b.data() + jb, j2 - jb);
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      if (i2 - i != j2 - j) return i2 - i < j2 - j;  // "01" before "001" only to keep the order strict
      i = i2;
      j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

Expected<std::vector<std::string>> list_depth_images(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return Error{dir + ": not a folder of depth images"};
  std::vector<std::string> all, depth;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (!e.is_regular_file(ec)) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    if (ext != ".png" && ext != ".tif" && ext != ".tiff") continue;
    all.push_back(e.path().string());
    std::string name = e.path().filename().string();
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    if (name.find("depth") != std::string::npos) depth.push_back(e.path().string());
  }
  if (ec) return Error{dir + ": cannot list: " + ec.message()};
  std::vector<std::string>& files = depth.empty() ? all : depth;
  if (files.empty()) return Error{dir + ": holds no .png, .tif or .tiff depth images"};
  std::sort(files.begin(), files.end(), natural_less);
  return files;
}

namespace {

class ImageSequenceSource final : public DepthSource {
 public:
  ImageSequenceSource(std::vector<std::string> files, SourceInfo info, double scale)
      : files_(std::move(files)), info_(std::move(info)), scale_(scale) {}
  const SourceInfo& info() const override { return info_; }
  Expected<std::optional<DepthFrame>> next_frame(int) override {
    if (next_ >= files_.size()) return std::optional<DepthFrame>();
    auto f = read_depth_image(files_[next_], info_.intrinsics, scale_);
    if (!f) return f.error();
    if (f->width() != info_.intrinsics.width || f->height() != info_.intrinsics.height)
      return Error{files_[next_] + ": is " + std::to_string(f->width()) + "x" + std::to_string(f->height()) +
                   ", the first image is " + std::to_string(info_.intrinsics.width) + "x" +
                   std::to_string(info_.intrinsics.height)};
    f->timestamp_s = static_cast<double>(next_) / info_.fps;
    ++next_;
    return std::optional<DepthFrame>(std::move(f.value()));
  }
  void close() override { next_ = files_.size(); }

 private:
  std::vector<std::string> files_;
  SourceInfo info_;
  double scale_;
  size_t next_ = 0;
};

}  // namespace

Expected<std::unique_ptr<DepthSource>> open_image_sequence(const std::string& dir, const CameraIntrinsics& intrinsics,
                                                           double depth_units_per_metre) {
  auto files = list_depth_images(dir);
  if (!files) return files.error();
  // The first image fixes the size and tells early whether the folder holds 16-bit depth at all.
  auto first = read_depth_image(files->front(), intrinsics, depth_units_per_metre);
  if (!first) return first.error();
  SourceInfo info;
  info.intrinsics = first->intrinsics;
  info.depth_units_per_metre = depth_units_per_metre;
  info.frame_count = static_cast<int64_t>(files->size());
  info.description = "image sequence " + dir + " (" + std::to_string(files->size()) + " frames, " +
                     std::to_string(first->width()) + "x" + std::to_string(first->height()) + ")";
  return std::unique_ptr<DepthSource>(new ImageSequenceSource(std::move(files.value()), info, depth_units_per_metre));
}

}  // namespace meshreel::capture
