#include "project_session.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "meshreel/codec_v1.h"
#include "meshreel/compressed_animation.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel::app {

namespace fs = std::filesystem;
using json = nlohmann::json;

namespace {

const char* coloring_key(Coloring c) {
  switch (c) {
    case Coloring::Auto: return "auto";
    case Coloring::Plain: return "plain";
    case Coloring::Texture: return "texture";
    case Coloring::Scalar: return "scalar";
    case Coloring::VertexColor: return "vertex-color";
  }
  return "auto";
}

Coloring parse_coloring(const std::string& s) {
  if (s == "plain") return Coloring::Plain;
  if (s == "texture") return Coloring::Texture;
  if (s == "scalar") return Coloring::Scalar;
  if (s == "vertex-color") return Coloring::VertexColor;
  return Coloring::Auto;
}

const char* scan_mesh_key(capture::ScanMesh m) {
  switch (m) {
    case capture::ScanMesh::None: return "none";
    case capture::ScanMesh::Grid: return "grid";
    case capture::ScanMesh::Poisson: return "poisson";
  }
  return "grid";
}

json generation_json(const TakeGeneration& g) {
  json j = {{"kind", g.source.kind == capture::SourceKind::Images ? "images" : "oni"},
            {"location", g.source.location},
            {"mesh", scan_mesh_key(g.mesh)},
            {"min_depth_mm", g.min_depth_mm},
            {"max_depth_mm", g.max_depth_mm},
            {"max_frames", g.max_frames}};
  if (g.source.intrinsics) {
    const CameraIntrinsics& k = *g.source.intrinsics;
    j["intrinsics"] = {{"width", k.width}, {"height", k.height}, {"fx", k.fx}, {"fy", k.fy}, {"cx", k.cx}, {"cy", k.cy}};
  }
  if (g.source.depth_units_per_metre) j["depth_units_per_metre"] = *g.source.depth_units_per_metre;
  return j;
}

// A manifest's "generation" back; nothing when a field is missing or of the wrong type (the take is then
// only as good as its stored frames, and a by-reference take cannot be made again: a warning says so).
std::optional<TakeGeneration> parse_generation(const json& j) {
  if (!j.is_object()) return std::nullopt;
  // Whole numbers in range, read as doubles first: casting an out-of-range float to int is undefined.
  const auto whole = [](const json& v, double lo, double hi) -> std::optional<int> {
    const double d = v.get<double>();
    if (!(d >= lo && d <= hi) || d != std::floor(d)) return std::nullopt;
    return int(d);
  };
  try {
    TakeGeneration g;
    g.source.kind = j.at("kind").get<std::string>() == "images" ? capture::SourceKind::Images : capture::SourceKind::OniFile;
    g.source.location = j.at("location").get<std::string>();
    auto mesh = capture::parse_scan_mesh(j.at("mesh").get<std::string>());
    if (!mesh) return std::nullopt;
    g.mesh = *mesh;
    g.min_depth_mm = j.at("min_depth_mm").get<double>();
    g.max_depth_mm = j.at("max_depth_mm").get<double>();
    const auto frames = whole(j.at("max_frames"), 0, 1e9);
    if (!frames) return std::nullopt;
    g.max_frames = *frames;
    if (j.contains("intrinsics")) {
      const json& k = j.at("intrinsics");
      CameraIntrinsics c;
      const auto w = whole(k.at("width"), 0, 16384), h = whole(k.at("height"), 0, 16384);
      if (!w || !h) return std::nullopt;
      c.width = *w;
      c.height = *h;
      c.fx = k.at("fx").get<double>();
      c.fy = k.at("fy").get<double>();
      c.cx = k.at("cx").get<double>();
      c.cy = k.at("cy").get<double>();
      g.source.intrinsics = c;
    }
    if (j.contains("depth_units_per_metre")) g.source.depth_units_per_metre = j.at("depth_units_per_metre").get<double>();
    return g;
  } catch (const json::exception&) {
    return std::nullopt;
  }
}

std::shared_ptr<const ProjectTake> project_take(const TakeFrames& t) {
  auto p = std::make_shared<ProjectTake>();
  p->frames = t.frames;
  p->fps = t.fps;
  p->source = t.source;
  return p;
}

json error_json(const ReconstructionError& e) {
  return {{"kg_percent", e.kg_percent}, {"rms_mm", e.rms_mm}, {"max_mm", e.max_mm},
          {"max_mm_per_frame", e.max_mm_per_frame}, {"rms_mm_per_frame", e.rms_mm_per_frame}};
}

json compression_json(const CompressionInfo& c) {
  json j = {{"codec", c.codec}, {"file_bytes", c.file_bytes}, {"components", c.components}};
  if (c.error) j["error"] = error_json(*c.error);
  json curve = json::array();
  for (const RatePoint& r : c.curve)
    curve.push_back({{"components", r.components}, {"bpfv", r.bpfv}, {"max_error_mm", r.max_error_mm}, {"kg_percent", r.kg_percent}});
  j["curve"] = curve;
  return j;
}

CompressionInfo parse_compression(const json& j) {
  CompressionInfo c;
  c.codec = j.value("codec", std::string());
  c.file_bytes = j.value("file_bytes", uint64_t(0));
  c.components = j.value("components", 0);
  if (j.contains("error") && j["error"].is_object()) {
    const json& e = j["error"];
    ReconstructionError r;
    r.kg_percent = e.value("kg_percent", 0.0);
    r.rms_mm = e.value("rms_mm", 0.0);
    r.max_mm = e.value("max_mm", 0.0);
    r.max_mm_per_frame = e.value("max_mm_per_frame", std::vector<float>());
    r.rms_mm_per_frame = e.value("rms_mm_per_frame", std::vector<float>());
    c.error = r;
  }
  if (j.contains("curve") && j["curve"].is_array()) {
    for (const json& p : j["curve"]) {
      if (!p.is_object()) continue;
      c.curve.push_back({p.value("components", 0), p.value("bpfv", 0.0), p.value("max_error_mm", 0.0), p.value("kg_percent", 0.0)});
    }
  }
  return c;
}

json tracking_json(const TrackingInfo& t) {
  return {{"method", t.method}, {"take", t.take}, {"frame_names", t.frame_names}, {"ok", t.ok},
          {"rms_mm", t.rms_mm}, {"inlier_fraction", t.inlier_fraction}, {"frames_failed", t.frames_failed},
          {"cancelled", t.cancelled}};
}

TrackingInfo parse_tracking(const json& j) {
  TrackingInfo t;
  t.method = j.value("method", std::string());
  t.take = j.value("take", std::string());
  t.frame_names = j.value("frame_names", std::vector<std::string>());
  t.ok = j.value("ok", std::vector<uint8_t>());
  t.rms_mm = j.value("rms_mm", std::vector<double>());
  t.inlier_fraction = j.value("inlier_fraction", std::vector<double>());
  t.frames_failed = j.value("frames_failed", 0);
  t.cancelled = j.value("cancelled", false);
  return t;
}

json registration_json(const RegistrationInfo& r) {
  return {{"method", r.method}, {"iterations", r.iterations}, {"converged", r.converged}, {"done", r.done},
          {"rms_history_mm", r.rms_history_mm}, {"message", r.message}, {"start", r.start}};
}

RegistrationInfo parse_registration(const json& j) {
  RegistrationInfo r;
  r.method = j.value("method", std::string());
  r.iterations = j.value("iterations", 0);
  r.converged = j.value("converged", false);
  r.done = j.value("done", false);
  r.rms_history_mm = j.value("rms_history_mm", std::vector<double>());
  r.message = j.value("message", std::string());
  r.start = j.value("start", std::string());
  return r;
}

fs::path xdg_dir(const char* var, const char* fallback_under_home) {
  if (const char* v = std::getenv(var); v && *v) return fs::path(v) / "meshreel";
  const char* home = std::getenv("HOME");
  return fs::path(home && *home ? home : "/tmp") / fallback_under_home / "meshreel";
}

// A by-reference take that can be read again: its generation, pointed at where the project says the recording
// is now. Nothing, and a warning naming `what`, when the project does not say how the frames were made or the
// recording is not there.
std::optional<TakeGeneration> readable_reference(std::optional<TakeGeneration> generation, const std::string& reference,
                                                 const std::string& what, std::vector<std::string>& warnings) {
  std::error_code ec;
  if (!generation) {
    warnings.push_back(what + ": kept by reference to " + reference +
                       ", but the project does not say how its frames were made; generate it again in the Capture tab");
    return std::nullopt;
  }
  if (!fs::exists(reference, ec)) {
    warnings.push_back(what + ": its recording " + reference +
                       " is not there (moved or deleted); the take is empty until it is put back and the project opened again");
    return std::nullopt;
  }
  generation->source.location = reference;
  return generation;
}

}  // namespace

