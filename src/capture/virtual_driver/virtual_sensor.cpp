// The virtual sensor's frames: the mesh (or the pose interpolated between key poses) rendered by
// render_depth, whose noise follows Nguyen, Izadi, Lovell, 3DIMPVT 2012; or depth images read in natural order.
#include "virtual_sensor.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "meshreel/capture/depth_source.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/units.h"

namespace meshreel::capture {

namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t\r");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t\r") - a + 1);
}

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    item = trim(item);
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

std::string resolve(const std::string& p, const std::string& spec_path) {
  if (p.empty() || fs::path(p).is_absolute() || spec_path.empty()) return p;
  return (fs::path(spec_path).parent_path() / p).lexically_normal().string();
}

}  // namespace

Expected<VirtualSensorSpec> parse_virtual_sensor_spec(const std::string& text, const std::string& spec_path) {
  VirtualSensorSpec s;
  s.spec_path = spec_path;
  std::stringstream in(text);
  std::string line;
  int lineno = 0;
  bool has_cx = false, has_cy = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (const size_t h = line.find('#'); h != std::string::npos) line.resize(h);
    line = trim(line);
    if (line.empty()) continue;
    const size_t eq = line.find('=');
    const std::string where = spec_path + ":" + std::to_string(lineno) + ": ";
    if (eq == std::string::npos) return Error{where + "expected key = value, got '" + line + "'"};
    const std::string key = trim(line.substr(0, eq)), val = trim(line.substr(eq + 1));
    auto num = [&](double& out) -> Status {
      try {
        size_t used = 0;
        out = std::stod(val, &used);
        if (used != val.size()) throw std::invalid_argument(val);
      } catch (const std::exception&) {
        return Error{where + key + ": '" + val + "' is not a number"};
      }
      return Status::Ok();
    };
    auto integer = [&](int& out) -> Status {
      double d = 0;
      if (Status st = num(d); !st) return st;
      if (d != std::floor(d) || d < 0 || d > 1e9) return Error{where + key + ": '" + val + "' is not a count"};
      out = static_cast<int>(d);
      return Status::Ok();
    };
    Status st;
    double d = 0;
    if (key == "mesh") s.mesh = resolve(val, spec_path);
    else if (key == "mesh_unit") s.mesh_unit = val;
    else if (key == "blendshapes") s.blendshapes = resolve(val, spec_path);
    else if (key == "images") s.images = resolve(val, spec_path);
    else if (key == "keyframes") for (const auto& k : split_list(val)) s.keyframes.push_back(resolve(k, spec_path));
    else if (key == "shapes") {
      for (const auto& k : split_list(val)) {
        try {
          s.shapes.push_back(std::stoi(k));
        } catch (const std::exception&) {
          return Error{where + "shapes: '" + k + "' is not an index"};
        }
      }
    } else if (key == "hold_frames") st = integer(s.hold_frames);
    else if (key == "frames_per_key") st = integer(s.frames_per_key);
    else if (key == "frames") st = integer(s.frames);
    else if (key == "width") st = integer(s.intrinsics.width);
    else if (key == "height") st = integer(s.intrinsics.height);
    else if (key == "distance_mm") st = num(s.distance_mm);
    else if (key == "yaw_deg") st = num(s.yaw_deg);
    else if (key == "pitch_deg") st = num(s.pitch_deg);
    else if (key == "background_mm") st = num(s.background_mm);
    else if (key == "depth_scale") st = num(s.depth_scale);
    else if (key == "fx") st = num(s.intrinsics.fx);
    else if (key == "fy") st = num(s.intrinsics.fy);
    else if (key == "cx") { st = num(s.intrinsics.cx); has_cx = true; }
    else if (key == "cy") { st = num(s.intrinsics.cy); has_cy = true; }
    else if (key == "fps") st = num(s.fps);
    else if (key == "seed") {
      // A whole number a double holds exactly: casting -50 or 3e39 to uint64_t is undefined (fuzzing found it).
      st = num(d);
      if (st && (d < 0 || d != std::floor(d) || d > 9007199254740992.0))
        return Error{where + "seed: '" + val + "' is not a whole number from 0 to 2^53"};
      s.seed = static_cast<uint64_t>(d);
    }
    else if (key == "color") {
      if (val == "auto") s.color = VirtualSensorSpec::Color::Auto;
      else if (val == "true" || val == "1" || val == "on") s.color = VirtualSensorSpec::Color::On;
      else if (val == "false" || val == "0" || val == "off") s.color = VirtualSensorSpec::Color::Off;
      else return Error{where + "color: expected auto, on or off, got '" + val + "'"};
    }
    else if (key == "color_offset_mm") {
      auto c = parse_color_offset(val);
      if (!c) return Error{where + "color_offset_mm: " + c.error().message};
      s.color_offset_mm = *c;
    }
    else if (key == "noise") {
      if (val == "true" || val == "1" || val == "on") s.noise = true;
      else if (val == "false" || val == "0" || val == "off") s.noise = false;
      else return Error{where + "noise: expected true or false, got '" + val + "'"};
    } else return Error{where + "unknown key '" + key + "'"};
    if (!st) return st.error();
  }
  const std::string where = spec_path + ": ";
  if (s.mesh.empty() == s.images.empty()) return Error{where + "needs exactly one of 'mesh = FILE' or 'images = DIR'"};
  if (s.intrinsics.width < 8 || s.intrinsics.height < 8 || s.intrinsics.width > 4096 || s.intrinsics.height > 4096)
    return Error{where + "width and height must be 8..4096"};
  if (!(s.intrinsics.fx > 0 && s.intrinsics.fy > 0)) return Error{where + "fx and fy must be positive"};
  if (!(s.fps > 0 && s.fps <= 1000)) return Error{where + "fps must be in (0, 1000]"};
  if (!(s.depth_scale > 0)) return Error{where + "depth_scale must be positive"};
  if (!has_cx) s.intrinsics.cx = (s.intrinsics.width - 1) / 2.0;
  if (!has_cy) s.intrinsics.cy = (s.intrinsics.height - 1) / 2.0;
  if (s.frames_per_key < 1) s.frames_per_key = 1;
  return s;
}

