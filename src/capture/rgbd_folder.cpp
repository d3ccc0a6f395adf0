// RGB-D folders (rgbd_folder.h): which layout a folder holds, its frames paired with their colour, and the take
// folder writer. Layouts after their own documentation: TUM RGB-D's file formats and associate.py (Sturm et
// al., IROS 2012), Redwood / Open3D's PinholeCameraIntrinsic JSON, PCL's OpenNI grabber (pcl_openni_grabber's
// TIFF + XML output).
#include "meshreel/capture/rgbd_folder.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>
#include <nlohmann/json.hpp>

#include "meshreel/animation_io.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel::capture {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Small text files only: a layout's lists and intrinsics are kilobytes; a larger one is not what it claims.
constexpr size_t kMaxSideFileBytes = size_t(64) << 20;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool is_depth_ext(const std::string& ext) { return ext == ".png" || ext == ".tif" || ext == ".tiff"; }
bool is_color_ext(const std::string& ext) { return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff"; }

std::vector<fs::path> files_in(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.is_regular_file(ec)) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end(), [](const fs::path& a, const fs::path& b) {
    return natural_less(a.filename().string(), b.filename().string());
  });
  return out;
}

bool parse_number(std::string_view s, double& out) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  if (s.empty()) return false;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(out);
}

// The rate a run of timestamps shows: the median step (robust to a dropped frame).
std::optional<double> fps_of(const std::vector<RgbdFrameFiles>& frames) {
  std::vector<double> steps;
  for (size_t i = 1; i < frames.size(); ++i) {
    if (frames[i].timestamp_s && frames[i - 1].timestamp_s) steps.push_back(*frames[i].timestamp_s - *frames[i - 1].timestamp_s);
  }
  if (steps.empty()) return std::nullopt;
  std::nth_element(steps.begin(), steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2), steps.end());
  const double step = steps[steps.size() / 2];
  if (!(step > 1e-4) || step > 60.0) return std::nullopt;
  return 1.0 / step;
}

// A JSON integer field in [lo, hi], read as a double first: a cast of an out-of-range float is undefined.
int json_int(const json& j, const char* key, int lo, int hi, const std::string& path) {
  const double v = j.at(key).get<double>();
  if (!(v >= lo && v <= hi) || v != std::floor(v))
    throw std::range_error(path + ": " + key + " must be a whole number in " + std::to_string(lo) + " .. " + std::to_string(hi));
  return int(v);
}

Status check_intrinsics(const CameraIntrinsics& k, const std::string& path) {
  if (!(k.fx > 0) || !(k.fy > 0) || !std::isfinite(k.cx) || !std::isfinite(k.cy))
    return Error{path + ": the intrinsics need positive fx, fy and finite cx, cy"};
  if (k.width < 0 || k.height < 0 || k.width > 16384 || k.height > 16384)
    return Error{path + ": image size " + std::to_string(k.width) + "x" + std::to_string(k.height) + " is out of range"};
  return Status::Ok();
}

// ---- the layouts ----------------------------------------------------------------------------------------

// Pairs each depth file with the colour file of the same stem in `color_dir`; every depth frame must have one.
Status pair_by_stem(std::vector<RgbdFrameFiles>& frames, const fs::path& color_dir) {
  std::map<std::string, std::string> colors;
  for (const fs::path& p : files_in(color_dir)) {
    if (is_color_ext(lower(p.extension().string()))) colors.emplace(p.stem().string(), p.string());
  }
  for (RgbdFrameFiles& f : frames) {
    auto it = colors.find(fs::path(f.depth).stem().string());
    if (it == colors.end())
      return Error{(color_dir / fs::path(f.depth).stem()).string() + ".png/.jpg: the colour frame of " + f.depth + " is missing"};
    f.color = it->second;
  }
  return Status::Ok();
}

std::vector<RgbdFrameFiles> depth_files(const fs::path& dir) {
  std::vector<RgbdFrameFiles> out;
  for (const fs::path& p : files_in(dir)) {
    if (is_depth_ext(lower(p.extension().string()))) out.push_back({p.string(), "", std::nullopt});
  }
  return out;
}

Expected<RgbdFolder> scan_take_folder(const fs::path& dir) {
  RgbdFolder out;
  out.layout = RgbdLayout::TakeFolder;
  out.dir = dir.string();
  const std::string ipath = (dir / "intrinsics.json").string();
  auto text = read_file_bytes(ipath, kMaxSideFileBytes);
  if (!text) return text.error();
  auto info = parse_take_intrinsics(*text, ipath);
  if (!info) return info.error();
  out.intrinsics = info->intrinsics;
  out.depth_units_per_metre = info->depth_units_per_metre;
  out.fps = info->fps;
  out.frames = depth_files(dir / "depth");
  if (out.frames.empty()) return Error{(dir / "depth").string() + ": the take folder holds no depth frames"};
  std::error_code ec;
  if (fs::is_directory(dir / "color", ec)) {
    if (Status st = pair_by_stem(out.frames, dir / "color"); !st) return st.error();
  }
  return out;
}

