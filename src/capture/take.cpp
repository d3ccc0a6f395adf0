// Takes read frame by frame (take.h). Only the recording reader touches OpenNI (through open_oni_file).
#include "meshreel/capture/take.h"

#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>

#include "meshreel/animation_io.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/capture/rgbd_folder.h"
#include "meshreel/depth_target.h"
#include "meshreel/io/mesh_io.h"

namespace meshreel::capture {

namespace fs = std::filesystem;

namespace {

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

bool is_depth_image(const std::string& p) {
  const std::string e = lower_ext(p);
  return e == ".png" || e == ".tif" || e == ".tiff";
}
bool is_scan(const std::string& p) {
  const std::string e = lower_ext(p);
  return e == ".ply" || e == ".obj";
}

// Depth frames of one take share one image size: a frame of another size is another camera (or another
// take) and would silently mix two geometries.
Status check_size(const DepthFrame& f, int& width, int& height, const std::string& what) {
  if (width == 0) {
    width = f.width();
    height = f.height();
    return Status::Ok();
  }
  if (f.width() != width || f.height() != height)
    return Error{what + ": " + std::to_string(f.width()) + "x" + std::to_string(f.height()) +
                 " pixels, but the take's first frame is " + std::to_string(width) + "x" + std::to_string(height)};
  return Status::Ok();
}

Expected<RegistrationTarget> depth_target(const DepthFrame& f, const TakeParams& p, const std::string& what) {
  BackProjectParams bp;
  bp.min_depth_mm = std::max(p.min_depth_mm, 1.0);
  bp.max_depth_mm = p.max_depth_mm;
  if (auto far = subject_far_depth_mm(f, bp.min_depth_mm, bp.max_depth_mm, p.background_gap_mm))
    bp.max_depth_mm = std::min(bp.max_depth_mm, *far);
  auto t = make_depth_target(f, bp, p.target);
  if (!t) return Error{what + ": " + t.error().message};
  return t;
}

class RecordingTake final : public TakeReader {
 public:
  Status open(const std::string& path, const TakeParams& params) {
    params_ = params;
    path_ = path;
    OpenParams op;
    op.intrinsics = params.intrinsics;
    op.color_from_depth_mm = params.color_from_depth_mm;
    auto src = open_oni_file(path, op);
    if (!src) return src.error();
    src_ = std::move(*src);
    count_ = src_->info().frame_count.value_or(0);
    desc_ = src_->info().description;
    return Status::Ok();
  }
  TakeKind kind() const override { return TakeKind::Recording; }
  int64_t frame_count() const override { return count_; }
  double fps() const override { return src_->info().fps > 0 ? src_->info().fps : params_.fps; }
  const std::string& description() const override { return desc_; }
  Expected<std::optional<TakeFrame>> next() override {
    // Manual stepping hands the next frame at once; the wait only guards against a stuck player.
    auto f = src_->next_frame(10000);
    if (!f) return f.error();
    if (!f->has_value()) return std::optional<TakeFrame>();
    const std::string what = path_ + ": frame " + std::to_string(read_);
    if (Status st = check_size(**f, width_, height_, what); !st) return st.error();
    auto t = depth_target(**f, params_, what);
    if (!t) return t.error();
    TakeFrame out{read_, frame_name(read_), std::move(*t), 1.0};
    ++read_;
    return std::optional<TakeFrame>(std::move(out));
  }
  Expected<bool> skip() override {
    auto f = src_->next_frame(10000);
    if (!f) return f.error();
    if (!f->has_value()) return false;
    ++read_;
    return true;
  }
  std::string frame_name(int64_t i) const override {
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04lld", static_cast<long long>(i));  // sorts, and fits a file name
    return name;
  }
  ~RecordingTake() override {
    if (src_) src_->close();
  }

 private:
  TakeParams params_;
  std::string path_, desc_;
  std::unique_ptr<DepthSource> src_;
  int64_t count_ = 0, read_ = 0;
  int width_ = 0, height_ = 0;
};

// Scans, or depth frames of any RGB-D folder (rgbd_folder.h; a glob of depth images is a plain one): what the
// folder states (intrinsics, depth units, rate) wins over the params, which are for folders that say nothing.
class FilesTake final : public TakeReader {
 public:
  FilesTake(TakeKind kind, std::vector<std::string> files, TakeParams params, const std::string& spec)
      : kind_(kind), files_(std::move(files)), params_(std::move(params)) {
    desc_ = std::to_string(files_.size()) + (kind_ == TakeKind::Scans ? " scans" : " depth images") + " (" + spec + ")";
    if (kind_ == TakeKind::DepthImages) {
      folder_.dir = spec;
      for (const std::string& f : files_) folder_.frames.push_back({f, "", std::nullopt});
    }
  }
  FilesTake(RgbdFolder folder, TakeParams params, const std::string& spec)
      : kind_(TakeKind::DepthImages), params_(std::move(params)), folder_(std::move(folder)) {
    for (const RgbdFrameFiles& f : folder_.frames) files_.push_back(f.depth);
    if (folder_.intrinsics) params_.intrinsics = folder_.intrinsics;  // the size comes from each image
    if (folder_.depth_units_per_metre) params_.depth_units_per_metre = *folder_.depth_units_per_metre;
    if (folder_.fps) params_.fps = *folder_.fps;
    desc_ = std::to_string(files_.size()) + " depth frames" + (folder_.has_color() ? " with colour" : "") + " (" +
            rgbd_layout_name(folder_.layout) + " " + spec + ")" + (folder_.note.empty() ? "" : "; " + folder_.note);
  }
  TakeKind kind() const override { return kind_; }
  int64_t frame_count() const override { return static_cast<int64_t>(files_.size()); }
  double fps() const override { return params_.fps; }
  const std::string& description() const override { return desc_; }
  Expected<std::optional<TakeFrame>> next() override {
    if (next_ >= files_.size()) return std::optional<TakeFrame>();
    const std::string& file = files_[next_];
    TakeFrame out;
    out.index = static_cast<int64_t>(next_);
    out.name = frame_name(out.index);
    if (kind_ == TakeKind::DepthImages) {
      auto f = read_rgbd_frame(folder_, next_, *params_.intrinsics, params_.depth_units_per_metre);
      if (!f) return f.error();
      if (Status st = check_size(*f, width_, height_, file); !st) return st.error();
      auto t = depth_target(*f, params_, file);
      if (!t) return t.error();
      out.target = std::move(*t);
    } else {
      ReadMeshParams rp;
      rp.units = params_.units;
      auto m = read_mesh(file, rp);
      if (!m) return m.error();
      auto t = make_target(m->mesh, params_.target);
      if (!t) return Error{file + ": " + t.error().message};
      out.target = std::move(*t);
      out.mm_per_unit = mm_per_unit(m->file_unit);
    }
    ++next_;
    return std::optional<TakeFrame>(std::move(out));
  }
  Expected<bool> skip() override {
    if (next_ >= files_.size()) return false;
    ++next_;
    return true;
  }
  std::string frame_name(int64_t i) const override {
    return i >= 0 && i < frame_count() ? fs::path(files_[static_cast<size_t>(i)]).stem().string() : std::string();
  }