Expected<VirtualSensorSpec> read_virtual_sensor_spec(const std::string& path) {
  std::ifstream f(path);
  if (!f) return Error{path + ": cannot read the virtual sensor spec"};
  std::stringstream ss;
  ss << f.rdbuf();
  return parse_virtual_sensor_spec(ss.str(), fs::absolute(path).string());
}

std::string format_virtual_sensor_spec(const VirtualSensorSpec& s) {
  std::ostringstream o;
  o.precision(10);
  o << "# MeshReel virtual sensor\n";
  if (!s.mesh.empty()) o << "mesh = " << s.mesh << "\n";
  if (!s.mesh_unit.empty()) o << "mesh_unit = " << s.mesh_unit << "\n";
  if (!s.images.empty()) o << "images = " << s.images << "\ndepth_scale = " << s.depth_scale << "\n";
  if (!s.keyframes.empty()) {
    o << "keyframes = ";
    for (size_t i = 0; i < s.keyframes.size(); ++i) o << (i ? ", " : "") << s.keyframes[i];
    o << "\n";
  }
  if (!s.blendshapes.empty()) {
    o << "blendshapes = " << s.blendshapes << "\nshapes = ";
    for (size_t i = 0; i < s.shapes.size(); ++i) o << (i ? ", " : "") << s.shapes[i];
    o << "\n";
  }
  o << "hold_frames = " << s.hold_frames << "\nframes_per_key = " << s.frames_per_key << "\nframes = " << s.frames
    << "\ndistance_mm = " << s.distance_mm << "\nyaw_deg = " << s.yaw_deg << "\npitch_deg = " << s.pitch_deg
    << "\nbackground_mm = " << s.background_mm << "\nwidth = " << s.intrinsics.width
    << "\nheight = " << s.intrinsics.height << "\nfx = " << s.intrinsics.fx << "\nfy = " << s.intrinsics.fy
    << "\ncx = " << s.intrinsics.cx << "\ncy = " << s.intrinsics.cy << "\nfps = " << s.fps
    << "\nnoise = " << (s.noise ? "true" : "false") << "\nseed = " << s.seed << "\ncolor = "
    << (s.color == VirtualSensorSpec::Color::Auto ? "auto" : s.color == VirtualSensorSpec::Color::On ? "on" : "off") << "\n";
  if (!s.color_offset_mm.isZero())
    o << "color_offset_mm = " << s.color_offset_mm.x() << "," << s.color_offset_mm.y() << "," << s.color_offset_mm.z() << "\n";
  return o.str();
}

