// Checking a photogrammetry photo set. The rules are the thesis' rules for the photos of the base model
// (its photogrammetry chapter): ISO 100, f/8, 1/100 s, a 50 mm lens, at least 15 photos, 10 degree steps
// around the head, rings at polar angles of 45, 90 and 135 degrees. The poses come from the formats as
// their projects document them:
//  - COLMAP's text model (colmap.github.io, "Output Format"): cameras.txt `CAMERA_ID MODEL WIDTH HEIGHT
//    PARAMS[]` with the parameter order of each camera model (colmap/src/colmap/sensor/models.h);
//    images.txt, two lines per image, `IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME` then `X Y POINT3D_ID`
//    triples, the quaternion and translation mapping world to camera (so the centre is -R^T t);
//    points3D.txt `POINT3D_ID X Y Z R G B ERROR TRACK[]`.
//  - AliceVision's SfMData JSON (Meshroom's cameras.sfm; aliceVision/sfmDataIO/jsonIO): numbers written as
//    strings; intrinsics with pxFocalLength or focalLength (mm) and sensorWidth; views naming a pose and an
//    intrinsic; poses whose transform holds the world-to-camera rotation, written element by element in
//    Eigen's column-major order, and the camera centre.
#include "meshreel/photo_set.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string_view>

#include "io/text_parse.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;
// Far more than any reconstruction's text files; a bound so that a wrong path (a video, a disk image) is
// refused before it is read into memory.
constexpr size_t kMaxModelFileBytes = size_t(2) << 30;

std::string at_line(const std::string& path, int64_t line) {
  return path + ":" + std::to_string(line) + ": ";
}

// Splits `text` into lines, counting from 1; a final line without '\n' counts.
class Lines {
 public:
  explicit Lines(std::string_view text) : text_(text) {}
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    const size_t end = text_.find('\n', pos_);
    const size_t stop = end == std::string_view::npos ? text_.size() : end;
    line = text_.substr(pos_, stop - pos_);
    pos_ = stop + 1;
    ++number_;
    return true;
  }
  int64_t number() const { return number_; }

 private:
  std::string_view text_;
  size_t pos_ = 0;
  int64_t number_ = 0;
};

bool skippable(std::string_view line) {
  const std::string_view t = text::trim(line);
  return t.empty() || t.front() == '#';
}

// The fields of one line, each checked as it is taken, so that errors name the field.
class Fields {
 public:
  Fields(std::string_view line, std::string where) : rest_(line), where_(std::move(where)) {}
  // The next token, or an Error naming `what` when the line has ended.
  Expected<std::string_view> token(const char* what) {
    const std::string_view t = text::next_token(rest_);
    if (t.empty()) return Error{where_ + "missing " + what};
    return t;
  }
  Expected<double> number(const char* what) {
    auto t = token(what);
    if (!t) return t.error();
    double v = 0;
    if (const auto e = text::parse_double(*t, v); e != text::NumberError::None)
      return Error{where_ + what + " '" + std::string(*t) + "' " + text::describe(e)};
    return v;
  }
  Expected<int64_t> integer(const char* what) {
    auto t = token(what);
    if (!t) return t.error();
    int64_t v = 0;
    if (const auto e = text::parse_int64(*t, v); e != text::NumberError::None)
      return Error{where_ + what + " '" + std::string(*t) + "' " +
                   (e == text::NumberError::OutOfRange ? "is out of range" : "is not an integer")};
    return v;
  }
  std::string_view rest() const { return text::trim(rest_); }
  const std::string& where() const { return where_; }

 private:
  std::string_view rest_;
  std::string where_;
};

struct ColmapModel {
  const char* name;
  int params;
  bool single_focal;  // f first; otherwise fx, fy first
};

// Every model COLMAP defines, with its parameter count; all start with the focal length(s).
constexpr ColmapModel kColmapModels[] = {
    {"SIMPLE_PINHOLE", 3, true},
    {"PINHOLE", 4, false},
    {"SIMPLE_RADIAL", 4, true},
    {"RADIAL", 5, true},
    {"OPENCV", 8, false},
    {"OPENCV_FISHEYE", 8, false},
    {"FULL_OPENCV", 12, false},
    {"FOV", 5, false},
    {"SIMPLE_RADIAL_FISHEYE", 4, true},
    {"RADIAL_FISHEYE", 5, true},
    {"THIN_PRISM_FISHEYE", 12, false},
    {"RAD_TAN_THIN_PRISM_FISHEYE", 16, false},
};

struct Intrinsic {
  double focal_px = 0, focal_mm = 0;
  int width = 0, height = 0;
};

// Images wider than this are no photo: a guard against a corrupt size turning into nonsense ratios.
constexpr int64_t kMaxImageSide = 1 << 20;

double focal_35mm(double focal_px, int w, int h) {
  const int side = std::max(w, h);
  return side > 0 && focal_px > 0 ? focal_px * 36.0 / side : 0.0;
}

Expected<std::map<int64_t, Intrinsic>> read_colmap_cameras(const std::string& path) {
  auto bytes = read_file_bytes(path, kMaxModelFileBytes);
  if (!bytes) return bytes.error();
  std::map<int64_t, Intrinsic> cams;
  Lines lines(*bytes);
  std::string_view line;
  while (lines.next(line)) {
    if (skippable(line)) continue;
    Fields f(line, at_line(path, lines.number()));
    auto id = f.integer("CAMERA_ID");
    if (!id) return id.error();
    auto model = f.token("MODEL");
    if (!model) return model.error();
    auto w = f.integer("WIDTH");
    if (!w) return w.error();
    auto h = f.integer("HEIGHT");
    if (!h) return h.error();
    const ColmapModel* m = nullptr;
    for (const ColmapModel& c : kColmapModels)
      if (*model == c.name) m = &c;
    if (!m) return Error{f.where() + "unknown camera model '" + std::string(*model) + "'"};
    if (*w <= 0 || *h <= 0 || *w > kMaxImageSide || *h > kMaxImageSide)
      return Error{f.where() + "image size " + std::to_string(*w) + " x " + std::to_string(*h) +
                   " is not valid"};
    std::vector<double> params;
    for (int i = 0; i < m->params; ++i) {
      auto p = f.number("camera parameter");
      if (!p) {
        return Error{f.where() + m->name + " has " + std::to_string(m->params) + " parameters, found " +
                     std::to_string(i) + (f.rest().empty() ? "" : " (then '" + std::string(f.rest()) + "')")};
      }
      params.push_back(*p);
    }
    if (!f.rest().empty())
      return Error{f.where() + m->name + " has " + std::to_string(m->params) + " parameters; more follow: '" +
                   std::string(f.rest()) + "'"};
    Intrinsic in;
    in.width = int(*w);
    in.height = int(*h);
    in.focal_px = m->single_focal ? params[0] : 0.5 * (params[0] + params[1]);
    if (!(in.focal_px > 0))
      return Error{f.where() + "focal length " + std::to_string(in.focal_px) + " is not positive"};
    if (!cams.emplace(*id, in).second)
      return Error{f.where() + "CAMERA_ID " + std::to_string(*id) + " is defined twice"};
  }
  return cams;
}

