// meshreel track: registers the base model to every frame of a sequence in order, each frame starting from the
// previous good result (a rigid step from the previous deformed shape, then the deformation graph warm-started
// with the previous node transforms composed with that rigid step). One OBJ per frame in the base model's
// layout, plus a small status file per frame, written after the OBJ, so that --resume can skip finished frames.
#include <glob.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "args.h"
#include "commands.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/registration_io.h"
#include "progress_bar.h"
#include "registration_common.h"

namespace meshreel::cli {

namespace {

namespace fs = std::filesystem;

constexpr const char* kHelp = R"(usage: meshreel track --source S --targets DIR_OR_GLOB --out-dir DIR [options]

Registers the source mesh (the base model) to each target frame in name order, starting each frame from the
previous good result. Writes DIR/<frame>.obj (the source's vertex order, polygons and UVs, in the source's unit)
and DIR/<frame>.status for every frame.
  --source S            OBJ/PLY/glTF base model
  --targets T           a folder (its .ply/.obj/.png/.tif files) or a quoted glob ("scans/*.png")
  --method M            graph (default) or rigid
  --out-dir DIR         output folder (created)
  --report R.json       per-frame status, RMS, iterations, times
  --resume              skip frames whose output and status file exist (an interrupted run goes on)
  --max-rms-mm D        a frame whose final RMS exceeds D mm fails (default 3); tracking continues from the
                        last good frame
  --min-inliers F       a frame with fewer paired source vertices than this fraction fails (default 0.2)
  --intrinsics F        fx,fy,cx,cy of depth-image targets (pixels); --depth-scale S depth units per metre
  --init T.txt          start transform for the first frame (else automatic orientation)
  --node-spacing-mm D   deformation graph node spacing (default 18)
  --denoise-mm R        smooth the target's depth noise first (MLS quadric fit, radius R mm; 0: off);
                        default: on for depth images (a 5-pixel disc at the median depth), off for meshes
  --units U             unit of the mesh files (mm, cm, m); --source-units/--target-units
Exit code 0 when every frame registered, 2 when some frames failed (see the report), 1 on errors.
)";

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

std::vector<std::string> list_targets(const std::string& spec) {
  std::vector<std::string> out;
  std::error_code ec;
  if (fs::is_directory(spec, ec)) {
    for (const auto& e : fs::directory_iterator(spec)) {
      const std::string ext = lower(e.path().extension().string());
      if (e.is_regular_file() && (ext == ".ply" || ext == ".obj" || ext == ".png" || ext == ".tif" || ext == ".tiff"))
        out.push_back(e.path().string());
    }
  } else {
    glob_t g{};
    if (glob(spec.c_str(), 0, nullptr, &g) == 0)
      for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
    globfree(&g);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// What a good frame leaves for the next one: the rest pose (base model in the first frame's target frame) and
// the graph's node parameters (empty for rigid tracking: then T is the whole motion).
struct TrackState {
  Eigen::Matrix4d T_rest = Eigen::Matrix4d::Identity();  // rigid part, mm
  Eigen::VectorXd node_params;
};

struct FrameStatus {
  std::string name;
  bool ok = false;
  bool skipped = false;  // resumed from an earlier run
  double rms_mm = 0, inlier_fraction = 0, seconds = 0;
  int iterations = 0;
  std::string message;
};

Status write_status(const std::string& path, const FrameStatus& f, const TrackState& s) {
  return write_file_atomically(path, [&](std::ostream& os) -> Status {
    os.precision(17);
    os << "meshreel-track-status 1\nstatus " << (f.ok ? "ok" : "failed") << "\nrms_mm " << f.rms_mm << "\ninliers "
       << f.inlier_fraction << "\niterations " << f.iterations << "\nseconds " << f.seconds << "\nT_rest";
    for (int i = 0; i < 16; ++i) os << ' ' << s.T_rest(i / 4, i % 4);
    os << "\nnode_params " << s.node_params.size();
    for (Eigen::Index i = 0; i < s.node_params.size(); ++i) os << ' ' << s.node_params(i);
    os << "\nmessage " << f.message << "\nend\n";
    return Status::Ok();
  }, false);
}

// Reads a status file written by write_status; false when it is missing or incomplete.
bool read_status(const std::string& path, FrameStatus& f, TrackState& s) {
  std::ifstream in(path);
  std::string key, magic;
  int version = 0;
  if (!(in >> magic >> version) || magic != "meshreel-track-status" || version != 1) return false;
  bool complete = false;
  while (in >> key) {
    if (key == "status") {
      std::string v;
      in >> v;
      f.ok = v == "ok";
    } else if (key == "rms_mm") in >> f.rms_mm;
    else if (key == "inliers") in >> f.inlier_fraction;
    else if (key == "iterations") in >> f.iterations;
    else if (key == "seconds") in >> f.seconds;
    else if (key == "T_rest") {
      for (int i = 0; i < 16; ++i) in >> s.T_rest(i / 4, i % 4);
    } else if (key == "node_params") {
      Eigen::Index n = 0;
      in >> n;
      if (n < 0 || n > 100000000) return false;
      s.node_params.resize(n);
      for (Eigen::Index i = 0; i < n; ++i) in >> s.node_params(i);
    } else if (key == "message") {
      std::getline(in, f.message);
      if (!f.message.empty() && f.message[0] == ' ') f.message.erase(0, 1);
    } else if (key == "end") {
      complete = true;
      break;
    } else {
      return false;
    }
    if (!in) return false;
  }
  return complete;
}

MatrixX3f transformed(const MatrixX3f& V, const Eigen::Matrix4d& T) {
  return ((V.cast<double>() * T.topLeftCorner<3, 3>().transpose()).rowwise() + T.topRightCorner<3, 1>().transpose())
      .cast<float>();
}

}  // namespace

int cmd_track(const Argv& argv) {
  Args args(argv,
            {"source", "targets", "method", "out-dir", "report", "max-rms-mm", "min-inliers", "intrinsics",
             "depth-scale", "init", "node-spacing-mm", "denoise-mm", "units", "source-units", "target-units", "max-iterations",
             "metric", "correspondence", "max-dist-mm"},
            {"help", "resume"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const auto src_path = args.get("source");
  const auto tgt_spec = args.get("targets");
  const auto out_dir = args.get("out-dir");
  if (!src_path || !tgt_spec || !out_dir) throw UsageError("needs --source, --targets and --out-dir (see --help)");
  const Method method = parse_method(args.get("method").value_or("graph"));
  if (method != Method::Graph && method != Method::Rigid) throw UsageError("track supports --method graph or rigid");
  const double max_rms = args.get_double("max-rms-mm", 3.0);
  const double min_inliers = args.get_double("min-inliers", 0.2);
  const bool resume = args.flag("resume");
  ReadMeshParams rp;
  rp.units = unit_option(args, "source-units");
  if (!rp.units) rp.units = unit_option(args, "units");
  auto src = read_mesh(*src_path, rp);
  if (!src) throw UsageError(src.error().message);
  if (src->mesh.num_vertices() < 4) throw UsageError(*src_path + ": source has fewer than 4 vertices");
  const std::vector<std::string> frames = list_targets(*tgt_spec);
  if (frames.empty()) throw UsageError(*tgt_spec + ": no target frames (.ply, .obj, .png, .tif)");
  std::error_code ec;
  fs::create_directories(*out_dir, ec);
  if (ec) throw UsageError(*out_dir + ": " + ec.message());
  const double s_src = mm_per_unit(src->file_unit);

  DeformationGraphParams gp;
  gp.node_spacing_mm = args.get_double("node-spacing-mm", gp.node_spacing_mm);
  // After the first frame the shape is already close: a short, softer schedule.
  DeformationGraphParams gp_warm = gp;
  gp_warm.w_rigid_start = 10 * gp.w_rigid_end;
  gp_warm.w_smooth_start = 10 * gp.w_smooth_end;

  std::optional<TrackState> good;  // the last good frame
  std::vector<FrameStatus> statuses;
  ProgressBar bar("track");
  int failed = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    FrameStatus fst;
    fst.name = fs::path(frames[k]).stem().string();
    const std::string obj = (fs::path(*out_dir) / (fst.name + ".obj")).string();
    const std::string stf = (fs::path(*out_dir) / (fst.name + ".status")).string();
    bar.update(double(k) / double(frames.size()), fst.name);
    if (resume) {
      FrameStatus old;
      TrackState st;
      old.name = fst.name;
      if (read_status(stf, old, st) && (!old.ok || fs::exists(obj))) {
        old.skipped = true;
        if (old.ok) good = st;
        else ++failed;
        statuses.push_back(old);
        continue;
      }
    }
    LoadedTarget tgt = load_target(frames[k], args);
    TrackState st;
    Mesh rest = src->mesh;
    MatrixX3f V;
    if (!good) {
      std::optional<Eigen::Matrix4d> init;
      if (auto p = args.get("init")) {
        auto T = read_transform(*p);
        if (!T) throw UsageError(T.error().message);
        init = transform_to_mm(*T, s_src, tgt.mm_per_unit);
      }
      const StageReport r = run_registration(tgt.target, src->mesh, Method::Rigid, init, args, {});
      st.T_rest = r.T_target_source;
      fst.rms_mm = r.rms_mm;
      fst.inlier_fraction = r.inlier_fraction;
      fst.iterations = r.iterations;
      fst.seconds = r.seconds;
      fst.message = r.message;
      V = r.V;
    } else {
      // Rigid step from the previous deformed shape onto this frame, composed with the previous state.
      rest.V = transformed(src->mesh.V, good->T_rest);
      Mesh prev_mesh = rest;
      DeformationGraphSolver replay;
      const bool warm = good->node_params.size() > 0 && replay.init(tgt.target, rest, gp, good->node_params).ok();
      if (warm) prev_mesh.V = replay.result().V;
      RigidIcpParams ip;
      ip.max_iterations = 30;
      const RigidIcpResult rr = align_rigid(tgt.target, registration_source(prev_mesh), Eigen::Matrix4d::Identity(), ip);
      if (warm) {
        st.T_rest = good->T_rest;
        st.node_params = compose_rigid(rr.T_target_source, replay.node_positions(), good->node_params);
      } else {
        st.T_rest = rr.T_target_source * good->T_rest;
      }
      fst.rms_mm = rr.rms_mm;
      fst.inlier_fraction = rr.inlier_fraction;
      fst.iterations = rr.iterations;
      fst.seconds = rr.seconds;
      fst.message = rr.message;
      V = transformed(src->mesh.V, st.T_rest);
    }
    if (method == Method::Graph) {
      rest.V = transformed(src->mesh.V, st.T_rest);
      const DeformationGraphResult r =
          deformation_graph_register(tgt.target, rest, good ? gp_warm : gp, {}, st.node_params);
      st.node_params = r.node_params;
      V = r.V;
      fst.rms_mm = r.rms_mm;
      fst.inlier_fraction = r.inlier_fraction;
      fst.iterations += r.iterations;
      fst.seconds += r.seconds;
      fst.message = r.message;
    }
    fst.ok = V.allFinite() && std::isfinite(fst.rms_mm) && fst.rms_mm <= max_rms && fst.inlier_fraction >= min_inliers;
    if (!fst.ok) {
      char buf[160];
      std::snprintf(buf, sizeof(buf), "failed: RMS %.3f mm (bound %.3f), inliers %.1f%% (bound %.1f%%); ", fst.rms_mm,
                    max_rms, 100 * fst.inlier_fraction, 100 * min_inliers);
      fst.message = buf + fst.message;
      ++failed;
    } else {
      if (Status s = write_like_source(obj, *src_path, *src, V); !s) throw UsageError(s.error().message);
      good = st;
    }
    if (Status s = write_status(stf, fst, st); !s) throw UsageError(s.error().message);
    statuses.push_back(fst);
  }
  bar.finish();
  int done = 0;
  for (const auto& f : statuses) done += f.ok;
  std::printf("%s: %d of %zu frames registered (%d failed) into %s\n", src_path->c_str(), done, frames.size(), failed,
              out_dir->c_str());
  for (const auto& f : statuses)
    if (!f.ok) std::printf("  %s: %s\n", f.name.c_str(), f.message.c_str());
  if (auto rpath = args.get("report")) {
    Status s = write_file_atomically(*rpath, [&](std::ostream& os) -> Status {
      os.precision(10);
      os << "{\n  \"source\": \"" << json_escape(*src_path) << "\",\n  \"method\": \"" << method_name(method)
         << "\",\n  \"frames_ok\": " << done << ",\n  \"frames_failed\": " << failed << ",\n  \"frames\": [";
      for (size_t i = 0; i < statuses.size(); ++i) {
        const auto& f = statuses[i];
        os << (i ? "," : "") << "\n    {\"name\": \"" << json_escape(f.name) << "\", \"status\": \"" << (f.ok ? "ok" : "failed")
           << "\", \"resumed\": " << (f.skipped ? "true" : "false") << ", \"rms_mm\": " << f.rms_mm
           << ", \"inlier_fraction\": " << f.inlier_fraction << ", \"iterations\": " << f.iterations
           << ", \"seconds\": " << f.seconds << ", \"message\": \"" << json_escape(f.message) << "\"}";
      }
      os << "\n  ]\n}\n";
      return Status::Ok();
    }, false);
    if (!s) throw UsageError(s.error().message);
  }
  return failed > 0 ? 2 : 0;
}

}  // namespace meshreel::cli