Expected<CameraIntrinsics> parse_open3d_intrinsics(const std::string& text, const std::string& path) {
  try {
    const json j = json::parse(text);
    const json& m = j.at("intrinsic_matrix");
    if (!m.is_array() || m.size() != 9) return Error{path + ": intrinsic_matrix must hold 9 numbers"};
    CameraIntrinsics k;
    k.width = json_int(j, "width", 1, 16384, path);
    k.height = json_int(j, "height", 1, 16384, path);
    // Column-major: fx at 0, fy at 4, cx at 6, cy at 7.
    k.fx = m.at(0).get<double>();
    k.fy = m.at(4).get<double>();
    k.cx = m.at(6).get<double>();
    k.cy = m.at(7).get<double>();
    if (Status st = check_intrinsics(k, path); !st) return st.error();
    return k;
  } catch (const json::exception& e) {
    return Error{path + ": not an Open3D camera intrinsic file: " + e.what()};
  } catch (const std::range_error& e) {
    return Error{e.what()};
  }
}

Expected<RgbdFolder> scan_redwood(const fs::path& dir) {
  RgbdFolder out;
  out.layout = RgbdLayout::Redwood;
  out.dir = dir.string();
  std::error_code ec;
  out.frames = depth_files(fs::is_directory(dir / "depth", ec) ? dir / "depth" : dir);
  if (out.frames.empty()) return Error{dir.string() + ": a Redwood folder (color/ beside it) with no depth frames"};
  if (Status st = pair_by_stem(out.frames, dir / "color"); !st) return st.error();
  for (const fs::path& p : files_in(dir)) {
    const std::string name = lower(p.filename().string());
    if (name.rfind("camera", 0) == 0 && p.extension() == ".json") {
      auto text = read_file_bytes(p.string(), kMaxSideFileBytes);
      if (!text) return text.error();
      auto k = parse_open3d_intrinsics(*text, p.string());
      if (!k) return k.error();
      out.intrinsics = *k;
      break;
    }
  }
  out.depth_units_per_metre = 1000.0;
  return out;
}

// A TUM list: "timestamp file" lines, '#' comments.
Expected<std::vector<std::pair<double, std::string>>> read_tum_list(const fs::path& path, const fs::path& dir) {
  auto text = read_file_bytes(path.string(), kMaxSideFileBytes);
  if (!text) return text.error();
  std::vector<std::pair<double, std::string>> out;
  size_t at = 0, line_no = 0;
  while (at < text->size()) {
    size_t end = text->find('\n', at);
    if (end == std::string::npos) end = text->size();
    std::string_view line(text->data() + at, end - at);
    at = end + 1;
    ++line_no;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.remove_suffix(1);
    if (line.empty() || line.front() == '#') continue;
    const size_t sp = line.find_first_of(" \t");
    double t = 0;
    if (sp == std::string_view::npos || !parse_number(line.substr(0, sp), t))
      return Error{path.string() + ": line " + std::to_string(line_no) + " is not 'timestamp file'"};
    std::string_view file = line.substr(sp + 1);
    while (!file.empty() && (file.front() == ' ' || file.front() == '\t')) file.remove_prefix(1);
    const fs::path rel(std::string{file});
    if (rel.empty() || rel.is_absolute() || rel.string().find("..") != std::string::npos)
      return Error{path.string() + ": line " + std::to_string(line_no) + " names '" + std::string(file) +
                   "', not a file inside the folder"};
    out.emplace_back(t, (dir / rel).string());
  }
  return out;
}