Project snapshot_project(const Workspace& ws, const json& settings, const SnapshotParams& params) {
  Project p;
  p.settings = settings;
  for (const Asset& a : ws.assets()) {
    ProjectAsset pa;
    pa.name = a.name;
    pa.source_path = a.source_path;
    pa.format = a.format;
    pa.file_unit = a.file_unit;
    pa.unit_was_guessed = a.unit_was_guessed;
    pa.visible = a.visible;
    pa.coloring = coloring_key(a.coloring);
    pa.depth_camera_frame = a.frame == AssetFrame::DepthCamera;
    pa.extra = json::object();
    if (a.registration) pa.extra["registration"] = registration_json(*a.registration);
    switch (a.kind()) {
      case AssetKind::Mesh:
        pa.kind = ProjectAssetKind::Mesh;
        pa.mesh = std::get<std::shared_ptr<const Mesh>>(a.data);
        break;
      case AssetKind::PointCloud:
        pa.kind = ProjectAssetKind::PointCloud;
        pa.cloud = std::get<std::shared_ptr<const PointCloud>>(a.data);
        break;
      case AssetKind::Take: {
        pa.kind = ProjectAssetKind::Take;
        const TakeFrames& t = *a.take();
        pa.take = project_take(t);
        if (t.generation) {
          pa.extra["generation"] = generation_json(*t.generation);
          if (!params.embed_takes) pa.take_reference = fs::absolute(t.generation->source.location).string();
        }
        break;
      }
      case AssetKind::Animation: {
        pa.kind = ProjectAssetKind::Animation;
        const bool v1 = a.compression && a.compression->v1_bytes && a.compressed;
        // A v1 result's frames are its decode: the .3ba bytes alone bring them back.
        if (v1) pa.compressed_v1 = a.compression->v1_bytes;
        else pa.animation = std::get<std::shared_ptr<const Animation>>(a.data);
        if (const Animation* anim = a.animation()) pa.extra["fps"] = anim->fps;
        pa.original = a.original;
        if (a.compression) pa.extra["compression"] = compression_json(*a.compression);
        if (a.tracking) pa.extra["tracking"] = tracking_json(*a.tracking);
        if (a.tracked_take) {
          pa.tracked_take = project_take(*a.tracked_take);
          if (a.tracked_take->generation) {
            pa.extra["tracked_take_generation"] = generation_json(*a.tracked_take->generation);
            if (!params.embed_takes)
              pa.tracked_take_reference = fs::absolute(a.tracked_take->generation->source.location).string();
          }
        }
        break;
      }
    }
    if (ws.selected() && *ws.selected() == a.id) p.selected = a.name;
    p.assets.push_back(std::move(pa));
  }
  return p;
}

