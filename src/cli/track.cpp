// meshreel track: registers the base model to every frame of a sequence in order through the pipeline's
// Tracker (register_pipeline.h): each frame starts from the previous good result (a rigid step from the
// previous deformed shape, then the method, the deformation graph warm-started with the previous node
// transforms composed with that rigid step). One OBJ per frame in the base model's
// layout, plus a small status file per frame, written after the OBJ, so that --resume can skip finished frames.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>

#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/capture/take.h"
#include "meshreel/head_stabilization.h"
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
  --targets T           the take: an .oni recording, a folder, or a quoted glob ("scans/*.ply",
                        "depth/*.png"): depth images or PLY/OBJ scans, in natural name order
  --method M            graph (default), rigid, affine or rbf
  --out-dir DIR         output folder (created)
  --report R.json       per-frame status, RMS, iterations, times
  --resume              skip frames whose output and status file exist (an interrupted run goes on)
  --max-rms-mm D        a frame whose final RMS exceeds D mm fails (default 3); tracking continues from the
                        last good frame
  --min-inliers F       a frame with fewer paired source vertices than this fraction fails (default 0.2)
  --intrinsics F        fx,fy,cx,cy of depth-image targets (pixels); --depth-scale S depth units per metre
  --init T.txt          start transform for the first frame (else automatic orientation)
  --node-spacing-mm D   deformation graph node spacing (default 18)
  --no-measurement-refit  keep each frame's ICP pose; by default a depth frame's rigid step ends with the
                        pose refined on the measured points under the sensor's noise model
  --no-color            depth alone: no texture term even where the take has colour (a take folder or an
                        RGB-D layout with colour, and a source with UVs and a texture, use it by default)
  --evidence-z A:B      graph: a node keeps none of its change where the rigid answer's misfit to the
                        measured points stands under A sigma above their noise, all of it over B (default 2:4;
                        0:0 off: every node free)
  --no-stabilize        keep every frame in the take's frame (a depth take's: the camera's, said in each
                        OBJ's header), head motion and expression together. Default (--stabilize): every
                        frame in the base model's own frame; the head's rigid pose is estimated from the
                        parts that did not deform (robust Kabsch) and removed; each frame's pose (model to
                        take, mm) goes into the report and NAME.head beside NAME.obj
  --temporal-weight W   graph: tie each frame to the previous one with weight W (per node, like the fit's 30;
                        default 3, 0: off): damps the sensor noise's jitter; 10 and more lag on fast expressions
  --no-source-pose      graph: take each frame's rigid answer (what the graph holds still parts at) from the
                        pose carried through the last frame's deformed shape alone. Default: rigid ICP of
                        the undeformed base model is weighed against it, and the one that explains more of
                        the face is kept, so the pose does not drift after a large expression
  --no-rigid-when-still graph: a frame where the evidence test freed no node stays the graph's own estimate.
                        Default: it is the rigid tracker's answer, carried alongside (the graph is then
                        exactly rigid tracking where nothing moved beyond the sensor's noise)
  --second-pass         graph: after the take, register every frame again, tied to the mean of its
                        neighbours' first-pass node maps (before and after it: no lag), which damps the
                        sensor noise's jitter; the frames are rewritten (twice the time; the first and
                        last frames stay as tracked)
  --second-pass-weight W  that tie's weight (default 30, per node like the fit's)
  --head-smooth-frames S  with stabilising: after the take, smooth the head track (a local quadratic fit of
                        the poses around each frame, Gaussian-weighted with sigma S frames; 0: off; default
                        auto: the sigma of 1, 1.5, 2, 3 that best predicts each frame's pose from the frames
                        around it, by leave-one-out cross-validation). The stabilised frames are not
                        touched; NAME.head gets the smoothed pose, the report both (head_pose_mm,
                        head_pose_own_mm). Failed frames keep theirs and split the track
  --smooth-expression S with stabilising: after the take, smooth each vertex's path through the stabilised
                        frames the same way (sigma S frames; 0: off; default auto, chosen as the head
                        track's over every vertex), which damps the sensor noise's jitter while an
                        expression keeps its path; the frames are rewritten. A resumed run smooths the
                        frames it tracked, with the earlier run's smoothed frames as their neighbours
  --keep-onsets         smoothing the expression, keep a sudden onset (a jaw that opens within 3 frames)
                        where it is instead of spreading it onto the frames beside it: a one-sided fit
                        there (the bundled recording 0.92 -> 0.90 mm as played; the recorded performance's
                        stabilised file 0.87x the unstabilised one instead of 0.60x; default off)
  --denoise-mm R        smooth the target's depth noise first (MLS quadric fit, radius R mm; 0: off);
                        default: on for depth images (7.5 mm, whatever the resolution), off for meshes
  --min-depth-mm D, --max-depth-mm D
                        depth data: drop readings outside [D, D] (e.g. the wall behind the face)
  --background-gap-mm G depth data: the subject ends at the first empty depth interval G mm deep behind
                        the nearest surface, and what lies behind it (a wall) is dropped, per frame
                        (default 50; 0: keep it)
  --fps F               frame rate of an image or scan take (default 30; recordings know theirs)
  --units U             unit of the mesh files (mm, cm, m); --source-units/--target-units
Exit code 0 when every frame registered, 2 when some frames failed (see the report), 1 on errors.
)";