 private:
  TakeKind kind_;
  std::vector<std::string> files_;
  TakeParams params_;
  RgbdFolder folder_;  // depth images: the files paired with their colour
  std::string desc_;
  size_t next_ = 0;
  int width_ = 0, height_ = 0;
};

}  // namespace

const char* take_kind_name(TakeKind kind) {
  switch (kind) {
    case TakeKind::Recording: return "recording";
    case TakeKind::DepthImages: return "depth images";
    case TakeKind::Scans: return "scans";
  }
  return "?";
}

std::vector<std::string> list_take_files(const std::string& spec) {
  std::vector<std::string> out;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& e : fs::directory_iterator(spec, ec)) {
      const std::string p = e.path().string();
      if (e.is_regular_file(ec) && (is_depth_image(p) || is_scan(p))) out.push_back(p);
    }
  } else {
    glob_t g{};
    if (glob(spec.c_str(), 0, nullptr, &g) == 0) {
      for (size_t i = 0; i < g.gl_pathc; ++i) {
        const std::string p = g.gl_pathv[i];
        if (fs::is_regular_file(p, ec) && (is_depth_image(p) || is_scan(p))) out.push_back(p);
      }
    }
    globfree(&g);
  }
  std::sort(out.begin(), out.end(), natural_less);
  return out;
}

Expected<std::unique_ptr<TakeReader>> open_take(const std::string& spec, const TakeParams& params) {
  if (spec.empty()) return Error{"the take names no recording, folder or glob"};
  std::error_code ec;
  if (lower_ext(spec) == ".oni" && !fs::is_directory(spec, ec)) {
    auto take = std::make_unique<RecordingTake>();
    if (Status st = take->open(spec, params); !st) return st.error();
    if (take->frame_count() <= 0) return Error{spec + ": the recording holds no depth frames"};
    return std::unique_ptr<TakeReader>(std::move(take));
  }
  if (!(params.fps > 0)) return Error{spec + ": the frame rate must be positive"};
  if (fs::is_directory(spec, ec)) {
    // A folder with a layout of its own (a take folder, TUM, Redwood, the grabber's) or colour beside its depth.
    auto folder = scan_rgbd_folder(spec);
    const bool rgbd = folder && (folder->layout != RgbdLayout::DepthImages || folder->has_color());
    if (!folder && list_take_files(spec).empty()) return folder.error();
    if (rgbd) {
      if (!folder->intrinsics && !params.intrinsics)
        return Error{spec + ": this " + std::string(rgbd_layout_name(folder->layout)) +
                     " folder does not state its camera intrinsics; give them (fx, fy, cx, cy in pixels)"};
      return std::unique_ptr<TakeReader>(std::make_unique<FilesTake>(std::move(*folder), params, spec));
    }
  }
  std::vector<std::string> files = list_take_files(spec);
  if (files.empty()) {
    const bool is_dir = fs::is_directory(spec, ec);
    return Error{spec + (is_dir ? ": the folder holds no depth images (.png, .tif) or scans (.ply, .obj)"
                                : ": matches no depth images (.png, .tif) or scans (.ply, .obj)")};
  }
  const size_t images = static_cast<size_t>(std::count_if(files.begin(), files.end(), is_depth_image));
  if (images > 0 && images < files.size())
    return Error{spec + ": mixes " + std::to_string(images) + " depth images and " + std::to_string(files.size() - images) +
                 " scans; a take is one or the other"};
  const TakeKind kind = images > 0 ? TakeKind::DepthImages : TakeKind::Scans;
  if (kind == TakeKind::DepthImages && !params.intrinsics)
    return Error{spec + ": depth images need the camera intrinsics (fx, fy, cx, cy in pixels)"};
  return std::unique_ptr<TakeReader>(std::make_unique<FilesTake>(kind, std::move(files), params, spec));
}

}  // namespace meshreel::capture