RestoredProject restore_project(const Project& project) {
  RestoredProject out;
  out.settings = project.settings;
  for (const ProjectAsset& pa : project.assets) {
    Asset a;
    a.name = pa.name;
    a.source_path = pa.source_path;
    a.format = pa.format;
    a.file_unit = pa.file_unit;
    a.unit_was_guessed = pa.unit_was_guessed;
    a.visible = pa.visible;
    a.coloring = parse_coloring(pa.coloring);
    a.frame = pa.depth_camera_frame ? AssetFrame::DepthCamera : AssetFrame::Model;
    const json& x = pa.extra;
    std::optional<std::pair<TakeGeneration, bool>> request;  // frames to read again; true: the tracked take
    if (x.is_object() && x.contains("registration") && x["registration"].is_object())
      a.registration = std::make_shared<const RegistrationInfo>(parse_registration(x["registration"]));
    bool keep = true;
    switch (pa.kind) {
      case ProjectAssetKind::Mesh: a.data = pa.mesh; break;
      case ProjectAssetKind::PointCloud: a.data = pa.cloud; break;
      case ProjectAssetKind::Take: {
        auto t = std::make_shared<TakeFrames>();
        if (pa.take) {
          t->frames = pa.take->frames;
          t->fps = pa.take->fps;
          t->source = pa.take->source;
        }
        if (x.is_object() && x.contains("generation")) t->generation = parse_generation(x["generation"]);
        if (!pa.take_reference.empty() && t->frames.empty()) {
          if (auto g = readable_reference(t->generation, pa.take_reference, "take '" + pa.name + "'", out.warnings)) {
            t->source = pa.take_reference;
            request = {*g, false};
          }
        }
        a.data = std::shared_ptr<const TakeFrames>(t);
        break;
      }
      case ProjectAssetKind::Animation: {
        std::shared_ptr<const Animation> anim = pa.animation;
        if (pa.compressed_v1) {
          auto c = decode_v1(*pa.compressed_v1, pa.name);
          if (!c) {
            out.warnings.push_back("animation '" + pa.name + "': its .3ba does not decode: " + c.error().message);
            if (!anim) keep = false;
          } else {
            auto shared = std::make_shared<const CompressedAnimation>(std::move(*c));
            a.compressed = shared;
            if (!anim) {
              auto decoded = std::make_shared<Animation>(decode_animation(*shared));
              if (x.is_object() && x.contains("fps") && x["fps"].is_number()) decoded->fps = x["fps"].get<double>();
              anim = decoded;
            }
          }
        }
        a.data = anim;
        a.original = pa.original;
        if (x.is_object() && x.contains("compression") && x["compression"].is_object()) {
          a.compression = parse_compression(x["compression"]);
          a.compression->v1_bytes = pa.compressed_v1;
        }
        if (x.is_object() && x.contains("tracking") && x["tracking"].is_object())
          a.tracking = std::make_shared<const TrackingInfo>(parse_tracking(x["tracking"]));
        if (pa.tracked_take && !pa.tracked_take->frames.empty()) {
          auto t = std::make_shared<TakeFrames>();
          t->frames = pa.tracked_take->frames;
          t->fps = pa.tracked_take->fps;
          t->source = pa.tracked_take->source;
          a.tracked_take = t;
        } else if (!pa.tracked_take_reference.empty()) {
          // Play shows the scans beside a tracked animation; kept by reference, they are read again like a take.
          std::optional<TakeGeneration> gen;
          if (x.is_object() && x.contains("tracked_take_generation")) gen = parse_generation(x["tracked_take_generation"]);
          if (auto g = readable_reference(gen, pa.tracked_take_reference, "animation '" + pa.name + "': its tracked take", out.warnings))
            request = {*g, true};
        }
        break;
      }
    }
    if (!keep) continue;
    if (request) {
      // One read per recording: a take and the animation tracked from it share the frames (Play pairs them
      // by identity), as they did before the save.
      const std::string key = generation_json(request->first).dump();
      auto same = std::find_if(out.regenerate.begin(), out.regenerate.end(), [&](const RestoredProject::Regenerate& r) {
        return generation_json(r.generation).dump() == key;
      });
      if (same == out.regenerate.end()) {
        out.regenerate.push_back({request->first, {}, {}});
        same = out.regenerate.end() - 1;
      }
      (request->second ? same->tracked_by : same->take_assets).push_back(out.assets.size());
    }
    if (pa.name == project.selected) out.selected = out.assets.size();
    out.assets.push_back(std::move(a));
  }
  return out;
}

