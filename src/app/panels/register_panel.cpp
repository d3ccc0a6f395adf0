// The Register tab: the base model onto one scan (Run, Step) or through a whole take (Track), both through the
// one registration pipeline in core (register_pipeline.h), on the worker.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cfloat>
#include <cstdio>
#include <filesystem>
#include <utility>
#include <vector>

#include "panels.h"

namespace meshreel::app {

namespace {

// A combo over the assets that have geometry; keeps the choice by id so renames and removals are safe.
void pick_geometry(const char* label, const Workspace& ws, std::optional<uint64_t>& choice, bool meshes_only) {
  const Asset* current = choice ? ws.find(*choice) : nullptr;
  if (current == nullptr) choice.reset();
  if (ImGui::BeginCombo(label, current ? current->name.c_str() : "(choose)")) {
    for (const Asset& a : ws.assets()) {
      if (a.mesh() == nullptr && (meshes_only || a.point_cloud() == nullptr)) continue;
      if (ImGui::Selectable(a.name.c_str(), choice == a.id)) choice = a.id;
    }
    ImGui::EndCombo();
  }
}

std::shared_ptr<const Mesh> source_mesh(const Asset& a) {
  if (auto* m = std::get_if<std::shared_ptr<const Mesh>>(&a.data)) return *m;
  auto mesh = std::make_shared<Mesh>();
  if (const Mesh* t = a.mesh()) *mesh = *t;  // an animation's topology
  if (const PointCloud* c = a.point_cloud()) mesh->V = c->P;
  return mesh;
}

std::optional<RegisterTargetData> target_data(const Asset& a) {
  if (auto* m = std::get_if<std::shared_ptr<const Mesh>>(&a.data)) return RegisterTargetData(*m);
  if (auto* c = std::get_if<std::shared_ptr<const PointCloud>>(&a.data)) return RegisterTargetData(*c);
  if (const Mesh* t = a.mesh()) return RegisterTargetData(std::make_shared<const Mesh>(*t));
  return std::nullopt;
}

MatrixX3d stack(const std::vector<Eigen::Vector3f>& points, size_t count) {
  MatrixX3d m(static_cast<Eigen::Index>(count), 3);
  for (size_t i = 0; i < count; ++i) m.row(static_cast<Eigen::Index>(i)) = points[i].cast<double>().transpose();
  return m;
}

constexpr const char* kMethodLabels[] = {"rigid (ICP)", "affine", "RBF (thesis)", "deformation graph"};
constexpr const char* kStartLabels[] = {"automatic orientation", "centroid", "given", "landmarks"};

}  // namespace

const Asset* RegisterPanel::source_asset(const Workspace& ws) const { return source ? ws.find(*source) : nullptr; }

std::optional<uint64_t> RegisterPanel::start_run(PanelContext& ctx, int max_steps) {
  Workspace& ws = ctx.workspace;
  const Asset* src = source_asset(ws);
  const Asset* tgt = target ? ws.find(*target) : nullptr;
  if (!src || !tgt) {
    ctx.log.error(std::string("Register: choose ") + (!src ? "a source (the base model)" : "a target (a scan)"));
    return std::nullopt;
  }
  if (src == tgt) {
    ctx.log.error("Register: the source and the target must differ");
    return std::nullopt;
  }
  if (job_running(ctx.jobs, job)) return std::nullopt;
  // Another source, target or setting means another solve.
  if (session && (src->id != session_source || tgt->id != session_target)) session.reset();
  if (!session || session->done()) {
    RegisterSettings s = settings;
    const size_t pairs = std::min(source_landmarks.size(), target_landmarks.size());
    if (s.plan.start.kind == StartKind::Landmarks) {
      if (pairs < 3) {
        ctx.log.error("Register: a landmark start needs 3 or more pairs (" + std::to_string(pairs) + " picked)");
        return std::nullopt;
      }
      s.plan.start.source_landmarks_mm = stack(source_landmarks, pairs);
      s.plan.start.target_landmarks_mm = stack(target_landmarks, pairs);
    }
    auto t = target_data(*tgt);
    if (!t) {
      ctx.log.error("Register: " + tgt->name + " has no geometry to register onto");
      return std::nullopt;
    }
    session_source = src->id;
    session_target = tgt->id;
    session = std::make_shared<RegisterSession>(source_mesh(*src), *t, s, src->id, tgt->id,
                                                src->name + " on " + tgt->name + " (" + method_name(s.plan.method) + ")");
  }
  job = ctx.jobs.submit((max_steps == 1 ? "Step " : "Register ") + session->name(), make_register_job(session, max_steps));
  return job;
}

std::optional<uint64_t> RegisterPanel::start_track(PanelContext& ctx) {
  Workspace& ws = ctx.workspace;
  const Asset* src = source_asset(ws);
  if (!src || !src->mesh()) {
    ctx.log.error("Track: choose a source (the base model)");
    return std::nullopt;
  }
  if (job_running(ctx.jobs, track_job)) return std::nullopt;
  TakeInput in;
  std::string what;
  const Asset* take = take_asset ? ws.find(*take_asset) : nullptr;
  if (take && take->take()) {
    in.store = std::get<std::shared_ptr<const TakeFrames>>(take->data);
    what = take->name;
  } else if (!take_path.empty()) {
    in.spec = take_path;
    in.params.units = take_units;
    CameraIntrinsics K;
    K.fx = take_intrinsics[0];
    K.fy = take_intrinsics[1];
    K.cx = take_intrinsics[2];
    K.cy = take_intrinsics[3];
    // The intrinsics fields are for depth images; a recording knows its own (and the fields' defaults would
    // distort it).
    const std::string ext = std::filesystem::path(take_path).extension().string();
    if (ext != ".oni" && ext != ".ONI") in.params.intrinsics = K;
    in.params.depth_units_per_metre = take_units_per_metre;
    in.params.min_depth_mm = take_min_depth_mm;
    in.params.max_depth_mm = take_max_depth_mm;
    in.params.background_gap_mm = settings.background_gap_mm;
    in.params.fps = take_fps;
    // Depth data is denoised by default (automatic radius); scans only when the field asks for it.
    in.params.target = settings.target.denoise_radius_mm > 0 ? settings.target : TargetParams{};
    what = std::filesystem::path(take_path).filename().string();
  } else {
    ctx.log.error("Track: choose a take (a take asset from Capture's Generate meshes, or a recording, folder or glob)");
    return std::nullopt;
  }
  live = std::make_shared<TrackLive>();
  live_seen = 0;
  preview_asset.reset();
  const std::string name = src->name + " tracked on " + what + " (" + method_name(settings.plan.method) + ")";
  track_job = ctx.jobs.submit("Track " + name, make_track_job(source_mesh(*src), std::move(in), settings, name, live));
  return track_job;
}

void RegisterPanel::update_preview(PanelContext& ctx) {
  if (!live) return;
  std::shared_ptr<const Mesh> newest;
  std::shared_ptr<const ColorImage> color;
  {
    std::lock_guard lock(live->mutex);
    if (live->version == live_seen) return;
    live_seen = live->version;
    newest = live->newest;
    color = live->newest_color;
  }
  // The colour the texture term matches against, shown beside the plot (GL: the UI thread, here).
  if (color && !color->empty()) {
    std::vector<uint8_t> rgba(color->rgb.size() / 3 * 4, 255);
    for (size_t i = 0; i * 3 < color->rgb.size(); ++i) std::copy_n(color->rgb.data() + i * 3, 3, rgba.data() + i * 4);
    color_texture = std::make_unique<render::Texture2D>(render::Texture2D::from_rgba(color->width, color->height, rgba, false));
  } else {
    color_texture.reset();
  }
  if (!newest) return;
  Workspace& ws = ctx.workspace;
  const bool running = job_running(ctx.jobs, track_job);
  if (preview_asset && ws.find(*preview_asset)) {
    ws.set_data(*preview_asset, newest);
  } else if (running) {
    Asset a;
    a.name = "tracking: newest frame";
    a.data = newest;
    a.coloring = Coloring::Scalar;
    preview_asset = ws.add(std::move(a));
    if (source) ws.set_visible(*source, false);
  }
}

void RegisterPanel::Draw(PanelContext& ctx) {
  Workspace& ws = ctx.workspace;
  const bool busy = job_running(ctx.jobs, job);
  if (!busy) job.reset();
  const bool tracking = job_running(ctx.jobs, track_job);
  update_preview(ctx);
  // The preview is a stand-in while the job runs; the animation asset replaces it.
  if (!tracking && preview_asset) {
    ws.remove(*preview_asset);
    preview_asset.reset();
  }

  ImGui::SetNextItemWidth(200.0f);
  pick_geometry("model (source)", ws, source, false);
  ImGui::RadioButton("one scan", reinterpret_cast<int*>(&target_mode), static_cast<int>(TargetMode::Scan));
  ImGui::SameLine();
  ImGui::RadioButton("a take (track)", reinterpret_cast<int*>(&target_mode), static_cast<int>(TargetMode::Take));
  if (target_mode == TargetMode::Scan) {
    ImGui::SetNextItemWidth(200.0f);
    pick_geometry("scan (target)", ws, target, false);
  } else {
    const Asset* t = take_asset ? ws.find(*take_asset) : nullptr;
    if (!t) take_asset.reset();
    if (!t && take_path.empty()) {  // the newest take in the store (Capture's Generate meshes) by default
      for (const Asset& a : ws.assets()) {
        if (a.take()) t = &a;
      }
      if (t) take_asset = t->id;
    }
    ImGui::SetNextItemWidth(200.0f);
    if (ImGui::BeginCombo("take", t ? t->name.c_str() : take_path.empty() ? "(choose)" : "(the path below)")) {
      if (ImGui::Selectable("(the path below)", !take_asset)) take_asset.reset();
      for (const Asset& a : ws.assets()) {
        if (a.take() && ImGui::Selectable(a.name.c_str(), take_asset == a.id)) take_asset = a.id;
      }
      ImGui::EndCombo();
    }
    tip("a take from Capture's Generate meshes, or a recording / folder / glob typed below");
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::InputTextWithHint("##take_path", ".oni, folder, or glob (scans/*.ply, depth/*.png)", &take_path);
    if (!take_path.empty() && !take_asset) {
      int unit = take_units ? static_cast<int>(*take_units) + 1 : 0;
      ImGui::SetNextItemWidth(140.0f);
      if (ImGui::Combo("scan units", &unit, "guess\0mm\0cm\0m\0"))
        take_units = unit == 0 ? std::nullopt : std::optional<Unit>(static_cast<Unit>(unit - 1));
      ImGui::SetNextItemWidth(200.0f);
      ImGui::InputFloat4("fx fy cx cy", take_intrinsics, "%.1f");
      tip("depth images: the camera's intrinsics in pixels (recordings know theirs)");
      ImGui::SetNextItemWidth(100.0f);
      ImGui::InputDouble("depth units / m", &take_units_per_metre, 0, 0, "%.0f");
      ImGui::SetNextItemWidth(100.0f);
      ImGui::InputDouble("max depth mm", &take_max_depth_mm, 0, 0, "%.0f");
      tip("depth data: readings farther than this are dropped (the wall behind the face)");
    }
    ImGui::SetNextItemWidth(100.0f);
    if (ImGui::InputDouble("background gap mm", &settings.background_gap_mm, 0, 0, "%.0f"))
      settings.background_gap_mm = std::max(0.0, settings.background_gap_mm);
    tip("depth data and take assets: per frame, the subject ends at the first empty depth interval this deep\n"
        "behind the nearest surface, and what lies behind it (a wall, the room) is dropped; 0: keep it");
  }

  int method = static_cast<int>(settings.plan.method);
  ImGui::SetNextItemWidth(200.0f);
  if (ImGui::Combo("method", &method, kMethodLabels, IM_ARRAYSIZE(kMethodLabels))) {
    settings.plan.method = static_cast<RegisterMethod>(method);
    session.reset();
  }
  tip("every method starts with the rigid stage (point-to-plane ICP from the start below); then\n"
      "affine: one global affine map; RBF: the thesis's local rigid fits at control points, interpolated;\n"
      "graph: embedded deformation (Sumner 2007, Li 2008).");
  int start = static_cast<int>(settings.plan.start.kind);
  ImGui::SetNextItemWidth(200.0f);
  if (ImGui::Combo("start", &start, kStartLabels, IM_ARRAYSIZE(kStartLabels))) {
    settings.plan.start.kind = static_cast<StartKind>(start);
    session.reset();
  }
  tip("automatic: the best of the 24 axis-aligned orientations (the model may face another way than the scan);\n"
      "centroid: centroid onto centroid, as loaded; given: identity (the model is in place already);\n"
      "landmarks: 3+ pairs clicked below (Kabsch)");

  if (ImGui::TreeNode("parameters")) {
    RigidIcpParams& rigid = settings.plan.rigid;
    int metric = static_cast<int>(rigid.metric);
    ImGui::SetNextItemWidth(140.0f);
    if (ImGui::Combo("rigid metric", &metric, "point-to-point\0point-to-plane\0")) rigid.metric = static_cast<IcpMetric>(metric);
    tip("point-to-plane converges in far fewer iterations on smooth surfaces");
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputInt("rigid max iterations", &rigid.max_iterations);
    tip("the thesis recommends 200");
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputDouble("RMS change tol mm", &rigid.rms_change_tolerance_mm, 0, 0, "%.1e");
    ImGui::Checkbox("refine pose on measurements", &settings.plan.refine_on_measurements);
    tip("tracking a recording, a folder of depth images or a take made from one: after ICP, each frame's pose is refined on the\n"
        "measured points (not the denoised ones), each weighted by the sensor's noise along the surface's\n"
        "normal; the neutral face lands about a third nearer its true pose (docs/registration.md)");
    switch (settings.plan.method) {
      case RegisterMethod::Rigid: break;
      case RegisterMethod::Affine:
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("affine max iterations", &settings.plan.affine.max_iterations);
        break;
      case RegisterMethod::Rbf:
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("control fraction", &settings.plan.rbf.control_fraction, 0, 0, "%.3f");
        tip("alpha: share of the source points used as control points (default 10%)");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("control radius", &settings.plan.rbf.control_radius_fraction, 0, 0, "%.3f");
        tip("beta: no two control points closer than this fraction of the largest extent (default 1%)");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("outer iterations", &settings.plan.rbf.outer_iterations);
        break;
      case RegisterMethod::Graph:
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("node spacing mm", &settings.plan.graph.node_spacing_mm, 0, 0, "%.1f");
        tip("graph nodes are at least this far apart on the surface");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("graph max iterations", &settings.plan.graph.max_iterations);
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("w rigid start", &settings.plan.graph.w_rigid_start, 0, 0, "%.3g");
        tip("stiffness starts high and is divided by 10 after each stage, down to its floor");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("w smooth start", &settings.plan.graph.w_smooth_start, 0, 0, "%.3g");
        {
          bool color = settings.plan.graph.texture.w_texture > 0;
          if (ImGui::Checkbox("use colour (texture term)", &color))
            settings.plan.graph.texture.w_texture = color ? TextureTermParams{}.w_texture : 0.0;
          tip("where the take has colour registered to its depth (a take folder, an RGB-D folder) and the\n"
              "source has UVs and a texture: optical flow from the source's texture to the colour image lets\n"
              "the graph follow skin that slides along the surface (a jaw opening, lips pulled sideways)");
        }
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("evidence z start", &settings.plan.graph.evidence_z_start, 0, 0, "%.2f");
        tip("a node keeps the rigid answer where that fits the measured points to within their noise: its\n"
            "misfit stands less than this many standard deviations above the noise (depth-image targets)");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("evidence z full", &settings.plan.graph.evidence_z_full, 0, 0, "%.2f");
        tip("... and keeps all of the fit's change above this many; in between, a share (0: no test, every\n"
            "node free: a still face then follows the sensor's noise)");
        break;
    }
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputDouble("denoise target mm", &settings.target.denoise_radius_mm, 0, 0, "%.1f");
    tip("MLS-smooth a raw scan's depth noise before fitting (radius in mm, 0: off; takes of depth data\n"
        "denoise automatically at 7.5 mm); 5-8 mm suits a raw Kinect-class frame at any resolution");
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputDouble("max pair dist mm", &rigid.correspondence.max_correspondence_dist_mm, 0, 0, "%.1f");
    tip("pairs further apart are rejected (0: no fixed cap; an adaptive cap still applies)");
    settings.plan.affine.correspondence.max_correspondence_dist_mm =
        settings.plan.rbf.correspondence.max_correspondence_dist_mm =
            settings.plan.graph.correspondence.max_correspondence_dist_mm =
                rigid.correspondence.max_correspondence_dist_mm;
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputDouble("track: max RMS mm", &settings.track.max_rms_mm, 0, 0, "%.2f");
    tip("a tracked frame whose RMS exceeds this fails: it is marked, and tracking goes on from the last good frame");
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputDouble("track: min inliers", &settings.track.min_inlier_fraction, 0, 0, "%.2f");
    if (settings.plan.method == RegisterMethod::Graph) {
      ImGui::SetNextItemWidth(140.0f);
      ImGui::InputDouble("track: temporal weight", &settings.track.w_temporal, 0, 0, "%.3g");
      tip("ties each frame's graph to the previous frame's, so sensor noise does not make the animation\n"
          "shimmer; motion beyond the temporal scale passes (0: every frame on its own)");
      ImGui::SetNextItemWidth(140.0f);
      ImGui::InputDouble("track: temporal scale mm", &settings.plan.graph.temporal_scale_mm, 0, 0, "%.2f");
      ImGui::Checkbox("track: weigh the model's own pose", &settings.track.source_pose_candidate);
      tip("each frame, the base model fitted rigidly as it is is weighed against the pose carried from the\n"
          "last frame's shape; the one that explains more of the face becomes the rigid answer the graph\n"
          "holds still parts at (keeps the pose from drifting after a large expression)");
      ImGui::Checkbox("track: the rigid answer where nothing moved", &settings.track.rigid_when_nothing_moved);
      tip("a frame where no part of the face moved clearly beyond the sensor's noise (the evidence test\n"
          "freed no node) is the rigid tracker's own answer, carried alongside: the graph is then exactly\n"
          "rigid tracking there instead of another, equally noisy estimate of the same pose");

    }
    ImGui::TreePop();
  }

  // Landmarks: clicks in the view land in ctx.view.picks while picking is on.
  if (target_mode == TargetMode::Scan) {
    ImGui::Text("landmarks: %zu source, %zu target", source_landmarks.size(), target_landmarks.size());
    ImGui::RadioButton("no picking", reinterpret_cast<int*>(&picking), static_cast<int>(Picking::Off));
    ImGui::SameLine();
    ImGui::RadioButton("pick on source", reinterpret_cast<int*>(&picking), static_cast<int>(Picking::Source));
    ImGui::SameLine();
    ImGui::RadioButton("on target", reinterpret_cast<int*>(&picking), static_cast<int>(Picking::Target));
    if (ImGui::SmallButton("clear landmarks")) {
      source_landmarks.clear();
      target_landmarks.clear();
    }
  } else {
    picking = Picking::Off;
  }
  ctx.view.pick_asset.reset();
  if (picking == Picking::Source && source) ctx.view.pick_asset = source;
  if (picking == Picking::Target && target) ctx.view.pick_asset = target;
  for (const Pick& p : std::exchange(ctx.view.picks, {})) {
    if (p.asset == source && picking == Picking::Source) source_landmarks.push_back(p.point);
    if (p.asset == target && picking == Picking::Target) target_landmarks.push_back(p.point);
  }
  ctx.view.markers.clear();
  for (const auto& p : source_landmarks) ctx.view.markers.emplace_back(p, 0);
  for (const auto& p : target_landmarks) ctx.view.markers.emplace_back(p, 1);

  if (target_mode == TargetMode::Scan) {
    const Asset* src = source_asset(ws);
    const Asset* tgt = target ? ws.find(*target) : nullptr;
    if (session && !busy && (!src || !tgt || src->id != session_source || tgt->id != session_target)) session.reset();
    ImGui::BeginDisabled(!src || !tgt || src == tgt || busy || tracking);
    if (ImGui::Button("Run")) start_run(ctx, 0);
    tip("the pipeline to the end on the worker: start, rigid stage, method");
    ImGui::SameLine();
    if (ImGui::Button("Step")) start_run(ctx, 1);
    tip("one iteration (on the worker)");
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!busy);
    if (ImGui::Button("Cancel")) ctx.jobs.cancel(*job);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(busy || !session);
    if (ImGui::Button("Reset")) session.reset();
    ImGui::EndDisabled();
    if (src == tgt && src) ImGui::TextDisabled("source and target must differ");
  } else {
    ImGui::Checkbox("stabilise the head", &settings.stabilize);
    tip("remove the head's rigid motion from every frame: the animation comes out in the base model's frame\n"
        "(what an animator expects, and fewer PCA components), the head's pose per frame kept as its own\n"
        "track (Play shows it on request; .3ba v1 and glTF carry it)");
    // A smoothing width: automatic (the cross-validated choice, -1) or frames (0: off).
    const auto sigma_field = [&](const char* label, const char* auto_id, double& sigma) {
      bool automatic = sigma < 0;
      if (ImGui::Checkbox(auto_id, &automatic)) sigma = automatic ? -1.0 : 1.0;
      ImGui::SameLine();
      ImGui::BeginDisabled(automatic);
      float s = automatic ? 0.0f : static_cast<float>(sigma);
      ImGui::SetNextItemWidth(110);
      if (ImGui::DragFloat(label, &s, 0.05f, 0.0f, 10.0f, automatic ? "auto" : "%.1f frames") && !automatic)
        sigma = std::max(0.0f, s);
      ImGui::EndDisabled();
    };
    ImGui::BeginDisabled(!settings.stabilize);
    sigma_field("smooth head track", "auto##head_smooth", settings.head_smooth.sigma_frames);
    ImGui::EndDisabled();
    tip("after the take, each frame's head pose becomes a local quadratic fit of the poses around it (sigma in\n"
        "frames; 0: off; auto: the width that best predicts each frame from its neighbours, by cross-validation):\n"
        "a head moves smoothly, and the per-frame estimate's noise is most of a take's jitter. Failed frames keep\n"
        "their pose");
    ImGui::BeginDisabled(!settings.stabilize);
    sigma_field("smooth expression", "auto##expression_smooth", settings.expression_smooth.sigma_frames);
    ImGui::EndDisabled();
    tip("after the take, each vertex's path through the stabilised frames becomes the same local quadratic fit:\n"
        "the sensor's noise stops making the face shimmer, while an expression that rises and falls keeps its\n"
        "path (auto: chosen by cross-validation over every vertex)");
    ImGui::BeginDisabled(!settings.stabilize || settings.expression_smooth.sigma_frames == 0);
    bool keep_onsets = settings.expression_smooth.kink_ratio > 0;
    if (ImGui::Checkbox("keep onsets", &keep_onsets)) settings.expression_smooth.kink_ratio = keep_onsets ? 4.0 : 0.0;
    ImGui::EndDisabled();
    tip("smoothing the expression, keep a sudden onset (a jaw that opens within 3 frames) where it is instead of\n"
        "spreading it onto the frames beside it; sharper onsets can make the compressed file larger\n"
        "(docs/registration.md, \"Keeping the onsets\")");
    ImGui::BeginDisabled(settings.plan.method != RegisterMethod::Graph);
    ImGui::Checkbox("second pass over the take", &settings.second_pass);
    ImGui::EndDisabled();
    tip("deformation graph: after the take, register every frame again, tied to the mean of the frames before\n"
        "and after it (no lag), so the sensor's noise does not make the animation jitter; twice the time");
    ImGui::BeginDisabled(!source_asset(ws) || tracking || busy);
    if (ImGui::Button("Track")) start_track(ctx);
    tip("register the model onto every frame in order, each from the last good one (on the worker)");
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!tracking);
    if (ImGui::Button("Cancel##track")) ctx.jobs.cancel(*track_job);
    tip("stop after the current frame; the frames done so far stay as an animation");
    ImGui::EndDisabled();
    if (tracking) {
      for (const JobStatus& st : ctx.jobs.active()) {
        if (st.id == *track_job) ImGui::ProgressBar(static_cast<float>(st.fraction), ImVec2(-1.0f, 0.0f), st.stage.c_str());
      }
    }
    draw_track_plot(ctx);
    return;
  }

  // The result of the session (or the selected registered asset).
  const Asset* res = session && session->result_asset_id ? ws.find(session->result_asset_id) : nullptr;
  if (!res && ws.selected()) {
    const Asset* a = ws.find(*ws.selected());
    if (a && a->registration) res = a;
  }
  if (!res || !res->registration) return;
  const RegistrationInfo& info = *res->registration;
  ImGui::Separator();
  ImGui::Text("%s: %s, %d iterations%s", res->name.c_str(), info.method.c_str(), info.iterations,
              info.done ? (info.converged ? ", converged" : ", stopped") : "");
  if (!info.start.empty()) ImGui::TextDisabled("start: %s", info.start.c_str());
  if (!info.rms_history_mm.empty()) {
    std::vector<float> rms(info.rms_history_mm.begin(), info.rms_history_mm.end());
    char overlay[64];
    std::snprintf(overlay, sizeof overlay, "RMS %.4g mm", rms.back());
    ImGui::PlotLines("##rms", rms.data(), static_cast<int>(rms.size()), 0, overlay, 0.0f, FLT_MAX,
                     ImVec2(-1.0f, 80.0f));
  }
  if (!info.message.empty()) ImGui::TextDisabled("%s", info.message.c_str());
  if (const Mesh* m = res->mesh(); m && m->has_scalar()) {
    ImGui::Text("distance to target: mean %.3f mm, max %.3f mm", m->Q.mean(), m->Q.maxCoeff());
  }
  const Asset* before = ws.find(info.source_id);
  if (before && ImGui::Checkbox("show before", &show_before)) {
    ws.set_visible(res->id, !show_before);
    ws.set_visible(before->id, show_before);
  }
}

