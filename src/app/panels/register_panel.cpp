#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <utility>
#include <cstdio>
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

void tip(const char* text) {
  if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s", text);
}

bool job_running(const Jobs& jobs, const std::optional<uint64_t>& id) {
  if (!id) return false;
  for (const JobStatus& s : jobs.active()) {
    if (s.id == *id) return true;
  }
  return false;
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

}  // namespace

void RegisterPanel::Draw(PanelContext& ctx) {
  Workspace& ws = ctx.workspace;
  const bool busy = job_running(ctx.jobs, job);
  if (!busy) job.reset();

  ImGui::SetNextItemWidth(200.0f);
  pick_geometry("model (source)", ws, source, false);
  ImGui::SetNextItemWidth(200.0f);
  pick_geometry("scan (target)", ws, target, false);
  const char* methods = "rigid (ICP)\0affine\0RBF (thesis)\0deformation graph\0";
  ImGui::SetNextItemWidth(200.0f);
  if (ImGui::Combo("method", &method, methods)) session.reset();
  tip("rigid: point-to-plane ICP; affine: one global affine map; RBF: local rigid fits at control points,\n"
      "interpolated; graph: embedded deformation (Sumner 2007, Li 2008). Non-rigid methods expect the\n"
      "source already roughly in place (run rigid first and use its result as the source).");
  settings.method = static_cast<RegisterMethod>(method);

  if (ImGui::TreeNode("parameters")) {
    switch (settings.method) {
      case RegisterMethod::Rigid: {
        int metric = static_cast<int>(settings.rigid.metric);
        ImGui::SetNextItemWidth(140.0f);
        if (ImGui::Combo("metric", &metric, "point-to-point\0point-to-plane\0"))
          settings.rigid.metric = static_cast<IcpMetric>(metric);
        tip("point-to-plane converges in far fewer iterations on smooth surfaces");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("max iterations", &settings.rigid.max_iterations);
        tip("the thesis recommends 200");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("RMS change tol mm", &settings.rigid.rms_change_tolerance_mm, 0, 0, "%.1e");
        tip("stop when the RMS changes by less than this between iterations");
        ImGui::Checkbox("estimate scale", &settings.rigid.estimate_scale);
        tip("Umeyama uniform scale (point-to-point only)");
        break;
      }
      case RegisterMethod::Affine:
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("max iterations", &settings.affine.max_iterations);
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("RMS change tol mm", &settings.affine.rms_change_tolerance_mm, 0, 0, "%.1e");
        break;
      case RegisterMethod::Rbf:
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("control fraction", &settings.rbf.control_fraction, 0, 0, "%.3f");
        tip("alpha: share of the source points used as control points (default 10%)");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("control radius", &settings.rbf.control_radius_fraction, 0, 0, "%.3f");
        tip("beta: no two control points closer than this fraction of the largest extent (default 1%)");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("outer iterations", &settings.rbf.outer_iterations);
        break;
      case RegisterMethod::Graph:
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("denoise target mm", &settings.target.denoise_radius_mm, 0, 0, "%.1f");
        tip("MLS-smooth a raw scan's depth noise before fitting (radius in mm, 0 or less: off); about 5 pixels' "
            "footprint suits a raw Kinect frame (~7 mm at 0.8 m)");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("node spacing mm", &settings.graph.node_spacing_mm, 0, 0, "%.1f");
        tip("graph nodes are at least this far apart on the surface");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputInt("max iterations", &settings.graph.max_iterations);
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("w rigid start", &settings.graph.w_rigid_start, 0, 0, "%.3g");
        tip("stiffness starts high and is divided by 10 after each stage, down to its floor");
        ImGui::SetNextItemWidth(140.0f);
        ImGui::InputDouble("w smooth start", &settings.graph.w_smooth_start, 0, 0, "%.3g");
        break;
    }
    ImGui::SetNextItemWidth(140.0f);
    ImGui::InputDouble("max pair dist mm", &settings.rigid.correspondence.max_correspondence_dist_mm, 0, 0, "%.1f");
    tip("pairs further apart are rejected (0: no fixed cap; an adaptive cap still applies)");
    settings.affine.correspondence = settings.rbf.correspondence = settings.graph.correspondence =
        settings.rigid.correspondence;
    ImGui::Checkbox("centroid start", &settings.centroid_start);
    tip("rigid/affine without landmarks: move the source centroid onto the target centroid first");
    ImGui::TreePop();
  }

  // Landmarks: clicks in the view land in ctx.view.picks while picking is on.
  ImGui::Text("landmarks: %zu source, %zu target", source_landmarks.size(), target_landmarks.size());
  ImGui::RadioButton("no picking", &picking, 0);
  ImGui::SameLine();
  ImGui::RadioButton("pick on source", &picking, 1);
  ImGui::SameLine();
  ImGui::RadioButton("on target", &picking, 2);
  ctx.view.pick_asset.reset();
  if (picking == 1 && source) ctx.view.pick_asset = source;
  if (picking == 2 && target) ctx.view.pick_asset = target;
  for (const Pick& p : std::exchange(ctx.view.picks, {})) {
    if (p.asset == source && picking == 1) source_landmarks.push_back(p.point);
    if (p.asset == target && picking == 2) target_landmarks.push_back(p.point);
  }
  if (ImGui::SmallButton("clear landmarks")) {
    source_landmarks.clear();
    target_landmarks.clear();
  }
  const size_t pairs = std::min(source_landmarks.size(), target_landmarks.size());
  ImGui::SameLine();
  ImGui::BeginDisabled(pairs < 3);
  ImGui::Checkbox("start from landmarks", &use_landmarks);
  ImGui::EndDisabled();
  tip("3 or more pairs (clicked in the same order on both) give a Kabsch start transform");
  ctx.view.markers.clear();
  for (const auto& p : source_landmarks) ctx.view.markers.emplace_back(p, 0);
  for (const auto& p : target_landmarks) ctx.view.markers.emplace_back(p, 1);

  const Asset* src = source ? ws.find(*source) : nullptr;
  const Asset* tgt = target ? ws.find(*target) : nullptr;
  const bool ready = src && tgt && src != tgt && !busy;
  // Another source or target means another solve.
  if (session && !busy && (!src || !tgt || src->id != session_source || tgt->id != session_target)) session.reset();
  auto start_session = [&]() -> bool {
    RegisterSettings s = settings;
    s.T_target_source_init.reset();
    if (use_landmarks && pairs >= 3) {
      auto T = transform_from_landmarks(stack(source_landmarks, pairs), stack(target_landmarks, pairs));
      if (!T) {
        ctx.log.error("landmarks: " + T.error().message);
        return false;
      }
      s.T_target_source_init = *T;
    }
    auto t = target_data(*tgt);
    if (!t) return false;
    session_source = src->id;
    session_target = tgt->id;
    session = std::make_shared<RegisterSession>(source_mesh(*src), *t, s, src->id, tgt->id,
                                                src->name + " on " + tgt->name + " (" +
                                                    register_method_name(s.method) + ")");
    return true;
  };
  ImGui::BeginDisabled(!ready);
  if (ImGui::Button("Run")) {
    if (!session || session->done()) start_session();
    if (session) job = ctx.jobs.submit("Register " + session->name(), make_register_job(session, 0));
  }
  tip("iterate to convergence on the worker");
  ImGui::SameLine();
  if (ImGui::Button("Step")) {
    if (!session || session->done()) start_session();
    if (session) job = ctx.jobs.submit("Step " + session->name(), make_register_job(session, 1));
  }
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

}  // namespace meshreel::app