std::string untitled_recovery_path() {
  return (xdg_dir("XDG_STATE_HOME", ".local/state") / "untitled.mrproj.recovery").string();
}

bool recovery_is_newer(const std::string& recovery, const std::string& project) {
  std::error_code ec;
  const fs::path rm = fs::path(recovery) / kProjectManifestName;
  if (!fs::is_regular_file(rm, ec)) return false;
  if (!inspect_project(recovery)) return false;
  if (project.empty()) return true;
  const fs::path pm = fs::path(project) / kProjectManifestName;
  if (!fs::is_regular_file(pm, ec)) return true;
  return fs::last_write_time(rm, ec) > fs::last_write_time(pm, ec);
}

bool remove_recovery(const std::string& recovery) {
  std::error_code ec;
  if (!fs::exists(recovery, ec)) return true;
  // Only a folder that is a project: never remove what a user put there by that name.
  if (!fs::is_regular_file(fs::path(recovery) / kProjectManifestName, ec)) return false;
  fs::remove_all(recovery, ec);
  return !ec;
}

std::vector<std::string> recent_projects() {
  std::ifstream in(xdg_dir("XDG_CONFIG_HOME", ".config") / "recent-projects.json");
  if (!in) return {};
  const json j = json::parse(in, nullptr, false);
  std::vector<std::string> out;
  if (!j.is_object() || !j.contains("recent") || !j["recent"].is_array()) return out;
  for (const json& p : j["recent"]) {
    if (p.is_string() && out.size() < kMaxRecent) out.push_back(p.get<std::string>());
  }
  return out;
}

