// Animation loaders and writers: OBJ frame folders and globs, Blender PC2 point caches, and the dispatch to
// the glTF animation sampler (io/gltf_animation.cpp).
#include "meshreel/animation_io.h"

#include <fnmatch.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "animation/gltf_animation.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/obj.h"
#include "meshreel/registration_io.h"

namespace meshreel {

namespace fs = std::filesystem;

namespace {

std::string lower_ext(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool has_glob_chars(const std::string& s) { return s.find_first_of("*?[") != std::string::npos; }

Unit pick_unit(const AnimationLoadParams& params, const MatrixX3f& first, bool& guessed) {
  guessed = !params.units.has_value();
  if (params.units) return *params.units;
  return guess_unit(bounding_box(first).largest_extent()).unit;
}

void to_mm(std::vector<MatrixX3f>& frames, Mesh& topology, Unit unit) {
  const double s = mm_per_unit(unit);
  if (s == 1.0) return;
  for (MatrixX3f& f : frames) f = (f.cast<double>() * s).cast<float>();
  scale_mesh(topology, s);
}

Expected<LoadedAnimation> load_obj_frames(const std::string& input, const AnimationLoadParams& params,
                                          const ProgressFn& progress) {
  auto files = list_frame_files(input);
  if (!files) return files.error();
  if (files->empty()) return Error{input + ": no .obj frames found"};
  if (int64_t(files->size()) > params.max_frames) {
    return Error{input + ": " + std::to_string(files->size()) + " frames, more than the " +
                 std::to_string(params.max_frames) + " accepted"};
  }
  LoadedAnimation out;
  out.source = AnimationSource::ObjFrames;
  out.files = *files;
  out.animation.fps = params.fps;
  out.animation.frames.reserve(files->size());
  for (size_t i = 0; i < files->size(); ++i) {
    const std::string& f = (*files)[i];
    ObjReadParams rp;
    rp.read_material = (i == 0);
    auto mesh = read_obj(f, rp);
    if (!mesh) return mesh.error();
    if (i == 0) {
      out.animation.topology = std::move(*mesh);
      out.animation.frames.push_back(out.animation.topology.V);
    } else {
      if (mesh->V.rows() != out.animation.topology.V.rows()) {
        return Error{f + ": frame " + std::to_string(i) + " has " + std::to_string(mesh->V.rows()) +
                     " vertices, but the first frame (" + (*files)[0] + ") has " +
                     std::to_string(out.animation.topology.V.rows())};
      }
      out.animation.frames.push_back(std::move(mesh->V));
    }
    if (!report(progress, double(i + 1) / double(files->size()), "read OBJ frames")) {
      return Error{input + ": cancelled"};
    }
  }
  out.file_unit = pick_unit(params, out.animation.frames[0], out.unit_was_guessed);
  to_mm(out.animation.frames, out.animation.topology, out.file_unit);
  out.depth_camera_frame = file_in_depth_camera_frame((*files)[0]);
  // A stabilised take (meshreel track --stabilize) has each frame's head pose beside it, NAME.head (mm):
  // all of them or none, so that a half-copied folder is not played with half a head track.
  size_t with_pose = 0;
  for (const std::string& f : *files) with_pose += fs::exists(fs::path(f).replace_extension(".head"));
  if (with_pose > 0 && with_pose < files->size()) {
    for (const std::string& f : *files)
      if (!fs::exists(fs::path(f).replace_extension(".head")))
        return Error{fs::path(f).replace_extension(".head").string() + ": missing, while " +
                     std::to_string(with_pose) + " other frames of " + input + " have their head pose"};
  }
  if (with_pose == files->size()) {
    for (const std::string& f : *files) {
      auto T = read_transform(fs::path(f).replace_extension(".head").string());
      if (!T) return T.error();
      out.animation.head_poses.push_back(*T);
    }
  }
  return out;
}

Expected<LoadedAnimation> load_pc2(const std::string& input, const AnimationLoadParams& params) {
  if (params.topology_path.empty()) return Error{input + ": a PC2 cache needs a topology mesh (--topology OBJ)"};
  ReadMeshParams rp;
  rp.units = params.units;
  auto topo = read_mesh(params.topology_path, rp);  // converts the topology to mm by its (guessed) unit
  if (!topo) return topo.error();
  double rate = 1.0;
  auto frames = read_pc2_frames(input, &rate);
  if (!frames) return frames.error();
  if (int64_t(frames->size()) > params.max_frames) {
    return Error{input + ": " + std::to_string(frames->size()) + " samples, more than the " +
                 std::to_string(params.max_frames) + " accepted"};
  }
  if (!frames->empty() && (*frames)[0].rows() != topo->mesh.V.rows()) {
    return Error{input + ": the cache has " + std::to_string((*frames)[0].rows()) + " points but the topology " +
                 params.topology_path + " has " + std::to_string(topo->mesh.V.rows()) + " vertices"};
  }
  LoadedAnimation out;
  out.source = AnimationSource::Pc2;
  out.file_unit = topo->file_unit;
  out.unit_was_guessed = topo->unit_was_guessed;
  out.animation.topology = std::move(topo->mesh);
  out.animation.frames = std::move(*frames);
  // The cache shares the topology's unit; the topology is already in mm.
  const double s = mm_per_unit(out.file_unit);
  if (s != 1.0) {
    for (MatrixX3f& f : out.animation.frames) f = (f.cast<double>() * s).cast<float>();
  }
  out.animation.fps = rate > 0 ? params.fps / rate : params.fps;
  return out;
}

}  // namespace

bool natural_less(const std::string& a, const std::string& b) {
  size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    const bool da = std::isdigit(static_cast<unsigned char>(a[i])), db = std::isdigit(static_cast<unsigned char>(b[j]));
    if (da && db) {
      size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      // Compare without leading zeros: longer digit run is larger, then lexicographic.
      size_t is = i, js = j;
      while (is + 1 < ie && a[is] == '0') ++is;
      while (js + 1 < je && b[js] == '0') ++js;
      if (ie - is != je - js) return ie - is < je - js;
      const int c = a.compare(is, ie - is, b, js, je - js);
      if (c != 0) return c < 0;
      if (ie - i != je - j) return ie - i < je - j;  // "01" before "1"... keep a strict order
      i = ie;
      j = je;
    } else {
      if (a[i] != b[j]) return static_cast<unsigned char>(a[i]) < static_cast<unsigned char>(b[j]);
      ++i;
      ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

Expected<std::vector<std::string>> list_frame_files(const std::string& folder_or_glob) {
  std::error_code ec;
  fs::path dir;
  std::string pattern;
  if (fs::is_directory(folder_or_glob, ec)) {
    dir = folder_or_glob;
    pattern.assign(1, '*');
  } else if (has_glob_chars(fs::path(folder_or_glob).filename().string())) {
    dir = fs::path(folder_or_glob).parent_path();
    if (dir.empty()) dir = ".";
    pattern = fs::path(folder_or_glob).filename().string();
    if (!fs::is_directory(dir, ec)) return Error{folder_or_glob + ": folder " + dir.string() + " does not exist"};
  } else {
    return Error{folder_or_glob + ": neither a folder nor a glob pattern"};
  }
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (!entry.is_regular_file(ec)) continue;
    const std::string name = entry.path().filename().string();
    if (fnmatch(pattern.c_str(), name.c_str(), 0) != 0) continue;
    if (pattern.size() == 1 && pattern[0] == '*' && lower_ext(name) != ".obj") continue;
    names.push_back(name);
  }
  if (ec) return Error{dir.string() + ": cannot list (" + ec.message() + ")"};
  std::sort(names.begin(), names.end(), natural_less);
  std::vector<std::string> out;
  out.reserve(names.size());
  for (const std::string& n : names) out.push_back((dir / n).string());
  return out;
}

Expected<LoadedAnimation> load_animation(const std::string& input, const AnimationLoadParams& params,
                                         const ProgressFn& progress) {
  std::error_code ec;
  const std::string ext = lower_ext(input);
  if (!fs::is_directory(input, ec) && !has_glob_chars(fs::path(input).filename().string())) {
    if (ext == ".pc2") return load_pc2(input, params);
    if (ext == ".gltf" || ext == ".glb") {
      auto sampled = sample_gltf_animation(input, params, progress);
      if (!sampled) return sampled.error();
      LoadedAnimation out = std::move(*sampled);
      out.file_unit = pick_unit(params, out.animation.frames.empty() ? out.animation.topology.V : out.animation.frames[0],
                                out.unit_was_guessed);
      to_mm(out.animation.frames, out.animation.topology, out.file_unit);
      return out;
    }
    if (!fs::exists(input, ec)) return Error{input + ": no such file or folder"};
    return Error{input + ": not an animation (expected a folder or glob of .obj frames, a .pc2 or a .gltf/.glb)"};
  }
  return load_obj_frames(input, params, progress);
}

Expected<std::vector<MatrixX3f>> read_pc2_frames(const std::string& path, double* sample_rate) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  const std::string& b = *bytes;
  if (b.size() < 32) return Error{path + ": " + std::to_string(b.size()) + " bytes, too short for a PC2 header (32)"};
  if (std::memcmp(b.data(), "POINTCACHE2\0", 12) != 0) return Error{path + ": byte 0: not a PC2 file (no POINTCACHE2 magic)"};
  int32_t version, points, samples;
  float start, rate;
  std::memcpy(&version, b.data() + 12, 4);
  std::memcpy(&points, b.data() + 16, 4);
  std::memcpy(&start, b.data() + 20, 4);
  std::memcpy(&rate, b.data() + 24, 4);
  std::memcpy(&samples, b.data() + 28, 4);
  if (version != 1) return Error{path + ": byte 12: PC2 version " + std::to_string(version) + " (only 1 is known)"};
  if (points < 0 || samples < 0) return Error{path + ": byte 16: negative point or sample count"};
  // Zero points make any sample count fit the size check below: 2^31 empty frames were a 48 GB allocation
  // from a 32-byte file (found by fuzzing).
  if (points == 0 && samples > 0) return Error{path + ": byte 16: " + std::to_string(samples) + " samples of no points"};
  const uint64_t need = 32 + uint64_t(points) * uint64_t(samples) * 12;
  if (need != b.size()) {
    return Error{path + ": header says " + std::to_string(samples) + " samples of " + std::to_string(points) +
                 " points (" + std::to_string(need) + " bytes) but the file has " + std::to_string(b.size()) + " bytes"};
  }
  if (sample_rate) *sample_rate = std::isfinite(rate) ? double(rate) : 1.0;
  // One frame at a time: a prototype frame for the vector's constructor would be allocated even for zero
  // samples, and zero samples let any point count through the size check (2 GB from a 32-byte file).
  std::vector<MatrixX3f> frames;
  frames.reserve(size_t(samples));
  for (int32_t s = 0; s < samples; ++s) {
    frames.emplace_back(points, 3);
    std::memcpy(frames[size_t(s)].data(), b.data() + 32 + uint64_t(s) * uint64_t(points) * 12, size_t(points) * 12);
    if (!frames[size_t(s)].allFinite()) return Error{path + ": sample " + std::to_string(s) + " has NaN or infinite positions"};
  }
  return frames;
}

Status write_pc2(const std::string& path, const Animation& animation, Unit units) {
  return write_file_atomically(path, [&](std::ostream& out) -> Status {
    const int32_t version = 1, points = int32_t(animation.num_vertices()), samples = int32_t(animation.num_frames());
    const float start = 0.0f, rate = 1.0f;
    out.write("POINTCACHE2\0", 12);
    out.write(reinterpret_cast<const char*>(&version), 4);
    out.write(reinterpret_cast<const char*>(&points), 4);
    out.write(reinterpret_cast<const char*>(&start), 4);
    out.write(reinterpret_cast<const char*>(&rate), 4);
    out.write(reinterpret_cast<const char*>(&samples), 4);
    const double s = 1.0 / mm_per_unit(units);
    for (const MatrixX3f& f : animation.frames) {
      if (f.rows() != points) return Error{path + ": frames differ in vertex count"};
      const MatrixX3f g = s == 1.0 ? f : MatrixX3f((f.cast<double>() * s).cast<float>());
      out.write(reinterpret_cast<const char*>(g.data()), std::streamsize(g.size() * 4));
    }
    return Status::Ok();
  });
}

Status write_obj_frames(const std::string& folder, const Animation& animation, Unit units,
                        const ProgressFn& progress) {
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return Error{folder + ": cannot create the folder (" + ec.message() + ")"};
  Mesh mesh = animation.topology;
  mesh.N.resize(0, 3);
  const double s = 1.0 / mm_per_unit(units);
  for (int64_t f = 0; f < animation.num_frames(); ++f) {
    const MatrixX3f& V = animation.frames[size_t(f)];
    mesh.V = s == 1.0 ? V : MatrixX3f((V.cast<double>() * s).cast<float>());
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05lld.obj", (long long)f);
    if (Status st = write_obj((fs::path(folder) / name).string(), mesh); !st) return st;
    if (!report(progress, double(f + 1) / double(animation.num_frames()), "write OBJ frames")) {
      return Error{folder + ": cancelled"};
    }
  }
  return Status::Ok();
}

}  // namespace meshreel