struct FrameStatus {
  std::string name;
  bool ok = false;
  bool skipped = false;  // resumed from an earlier run
  double rms_mm = 0, inlier_fraction = 0, seconds = 0;
  int iterations = 0;
  int nodes_held = 0, nodes_partial = 0, nodes_free = 0;  // graph: the evidence test (not kept for resumed frames)
  bool rigid_answer = false;  // graph: nothing moved, the frame is the carried rigid tracker's answer
  bool second_pass = false;  // rewritten by --second-pass
  bool expression_smoothed = false;  // NAME.obj holds the smoothed expression (--smooth-expression)
  std::string message;
  std::optional<Eigen::Matrix4d> head_pose_mm;      // --stabilize: model to take, smoothed (NAME.head)
  std::optional<Eigen::Matrix4d> head_pose_own_mm;  //   the stabiliser's own for this frame (the status file)
};

// The automatic smoothing's cross-validation scores: [[sigma_frames, rms_mm], ...].
nlohmann::ordered_json cv_json(const std::vector<std::pair<double, double>>& cv) {
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const auto& [sigma, e] : cv) j.push_back({sigma, e});
  return j;
}

Status write_status(const std::string& path, const FrameStatus& f, const TrackState& s) {
  return write_file_atomically(path, [&](std::ostream& os) -> Status {
    os.precision(17);
    os << "meshreel-track-status 1\nstatus " << (f.ok ? "ok" : "failed") << "\nrms_mm " << f.rms_mm << "\ninliers "
       << f.inlier_fraction << "\niterations " << f.iterations << "\nseconds " << f.seconds << "\nT_rest";
    for (int i = 0; i < 16; ++i) os << ' ' << s.T_rest(i / 4, i % 4);
    os << "\nT_pose";
    for (int i = 0; i < 16; ++i) os << ' ' << s.T_pose(i / 4, i % 4);
    if (s.T_rigid) {
      os << "\nT_rigid";
      for (int i = 0; i < 16; ++i) os << ' ' << (*s.T_rigid)(i / 4, i % 4);
    }
    os << "\nnode_params " << s.node_params.size();
    for (Eigen::Index i = 0; i < s.node_params.size(); ++i) os << ' ' << s.node_params(i);
    if (f.head_pose_own_mm) {
      os << "\nhead_pose";
      for (int i = 0; i < 16; ++i) os << ' ' << (*f.head_pose_own_mm)(i / 4, i % 4);
    }
    if (f.expression_smoothed) os << "\nexpression_smoothed 1";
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
  bool complete = false, has_pose = false;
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
      if (!has_pose) s.T_pose = s.T_rest;  // a status written before T_pose was kept
    } else if (key == "T_pose") {
      for (int i = 0; i < 16; ++i) in >> s.T_pose(i / 4, i % 4);
      has_pose = true;
    } else if (key == "T_rigid") {
      Eigen::Matrix4d T;
      for (int i = 0; i < 16; ++i) in >> T(i / 4, i % 4);
      s.T_rigid = T;
    } else if (key == "node_params") {
      Eigen::Index n = 0;
      in >> n;
      if (n < 0 || n > 100000000) return false;
      s.node_params.resize(n);
      for (Eigen::Index i = 0; i < n; ++i) in >> s.node_params(i);
    } else if (key == "head_pose") {
      Eigen::Matrix4d T;
      for (int i = 0; i < 16; ++i) in >> T(i / 4, i % 4);
      f.head_pose_own_mm = T;
    } else if (key == "expression_smoothed") {
      int v = 0;
      in >> v;
      f.expression_smoothed = v != 0;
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

}  // namespace

int cmd_track(const Argv& argv) {
  Args args(argv,
            {"source", "targets", "method", "out-dir", "report", "max-rms-mm", "min-inliers", "intrinsics",
             "depth-scale", "init", "node-spacing-mm", "evidence-z", "temporal-weight", "denoise-mm", "units", "source-units", "target-units", "max-iterations",
             "metric", "correspondence", "max-dist-mm", "min-depth-mm", "max-depth-mm", "background-gap-mm", "fps", "second-pass-weight",
             "head-smooth-frames", "smooth-expression"},
            {"help", "resume", "stabilize", "no-stabilize", "no-color", "second-pass", "no-source-pose", "no-rigid-when-still", "no-measurement-refit",
             "keep-onsets"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const auto src_path = args.get("source");
  const auto tgt_spec = args.get("targets");
  const auto out_dir = args.get("out-dir");
  if (!src_path || !tgt_spec || !out_dir) throw UsageError("needs --source, --targets and --out-dir (see --help)");
  const RegisterMethod method = method_option(args, RegisterMethod::Graph);
  TrackParams tp;
  tp.plan = plan_from_args(args, method);
  tp.max_rms_mm = args.get_double("max-rms-mm", tp.max_rms_mm);
  tp.min_inlier_fraction = args.get_double("min-inliers", tp.min_inlier_fraction);
  tp.w_temporal = args.get_double("temporal-weight", tp.w_temporal);
  if (!(tp.w_temporal >= 0)) throw UsageError("--temporal-weight must be >= 0");
  tp.source_pose_candidate = !args.flag("no-source-pose");
  tp.rigid_when_nothing_moved = !args.flag("no-rigid-when-still");
  const bool second_pass = args.flag("second-pass");
  tp.second_pass_w_temporal = args.get_double("second-pass-weight", tp.second_pass_w_temporal);
  if (!(tp.second_pass_w_temporal >= 0)) throw UsageError("--second-pass-weight must be >= 0");
  if (second_pass && method != RegisterMethod::Graph) throw UsageError("--second-pass needs --method graph");
  // A smoothing width: "auto" (-1), else frames >= 0.
  const auto sigma_option = [&](const std::string& name, double fallback) {
    const auto v = args.get(name);
    if (!v || *v == "auto") return fallback;
    const double x = args.get_double(name, fallback);
    if (!(x >= 0)) throw UsageError("--" + name + " must be auto or >= 0 frames");
    return x;
  };
  HeadTrackSmoothParams smooth;
  smooth.sigma_frames = sigma_option("head-smooth-frames", smooth.sigma_frames);
  ExpressionSmoothParams expression_smooth;
  expression_smooth.sigma_frames = sigma_option("smooth-expression", expression_smooth.sigma_frames);
  if (args.flag("keep-onsets")) expression_smooth.kink_ratio = 4.0;
  if (!(tp.max_rms_mm > 0)) throw UsageError("--max-rms-mm must be > 0");
  if (!(tp.min_inlier_fraction >= 0 && tp.min_inlier_fraction <= 1)) throw UsageError("--min-inliers must be in [0, 1]");
  const bool resume = args.flag("resume");
  ReadMeshParams rp;
  rp.units = unit_option(args, "source-units");
  if (!rp.units) rp.units = unit_option(args, "units");
  auto src = read_mesh(*src_path, rp);
  if (!src) throw UsageError(src.error().message);
  if (src->mesh.num_vertices() < 4) throw UsageError(*src_path + ": source has fewer than 4 vertices");
  auto take = capture::open_take(*tgt_spec, take_params(args));
  if (!take) throw UsageError(take.error().message);
  const int64_t frame_count = (*take)->frame_count();
  std::error_code ec;
  fs::create_directories(*out_dir, ec);
  if (ec) throw UsageError(*out_dir + ": " + ec.message());
  const double s_src = mm_per_unit(src->file_unit);

  Tracker tracker(src->mesh, tp);
  // Stabilised by default (the frames in the model's frame, the head's pose beside them); --no-stabilize keeps
  // the take's frame. Depth data is in the camera's frame, which unstabilised frames then say in their header.
  if (args.flag("stabilize") && args.flag("no-stabilize")) throw UsageError("--stabilize and --no-stabilize contradict");
  const bool stabilize = !args.flag("no-stabilize");
  const bool camera_take = (*take)->kind() != capture::TakeKind::Scans;
  HeadStabilizer stabilizer(src->mesh.V);
  std::vector<FrameStatus> statuses;
  std::vector<std::optional<TrackState>> states(static_cast<size_t>(std::max<int64_t>(0, frame_count)));  // ok frames'
  ProgressBar bar("track");
  int failed = 0;
  // The stabilised frames of this run are held for smoothing the expression after the take; a take too long
  // to hold (over 4 GiB of vertices) is not smoothed, and says so before it starts.
  constexpr double kMaxHeldBytes = 4.0 * 1024 * 1024 * 1024;
  const double held_bytes = double(std::max<int64_t>(0, frame_count)) * double(src->mesh.num_vertices()) * 12.0;
  const bool smooth_expr = stabilize && expression_smooth.sigma_frames != 0 && held_bytes <= kMaxHeldBytes;
  if (stabilize && expression_smooth.sigma_frames != 0 && !smooth_expr)
    std::printf("%s: the expression will not be smoothed: %lld frames of %lld vertices are more than 4 GiB to hold; "
                "split the take, or pass --smooth-expression 0 to silence this\n",
                out_dir->c_str(), static_cast<long long>(frame_count), static_cast<long long>(src->mesh.num_vertices()));
  std::vector<MatrixX3f> expr(smooth_expr ? static_cast<size_t>(std::max<int64_t>(0, frame_count)) : 0);
  std::vector<std::optional<TrackState>> written(expr.size());  // the state in each frame's status file
  // A frame's result into its status and files: the OBJ (stabilised unless --no-stabilize), NAME.head, and the
  // status file last (what --resume trusts).
  const auto emit = [&](FrameStatus& fst, const TrackFrameResult& r, HeadStabilizer& stab, size_t k) {
    fst.ok = r.ok;
    fst.rms_mm = r.rms_mm;
    fst.inlier_fraction = r.inlier_fraction;
    fst.iterations = r.iterations;
    fst.nodes_held = r.nodes_held;
    fst.nodes_partial = r.nodes_partial;
    fst.nodes_free = r.nodes_free;
    fst.rigid_answer = r.rigid_answer;
    fst.seconds = r.seconds;
    fst.message = r.message;
    const std::string obj = (fs::path(*out_dir) / (fst.name + ".obj")).string();
    const std::string stf = (fs::path(*out_dir) / (fst.name + ".status")).string();
    MatrixX3f V = r.V;
    if (fst.ok && stabilize) {
      auto st = stab.add(r.V);
      if (!st) throw UsageError(st.error().message);
      V = std::move(st->V);
      if (k < expr.size()) expr[k] = V;
      fst.expression_smoothed = false;
      fst.head_pose_mm = fst.head_pose_own_mm = st->T_frame_model;
      const std::string head = (fs::path(*out_dir) / (fst.name + ".head")).string();
      if (Status s = write_transform(head, st->T_frame_model, "head pose, model to take (mm): meshreel track --stabilize");
          !s)
        throw UsageError(s.error().message);
    }
    if (fst.ok) {
      if (Status s = write_like_source(obj, *src_path, *src, V, !stabilize && camera_take); !s)
        throw UsageError(s.error().message);
    }
    if (Status s = write_status(stf, fst, r.state); !s) throw UsageError(s.error().message);
    if (k < written.size()) written[k] = r.state;
  };
  for (int64_t k = 0; k < frame_count; ++k) {
    FrameStatus fst;
    fst.name = (*take)->frame_name(k);
    const std::string obj = (fs::path(*out_dir) / (fst.name + ".obj")).string();
    const std::string stf = (fs::path(*out_dir) / (fst.name + ".status")).string();
    bar.update(double(k) / double(frame_count), fst.name);
    if (resume) {
      FrameStatus old;
      TrackState st;
      old.name = fst.name;
      if (read_status(stf, old, st) && (!old.ok || fs::exists(obj))) {
        old.skipped = true;
        if (old.ok) {
          tracker.resume(st), states[static_cast<size_t>(k)] = st;
          if (static_cast<size_t>(k) < written.size()) written[static_cast<size_t>(k)] = st;
        }
        else ++failed;
        // The frame's own pose (a status written before it was kept: the .head file's) for smoothing again.
        if (old.ok && stabilize && !old.head_pose_own_mm) {
          if (auto T = read_transform((fs::path(*out_dir) / (fst.name + ".head")).string())) old.head_pose_own_mm = *T;
        }
        old.head_pose_mm = old.head_pose_own_mm;
        statuses.push_back(old);
        if (auto sk = (*take)->skip(); !sk) throw UsageError(sk.error().message);
        continue;
      }
    }
    auto frame = (*take)->next();
    if (!frame) throw UsageError(frame.error().message);
    if (!*frame) break;  // the recording ended early
    const capture::TakeFrame& tgt = **frame;
    if (!tracker.last_good()) {
      // The first frame's start: --init in the files' units, else the automatic orientation search.
      if (auto p = args.get("init")) {
        auto T = read_transform(*p);
        if (!T) throw UsageError(T.error().message);
        TrackParams first = tp;
        first.plan.start.kind = StartKind::Given;
        first.plan.start.T_target_source_mm = transform_to_mm(*T, s_src, tgt.mm_per_unit);
        tracker = Tracker(src->mesh, first);
      }
    }
    const double k0 = double(k) / double(frame_count), k1 = double(k + 1) / double(frame_count);
    const TrackFrameResult r = tracker.track(tgt.target, [&](double f, std::string_view) {
      bar.update(k0 + (k1 - k0) * f, fst.name);
      return true;
    });
    emit(fst, r, stabilizer, static_cast<size_t>(k));
    if (!fst.ok) ++failed;
    else states[static_cast<size_t>(k)] = r.state;
    statuses.push_back(fst);
  }
  nlohmann::ordered_json head_smoothing;  // null unless the head track was smoothed
  if (second_pass) {
    // Every frame again, tied to its neighbours' first-pass maps (retrack_frame); the take is read a second
    // time. A frame whose second pass fails keeps its first-pass files.
    auto again = capture::open_take(*tgt_spec, take_params(args));
    if (!again) throw UsageError(again.error().message);
    HeadStabilizer stabilizer2(src->mesh.V);
    for (size_t k = 0; k < statuses.size(); ++k) {
      bar.update(double(k) / double(statuses.size()), "second pass: " + statuses[k].name);
      if (!states[k]) {
        if (auto sk = (*again)->skip(); !sk) throw UsageError(sk.error().message);
        continue;
      }
      auto frame = (*again)->next();
      if (!frame) throw UsageError(frame.error().message);
      if (!*frame) break;
      const TrackState* before = k > 0 && states[k - 1] ? &*states[k - 1] : nullptr;
      const TrackState* after = k + 1 < states.size() && states[k + 1] ? &*states[k + 1] : nullptr;
      if (!before || !after) continue;  // an end of the take (or next to a failed frame): stays as tracked
      const double k0 = double(k) / double(statuses.size()), k1 = double(k + 1) / double(statuses.size());
      const TrackFrameResult r = retrack_frame(src->mesh, tp, (**frame).target, *states[k], before, after,
                                               [&](double f, std::string_view) {
                                                 bar.update(k0 + (k1 - k0) * f, "second pass: " + statuses[k].name);
                                                 return true;
                                               });
      if (!r.ok) {
        statuses[k].message += "; second pass " + r.message + " (the first pass's result is kept)";
        continue;
      }
      emit(statuses[k], r, stabilizer2, k);
      statuses[k].second_pass = true;
      statuses[k].skipped = false;
    }
  }
  if (stabilize) {
    // The head track smoothed over the take (smooth_head_track; sigma 0: as estimated); frames without a pose
    // split it. Every NAME.head is written again, so that a resumed take's files follow this run's setting.
    std::vector<Eigen::Matrix4d> poses;
    std::vector<uint8_t> valid;
    for (const FrameStatus& f : statuses) {
      poses.push_back(f.ok && f.head_pose_own_mm ? *f.head_pose_own_mm : Eigen::Matrix4d::Identity());
      valid.push_back(f.ok && f.head_pose_own_mm ? 1 : 0);
    }
    const Eigen::Vector3d centre = src->mesh.V.cast<double>().colwise().mean().transpose();
    auto sm = smooth_head_track(poses, centre, smooth, valid);
    if (!sm) throw UsageError(sm.error().message);
    for (size_t k = 0; k < statuses.size(); ++k) {
      if (!valid[k]) continue;
      statuses[k].head_pose_mm = sm->T_frame_model[k];
      const std::string head = (fs::path(*out_dir) / (statuses[k].name + ".head")).string();
      if (Status s = write_transform(head, sm->T_frame_model[k],
                                     sm->sigma_frames > 0
                                         ? "head pose, model to take (mm), smoothed: meshreel track --stabilize"
                                         : "head pose, model to take (mm): meshreel track --stabilize");
          !s)
        throw UsageError(s.error().message);
    }
    if (sm->sigma_frames > 0)
      head_smoothing = {{"sigma_frames", sm->sigma_frames},
                      {"automatic", smooth.sigma_frames < 0},
                      {"cross_validation_mm", cv_json(sm->cv_mm)},
                      {"frames_smoothed", sm->smoothed},
                      {"frames_kept", sm->kept},
                      {"mean_correction_deg", sm->mean_correction_deg},
                      {"max_correction_deg", sm->max_correction_deg},
                      {"mean_correction_mm", sm->mean_correction_mm},
                      {"max_correction_mm", sm->max_correction_mm}};
  }
  nlohmann::ordered_json expression_smoothing;  // null unless the expression was smoothed
  if (smooth_expr) {
    // Resumed frames come from their files (an earlier run's smoothed ones only as neighbours: smoothing them
    // again would smooth twice); frames without a shape split the take.
    std::vector<uint8_t> valid(statuses.size(), 0), rewrite(statuses.size(), 0);
    const int64_t nv = src->mesh.num_vertices();
    for (size_t k = 0; k < statuses.size() && k < expr.size(); ++k) {
      if (!statuses[k].ok) continue;
      if (expr[k].rows() == 0) {
        const std::string obj = (fs::path(*out_dir) / (statuses[k].name + ".obj")).string();
        auto m = read_mesh(obj, rp);
        if (!m) throw UsageError(m.error().message);
        if (m->mesh.num_vertices() != nv)
          throw UsageError(obj + ": " + std::to_string(m->mesh.num_vertices()) + " vertices, the source " +
                           std::to_string(nv) + " (not this take's frame)");
        expr[k] = m->mesh.V;
      }
      valid[k] = 1;
      rewrite[k] = !(statuses[k].skipped && statuses[k].expression_smoothed);
    }
    bar.update(1.0, "smoothing the expression");
    auto es = smooth_expression(expr, expression_smooth, valid);
    if (!es) throw UsageError(es.error().message);
    int rewritten = 0;
    if (es->sigma_frames > 0) {
      for (size_t k = 0; k < statuses.size() && k < expr.size(); ++k) {
        if (!valid[k] || !rewrite[k] || !written[k]) continue;
        const std::string obj = (fs::path(*out_dir) / (statuses[k].name + ".obj")).string();
        const std::string stf = (fs::path(*out_dir) / (statuses[k].name + ".status")).string();
        if (Status st = write_like_source(obj, *src_path, *src, es->frames[k], false); !st)
          throw UsageError(st.error().message);
        statuses[k].expression_smoothed = true;
        if (Status st = write_status(stf, statuses[k], *written[k]); !st) throw UsageError(st.error().message);
        ++rewritten;
      }
    }
    expression_smoothing = {{"sigma_frames", es->sigma_frames},
                            {"automatic", expression_smooth.sigma_frames < 0},
                            {"cross_validation_mm", cv_json(es->cv_mm)},
                            {"frames_rewritten", rewritten},
                            {"rms_correction_mm", es->rms_correction_mm},
                            {"max_correction_mm", es->max_correction_mm},
                            {"one_sided_vertex_frames", es->one_sided}};
  }
  bar.finish();
  int done = 0;
  for (const auto& f : statuses) done += f.ok;
  std::printf("%s: %d of %lld frames registered (%d failed) into %s\n", src_path->c_str(), done, static_cast<long long>(frame_count), failed,
              out_dir->c_str());
  for (const auto& f : statuses)
    if (!f.ok) std::printf("  %s: %s\n", f.name.c_str(), f.message.c_str());
  if (auto rpath = args.get("report")) {
    nlohmann::ordered_json list = nlohmann::ordered_json::array();
    for (const auto& f : statuses)
      list.push_back({{"name", f.name},
                      {"status", f.ok ? "ok" : "failed"},
                      {"resumed", f.skipped},
                      {"second_pass", f.second_pass},
                      {"rms_mm", f.rms_mm},
                      {"inlier_fraction", f.inlier_fraction},
                      {"iterations", f.iterations},
                      {"evidence", {{"nodes_held", f.nodes_held}, {"nodes_partial", f.nodes_partial},
                                    {"nodes_free", f.nodes_free}, {"rigid_answer", f.rigid_answer}}},
                      {"seconds", f.seconds},
                      {"head_pose_mm", f.head_pose_mm ? matrix_json(*f.head_pose_mm) : nlohmann::ordered_json()},
                      {"head_pose_own_mm", f.head_pose_own_mm ? matrix_json(*f.head_pose_own_mm) : nlohmann::ordered_json()},
                      {"message", f.message}});
    write_report(*rpath, {{"source", *src_path},
                          {"method", method_name(method)},
                          {"frame", stabilize ? "model (stabilised; head_pose_mm per frame)" : "take (camera)"},
                          {"frames_ok", done},
                          {"frames_failed", failed},
                          {"head_track_smoothing", head_smoothing},
                          {"expression_smoothing", expression_smoothing},
                          {"frames", list}});
  }
  return failed > 0 ? 2 : 0;
}

}  // namespace meshreel::cli