void note_recent_project(const std::string& path) {
  const std::string abs = fs::absolute(path).lexically_normal().string();
  std::vector<std::string> list = recent_projects();
  std::erase(list, abs);
  list.insert(list.begin(), abs);
  if (list.size() > kMaxRecent) list.resize(kMaxRecent);
  const fs::path dir = xdg_dir("XDG_CONFIG_HOME", ".config");
  std::error_code ec;
  fs::create_directories(dir, ec);
  const std::string text = json{{"recent", list}}.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
  // Best effort: a read-only home must not stop a save that succeeded.
  (void)write_file_atomically((dir / "recent-projects.json").string(), [&](std::ostream& os) -> Status {
    os << text;
    return Status::Ok();
  }, false);
}

ProjectSaver::~ProjectSaver() { wait(); }

bool ProjectSaver::start(Project project, std::string dir, bool autosave, uint64_t change_count, bool embed_takes) {
  if (busy_.load()) return false;
  wait();  // joins the thread of the save before (finished: busy_ is false)
  busy_.store(true);
  autosave_.store(autosave);
  cancel_.store(false);
  fraction_.store(0.0);
  thread_ = std::thread([this, project = std::move(project), dir = std::move(dir), autosave, change_count, embed_takes] {
    ProjectSaveParams sp;
    sp.embed_takes = embed_takes;
    sp.progress = [this](double f, std::string_view) {
      fraction_.store(f);
      return !cancel_.load();
    };
    Done d;
    d.autosave = autosave;
    d.dir = dir;
    d.change_count = change_count;
    d.result = save_project(project, dir, sp);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      done_ = std::move(d);
    }
    busy_.store(false);
  });
  return true;
}

std::optional<ProjectSaver::Done> ProjectSaver::poll() {
  std::lock_guard<std::mutex> lock(mutex_);
  std::optional<Done> d = std::move(done_);
  done_.reset();
  return d;
}

void ProjectSaver::wait() {
  if (thread_.joinable()) thread_.join();
}

}  // namespace meshreel::app