// The camera centre and rotation of a world-to-camera pose (COLMAP's quaternion and translation).
Expected<PhotoCamera> pose_from_colmap(const double q[4], const Eigen::Vector3d& t,
                                       const std::string& where) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(n > 1e-9)) return Error{where + "the quaternion QW QX QY QZ has zero length"};
  const Eigen::Quaterniond quat(q[0] / n, q[1] / n, q[2] / n, q[3] / n);
  PhotoCamera c;
  c.R_camera_model = quat.toRotationMatrix();
  c.center = -c.R_camera_model.transpose() * t;
  return c;
}

Expected<PhotoSet> read_colmap_images(const std::string& path, const std::map<int64_t, Intrinsic>& cams) {
  auto bytes = read_file_bytes(path, kMaxModelFileBytes);
  if (!bytes) return bytes.error();
  PhotoSet set;
  std::set<int64_t> ids;
  Lines lines(*bytes);
  std::string_view line;
  while (lines.next(line)) {
    if (skippable(line)) continue;
    Fields f(line, at_line(path, lines.number()));
    auto id = f.integer("IMAGE_ID");
    if (!id) return id.error();
    double v[7];
    static const char* const kNames[7] = {"QW", "QX", "QY", "QZ", "TX", "TY", "TZ"};
    for (int i = 0; i < 7; ++i) {
      auto x = f.number(kNames[i]);
      if (!x) return x.error();
      v[i] = *x;
    }
    auto cam_id = f.integer("CAMERA_ID");
    if (!cam_id) return cam_id.error();
    const std::string name(f.rest());  // the rest: COLMAP's own reader stops at a space, some writers don't
    if (name.empty()) return Error{f.where() + "missing NAME"};
    if (!ids.insert(*id).second)
      return Error{f.where() + "IMAGE_ID " + std::to_string(*id) + " appears twice"};
    const auto it = cams.find(*cam_id);
    if (it == cams.end())
      return Error{f.where() + "CAMERA_ID " + std::to_string(*cam_id) + " is not in cameras.txt"};
    auto cam = pose_from_colmap(v, Eigen::Vector3d(v[4], v[5], v[6]), f.where());
    if (!cam) return cam.error();
    cam->name = name;
    cam->intrinsic_id = *cam_id;
    cam->focal_px = it->second.focal_px;
    cam->width_px = it->second.width;
    cam->height_px = it->second.height;
    cam->focal_35mm = focal_35mm(cam->focal_px, cam->width_px, cam->height_px);
    // The second line: X Y POINT3D_ID triples (possibly none). The file may end without it.
    if (lines.next(line)) {
      Fields p(line, at_line(path, lines.number()));
      int64_t matched = 0;
      while (!p.rest().empty()) {
        for (const char* what : {"point X", "point Y"}) {
          auto x = p.number(what);
          if (!x) return x.error();
        }
        auto pid = p.integer("POINT3D_ID");
        if (!pid) return pid.error();
        if (*pid >= 0) ++matched;
      }
      cam->observations = matched;
    }
    set.cameras.push_back(std::move(*cam));
  }
  return set;
}

Status read_colmap_points(const std::string& path, PhotoSet& set) {
  auto bytes = read_file_bytes(path, kMaxModelFileBytes);
  if (!bytes) return bytes.error();
  std::vector<Eigen::Vector3d> pts;
  Lines lines(*bytes);
  std::string_view line;
  while (lines.next(line)) {
    if (skippable(line)) continue;
    Fields f(line, at_line(path, lines.number()));
    auto id = f.integer("POINT3D_ID");
    if (!id) return id.error();
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) {
      auto x = f.number(i == 0 ? "X" : i == 1 ? "Y" : "Z");
      if (!x) return x.error();
      p[i] = *x;
    }
    for (const char* what : {"R", "G", "B", "ERROR"}) {
      auto x = f.number(what);
      if (!x) return x.error();
    }
    pts.push_back(p);
  }
  set.points.resize(Eigen::Index(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) set.points.row(Eigen::Index(i)) = pts[i].transpose();
  return Status::Ok();
}

void sort_by_name(PhotoSet& set) {
  std::stable_sort(set.cameras.begin(), set.cameras.end(),
                   [](const PhotoCamera& a, const PhotoCamera& b) { return a.name < b.name; });
}

// ---- Meshroom ----

// A JSON error naming the file and the element.
Error json_error(const std::string& path, const std::string& element, const std::string& problem) {
  return Error{path + ": " + element + ": " + problem};
}

// AliceVision writes every number as a string; other writers (and hand edits) use numbers.
bool json_double(const json& v, double& out) {
  if (v.is_number()) {
    out = v.get<double>();
    return std::isfinite(out);
  }
  if (!v.is_string()) return false;
  const std::string& s = v.get_ref<const std::string&>();
  return text::parse_double(text::trim(s), out) == text::NumberError::None;
}

bool json_int(const json& v, int64_t& out) {
  if (v.is_number_integer()) {
    out = v.get<int64_t>();
    return true;
  }
  if (v.is_number_unsigned()) {
    const uint64_t u = v.get<uint64_t>();
    if (u > uint64_t(INT64_MAX)) return false;
    out = int64_t(u);
    return true;
  }
  if (!v.is_string()) return false;
  return text::parse_int64(text::trim(v.get_ref<const std::string&>()), out) == text::NumberError::None;
}

std::string show(const json& v) {
  std::string s = v.dump(-1, ' ', false, json::error_handler_t::replace);
  if (s.size() > 40) s = s.substr(0, 37) + "...";
  return s;
}

// Reads element `key` of object `obj` as a number; `where` names obj ("views[3]").
Expected<double> member_double(const std::string& path, const json& obj, const std::string& where,
                               const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end()) return json_error(path, where, std::string("missing \"") + key + "\"");
  double v = 0;
  if (!json_double(*it, v))
    return json_error(path, where + "." + key, "expected a number, found " + show(*it));
  return v;
}

Expected<int64_t> member_int(const std::string& path, const json& obj, const std::string& where,
                             const char* key) {
  const auto it = obj.find(key);
  if (it == obj.end()) return json_error(path, where, std::string("missing \"") + key + "\"");
  int64_t v = 0;
  if (!json_int(*it, v))
    return json_error(path, where + "." + key, "expected an integer, found " + show(*it));
  return v;
}

// A fixed-length array of numbers (rotation, center, X).
Status member_numbers(const std::string& path, const json& obj, const std::string& where, const char* key,
                      double* out, size_t n) {
  const auto it = obj.find(key);
  if (it == obj.end()) return json_error(path, where, std::string("missing \"") + key + "\"");
  if (!it->is_array() || it->size() != n)
    return json_error(path, where + "." + key,
                      "expected " + std::to_string(n) + " numbers, found " + show(*it));
  for (size_t i = 0; i < n; ++i) {
    if (!json_double((*it)[i], out[i]))
      return json_error(path, where + "." + key + "[" + std::to_string(i) + "]",
                        "expected a number, found " + show((*it)[i]));
  }
  return Status::Ok();
}