// Per-frame RMS (line) and inlier share (bars) of the running or the selected tracked take; failed frames in red.
void RegisterPanel::draw_track_plot(PanelContext& ctx) {
  std::vector<TrackLive::Frame> frames;
  int64_t total = 0;
  if (live) {
    std::lock_guard lock(live->mutex);
    frames = live->frames;
    total = live->total;
  }
  if (frames.empty()) {
    if (const auto sel = ctx.workspace.selected()) {
      const Asset* a = ctx.workspace.find(*sel);
      if (a && a->tracking) {
        const TrackingInfo& t = *a->tracking;
        for (size_t i = 0; i < t.ok.size(); ++i) frames.push_back({t.frame_names[i], t.ok[i] != 0, t.rms_mm[i], t.inlier_fraction[i], 0.0, 0, {}});
        total = static_cast<int64_t>(frames.size());
      }
    }
  }
  if (frames.empty()) return;
  ImGui::Separator();
  int failed = 0;
  double worst = 0.0;
  for (const auto& f : frames) {
    failed += f.ok ? 0 : 1;
    worst = std::max(worst, f.rms_mm);
  }
  ImGui::Text("%zu of %lld frames, %d failed, RMS up to %.3f mm", frames.size(), static_cast<long long>(total), failed, worst);
  if (color_texture && color_texture->valid()) {
    const float cw = std::min(ImGui::GetContentRegionAvail().x, 240.0f);
    const float chh = cw * static_cast<float>(color_texture->height()) / static_cast<float>(std::max(1, color_texture->width()));
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<uintptr_t>(color_texture->id())), ImVec2(cw, chh));
    ImGui::TextDisabled("the frame's colour (the texture term follows the model's texture in it)");
  }
  const ImVec2 size(ImGui::GetContentRegionAvail().x, 90.0f);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("##trackplot", size);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(p0, ImVec2(p0.x + size.x, p0.y + size.y), IM_COL32(30, 30, 34, 255));
  const double n = static_cast<double>(std::max<int64_t>(total, static_cast<int64_t>(frames.size())));
  const double top = worst > 0 ? worst * 1.1 : 1.0;
  const float w = static_cast<float>(size.x / std::max(1.0, n));
  ImVec2 prev;
  for (size_t i = 0; i < frames.size(); ++i) {
    const float x = p0.x + (static_cast<float>(i) + 0.5f) * w;
    const float bar = static_cast<float>(std::clamp(frames[i].inlier_fraction, 0.0, 1.0)) * (size.y - 4.0f);
    dl->AddRectFilled(ImVec2(x - 0.4f * w, p0.y + size.y - bar), ImVec2(x + 0.4f * w, p0.y + size.y),
                      frames[i].ok ? IM_COL32(70, 90, 120, 255) : IM_COL32(200, 60, 60, 255));
    const ImVec2 pt(x, p0.y + size.y - static_cast<float>(frames[i].rms_mm / top) * (size.y - 4.0f));
    if (i > 0) dl->AddLine(prev, pt, IM_COL32(250, 200, 80, 255), 2.0f);
    prev = pt;
  }
  if (ImGui::IsItemHovered()) {
    const int i = static_cast<int>((ImGui::GetIO().MousePos.x - p0.x) / std::max(1.0f, w));
    if (i >= 0 && i < static_cast<int>(frames.size())) {
      const auto& f = frames[static_cast<size_t>(i)];
      ImGui::SetTooltip("%s: %s, RMS %.3f mm, inliers %.0f%%%s%s", f.name.c_str(), f.ok ? "ok" : "FAILED", f.rms_mm,
                        100 * f.inlier_fraction, f.message.empty() ? "" : "\n", f.message.c_str());
    }
  }
  ImGui::TextDisabled("bars: inlier share; line: RMS to the scan; red: failed frames");
}

}  // namespace meshreel::app