Expected<RgbdFolder> scan_tum(const fs::path& dir) {
  RgbdFolder out;
  out.layout = RgbdLayout::Tum;
  out.dir = dir.string();
  out.depth_units_per_metre = 5000.0;
  auto depth = read_tum_list(dir / "depth.txt", dir);
  if (!depth) return depth.error();
  auto rgb = read_tum_list(dir / "rgb.txt", dir);
  if (!rgb) return rgb.error();
  if (depth->empty()) return Error{(dir / "depth.txt").string() + ": lists no depth frames"};
  std::sort(rgb->begin(), rgb->end());
  // associate.py: each depth frame with the nearest colour frame within 20 ms, each colour frame used once.
  constexpr double kMaxDifferenceS = 0.02;
  std::vector<bool> used(rgb->size(), false);
  int64_t dropped = 0;
  for (const auto& [t, file] : *depth) {
    auto it = std::lower_bound(rgb->begin(), rgb->end(), std::make_pair(t, std::string()));
    size_t best = rgb->size();
    double best_d = kMaxDifferenceS;
    for (auto c : {it, it == rgb->begin() ? it : it - 1}) {
      if (c == rgb->end()) continue;
      const size_t i = static_cast<size_t>(c - rgb->begin());
      const double d = std::abs(c->first - t);
      if (!used[i] && d <= best_d) {
        best = i;
        best_d = d;
      }
    }
    if (best == rgb->size()) {
      ++dropped;
      continue;
    }
    used[best] = true;
    out.frames.push_back({file, (*rgb)[best].second, t});
  }
  if (out.frames.empty()) return Error{dir.string() + ": no depth frame of depth.txt has a colour frame within 20 ms"};
  if (dropped) out.note = std::to_string(dropped) + " depth frames with no colour frame within 20 ms left out";
  out.fps = fps_of(out.frames);
  return out;
}

// The PCL grabber's "frame_20121214T142255.814212": seconds since midnight (frames of one take).
std::optional<double> grabber_time(const std::string& stem) {
  const size_t t = stem.find('T');
  if (t == std::string::npos || t + 7 > stem.size()) return std::nullopt;
  double hh = 0, mm = 0, ss = 0;
  if (!parse_number(std::string_view(stem).substr(t + 1, 2), hh) || !parse_number(std::string_view(stem).substr(t + 3, 2), mm) ||
      !parse_number(std::string_view(stem).substr(t + 5), ss)) {
    return std::nullopt;
  }
  return hh * 3600 + mm * 60 + ss;
}

// <depth><focal_length_x>525</focal_length_x>...</depth> from the grabber's XML: the few tags it writes.
std::optional<double> xml_number(const std::string& xml, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const size_t a = xml.find(open);
  if (a == std::string::npos) return std::nullopt;
  const size_t b = xml.find(close, a);
  if (b == std::string::npos) return std::nullopt;
  double v = 0;
  if (!parse_number(std::string_view(xml).substr(a + open.size(), b - a - open.size()), v)) return std::nullopt;
  return v;
}

Status read_grabber_xml(const fs::path& path, RgbdFolder& out) {
  auto text = read_file_bytes(path.string(), kMaxSideFileBytes);
  if (!text) return text.error();
  const size_t a = text->find("<depth>"), b = text->find("</depth>");
  if (a == std::string::npos || b == std::string::npos || b < a) return Error{path.string() + ": no <depth> element"};
  const std::string depth = text->substr(a, b - a);
  auto fx = xml_number(depth, "focal_length_x"), fy = xml_number(depth, "focal_length_y");
  auto cx = xml_number(depth, "principal_point_x"), cy = xml_number(depth, "principal_point_y");
  if (!fx || !fy || !cx || !cy) return Error{path.string() + ": <depth> lacks a focal length or principal point"};
  CameraIntrinsics k;
  k.width = k.height = 0;
  k.fx = *fx;
  k.fy = *fy;
  k.cx = *cx;
  k.cy = *cy;
  if (Status st = check_intrinsics(k, path.string()); !st) return st;
  out.intrinsics = k;
  if (auto z = xml_number(depth, "z_multiplication_factor")) {
    // metres per depth unit
    if (!(*z > 0) || *z > 1) return Error{path.string() + ": z_multiplication_factor must be in (0, 1] metres per unit"};
    out.depth_units_per_metre = 1.0 / *z;
  }
  return Status::Ok();
}