// A value from the photo's EXIF as OpenImageIO names it; 0 when absent or not a number ("1/100" allowed).
double metadata_number(const json& meta, std::initializer_list<const char*> keys) {
  for (const char* k : keys) {
    const auto it = meta.find(k);
    if (it == meta.end() || !it->is_string()) continue;
    const std::string_view s = text::trim(it->get_ref<const std::string&>());
    double v = 0;
    if (text::parse_double(s, v) == text::NumberError::None && v > 0) return v;
    const size_t slash = s.find('/');
    double a = 0, b = 0;
    if (slash != std::string_view::npos &&
        text::parse_double(s.substr(0, slash), a) == text::NumberError::None &&
        text::parse_double(s.substr(slash + 1), b) == text::NumberError::None && a > 0 && b > 0)
      return a / b;
  }
  return 0.0;
}

Expected<std::map<int64_t, Intrinsic>> read_meshroom_intrinsics(const std::string& path, const json& root) {
  std::map<int64_t, Intrinsic> out;
  const auto it = root.find("intrinsics");
  if (it == root.end()) return out;
  if (!it->is_array()) return json_error(path, "intrinsics", "expected an array");
  for (size_t i = 0; i < it->size(); ++i) {
    const json& o = (*it)[i];
    const std::string where = "intrinsics[" + std::to_string(i) + "]";
    if (!o.is_object()) return json_error(path, where, "expected an object");
    auto id = member_int(path, o, where, "intrinsicId");
    if (!id) return id.error();
    auto w = member_int(path, o, where, "width");
    if (!w) return w.error();
    auto h = member_int(path, o, where, "height");
    if (!h) return h.error();
    if (*w <= 0 || *h <= 0 || *w > kMaxImageSide || *h > kMaxImageSide)
      return json_error(path, where,
                        "image size " + std::to_string(*w) + " x " + std::to_string(*h) + " is not valid");
    Intrinsic in;
    in.width = int(*w);
    in.height = int(*h);
    // AliceVision relates millimetres and pixels through the sensor's long side and the image's long side.
    const double long_side = double(std::max(in.width, in.height));
    double sensor_mm = 0;
    if (o.contains("sensorWidth") && !json_double(o["sensorWidth"], sensor_mm))
      return json_error(path, where + ".sensorWidth", "expected a number, found " + show(o["sensorWidth"]));
    if (const auto px = o.find("pxFocalLength"); px != o.end()) {
      double f[2] = {0, 0};
      if (px->is_array()) {  // [fx, fy] in newer AliceVision
        if (px->size() != 2 || !json_double((*px)[0], f[0]) || !json_double((*px)[1], f[1]))
          return json_error(path, where + ".pxFocalLength", "expected a number or two, found " + show(*px));
        in.focal_px = 0.5 * (f[0] + f[1]);
      } else if (!json_double(*px, in.focal_px)) {
        return json_error(path, where + ".pxFocalLength", "expected a number, found " + show(*px));
      }
      if (sensor_mm > 0) in.focal_mm = in.focal_px * sensor_mm / long_side;
    } else if (o.contains("focalLength")) {
      auto fmm = member_double(path, o, where, "focalLength");
      if (!fmm) return fmm.error();
      if (!(sensor_mm > 0))
        return json_error(path, where, "has focalLength in mm but no sensorWidth to turn it into pixels");
      in.focal_mm = *fmm;
      in.focal_px = *fmm * long_side / sensor_mm;
    } else {
      return json_error(path, where, "missing \"pxFocalLength\" (or \"focalLength\" and \"sensorWidth\")");
    }
    if (!(in.focal_px > 0)) return json_error(path, where, "focal length is not positive");
    if (!out.emplace(*id, in).second)
      return json_error(path, where, "intrinsicId " + std::to_string(*id) + " appears twice");
  }
  return out;
}

struct MeshroomPose {
  Eigen::Matrix3d R_camera_model;
  Eigen::Vector3d center;
};

Expected<std::map<int64_t, MeshroomPose>> read_meshroom_poses(const std::string& path, const json& root) {
  std::map<int64_t, MeshroomPose> out;
  const auto it = root.find("poses");
  if (it == root.end()) return out;
  if (!it->is_array()) return json_error(path, "poses", "expected an array");
  for (size_t i = 0; i < it->size(); ++i) {
    const json& o = (*it)[i];
    const std::string where = "poses[" + std::to_string(i) + "]";
    if (!o.is_object()) return json_error(path, where, "expected an object");
    auto id = member_int(path, o, where, "poseId");
    if (!id) return id.error();
    const auto pose = o.find("pose");
    if (pose == o.end() || !pose->is_object()) return json_error(path, where, "missing the \"pose\" object");
    const auto tr = pose->find("transform");
    if (tr == pose->end() || !tr->is_object())
      return json_error(path, where + ".pose", "missing the \"transform\" object");
    const std::string twhere = where + ".pose.transform";
    double r[9], c[3];
    if (Status st = member_numbers(path, *tr, twhere, "rotation", r, 9); !st) return st.error();
    if (Status st = member_numbers(path, *tr, twhere, "center", c, 3); !st) return st.error();
    MeshroomPose p;
    // Element k is R(k % 3, k / 3) of the world-to-camera rotation (Eigen's column-major order); read row
    // by row the nine numbers are its transpose, the camera-to-world rotation.
    for (int k = 0; k < 9; ++k) p.R_camera_model(k % 3, k / 3) = r[k];
    const double err = (p.R_camera_model * p.R_camera_model.transpose() - Eigen::Matrix3d::Identity()).norm();
    if (!(err < 1e-3) || !(p.R_camera_model.determinant() > 0))
      return json_error(path, twhere + ".rotation",
                        "is not a rotation (|R R^T - I| = " + std::to_string(err) + ")");
    // Re-orthonormalise: the strings carry six digits, enough to show but not to keep R exactly orthogonal.
    Eigen::JacobiSVD<Eigen::Matrix3d> svd(p.R_camera_model, Eigen::ComputeFullU | Eigen::ComputeFullV);
    p.R_camera_model = svd.matrixU() * svd.matrixV().transpose();
    p.center = Eigen::Vector3d(c[0], c[1], c[2]);
    if (!out.emplace(*id, p).second)
      return json_error(path, where, "poseId " + std::to_string(*id) + " appears twice");
  }
  return out;
}

}  // namespace

const char* photo_set_format_name(PhotoSetFormat f) {
  switch (f) {
    case PhotoSetFormat::ColmapText:
      return "COLMAP text model";
    case PhotoSetFormat::MeshroomSfm:
      return "Meshroom cameras.sfm";
  }
  return "unknown";
}

