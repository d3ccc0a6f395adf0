#include <GLFW/glfw3.h>  // key codes only: ImGui 1.86 indexes keys by the backend's codes
#include <imgui.h>

#include <cmath>
#include <cstdio>

#include "meshreel/render/colormap.h"
#include "panels.h"

namespace meshreel::app {

namespace {

constexpr ImGuiWindowFlags kOverlayFlags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_AlwaysAutoResize |
                                           ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoFocusOnAppearing |
                                           ImGuiWindowFlags_NoNav | ImGuiWindowFlags_NoMove;

ImU32 to_imgui(const glm::vec3& c) {
  return IM_COL32(static_cast<int>(c.r * 255.0f), static_cast<int>(c.g * 255.0f), static_cast<int>(c.b * 255.0f), 255);
}

void draw_mouse_input(PanelContext& ctx) {
  ViewState& v = ctx.view;
  ImGuiIO& io = ImGui::GetIO();
  // One invisible button over the whole view: ImGui then tells whether a drag started in the view (and not
  // on an overlay or panel) and keeps reporting it while the button is held, even outside the view.
  ImGui::SetCursorScreenPos(ImVec2(v.rect.x, v.rect.y));
  ImGui::InvisibleButton("##canvas", ImVec2(std::max(v.rect.w, 1.0f), std::max(v.rect.h, 1.0f)),
                         ImGuiButtonFlags_MouseButtonLeft | ImGuiButtonFlags_MouseButtonMiddle |
                             ImGuiButtonFlags_MouseButtonRight);
  const bool hovered = ImGui::IsItemHovered();
  // A press on a crop handle drags the handle instead of the camera, until the button is let go.
  const bool gizmo_on = v.crop && v.crop_frame == ImGui::GetFrameCount();
  if (gizmo_on && ImGui::IsItemActivated() && io.MouseDown[ImGuiMouseButton_Left] && !io.KeyShift)
    v.crop_handle = render::gizmo_hit(*v.crop, v.camera, v.rect.w, v.rect.h,
                                      glm::vec2(io.MousePos.x - v.rect.x, io.MousePos.y - v.rect.y));
  const bool on_handle = v.crop_handle >= 0;
  if (!ImGui::IsItemActive() || !gizmo_on) v.crop_handle = -1;
  if (ImGui::IsItemActive() && v.crop_handle >= 0) {
    const glm::vec2 to(io.MousePos.x - v.rect.x, io.MousePos.y - v.rect.y), from = to - glm::vec2(io.MouseDelta.x, io.MouseDelta.y);
    if (from != to) {
      render::gizmo_drag(*v.crop, v.crop_handle, v.camera, v.rect.w, v.rect.h, from, to);
      v.crop_dragged = true;
    }
  } else if (ImGui::IsItemActive()) {
    const ImVec2 d = io.MouseDelta;
    const bool pan = io.MouseDown[ImGuiMouseButton_Middle] || io.MouseDown[ImGuiMouseButton_Right] ||
                     (io.MouseDown[ImGuiMouseButton_Left] && io.KeyShift);
    if (d.x != 0.0f || d.y != 0.0f) {
      if (pan) {
        v.camera.pan(d.x, d.y, v.rect.h);
      } else if (io.MouseDown[ImGuiMouseButton_Left]) {
        v.camera.orbit(d.x, d.y);
      }
    }
  }
  // A click without a drag while picking: ray-cast the picked asset under the cursor.
  if (v.pick_asset && hovered && !on_handle && ImGui::IsMouseReleased(ImGuiMouseButton_Left) && !io.KeyShift &&
      io.MouseDragMaxDistanceSqr[ImGuiMouseButton_Left] < 9.0f) {
    if (const Asset* a = ctx.workspace.find(*v.pick_asset)) {
      const float nx = 2.0f * (io.MousePos.x - v.rect.x) / v.rect.w - 1.0f;
      const float ny = 1.0f - 2.0f * (io.MousePos.y - v.rect.y) / v.rect.h;
      const float th = std::tan(0.5f * v.camera.fov_y_rad);
      const glm::vec3 eye = v.camera.eye();
      const glm::vec3 dir =
          v.camera.forward() + v.camera.right() * (nx * th * v.rect.w / v.rect.h) + v.camera.up() * (ny * th);
      const Eigen::Vector3f o(eye.x, eye.y, eye.z), d(dir.x, dir.y, dir.z);
      const float radius = 6.0f * v.camera.world_per_pixel(v.rect.h);
      std::optional<Eigen::Vector3f> hit;
      if (const Mesh* m = a->mesh()) hit = pick_point(m->V, m->F, o, d, radius);
      if (const PointCloud* c = a->point_cloud()) hit = pick_point(c->P, MatrixX3i(), o, d, radius);
      if (hit) {
        v.picks.push_back(Pick{a->id, *hit});
      } else {
        ctx.log.warning("pick: nothing of " + a->name + " under the cursor");
      }
    }
  }
  if (hovered && io.MouseWheel != 0.0f) {
    v.camera.zoom(io.MouseWheel, io.MousePos.x - v.rect.x, io.MousePos.y - v.rect.y, v.rect.w, v.rect.h);
  }
  if (!io.WantTextInput && ImGui::IsKeyPressed(GLFW_KEY_F, false)) frame_all(ctx);
}

void draw_toolbar(PanelContext& ctx) {
  ViewState& v = ctx.view;
  ImGui::SetNextWindowPos(ImVec2(v.rect.x + 8.0f, v.rect.y + 8.0f));
  ImGui::SetNextWindowBgAlpha(0.55f);
  if (ImGui::Begin("##view_toolbar", nullptr, kOverlayFlags)) {
    if (ImGui::Button("Frame all (F)")) frame_all(ctx);
    ImGui::SameLine();
    ImGui::Checkbox("Wireframe", &v.options.wireframe);
    ImGui::SameLine();
    int map = static_cast<int>(v.options.colormap);
    ImGui::SetNextItemWidth(90.0f);
    if (ImGui::Combo("##colormap", &map, "viridis\0turbo\0")) v.options.colormap = static_cast<render::Colormap>(map);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(70.0f);
    ImGui::SliderFloat("point size", &v.options.point_size_px, 1.0f, 12.0f, "%.0f px");
  }
  ImGui::End();
}

// The colour bar for the scalar shown: the selected asset if it is coloured by its scalar, else the first
// visible one that is.
void draw_colour_bar(PanelContext& ctx, ImDrawList* dl) {
  const Asset* shown = nullptr;
  auto uses_scalar = [&](const Asset& a) {
    return a.visible && ctx.renderer.resolved_color(a.id, static_cast<render::ColorMode>(a.coloring)) ==
                            render::ColorMode::Scalar;
  };
  if (auto sel = ctx.workspace.selected()) {
    const Asset* a = ctx.workspace.find(*sel);
    if (a && uses_scalar(*a)) shown = a;
  }
  for (const Asset& a : ctx.workspace.assets()) {
    if (!shown && uses_scalar(a)) shown = &a;
  }
  const render::GpuMesh* gpu = shown ? ctx.renderer.find(shown->id) : nullptr;
  if (gpu == nullptr) return;

  const Rect& r = ctx.view.rect;
  const float bar_w = 18.0f, bar_h = std::min(260.0f, r.h * 0.5f);
  const ImVec2 top(r.x + r.w - bar_w - 70.0f, r.y + 0.5f * (r.h - bar_h));
  constexpr int kSteps = 48;
  for (int i = 0; i < kSteps; ++i) {
    // Top of the bar is the maximum.
    const float t0 = 1.0f - static_cast<float>(i) / kSteps, t1 = 1.0f - static_cast<float>(i + 1) / kSteps;
    const ImU32 c0 = to_imgui(render::sample_colormap(ctx.view.options.colormap, t0));
    const ImU32 c1 = to_imgui(render::sample_colormap(ctx.view.options.colormap, t1));
    const float y0 = top.y + bar_h * i / kSteps, y1 = top.y + bar_h * (i + 1) / kSteps;
    dl->AddRectFilledMultiColor(ImVec2(top.x, y0), ImVec2(top.x + bar_w, y1), c0, c0, c1, c1);
  }
  dl->AddRect(top, ImVec2(top.x + bar_w, top.y + bar_h), IM_COL32(230, 230, 230, 200));
  char text[64];
  std::snprintf(text, sizeof text, "%.4g", gpu->scalar_max());
  dl->AddText(ImVec2(top.x + bar_w + 6.0f, top.y - 7.0f), IM_COL32(240, 240, 240, 255), text);
  std::snprintf(text, sizeof text, "%.4g", gpu->scalar_min());
  dl->AddText(ImVec2(top.x + bar_w + 6.0f, top.y + bar_h - 7.0f), IM_COL32(240, 240, 240, 255), text);
  const ImVec2 name_size = ImGui::CalcTextSize(shown->name.c_str());
  dl->AddText(ImVec2(top.x + bar_w - name_size.x, top.y - 26.0f), IM_COL32(240, 240, 240, 255), shown->name.c_str());
}

// Landmarks as numbered dots: source orange, target cyan, the n-th of each list labelled n.
void draw_markers(PanelContext& ctx, ImDrawList* dl) {
  const ViewState& v = ctx.view;
  if (v.markers.empty() || v.rect.w <= 0 || v.rect.h <= 0) return;
  const glm::mat4 pv = v.camera.projection(v.rect.w / v.rect.h) * v.camera.view();
  int counts[2] = {0, 0};
  for (const auto& [p, side] : v.markers) {
    const int k = ++counts[side != 0 ? 1 : 0];
    const glm::vec4 c = pv * glm::vec4(p.x(), p.y(), p.z(), 1.0f);
    if (c.w <= 0.0f) continue;
    const ImVec2 s(v.rect.x + (0.5f + 0.5f * c.x / c.w) * v.rect.w, v.rect.y + (0.5f - 0.5f * c.y / c.w) * v.rect.h);
    const ImU32 col = side == 0 ? IM_COL32(250, 150, 40, 255) : IM_COL32(60, 220, 240, 255);
    dl->AddCircleFilled(s, 5.0f, col);
    dl->AddCircle(s, 5.0f, IM_COL32(0, 0, 0, 255));
    char n[16];
    std::snprintf(n, sizeof n, "%d", k);
    dl->AddText(ImVec2(s.x + 6.0f, s.y - 8.0f), col, n);
  }
}

// The Import tab's crop region: its outline, and its handles as squares (the one under the cursor or being
// dragged highlighted).
void draw_crop(PanelContext& ctx, ImDrawList* dl) {
  const ViewState& v = ctx.view;
  if (!v.crop || v.crop_frame != ImGui::GetFrameCount() || v.rect.w <= 0 || v.rect.h <= 0) return;
  const ImVec2 o(v.rect.x, v.rect.y);
  for (const auto& [a, b] : render::gizmo_lines(*v.crop, v.camera)) {
    glm::vec2 pa, pb;
    if (!render::project_to_pixel(v.camera, v.rect.w, v.rect.h, a, pa) || !render::project_to_pixel(v.camera, v.rect.w, v.rect.h, b, pb))
      continue;
    dl->AddLine(ImVec2(o.x + pa.x, o.y + pa.y), ImVec2(o.x + pb.x, o.y + pb.y), IM_COL32(250, 210, 60, 170), 1.5f);
  }
  const ImVec2 mouse = ImGui::GetIO().MousePos;
  const int hot = v.crop_handle >= 0 ? v.crop_handle
                                     : render::gizmo_hit(*v.crop, v.camera, v.rect.w, v.rect.h, glm::vec2(mouse.x - o.x, mouse.y - o.y));
  const std::vector<glm::vec3> hs = render::gizmo_handles(*v.crop, v.camera);
  for (size_t i = 0; i < hs.size(); ++i) {
    glm::vec2 p;
    if (!render::project_to_pixel(v.camera, v.rect.w, v.rect.h, hs[i], p)) continue;
    const ImVec2 c(o.x + p.x, o.y + p.y);
    const ImU32 fill = int(i) == hot ? IM_COL32(255, 240, 120, 255) : IM_COL32(250, 210, 60, 220);
    dl->AddRectFilled(ImVec2(c.x - 5, c.y - 5), ImVec2(c.x + 5, c.y + 5), fill);
    dl->AddRect(ImVec2(c.x - 5, c.y - 5), ImVec2(c.x + 5, c.y + 5), IM_COL32(0, 0, 0, 255));
  }
}

// World axes in the bottom-left corner, turning with the camera, so the user always knows which way is up.
void draw_axes(PanelContext& ctx, ImDrawList* dl) {
  const Rect& r = ctx.view.rect;
  const glm::mat3 rot(ctx.view.camera.view());
  const ImVec2 o(r.x + 45.0f, r.y + r.h - 45.0f);
  const glm::vec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  const ImU32 colours[3] = {IM_COL32(230, 80, 80, 255), IM_COL32(110, 210, 90, 255), IM_COL32(90, 140, 240, 255)};
  const char* names[3] = {"X", "Y", "Z"};
  for (int k = 0; k < 3; ++k) {
    const glm::vec3 p = rot * axes[k];
    const ImVec2 end(o.x + 30.0f * p.x, o.y - 30.0f * p.y);
    dl->AddLine(o, end, colours[k], 2.0f);
    dl->AddText(ImVec2(end.x - 4.0f, end.y - 7.0f), colours[k], names[k]);
  }
}

void draw_progress(PanelContext& ctx) {
  const std::vector<JobStatus> active = ctx.jobs.active();
  if (active.empty()) return;
  const Rect& r = ctx.view.rect;
  ImGui::SetNextWindowPos(ImVec2(r.x + 0.5f * r.w, r.y + r.h - 16.0f), ImGuiCond_Always, ImVec2(0.5f, 1.0f));
  ImGui::SetNextWindowSize(ImVec2(std::min(460.0f, r.w - 20.0f), 0.0f));
  ImGui::SetNextWindowBgAlpha(0.85f);
  if (ImGui::Begin("##jobs", nullptr, kOverlayFlags & ~ImGuiWindowFlags_AlwaysAutoResize)) {
    const JobStatus& j = active.front();
    ImGui::Text("%s: %s", j.name.c_str(), j.stage.empty() ? job_state_name(j.state) : j.stage.c_str());
    if (active.size() > 1) {
      ImGui::SameLine();
      ImGui::TextDisabled("(+%zu queued)", active.size() - 1);
    }
    ImGui::ProgressBar(static_cast<float>(j.fraction), ImVec2(-80.0f, 0.0f));
    ImGui::SameLine();
    if (ImGui::Button("Cancel", ImVec2(-1.0f, 0.0f))) ctx.jobs.cancel_all();
  }
  ImGui::End();
}

void draw_error_banner(PanelContext& ctx, size_t& dismissed) {
  if (ctx.log.error_count() <= dismissed) return;
  const LogEntry* newest = nullptr;
  for (const LogEntry& e : ctx.log.entries()) {
    if (e.level == LogLevel::Error) newest = &e;
  }
  if (newest == nullptr) {  // the log was cleared
    dismissed = ctx.log.error_count();
    return;
  }
  const Rect& r = ctx.view.rect;
  ImGui::SetNextWindowPos(ImVec2(r.x + 0.5f * r.w, r.y + 52.0f), ImGuiCond_Always, ImVec2(0.5f, 0.0f));
  ImGui::SetNextWindowSize(ImVec2(std::min(640.0f, r.w - 20.0f), 0.0f));
  ImGui::PushStyleColor(ImGuiCol_WindowBg, ImVec4(0.55f, 0.12f, 0.12f, 0.95f));
  if (ImGui::Begin("##error_banner", nullptr, kOverlayFlags & ~ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::TextWrapped("%s", newest->text.c_str());
    if (ImGui::Button("Dismiss")) dismissed = ctx.log.error_count();
    ImGui::SameLine();
    ImGui::TextDisabled("(all messages are in the log below)");
  }
  ImGui::End();
  ImGui::PopStyleColor();
}

}  // namespace

void frame_all(PanelContext& ctx) {
  const AlignedBox3 box = ctx.workspace.visible_bounds();
  if (box.empty) return;
  const float aspect = ctx.view.rect.h > 0 ? ctx.view.rect.w / ctx.view.rect.h : 1.6f;
  ctx.view.camera.frame(glm::vec3(box.min.x(), box.min.y(), box.min.z()),
                        glm::vec3(box.max.x(), box.max.y(), box.max.z()), aspect);
}

void ViewportPanel::Draw(PanelContext& ctx) {
  const Rect& r = ctx.view.rect;
  ImGui::SetNextWindowPos(ImVec2(r.x, r.y));
  ImGui::SetNextWindowSize(ImVec2(r.w, r.h));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(0, 0));
  // No background: the 3D view drawn before ImGui shows through. Never brought to the front, so the
  // overlays stay above it.
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoBackground |
                                 ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoBringToFrontOnFocus |
                                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoScrollWithMouse | ImGuiWindowFlags_NoNav;
  if (ImGui::Begin("##viewport", nullptr, flags)) {
    draw_mouse_input(ctx);
    ImDrawList* dl = ImGui::GetWindowDrawList();
    draw_colour_bar(ctx, dl);
    draw_axes(ctx, dl);
    draw_markers(ctx, dl);
    draw_crop(ctx, dl);
    if (ctx.workspace.empty() && ctx.jobs.idle()) {
      const char* hint = "Drop a mesh here, or open one in the Import tab";
      const ImVec2 size = ImGui::CalcTextSize(hint);
      dl->AddText(ImVec2(r.x + 0.5f * (r.w - size.x), r.y + 0.5f * (r.h - size.y)), IM_COL32(200, 200, 200, 160),
                  hint);
    }
  }
  ImGui::End();
  ImGui::PopStyleVar();
  draw_toolbar(ctx);
  draw_progress(ctx);
  draw_error_banner(ctx, dismissed_errors);
}

}  // namespace meshreel::app