// A flat folder: depth images, each "…depth…" name paired with the same name holding color/colour/rgb.
Expected<RgbdFolder> scan_flat(const fs::path& dir) {
  RgbdFolder out;
  out.dir = dir.string();
  std::vector<fs::path> all = files_in(dir), depth, images;
  std::map<std::string, std::string> by_lower;
  for (const fs::path& p : all) {
    const std::string ext = lower(p.extension().string());
    if (is_color_ext(ext)) by_lower.emplace(lower(p.filename().string()), p.string());
    if (!is_depth_ext(ext)) continue;
    images.push_back(p);
    if (lower(p.filename().string()).find("depth") != std::string::npos) depth.push_back(p);
  }
  const std::vector<fs::path>& chosen = depth.empty() ? images : depth;
  if (chosen.empty()) return Error{dir.string() + ": holds no .png, .tif or .tiff depth images"};
  size_t with_color = 0;
  for (const fs::path& p : chosen) {
    RgbdFrameFiles f{p.string(), "", std::nullopt};
    const std::string name = lower(p.stem().string());
    const size_t at = name.rfind("depth");
    if (!depth.empty() && at != std::string::npos) {
      for (const char* word : {"rgb", "color", "colour"}) {
        for (const char* ext : {".png", ".jpg", ".jpeg", ".tiff", ".tif"}) {
          auto it = by_lower.find(name.substr(0, at) + word + name.substr(at + 5) + ext);
          if (it != by_lower.end() && f.color.empty()) f.color = it->second;
        }
      }
      std::string stem = p.stem().string().substr(0, at);  // "frame_20121214T142255.814212_" of ..._depth
      while (!stem.empty() && (stem.back() == '_' || stem.back() == '-')) stem.pop_back();
      f.timestamp_s = grabber_time(stem);
    }
    with_color += f.color.empty() ? 0 : 1;
    out.frames.push_back(std::move(f));
  }
  // Colour for some frames only is a folder that lost files: say which, rather than track half in colour.
  if (with_color > 0 && with_color < out.frames.size()) {
    for (const RgbdFrameFiles& f : out.frames) {
      if (f.color.empty()) return Error{f.depth + ": has no colour image beside it (" + std::to_string(with_color) +
                                        " of " + std::to_string(out.frames.size()) + " depth images do)"};
    }
  }
  // The PCL grabber writes NAME.xml beside NAME_depth.tiff.
  const std::string first = chosen.front().stem().string();
  const size_t at = lower(first).rfind("_depth");
  const fs::path xml = at != std::string::npos ? dir / (first.substr(0, at) + ".xml") : fs::path();
  std::error_code ec;
  if (!xml.empty() && fs::is_regular_file(xml, ec)) {
    out.layout = RgbdLayout::PclGrabber;
    if (Status st = read_grabber_xml(xml, out); !st) return st.error();
    out.fps = fps_of(out.frames);
  } else {
    out.layout = RgbdLayout::DepthImages;
  }
  return out;
}

}  // namespace

const char* rgbd_layout_name(RgbdLayout layout) {
  switch (layout) {
    case RgbdLayout::TakeFolder: return "take folder";
    case RgbdLayout::Tum: return "TUM RGB-D";
    case RgbdLayout::Redwood: return "Redwood";
    case RgbdLayout::PclGrabber: return "PCL grabber";
    case RgbdLayout::DepthImages: return "depth images";
  }
  return "?";
}

Expected<RgbdFolder> scan_rgbd_folder(const std::string& dir_text) {
  std::error_code ec;
  const fs::path dir(dir_text);
  if (!fs::is_directory(dir, ec)) return Error{dir_text + ": not a folder"};
  if (fs::is_regular_file(dir / "intrinsics.json", ec)) return scan_take_folder(dir);
  if (fs::is_directory(dir / "depth", ec) && !fs::is_directory(dir / "color", ec) && !fs::is_regular_file(dir / "depth.txt", ec))
    return Error{dir_text + ": a take folder without intrinsics.json (a take that did not finish, or not a take)"};
  if (fs::is_regular_file(dir / "depth.txt", ec) && fs::is_regular_file(dir / "rgb.txt", ec)) return scan_tum(dir);
  if (fs::is_directory(dir / "color", ec)) return scan_redwood(dir);
  return scan_flat(dir);
}

Expected<DepthFrame> read_rgbd_frame(const RgbdFolder& folder, size_t i, const CameraIntrinsics& intrinsics,
                                     double depth_units_per_metre) {
  if (i >= folder.frames.size()) return Error{folder.dir + ": no frame " + std::to_string(i)};
  const RgbdFrameFiles& files = folder.frames[i];
  auto f = read_depth_image(files.depth, intrinsics, depth_units_per_metre);
  if (!f) return f.error();
  if (files.timestamp_s) f->timestamp_s = *files.timestamp_s;
  if (files.color.empty()) return f;
  auto c = read_color_image(files.color);
  if (!c) return c.error();
  if (c->width != f->width() || c->height != f->height())
    return Error{files.color + ": colour is " + std::to_string(c->width) + "x" + std::to_string(c->height) + ", its depth image " +
                 files.depth + " is " + std::to_string(f->width()) + "x" + std::to_string(f->height()) +
                 " (colour must be registered to depth: same size and intrinsics)"};
  f->color = std::move(*c);
  return f;
}