const char* verdict_name(Verdict v) {
  switch (v) {
    case Verdict::Pass:
      return "pass";
    case Verdict::Warn:
      return "warn";
    case Verdict::Fail:
      return "fail";
    case Verdict::Skip:
      return "skip";
  }
  return "skip";
}

Expected<PhotoSet> read_colmap_text_model(const std::string& dir) {
  const fs::path d(dir);
  auto cams = read_colmap_cameras((d / "cameras.txt").string());
  if (!cams) return cams.error();
  auto set = read_colmap_images((d / "images.txt").string(), *cams);
  if (!set) return set.error();
  set->format = PhotoSetFormat::ColmapText;
  set->path = dir;
  set->intrinsics = int64_t(cams->size());
  const std::string points = (d / "points3D.txt").string();
  std::error_code ec;
  if (fs::exists(points, ec)) {
    if (Status st = read_colmap_points(points, *set); !st) return st.error();
  } else {
    set->notes.push_back(points + " is absent: no sparse points");
  }
  sort_by_name(*set);
  return set;
}

Expected<PhotoSet> read_meshroom_sfm(const std::string& path) {
  auto bytes = read_file_bytes(path, kMaxModelFileBytes);
  if (!bytes) return bytes.error();
  json root;
  try {
    root = json::parse(*bytes);
  } catch (const json::parse_error& e) {
    // e.what() carries nlohmann's own position text; the byte is what a user can find in an editor.
    return Error{path + ": byte " + std::to_string(e.byte) + ": not valid JSON (" + e.what() + ")"};
  } catch (const json::exception& e) {
    // A number too large for a double (1E9000) is out_of_range, not a parse_error (found by fuzzing).
    return Error{path + ": not readable JSON (" + e.what() + ")"};
  }
  if (!root.is_object()) return Error{path + ": not an SfMData JSON object"};
  if (!root.contains("views")) return Error{path + ": no \"views\": not a Meshroom/AliceVision SfMData file"};
  try {
    auto intrinsics = read_meshroom_intrinsics(path, root);
    if (!intrinsics) return intrinsics.error();
    auto poses = read_meshroom_poses(path, root);
    if (!poses) return poses.error();
    PhotoSet set;
    set.format = PhotoSetFormat::MeshroomSfm;
    set.path = path;
    set.intrinsics = int64_t(intrinsics->size());
    const json& views = root["views"];
    if (!views.is_array()) return json_error(path, "views", "expected an array");
    for (size_t i = 0; i < views.size(); ++i) {
      const json& v = views[i];
      const std::string where = "views[" + std::to_string(i) + "]";
      if (!v.is_object()) return json_error(path, where, "expected an object");
      const auto p = v.find("path");
      if (p == v.end() || !p->is_string()) return json_error(path, where, "missing \"path\" (a string)");
      int64_t pose_id = -1;
      if (v.contains("poseId")) {
        auto id = member_int(path, v, where, "poseId");
        if (!id) return id.error();
        pose_id = *id;
      }
      const auto pose = poses->find(pose_id);
      if (pose == poses->end()) {
        ++set.unposed_photos;  // SfM could not place this photo
        continue;
      }
      auto intr_id = member_int(path, v, where, "intrinsicId");
      if (!intr_id) return intr_id.error();
      const auto intr = intrinsics->find(*intr_id);
      if (intr == intrinsics->end())
        return json_error(path, where + ".intrinsicId",
                          std::to_string(*intr_id) + " is not in \"intrinsics\"");
      PhotoCamera c;
      c.name = fs::path(p->get<std::string>()).filename().string();
      c.R_camera_model = pose->second.R_camera_model;
      c.center = pose->second.center;
      c.intrinsic_id = *intr_id;
      c.focal_px = intr->second.focal_px;
      c.focal_mm = intr->second.focal_mm;
      c.width_px = intr->second.width;
      c.height_px = intr->second.height;
      c.focal_35mm = focal_35mm(c.focal_px, c.width_px, c.height_px);
      if (const auto m = v.find("metadata"); m != v.end() && m->is_object()) {
        c.iso =
            metadata_number(*m, {"Exif:PhotographicSensitivity", "Exif:ISOSpeedRatings", "ISOSpeedRatings"});
        c.f_number = metadata_number(*m, {"FNumber", "Exif:FNumber"});
        c.exposure_s = metadata_number(*m, {"ExposureTime", "Exif:ExposureTime"});
      }
      set.cameras.push_back(std::move(c));
    }
    if (const auto s = root.find("structure"); s != root.end()) {
      if (!s->is_array()) return json_error(path, "structure", "expected an array");
      set.points.resize(Eigen::Index(s->size()), 3);
      for (size_t i = 0; i < s->size(); ++i) {
        const std::string where = "structure[" + std::to_string(i) + "]";
        if (!(*s)[i].is_object()) return json_error(path, where, "expected an object");
        double x[3];
        if (Status st = member_numbers(path, (*s)[i], where, "X", x, 3); !st) return st.error();
        set.points.row(Eigen::Index(i)) << x[0], x[1], x[2];
      }
    }
    if (set.points.rows() == 0) set.notes.push_back(path + " holds no structure: no sparse points");
    sort_by_name(set);
    return set;
  } catch (const json::exception& e) {
    // The checks above should leave nothing to throw; this keeps a surprise an Error, not a crash.
    return Error{path + ": unexpected JSON content (" + e.what() + ")"};
  }
}

Expected<PhotoSet> read_photo_set(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  if (!fs::exists(p, ec)) return Error{path + ": no such file or folder"};
  if (!fs::is_directory(p, ec)) {
    const std::string name = p.filename().string();
    if (name == "cameras.txt" || name == "images.txt" || name == "points3D.txt")
      return read_colmap_text_model(p.parent_path().empty() ? "." : p.parent_path().string());
    return read_meshroom_sfm(path);
  }
  for (const fs::path& d : {p, p / "sparse" / "0", p / "sparse", p / "0"}) {
    if (fs::is_regular_file(d / "cameras.txt", ec) && fs::is_regular_file(d / "images.txt", ec))
      return read_colmap_text_model(d.string());
  }
  if (fs::is_regular_file(p / "cameras.sfm", ec)) return read_meshroom_sfm((p / "cameras.sfm").string());
  // A Meshroom project folder: the StructureFromMotion node's output, the newest when it ran several times.
  for (const fs::path& sfm : {p / "MeshroomCache" / "StructureFromMotion", p / "StructureFromMotion"}) {
    if (!fs::is_directory(sfm, ec)) continue;
    fs::path best;
    fs::file_time_type best_time{};
    for (const auto& e : fs::directory_iterator(sfm, ec)) {
      const fs::path f = e.path() / "cameras.sfm";
      if (!fs::is_regular_file(f, ec)) continue;
      const auto t = fs::last_write_time(f, ec);
      if (best.empty() || t > best_time) {
        best = f;
        best_time = t;
      }
    }
    if (!best.empty()) return read_meshroom_sfm(best.string());
  }
  for (const fs::path& d : {p, p / "sparse" / "0", p / "sparse", p / "0"}) {
    if (fs::is_regular_file(d / "cameras.bin", ec))
      return Error{d.string() +
                   ": a binary COLMAP model; convert it to text with `colmap model_converter --input_path " +
                   d.string() + " --output_path " + d.string() + " --output_type TXT`"};
  }
  return Error{path + ": no COLMAP text model (cameras.txt and images.txt) and no Meshroom cameras.sfm here"};
}