Expected<VirtualSensor> VirtualSensor::load(const VirtualSensorSpec& spec) {
  VirtualSensor vs;
  vs.spec_ = spec;
  if (!spec.images.empty()) {
    auto files = list_depth_images(spec.images);
    if (!files) return files.error();
    auto first = read_depth_image(files->front(), spec.intrinsics, spec.depth_scale);
    if (!first) return first.error();
    if (first->width() != spec.intrinsics.width || first->height() != spec.intrinsics.height)
      return Error{files->front() + ": is " + std::to_string(first->width()) + "x" + std::to_string(first->height()) +
                   " but the virtual sensor spec says " + std::to_string(spec.intrinsics.width) + "x" +
                   std::to_string(spec.intrinsics.height)};
    vs.image_files_ = std::move(files.value());
    vs.loop_ = spec.frames > 0 ? spec.frames : static_cast<int>(vs.image_files_.size());
    return vs;
  }
  ReadMeshParams rp;
  if (!spec.mesh_unit.empty()) {
    rp.units = parse_unit(spec.mesh_unit);
    if (!rp.units) return Error{spec.spec_path + ": mesh_unit must be mm, cm or m"};
  }
  auto m = read_mesh(spec.mesh, rp);
  if (!m) return m.error();
  if (m->mesh.F.rows() == 0) return Error{spec.mesh + ": has no faces; the virtual sensor renders surfaces"};
  vs.mesh_ = std::move(m->mesh);
  vs.subject_vertices_ = vs.mesh_.V.rows();
  if (spec.color != VirtualSensorSpec::Color::Off) {
    auto albedo = load_albedo(vs.mesh_);
    if (!albedo && spec.color == VirtualSensorSpec::Color::On) return Error{spec.spec_path + ": color = on: " + albedo.error().message};
    const bool has_albedo = albedo && (!albedo->texture.empty() || vs.mesh_.has_colors());
    if (spec.color == VirtualSensorSpec::Color::On && !has_albedo)
      return Error{spec.spec_path + ": color = on, but " + spec.mesh + " has no texture and no vertex colours to render"};
    if (has_albedo) {
      vs.color_ = true;
      vs.albedo_ = std::move(albedo.value());
      vs.subject_ = vs.mesh_;
    }
  }
  const double scale = mm_per_unit(m->file_unit);
  const Eigen::Index nv = vs.mesh_.V.rows();
  for (const std::string& k : spec.keyframes) {
    ReadMeshParams kp;
    kp.units = m->file_unit;
    auto km = read_mesh(k, kp);
    if (!km) return km.error();
    if (km->mesh.V.rows() != nv)
      return Error{k + ": has " + std::to_string(km->mesh.V.rows()) + " vertices, the mesh " + spec.mesh + " has " +
                   std::to_string(nv) + " (keyframes need the same topology)"};
    vs.keys_.push_back(std::move(km->mesh.V));
  }
  if (!spec.blendshapes.empty()) {
    std::ifstream f(spec.blendshapes, std::ios::binary | std::ios::ate);
    if (!f) return Error{spec.blendshapes + ": cannot read"};
    const int64_t bytes = f.tellg();
    const int64_t per_shape = static_cast<int64_t>(nv) * 12;
    if (bytes <= 0 || bytes % per_shape != 0)
      return Error{spec.blendshapes + ": " + std::to_string(bytes) + " bytes is not a whole number of shapes of " +
                   std::to_string(nv) + " vertices x 3 float32"};
    const int64_t n_shapes = bytes / per_shape;
    for (int s : spec.shapes) {
      if (s < 0 || s >= n_shapes)
        return Error{spec.blendshapes + ": shape " + std::to_string(s) + " out of range (file holds " +
                     std::to_string(n_shapes) + ")"};
      std::vector<float> buf(static_cast<size_t>(nv) * 3);
      f.seekg(s * per_shape);
      f.read(reinterpret_cast<char*>(buf.data()), per_shape);
      if (!f) return Error{spec.blendshapes + ": short read in shape " + std::to_string(s)};
      MatrixX3f K = Eigen::Map<MatrixX3f>(buf.data(), nv, 3) * static_cast<float>(scale);
      vs.keys_.push_back(std::move(K));
    }
  }
  // Camera on the mesh's +z side looking at its bounding-box centre: model y up becomes camera y down.
  const AlignedBox3 box = bounding_box(vs.mesh_.V);
  const Eigen::Vector3d c = box.center().cast<double>();
  const double deg = M_PI / 180.0;
  Eigen::Matrix3d R_head = (Eigen::AngleAxisd(spec.yaw_deg * deg, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(spec.pitch_deg * deg, Eigen::Vector3d::UnitX()))
                               .toRotationMatrix();
  Eigen::Matrix3d flip = Eigen::Vector3d(1, -1, -1).asDiagonal();
  vs.T_camera_model_.linear() = flip * R_head;
  vs.T_camera_model_.translation() = -(flip * R_head * c) + Eigen::Vector3d(0, 0, spec.distance_mm);
  if (spec.background_mm > 0) {
    // A wall behind the subject, facing the camera, wide enough to fill the view.
    const Eigen::Index v0 = vs.mesh_.V.rows(), f0 = vs.mesh_.F.rows();
    const double z = spec.distance_mm + spec.background_mm, half = 2.0 * z;
    const Eigen::Isometry3d T_model_camera = vs.T_camera_model_.inverse();
    vs.mesh_.V.conservativeResize(v0 + 4, 3);
    const double corners[4][2] = {{-half, -half}, {half, -half}, {half, half}, {-half, half}};
    for (int k = 0; k < 4; ++k)
      vs.mesh_.V.row(v0 + k) = (T_model_camera * Eigen::Vector3d(corners[k][0], corners[k][1], z)).cast<float>().transpose();
    vs.mesh_.F.conservativeResize(f0 + 2, 3);
    vs.mesh_.F.row(f0) << int32_t(v0), int32_t(v0 + 1), int32_t(v0 + 2);
    vs.mesh_.F.row(f0 + 1) << int32_t(v0), int32_t(v0 + 2), int32_t(v0 + 3);
    for (MatrixX3f& K : vs.keys_) {
      K.conservativeResize(v0 + 4, 3);
      K.bottomRows(4) = vs.mesh_.V.bottomRows(4);
    }
  }
  const int keyed = vs.keys_.empty() ? 0 : spec.hold_frames + 2 * spec.frames_per_key * static_cast<int>(vs.keys_.size());
  vs.loop_ = spec.frames > 0 ? spec.frames : keyed;
  return vs;
}

MatrixX3f VirtualSensor::pose(int64_t i) const {
  if (keys_.empty()) return mesh_.V;
  const int64_t loop = spec_.hold_frames + 2 * spec_.frames_per_key * static_cast<int64_t>(keys_.size());
  int64_t t = i % loop - spec_.hold_frames;
  if (t < 0) return mesh_.V;
  const int64_t seg = t / spec_.frames_per_key;  // 0: neutral -> key 0, 1: key 0 -> neutral, ...
  const double a = static_cast<double>(t % spec_.frames_per_key + 1) / spec_.frames_per_key;
  const MatrixX3f& K = keys_[static_cast<size_t>(seg / 2)];
  const double w = (seg % 2 == 0) ? a : 1.0 - a;
  return ((1.0 - w) * mesh_.V.cast<double>() + w * K.cast<double>()).cast<float>();
}

VirtualDepthCameraParams VirtualSensor::camera(int64_t i) const {
  VirtualDepthCameraParams p;
  p.intrinsics = spec_.intrinsics;
  p.noise = spec_.noise;
  p.seed = spec_.seed + static_cast<uint64_t>(i);
  p.depth_units_per_metre = 1000;
  return p;
}

Expected<DepthFrame> VirtualSensor::frame(int64_t i, bool with_color) const {
  if (!image_files_.empty()) {
    const std::string& path = image_files_[static_cast<size_t>(i % static_cast<int64_t>(image_files_.size()))];
    auto f = read_depth_image(path, spec_.intrinsics, spec_.depth_scale);
    if (!f) return f.error();
    if (f->width() != spec_.intrinsics.width || f->height() != spec_.intrinsics.height)
      return Error{path + ": size differs from the first image"};
    if (spec_.depth_scale != 1000) {
      const double k = 1000.0 / spec_.depth_scale;
      for (uint16_t& d : f->depth) d = static_cast<uint16_t>(std::min(65535.0, std::round(d * k)));
      f->depth_units_per_metre = 1000;
    }
    f->timestamp_s = static_cast<double>(i) / spec_.fps;
    return f;
  }
  const MatrixX3f V = pose(i);
  VirtualDepthResult r = render_depth(V, mesh_.F, T_camera_model_, camera(i));
  r.frame.timestamp_s = static_cast<double>(i) / spec_.fps;
  if (color_ && with_color) {
    // The same pinhole, at the depth camera (registered to the depth image) or beside it (colour_offset_mm).
    // The wall behind is left out of the colour render; it shows as the colour camera's background.
    VirtualColorCameraParams cp;
    cp.intrinsics = spec_.intrinsics;
    cp.seed = spec_.seed + static_cast<uint64_t>(i);
    if (!spec_.noise) cp.noise_sigma = 0;
    const Eigen::Isometry3d T_color_model = color_pose_from_offset(spec_.color_offset_mm) * T_camera_model_;
    r.frame.color = render_color(subject_, albedo_, V.topRows(subject_vertices_), T_color_model, cp).image;
  }
  return std::move(r.frame);
}

std::vector<float> VirtualSensor::true_depth_mm(int64_t i) const {
  if (!image_files_.empty()) {
    auto f = frame(i);
    std::vector<float> out;
    if (f) for (uint16_t d : f->depth) out.push_back(static_cast<float>(d));
    return out;
  }
  VirtualDepthCameraParams p = camera(i);
  p.noise = false;
  return render_depth(pose(i), mesh_.F, T_camera_model_, p).true_depth_mm;
}

VirtualSensorTruth VirtualSensor::true_vertices(int64_t i) const {
  VirtualSensorTruth out;
  if (!image_files_.empty()) return out;
  const MatrixX3f V = pose(i);
  VirtualDepthCameraParams p = camera(i);
  p.noise = false;  // visibility comes from the exact z-buffer, the same with or without noise
  std::vector<uint8_t> visible = render_depth(V, mesh_.F, T_camera_model_, p).vertex_visible;
  visible.resize(static_cast<size_t>(subject_vertices_));
  out.visible = std::move(visible);
  out.V_camera_mm.resize(subject_vertices_, 3);
  for (Eigen::Index v = 0; v < subject_vertices_; ++v)
    out.V_camera_mm.row(v) = (T_camera_model_ * V.row(v).cast<double>().transpose()).cast<float>().transpose();
  return out;
}

}  // namespace meshreel::capture