Expected<TakeFolderInfo> parse_take_intrinsics(const std::string& text, const std::string& path) {
  try {
    const json j = json::parse(text);
    if (!j.is_object()) return Error{path + ": not a JSON object"};
    TakeFolderInfo info;
    info.intrinsics.width = json_int(j, "width", 1, 16384, path);
    info.intrinsics.height = json_int(j, "height", 1, 16384, path);
    info.intrinsics.fx = j.at("fx").get<double>();
    info.intrinsics.fy = j.at("fy").get<double>();
    info.intrinsics.cx = j.at("cx").get<double>();
    info.intrinsics.cy = j.at("cy").get<double>();
    info.depth_units_per_metre = j.at("depth_units_per_metre").get<double>();
    info.fps = j.at("fps").get<double>();
    if (Status st = check_intrinsics(info.intrinsics, path); !st) return st.error();
    if (info.intrinsics.width <= 0 || info.intrinsics.height <= 0) return Error{path + ": width and height must be positive"};
    if (!(info.depth_units_per_metre > 0) || info.depth_units_per_metre > 1e6)
      return Error{path + ": depth_units_per_metre must be in (0, 1e6]"};
    if (!(info.fps > 0) || info.fps > 10000) return Error{path + ": fps must be in (0, 10000]"};
    return info;
  } catch (const json::exception& e) {
    return Error{path + ": " + e.what()};
  } catch (const std::range_error& e) {
    return Error{e.what()};
  }
}

std::string format_take_intrinsics(const TakeFolderInfo& info) {
  const CameraIntrinsics& k = info.intrinsics;
  const json j = {{"width", k.width}, {"height", k.height}, {"fx", k.fx},   {"fy", k.fy},
                  {"cx", k.cx},       {"cy", k.cy},         {"depth_units_per_metre", info.depth_units_per_metre},
                  {"fps", info.fps}};
  return j.dump(2) + "\n";
}

Expected<TakeFolderWriter> TakeFolderWriter::create(const std::string& dir, const TakeFolderInfo& info) {
  std::error_code ec;
  if (fs::exists(dir, ec) && (!fs::is_directory(dir, ec) || !fs::is_empty(dir, ec)))
    return Error{dir + ": exists and is not an empty folder; a take folder is never written over"};
  if (Status st = check_intrinsics(info.intrinsics, dir); !st) return st.error();
  fs::create_directories(fs::path(dir) / "depth", ec);
  if (ec) return Error{dir + ": cannot make the take folder: " + ec.message()};
  TakeFolderWriter w;
  w.dir_ = dir;
  w.info_ = info;
  return w;
}

Status TakeFolderWriter::add(const DepthFrame& frame) {
  if (frame.width() != info_.intrinsics.width || frame.height() != info_.intrinsics.height)
    return Error{dir_ + ": frame " + std::to_string(frames_) + " is " + std::to_string(frame.width()) + "x" +
                 std::to_string(frame.height()) + ", the take is " + std::to_string(info_.intrinsics.width) + "x" +
                 std::to_string(info_.intrinsics.height)};
  if (!frame.color.empty() && (frame.color.width != frame.width() || frame.color.height != frame.height()))
    return Error{dir_ + ": frame " + std::to_string(frames_) + "'s colour is " + std::to_string(frame.color.width) + "x" +
                 std::to_string(frame.color.height) + ", its depth " + std::to_string(frame.width()) + "x" +
                 std::to_string(frame.height()) + " (colour must be registered to depth)"};
  if (frames_ == 0) color_ = !frame.color.empty();
  if (color_ != !frame.color.empty())
    return Error{dir_ + ": frame " + std::to_string(frames_) + (color_ ? " has no colour" : " has colour") +
                 ", the take's first frame " + (color_ ? "had" : "had none")};
  char name[32];
  std::snprintf(name, sizeof name, "%06lld", static_cast<long long>(frames_));
  if (Status st = write_depth_png((fs::path(dir_) / "depth" / (std::string(name) + ".png")).string(), frame); !st) return st;
  if (color_) {
    std::error_code ec;
    fs::create_directories(fs::path(dir_) / "color", ec);
    if (ec) return Error{dir_ + "/color: cannot make: " + ec.message()};
    if (Status st = write_color_image((fs::path(dir_) / "color" / (std::string(name) + ".png")).string(), frame.color); !st) return st;
  }
  ++frames_;
  return Status::Ok();
}

Status TakeFolderWriter::finish() {
  const std::string text = format_take_intrinsics(info_);
  return write_file_atomically((fs::path(dir_) / "intrinsics.json").string(), [&](std::ostream& os) -> Status {
    os << text;
    return Status::Ok();
  });
}

}  // namespace meshreel::capture