// ---- judging ----

namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  double hi = v[m];
  if (v.size() % 2 == 1) return hi;
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + m));
}

double wrap360(double a) {
  a = std::fmod(a, 360.0);
  return a < 0 ? a + 360.0 : a;
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string deg(double v) { return fmt("%.0f°", v); }

// The region of the head a direction points to, from its polar angle and its azimuth (from the front,
// towards the subject's left).
std::string region_name(double polar_deg, double azimuth_deg) {
  if (polar_deg < 30.0) return "top of the head";
  if (polar_deg > 150.0) return "under the chin";
  static const char* const kSectors[8] = {"front", "front left", "left",  "back left",
                                          "back",  "back right", "right", "front right"};
  const int s = int(std::floor(wrap360(azimuth_deg + 22.5) / 45.0)) % 8;
  const char* band = polar_deg < 67.5 ? "upper " : polar_deg > 112.5 ? "lower " : "";
  return std::string(band) + kSectors[s];
}

std::string ring_place(double polar_deg) {
  if (polar_deg < 75.0) return "above the head, looking down";
  if (polar_deg > 105.0) return "below the head, looking up";
  return "level with the head";
}

// Whether `p` projects into the camera's image (principal point at the centre), or, without a focal
// length, lies within 30° of the viewing axis.
bool in_frame(const PhotoCamera& c, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = c.R_camera_model * (p - c.center);
  if (!(q.z() > 0)) return false;
  if (c.focal_px > 0 && c.width_px > 0 && c.height_px > 0) {
    return std::abs(c.focal_px * q.x() / q.z()) <= 0.5 * c.width_px &&
           std::abs(c.focal_px * q.y() / q.z()) <= 0.5 * c.height_px;
  }
  return q.z() >= std::cos(30.0 / kDeg) * q.norm();
}

Verdict worse(Verdict a, Verdict b) {
  auto rank = [](Verdict v) {
    return v == Verdict::Fail ? 3 : v == Verdict::Warn ? 2 : v == Verdict::Pass ? 1 : 0;
  };
  return rank(a) >= rank(b) ? a : b;
}

// Smallest eigenvector and the two smallest eigenvalues of a symmetric 3x3.
struct Eig3 {
  Eigen::Vector3d v0;
  double l0, l1;
};
Eig3 smallest_eigen(const Eigen::Matrix3d& M) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(M);
  return {es.eigenvectors().col(0), es.eigenvalues()(0), es.eigenvalues()(1)};
}

void estimate_center(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  const size_t n = set.cameras.size();
  // The point nearest every viewing line: sum (I - f f^T)(x - c) = 0.
  if (n >= 2) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b = Eigen::Vector3d::Zero();
    for (const PhotoCamera& c : set.cameras) {
      const Eigen::Vector3d f = c.forward();
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - f * f.transpose();
      A += P;
      b += P * c.center;
    }
    // Rays that span too few directions (all nearly parallel) leave the point free along them.
    if (smallest_eigen(A).l0 / double(n) > 0.05) {
      r.center_from_rays = A.ldlt().solve(b);
      r.have_rays_center = r.center_from_rays.allFinite();
    }
  }
  if (set.points.rows() >= 10) {
    for (int k = 0; k < 3; ++k) {
      std::vector<double> col(size_t(set.points.rows()));
      for (Eigen::Index i = 0; i < set.points.rows(); ++i) col[size_t(i)] = set.points(i, k);
      r.center_from_points[k] = median(std::move(col));
    }
    r.have_points_center = true;
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const PhotoCamera& c : set.cameras) centroid += c.center;
  if (n > 0) centroid /= double(n);
  const bool want_points = prm.center_from == SubjectCenter::SparsePoints;
  if (prm.center_from != SubjectCenter::SparsePoints && r.have_rays_center) {
    r.center = r.center_from_rays;
    r.center_method = "viewing rays";
  } else if (prm.center_from != SubjectCenter::ViewingRays && r.have_points_center) {
    r.center = r.center_from_points;
    r.center_method = "sparse points";
  } else if (want_points && r.have_rays_center) {
    r.center = r.center_from_rays;
    r.center_method = "viewing rays (no sparse points)";
  } else {
    r.center = centroid;
    r.center_method = "camera centroid";
  }
}

void estimate_up(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  const size_t n = set.cameras.size();
  if (prm.up_axis.norm() > 0) {
    r.up = prm.up_axis.normalized();
    r.up_method = "given";
  } else {
    Eigen::Vector3d mean_up = Eigen::Vector3d::Zero();
    for (const PhotoCamera& c : set.cameras) mean_up += c.up();
    Eigen::Vector3d u = mean_up.norm() > 1e-6 * double(std::max<size_t>(n, 1)) ? mean_up.normalized()
                                                                               : Eigen::Vector3d::UnitY();
    r.up_method = "mean image up";
    // The horizontal axis of each photo is its right axis, or its up axis when it was held on its side;
    // which one is decided against the current estimate, so a few iterations settle portrait photos.
    for (int iter = 0; iter < 4 && n >= 2; ++iter) {
      Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
      for (const PhotoCamera& c : set.cameras) {
        const Eigen::Vector3d h = std::abs(c.right().dot(u)) <= std::abs(c.up().dot(u)) ? c.right() : c.up();
        M += h * h.transpose();
      }
      const Eig3 e = smallest_eigen(M);
      if (e.l1 / double(n) < 0.05) break;  // the horizontal axes do not span a plane
      Eigen::Vector3d v = e.v0.normalized();
      if (v.dot(mean_up.norm() > 0 ? mean_up : u) < 0) v = -v;
      u = v;
      r.up_method = "camera horizons";
    }
    r.up = u;
  }
  r.portrait_photos = 0;
  for (const PhotoCamera& c : set.cameras)
    if (std::abs(c.right().dot(r.up)) > std::abs(c.up().dot(r.up))) ++r.portrait_photos;
}

// Any unit vector perpendicular to `u`.
Eigen::Vector3d perpendicular(const Eigen::Vector3d& u) {
  const Eigen::Vector3d a = std::abs(u.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return (a - a.dot(u) * u).normalized();
}

void estimate_front(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  auto horizontal = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(r.up) * r.up); };
  Eigen::Vector3d f = Eigen::Vector3d::Zero();
  if (prm.front_axis.norm() > 0) {
    f = horizontal(prm.front_axis);
    r.front_from = "given";
  } else if (!set.cameras.empty()) {
    f = horizontal(set.cameras.front().center - r.center);
    r.front_from = "the first photo, " + set.cameras.front().name;
  }
  if (f.norm() < 1e-9) {
    f = perpendicular(r.up);
    if (r.front_from.empty() || r.front_from == "given")
      r.front_from += " (along the up axis: an arbitrary front)";
  }
  r.front = f.normalized();
}

void find_rings(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  const int n = int(set.cameras.size());
  std::vector<int> assigned(size_t(n), -1);
  const auto& expected = prm.ring_polar_angles_deg;
  std::vector<std::vector<int>> members(expected.size());
  for (int i = 0; i < n; ++i) {
    int best = -1;
    double best_d = prm.ring_tolerance_deg;
    for (size_t k = 0; k < expected.size(); ++k) {
      const double d = std::abs(r.polar_deg[size_t(i)] - expected[k]);
      if (d <= best_d) {
        best = int(k);
        best_d = d;
      }
    }
    if (best >= 0) members[size_t(best)].push_back(i);
  }
  std::vector<PhotoRing> rings;
  for (size_t k = 0; k < expected.size(); ++k) {
    if (int(members[k].size()) < prm.min_ring_photos) {
      r.missing_rings_deg.push_back(expected[k]);
      continue;
    }
    PhotoRing ring;
    ring.expected_polar_deg = expected[k];
    ring.cameras = members[k];
    for (int i : members[k]) assigned[size_t(i)] = int(k);
    rings.push_back(ring);
  }
  // The rest: rings the rules do not name (a fourth height) where enough cameras share a polar angle.
  std::vector<int> rest;
  for (int i = 0; i < n; ++i)
    if (assigned[size_t(i)] < 0) rest.push_back(i);
  std::sort(rest.begin(), rest.end(),
            [&](int a, int b) { return r.polar_deg[size_t(a)] < r.polar_deg[size_t(b)]; });
  for (size_t s = 0; s < rest.size();) {
    size_t e = s + 1;
    while (e < rest.size() &&
           r.polar_deg[size_t(rest[e])] - r.polar_deg[size_t(rest[e - 1])] <= 0.5 * prm.ring_tolerance_deg)
      ++e;
    std::vector<int> group(rest.begin() + long(s), rest.begin() + long(e));
    if (int(group.size()) >= prm.min_ring_photos) {
      PhotoRing ring;
      ring.cameras = group;
      rings.push_back(ring);
    } else {
      r.cameras_outside_rings.insert(r.cameras_outside_rings.end(), group.begin(), group.end());
    }
    s = e;
  }
  std::sort(r.cameras_outside_rings.begin(), r.cameras_outside_rings.end());
  for (PhotoRing& ring : rings) {
    std::sort(ring.cameras.begin(), ring.cameras.end(),
              [&](int a, int b) { return r.azimuth_deg[size_t(a)] < r.azimuth_deg[size_t(b)]; });
    double sum = 0;
    std::vector<double> gaps;
    for (size_t j = 0; j < ring.cameras.size(); ++j) {
      sum += r.polar_deg[size_t(ring.cameras[j])];
      const double a = r.azimuth_deg[size_t(ring.cameras[j])];
      const double b = j + 1 < ring.cameras.size() ? r.azimuth_deg[size_t(ring.cameras[j + 1])]
                                                   : r.azimuth_deg[size_t(ring.cameras[0])] + 360.0;
      gaps.push_back(b - a);
      if (b - a > ring.largest_gap_deg || j == 0) {
        ring.largest_gap_deg = b - a;
        ring.gap_from_azimuth_deg = a;
      }
    }
    ring.polar_deg = sum / double(ring.cameras.size());
    ring.median_step_deg = median(gaps);
  }
  std::sort(rings.begin(), rings.end(),
            [](const PhotoRing& a, const PhotoRing& b) { return a.polar_deg < b.polar_deg; });
  r.rings = std::move(rings);
}

void check_count(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  PhotoCheck c{"photos", Verdict::Pass, ""};
  const int n = r.photos;
  c.message = std::to_string(n) + " posed photos (the rule: at least " + std::to_string(prm.min_photos) + ")";
  if (n < prm.min_photos) {
    c.verdict = Verdict::Fail;
    c.message = "only " + c.message;
  }
  if (set.unposed_photos > 0) {
    c.verdict = worse(c.verdict, Verdict::Warn);
    c.message +=
        "; " + std::to_string(set.unposed_photos) + " more could not be placed by the reconstruction";
  }
  r.checks.push_back(c);
}

void check_rings(PhotoCheckResult& r) {
  PhotoCheck c{"rings", Verdict::Pass, ""};
  std::string found;
  for (const PhotoRing& ring : r.rings) {
    if (!found.empty()) found += ", ";
    found += deg(ring.polar_deg) + " (" + std::to_string(ring.cameras.size()) + " photos" +
             (ring.expected_polar_deg < 0 ? ", not one of the rule's" : "") + ")";
  }
  c.message = r.rings.empty() ? std::string("no ring of cameras found")
                              : std::to_string(r.rings.size()) + " ring" + (r.rings.size() == 1 ? "" : "s") +
                                    ": " + found;
  if (!r.missing_rings_deg.empty()) {
    c.verdict = Verdict::Fail;
    std::string miss;
    for (double m : r.missing_rings_deg) {
      if (!miss.empty()) miss += "; ";
      miss += deg(m) + " (" + ring_place(m) + ")";
    }
    c.message +=
        "; missing the rule's ring" + std::string(r.missing_rings_deg.size() == 1 ? "" : "s") + " at " + miss;
  }
  if (!r.cameras_outside_rings.empty()) {
    c.message += "; " + std::to_string(r.cameras_outside_rings.size()) + " photos in no ring";
    // A few stray shots are harmless; a quarter of the set means the rings were not kept.
    if (4 * r.cameras_outside_rings.size() > size_t(r.photos)) c.verdict = worse(c.verdict, Verdict::Warn);
  }
  r.checks.push_back(c);
}

void check_gaps(const PhotoCheckParams& prm, PhotoCheckResult& r) {
  PhotoCheck c{"gaps", Verdict::Pass, ""};
  if (r.rings.empty()) {
    c.verdict = Verdict::Skip;
    c.message = "no ring to check";
    r.checks.push_back(c);
    return;
  }
  std::string ok, bad;
  for (const PhotoRing& ring : r.rings) {
    const double g = ring.largest_gap_deg;
    const std::string name = "ring " + deg(ring.polar_deg);
    if (g > prm.warn_gap_deg + 1e-6) {
      const bool fail = g > prm.max_gap_deg + 1e-6;
      c.verdict = worse(c.verdict, fail ? Verdict::Fail : Verdict::Warn);
      const double mid = wrap360(ring.gap_from_azimuth_deg + 0.5 * g);
      if (!bad.empty()) bad += "; ";
      bad += name + ": a " + deg(g) + " gap from azimuth " + deg(wrap360(ring.gap_from_azimuth_deg)) +
             " to " + deg(wrap360(ring.gap_from_azimuth_deg + g)) + " (" + region_name(ring.polar_deg, mid) +
             "), about " + std::to_string(std::max(1, int(std::lround(g / prm.azimuth_step_deg)) - 1)) +
             " photos missing";
    } else {
      if (!ok.empty()) ok += ", ";
      ok += name + " " + deg(g);
    }
  }
  if (bad.empty()) {
    c.message = "largest gaps " + ok + " (the rule: " + deg(prm.azimuth_step_deg) + " steps; over " +
                deg(prm.max_gap_deg) + " fails)";
  } else {
    c.message = bad + (ok.empty() ? "" : "; fine: " + ok);
  }
  r.checks.push_back(c);
}

void check_focal(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  PhotoCheck c{"focal", Verdict::Pass, ""};
  std::vector<double> px, e35, mm;
  for (const PhotoCamera& cam : set.cameras) {
    px.push_back(cam.focal_px);
    e35.push_back(cam.focal_35mm);
    double f_mm = cam.focal_mm;
    if (!(f_mm > 0) && prm.sensor_width_mm > 0 && std::max(cam.width_px, cam.height_px) > 0)
      f_mm = cam.focal_px * prm.sensor_width_mm / std::max(cam.width_px, cam.height_px);
    mm.push_back(f_mm);
  }
  if (px.empty()) {
    r.checks.push_back({"focal", Verdict::Skip, "no photos"});
    r.checks.push_back({"lens", Verdict::Skip, "no photos"});
    return;
  }
  r.focal_min_px = *std::min_element(px.begin(), px.end());
  r.focal_max_px = *std::max_element(px.begin(), px.end());
  r.focal_median_px = median(px);
  r.focal_min_35mm = *std::min_element(e35.begin(), e35.end());
  r.focal_max_35mm = *std::max_element(e35.begin(), e35.end());
  // The 35 mm equivalent does not change when some photos were scaled down; pixels would.
  const bool have35 = r.focal_min_35mm > 0;
  const double lo = have35 ? r.focal_min_35mm : r.focal_min_px,
               hi = have35 ? r.focal_max_35mm : r.focal_max_px;
  const double mid = have35 ? median(e35) : r.focal_median_px;
  r.focal_relative_spread = mid > 0 ? (hi - lo) / mid : 0.0;
  const double spread = r.focal_relative_spread;
  c.message = fmt("%.0f", r.focal_min_px) +
              (r.focal_max_px > r.focal_min_px ? fmt("-%.0f", r.focal_max_px) : "") +
              " px, 35 mm equivalent " + fmt("%.0f", r.focal_min_35mm) +
              (r.focal_max_35mm - r.focal_min_35mm >= 0.5 ? fmt("-%.0f", r.focal_max_35mm) : "") +
              " mm; spread " + fmt("%.1f%%", 100.0 * spread);
  if (spread > prm.focal_max_spread) {
    c.verdict = Verdict::Fail;
    c.message += ": the focal length changed during the shoot (a zoom moved?); the rule is one fixed lens";
  } else if (spread > prm.focal_warn_spread) {
    c.verdict = Verdict::Warn;
    c.message += ": more than autofocus explains; was the zoom touched?";
  }
  r.checks.push_back(c);

  PhotoCheck l{"lens", Verdict::Pass, ""};
  const bool known = std::all_of(mm.begin(), mm.end(), [](double v) { return v > 0; });
  if (!known) {
    l.verdict = Verdict::Skip;
    l.message =
        "sensor size unknown (COLMAP keeps focal lengths in pixels): cannot tell the lens; give the sensor "
        "width to check it against the rule's " +
        fmt("%.0f", prm.lens_focal_mm) + " mm";
  } else {
    r.focal_min_mm = *std::min_element(mm.begin(), mm.end());
    r.focal_max_mm = *std::max_element(mm.begin(), mm.end());
    const double m = median(mm);
    l.message = fmt("%.1f", m) + " mm lens (the rule: " + fmt("%.0f", prm.lens_focal_mm) + " mm)";
    if (std::abs(m - prm.lens_focal_mm) > prm.lens_tolerance * prm.lens_focal_mm) l.verdict = Verdict::Warn;
  }
  r.checks.push_back(l);
}

void check_exposure(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  PhotoCheck c{"exposure", Verdict::Pass, ""};
  std::vector<double> iso, fn, ex;
  for (const PhotoCamera& cam : set.cameras) {
    if (cam.iso > 0) iso.push_back(cam.iso);
    if (cam.f_number > 0) fn.push_back(cam.f_number);
    if (cam.exposure_s > 0) ex.push_back(cam.exposure_s);
  }
  if (iso.empty() && fn.empty() && ex.empty()) {
    c.verdict = Verdict::Skip;
    c.message = "no EXIF exposure in the reconstruction (the rule: ISO " + fmt("%.0f", prm.iso) + ", f/" +
                fmt("%g", prm.f_number) + ", 1/" + fmt("%.0f", 1.0 / prm.exposure_s) + " s)";
    r.checks.push_back(c);
    return;
  }
  std::vector<std::string> varies, differs;
  auto judge = [&](const std::vector<double>& v, double rule, double rel, const char* what,
                   const std::string& show_lo, const std::string& show_hi) {
    if (v.empty()) return;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    if (*hi - *lo > rel * *hi)
      varies.push_back(std::string(what) + " " + show_lo + " to " + show_hi);
    else if (std::abs(median(v) - rule) > rel * rule)
      differs.push_back(std::string(what) + " " + show_lo);
  };
  auto exposure_text = [](double s) { return s < 1.0 ? "1/" + fmt("%.0f", 1.0 / s) + " s" : fmt("%g s", s); };
  if (!iso.empty()) {
    const auto [lo, hi] = std::minmax_element(iso.begin(), iso.end());
    judge(iso, prm.iso, 0.01, "ISO", fmt("%.0f", *lo), fmt("%.0f", *hi));
  }
  if (!fn.empty()) {
    const auto [lo, hi] = std::minmax_element(fn.begin(), fn.end());
    judge(fn, prm.f_number, 0.03, "aperture", fmt("f/%g", *lo), fmt("f/%g", *hi));
  }
  if (!ex.empty()) {
    const auto [lo, hi] = std::minmax_element(ex.begin(), ex.end());
    judge(ex, prm.exposure_s, 0.05, "shutter", exposure_text(*lo), exposure_text(*hi));
  }
  const std::string rule = "the rule: ISO " + fmt("%.0f", prm.iso) + ", f/" + fmt("%g", prm.f_number) + ", " +
                           exposure_text(prm.exposure_s) + ", the same for every photo";
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
    return s;
  };
  if (!varies.empty()) {
    c.verdict = Verdict::Warn;
    c.message = "exposure varies between photos (" + join(varies) + "): the texture will show seams; " + rule;
  } else if (!differs.empty()) {
    c.verdict = Verdict::Warn;
    c.message = join(differs) + " (" + rule + ")";
  } else {
    c.message = "as the rule asks: ISO " + fmt("%.0f", prm.iso) + ", f/" + fmt("%g", prm.f_number) + ", " +
                exposure_text(prm.exposure_s);
  }
  const size_t known = std::max({iso.size(), fn.size(), ex.size()});
  if (known < set.cameras.size())
    c.message +=
        " (" + std::to_string(known) + " of " + std::to_string(set.cameras.size()) + " photos have EXIF)";
  r.checks.push_back(c);
}

void check_aim(const PhotoSet& set, PhotoCheckResult& r) {
  PhotoCheck c{"aim", Verdict::Pass, ""};
  for (size_t i = 0; i < set.cameras.size(); ++i)
    if (!in_frame(set.cameras[i], r.center)) r.cameras_not_aimed.push_back(int(i));
  const size_t k = r.cameras_not_aimed.size();
  if (k == 0) {
    c.message = "every photo has the subject's centre in its frame";
  } else {
    std::string names;
    for (size_t j = 0; j < std::min<size_t>(k, 5); ++j)
      names += (j ? ", " : "") + set.cameras[size_t(r.cameras_not_aimed[j])].name;
    if (k > 5) names += ", ...";
    c.verdict = 2 * k > set.cameras.size() ? Verdict::Fail : Verdict::Warn;
    c.message = std::to_string(k) + " of " + std::to_string(set.cameras.size()) +
                " photos do not have the subject's centre in their frame (" + names + ")";
    if (c.verdict == Verdict::Fail) c.message += ": the poses or the centre estimate are wrong";
  }
  r.checks.push_back(c);
}

void check_coverage(const PhotoSet& set, const PhotoCheckParams& prm, PhotoCheckResult& r) {
  PhotoCheck c{"coverage", Verdict::Pass, ""};
  const int N = std::max(prm.coverage_directions, 1);
  r.coverage_directions = N;
  const Eigen::Vector3d left = r.up.cross(r.front);
  const double cos_good = std::cos(prm.good_view_angle_deg / kDeg);
  const double golden = kPi * (3.0 - std::sqrt(5.0));
  std::map<std::string, CoverageRegion> regions;
  int seen = 0;
  for (int i = 0; i < N; ++i) {
    // A Fibonacci sphere: equal-area bands in height, the golden angle around, so no direction is favoured.
    const double z = 1.0 - (2.0 * i + 1.0) / N;
    const double s = std::sqrt(std::max(0.0, 1.0 - z * z));
    const double phi = golden * i;
    const Eigen::Vector3d d =
        (s * std::cos(phi) * r.front + s * std::sin(phi) * left + z * r.up).normalized();
    const Eigen::Vector3d p = r.center + r.subject_radius * d;
    int views = 0;
    for (const PhotoCamera& cam : set.cameras) {
      const Eigen::Vector3d to_cam = cam.center - p;
      const double dist = to_cam.norm();
      if (!(dist > 0) || d.dot(to_cam) < cos_good * dist || !in_frame(cam, p)) continue;
      if (++views >= prm.min_views_per_direction) break;
    }
    if (views >= prm.min_views_per_direction) {
      ++seen;
      continue;
    }
    r.unseen_directions.push_back(d);
    const double polar = std::acos(std::clamp(z, -1.0, 1.0)) * kDeg;
    const double azim = wrap360(std::atan2(d.dot(left), d.dot(r.front)) * kDeg);
    CoverageRegion& reg = regions[region_name(polar, azim)];
    reg.directions += 1;
    reg.direction += d;
  }
  r.coverage_fraction = double(seen) / N;
  for (auto& [name, reg] : regions) {
    reg.name = name;
    reg.fraction = double(reg.directions) / N;
    if (reg.direction.norm() > 0) reg.direction.normalize();
    r.unseen_regions.push_back(reg);
  }
  std::stable_sort(
      r.unseen_regions.begin(), r.unseen_regions.end(),
      [](const CoverageRegion& a, const CoverageRegion& b) { return a.directions > b.directions; });
  c.message = fmt("%.1f%%", 100.0 * r.coverage_fraction) +
              " of the directions around the head seen at under " + deg(prm.good_view_angle_deg);
  if (!r.unseen_regions.empty()) {
    c.message += "; unseen: ";
    for (size_t j = 0; j < std::min<size_t>(r.unseen_regions.size(), 4); ++j)
      c.message +=
          (j ? ", " : "") + r.unseen_regions[j].name + fmt(" (%.1f%%)", 100.0 * r.unseen_regions[j].fraction);
    if (r.unseen_regions.size() > 4) c.message += ", ...";
  }
  if (r.coverage_fraction < prm.coverage_fail_fraction)
    c.verdict = Verdict::Fail;
  else if (r.coverage_fraction < prm.coverage_warn_fraction)
    c.verdict = Verdict::Warn;
  r.checks.push_back(c);
}

}  // namespace

PhotoCheckResult check_photo_set(const PhotoSet& set, const PhotoCheckParams& params) {
  PhotoCheckResult r;
  r.photos = int(set.cameras.size());
  check_count(set, params, r);
  if (set.cameras.empty()) {
    for (const char* name : {"rings", "gaps", "focal", "lens", "exposure", "aim", "coverage"})
      r.checks.push_back({name, Verdict::Skip, "no posed photos"});
    r.verdict = Verdict::Fail;
    return r;
  }
  estimate_center(set, params, r);
  estimate_up(set, params, r);
  estimate_front(set, params, r);
  const Eigen::Vector3d left = r.up.cross(r.front);
  std::vector<double> dist;
  for (const PhotoCamera& c : set.cameras) {
    const Eigen::Vector3d v = c.center - r.center;
    dist.push_back(v.norm());
    const double vn = v.norm();
    r.polar_deg.push_back(vn > 0 ? std::acos(std::clamp(v.dot(r.up) / vn, -1.0, 1.0)) * kDeg : 90.0);
    r.azimuth_deg.push_back(wrap360(std::atan2(v.dot(left), v.dot(r.front)) * kDeg));
  }
  r.median_camera_distance = median(dist);
  if (params.subject_radius > 0) {
    r.subject_radius = params.subject_radius;
  } else if (set.points.rows() >= 10) {
    std::vector<double> pd(size_t(set.points.rows()));
    for (Eigen::Index i = 0; i < set.points.rows(); ++i)
      pd[size_t(i)] = (set.points.row(i).transpose() - r.center).norm();
    // Background points (a wall, the floor) can push the median out; a head is never half the camera
    // distance across.
    r.subject_radius = std::min(median(std::move(pd)), 0.5 * r.median_camera_distance);
  } else {
    r.subject_radius = 0.1 * r.median_camera_distance;
  }
  find_rings(set, params, r);
  check_rings(r);
  check_gaps(params, r);
  check_focal(set, params, r);
  check_exposure(set, params, r);
  check_aim(set, r);
  check_coverage(set, params, r);
  r.verdict = Verdict::Skip;
  for (const PhotoCheck& c : r.checks) r.verdict = worse(r.verdict, c.verdict);
  return r;
}

}  // namespace meshreel
