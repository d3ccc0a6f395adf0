#include <imgui.h>
#include <imgui_stdlib.h>

#include <cstdio>
#include <filesystem>

#include "../commands.h"
#include "panels.h"

namespace meshreel::app {

namespace {
constexpr Unit kUnits[] = {Unit::Millimetre, Unit::Centimetre, Unit::Metre};

// Known distances on an adult face for the scale step, mean values (Farkas, Anthropometry of the Head and
// Face, 1994): a convenience when no ruler was in the shot; a measured distance is better.
struct ScalePreset {
  const char* name;
  double mm;
};
constexpr ScalePreset kScalePresets[] = {
    {"outer eye corners (ex-ex), ~90 mm", 90.0},
    {"pupils (interpupillary), ~63 mm", 63.0},
    {"inner eye corners (en-en), ~32 mm", 32.0},
    {"mouth corners (ch-ch), ~50 mm", 50.0},
    {"nose root to chin (n-gn), ~120 mm", 120.0},
};

std::string point_text(const std::optional<Eigen::Vector3d>& p) {
  if (!p) return "not set";
  char t[96];
  std::snprintf(t, sizeof t, "%.1f, %.1f, %.1f", p->x(), p->y(), p->z());
  return t;
}

}  // namespace

std::optional<uint64_t> ImportPanel::start_step(PanelContext& ctx, PrepareStepKind kind) {
  const Asset* a = ctx.workspace.selected() ? ctx.workspace.find(*ctx.workspace.selected()) : nullptr;
  const std::string name = prepare_step_name(kind);
  if (!a || a->kind() != AssetKind::Mesh || !a->mesh() || a->mesh()->num_faces() == 0) {
    ctx.log.error(name + ": select a mesh with triangles (the base model to prepare)");
    return std::nullopt;
  }
  if (job_running(ctx.jobs, job)) {
    ctx.log.error(name + ": a step is still running");
    return std::nullopt;
  }
  PrepareStep step;
  step.kind = kind;
  auto need = [&](const std::optional<Eigen::Vector3d>& p, const char* what) {
    if (!p) ctx.log.error(name + ": pick " + what + " first");
    return p.has_value();
  };
  switch (kind) {
    case PrepareStepKind::Scale:
      if (!need(scale_a, "the first point") || !need(scale_b, "the second point")) return std::nullopt;
      step.scale_a_mm = *scale_a;
      step.scale_b_mm = *scale_b;
      step.scale_true_mm = scale_true_mm;
      break;
    case PrepareStepKind::Orient:
      // Three points when all are picked, else the automatic orientation.
      step.orient_auto = !(left_eye && right_eye && chin);
      if (!step.orient_auto) {
        step.left_eye_mm = *left_eye;
        step.right_eye_mm = *right_eye;
        step.chin_mm = *chin;
      }
      break;
    case PrepareStepKind::Crop:
      if (crop_box) {
        step.crop.shape = CropShape::Box;
        step.crop.box_min_mm = box_min_mm.cwiseMin(box_max_mm);
        step.crop.box_max_mm = box_min_mm.cwiseMax(box_max_mm);
      } else {
        step.crop.shape = CropShape::Sphere;
        step.crop.center_mm = crop_centre ? *crop_centre : bounding_box(a->mesh()->V).center().cast<double>();
        step.crop.radius_mm = crop_radius_mm;
      }
      break;
    case PrepareStepKind::Clean:
      step.clean.keep_largest_part = keep_largest;
      step.clean.min_part_vertex_fraction = keep_largest ? 0.0 : min_part_fraction;
      break;
    case PrepareStepKind::Decimate:
      if (decimate_error_mm > 0) step.decimate.target_error_mm = decimate_error_mm;
      else step.decimate.target_vertices = decimate_vertices;
      break;
    case PrepareStepKind::FillHoles: step.holes.max_hole_edges = fill_max_edges; break;
    case PrepareStepKind::Smooth: step.smooth_iterations = smooth_iterations; break;
  }
  std::shared_ptr<const Mesh> mesh = std::get<std::shared_ptr<const Mesh>>(a->data);
  job = ctx.jobs.submit("Prepare " + a->name, make_prepare_job(a->id, mesh, step));
  return job;
}

std::optional<uint64_t> ImportPanel::start_save(PanelContext& ctx) {
  const Asset* a = ctx.workspace.selected() ? ctx.workspace.find(*ctx.workspace.selected()) : nullptr;
  if (!a || a->kind() != AssetKind::Mesh || !a->mesh()) {
    ctx.log.error("save: select a mesh");
    return std::nullopt;
  }
  if (save_path.empty()) {
    ctx.log.error("save: give a path (.obj with its texture beside it, .glb, .ply)");
    return std::nullopt;
  }
  job = ctx.jobs.submit("Save " + std::filesystem::path(save_path).filename().string(),
                        make_save_mesh_job(std::get<std::shared_ptr<const Mesh>>(a->data), save_path, a->file_unit));
  return job;
}

std::optional<uint64_t> ImportPanel::start_photo_check(PanelContext& ctx) {
  if (photos_path.empty()) {
    ctx.log.error("photos: give a COLMAP text model folder or a Meshroom cameras.sfm");
    return std::nullopt;
  }
  job = ctx.jobs.submit("Check photos " + std::filesystem::path(photos_path).filename().string(),
                        make_photo_set_job(photos_path));
  return job;
}

namespace {

// The verdicts of a photo set, check by check, coloured.
void draw_photo_check(const PhotoCheckResult& r) {
  auto colour = [](Verdict v) {
    switch (v) {
      case Verdict::Pass: return ImVec4(0.4f, 0.85f, 0.4f, 1.0f);
      case Verdict::Warn: return ImVec4(1.0f, 0.8f, 0.25f, 1.0f);
      case Verdict::Fail: return ImVec4(1.0f, 0.35f, 0.3f, 1.0f);
      case Verdict::Skip: break;
    }
    return ImVec4(0.6f, 0.6f, 0.6f, 1.0f);
  };
  ImGui::TextColored(colour(r.verdict), "photo set: %s (%d photos)", verdict_name(r.verdict), r.photos);
  for (const PhotoCheck& c : r.checks) {
    ImGui::TextColored(colour(c.verdict), "%-9s %-4s", c.name.c_str(), verdict_name(c.verdict));
    ImGui::SameLine();
    ImGui::TextWrapped("%s", c.message.c_str());
  }
  for (const PhotoRing& ring : r.rings) {
    ImGui::TextDisabled("ring at %.0f deg: %zu photos, largest gap %.0f deg", ring.polar_deg, ring.cameras.size(),
                        ring.largest_gap_deg);
  }
  for (double m : r.missing_rings_deg) ImGui::TextColored(colour(Verdict::Fail), "ring at %.0f deg: missing", m);
  for (const CoverageRegion& u : r.unseen_regions)
    ImGui::TextDisabled("not seen at a good angle: %s (%.0f%% of directions)", u.name.c_str(), 100 * u.fraction);
  ImGui::TextDisabled("frusta coloured by ring; red: on no ring. Thesis rules: docs/repair.md.");
}

}  // namespace

bool ImportPanel::step_edit(PanelContext& ctx, bool forward) {
  const char* what = forward ? "redo" : "undo";
  const std::optional<uint64_t> id = ctx.workspace.selected();
  if (job_running(ctx.jobs, job)) return false;
  auto label = !id ? std::nullopt : forward ? ctx.workspace.redo(*id) : ctx.workspace.undo(*id);
  if (!label) {
    ctx.log.error(std::string(what) + ": nothing to " + what);
    return false;
  }
  ctx.log.info((forward ? "redone: " : "undone: ") + *label);
  return true;
}

void ImportPanel::draw_prepare(PanelContext& ctx, const Asset& a) {
  // Points belong to the mesh as it was when they were picked: an edit (a scale, a turn) forgets them.
  if (points_asset != a.id || points_revision != a.revision) {
    scale_a.reset(), scale_b.reset(), left_eye.reset(), right_eye.reset(), chin.reset(), crop_centre.reset();
    picking = Pick::Off;
    box_set = false;
    points_asset = a.id;
    points_revision = a.revision;
  }
  const bool busy = job_running(ctx.jobs, job);
  const Mesh& m = *a.mesh();
  ImGui::Text("Prepare as a base model: %lld vertices, %lld triangles", static_cast<long long>(m.num_vertices()),
              static_cast<long long>(m.num_faces()));
  ImGui::BeginDisabled(busy || a.undo.empty());
  if (ImGui::Button("Undo")) undo(ctx);
  ImGui::EndDisabled();
  if (!a.undo.empty()) tip(a.undo.back().label.c_str());
  ImGui::SameLine();
  ImGui::BeginDisabled(busy || a.redo.empty());
  if (ImGui::Button("Redo")) redo(ctx);
  ImGui::EndDisabled();
  if (!a.redo.empty()) tip(a.redo.back().label.c_str());
  if (busy) {
    ImGui::SameLine();
    if (ImGui::Button("Cancel##prepare")) ctx.jobs.cancel(*job);
    for (const JobStatus& st : ctx.jobs.active())
      if (st.id == *job) ImGui::ProgressBar(static_cast<float>(st.fraction), ImVec2(-1.0f, 0.0f), st.stage.c_str());
  }
  ImGui::BeginDisabled(busy);
  auto pick_button = [&](const char* label, Pick which, const std::optional<Eigen::Vector3d>& p) {
    const bool on = picking == which;
    if (on) ImGui::PushStyleColor(ImGuiCol_Button, ImVec4(0.8f, 0.45f, 0.1f, 1.0f));
    if (ImGui::SmallButton(label)) picking = on ? Pick::Off : which;
    if (on) ImGui::PopStyleColor();
    ImGui::SameLine();
    ImGui::TextDisabled("%s", point_text(p).c_str());
  };
  if (ImGui::TreeNodeEx("1 scale", ImGuiTreeNodeFlags_DefaultOpen)) {
    pick_button("pick A", Pick::ScaleA, scale_a);
    pick_button("pick B", Pick::ScaleB, scale_b);
    if (scale_a && scale_b) ImGui::Text("now %.2f mm apart", (*scale_a - *scale_b).norm());
    ImGui::SetNextItemWidth(110.0f);
    ImGui::InputDouble("true distance mm", &scale_true_mm, 0, 0, "%.2f");
    const char* preview = kScalePresets[std::clamp(scale_preset, 0, int(std::size(kScalePresets)) - 1)].name;
    ImGui::SetNextItemWidth(-1.0f);
    if (ImGui::BeginCombo("##preset", preview)) {
      for (int i = 0; i < int(std::size(kScalePresets)); ++i)
        if (ImGui::Selectable(kScalePresets[i].name, i == scale_preset)) {
          scale_preset = i;
          scale_true_mm = kScalePresets[i].mm;
        }
      ImGui::EndCombo();
    }
    tip("typical adult distances: a ruler or a measured distance in the shot is better");
    if (ImGui::Button("Apply scale")) start_step(ctx, PrepareStepKind::Scale);
    ImGui::TreePop();
  }
  if (ImGui::TreeNodeEx("2 orient", ImGuiTreeNodeFlags_DefaultOpen)) {
    pick_button("left eye", Pick::LeftEye, left_eye);
    tip("the outer corner of the subject's left eye (on the viewer's right when facing them)");
    pick_button("right eye", Pick::RightEye, right_eye);
    pick_button("chin", Pick::Chin, chin);
    const bool points = left_eye && right_eye && chin;
    if (ImGui::Button(points ? "Orient from the points" : "Orient automatically")) start_step(ctx, PrepareStepKind::Orient);
    tip("face +z, +y up, the subject's left at +x; automatic: principal axes and the face's mirror symmetry");
    ImGui::TreePop();
  }
  if (ImGui::TreeNodeEx("3 crop", ImGuiTreeNodeFlags_DefaultOpen)) {
    // A handle dragged in the view last frame: its values come back into the fields.
    if (ctx.view.crop && ctx.view.crop_dragged) {
      const render::CropGizmo& g = *ctx.view.crop;
      if (crop_box && g.shape == render::CropGizmo::Shape::Box && box_set) {
        box_min_mm = Eigen::Vector3d(g.box_min.x, g.box_min.y, g.box_min.z);
        box_max_mm = Eigen::Vector3d(g.box_max.x, g.box_max.y, g.box_max.z);
      } else if (!crop_box && g.shape == render::CropGizmo::Shape::Sphere) {
        crop_centre = Eigen::Vector3d(g.centre.x, g.centre.y, g.centre.z);
        crop_radius_mm = g.radius;
      }
    }
    ctx.view.crop_dragged = false;
    ImGui::Checkbox("box", &crop_box);
    tip("a box (min and max corners, mm) instead of a sphere around a picked point");
    if (crop_box) {
      if (!box_set) {
        const AlignedBox3 b = bounding_box(m.V);
        box_min_mm = b.min.cast<double>();
        box_max_mm = b.max.cast<double>();
        box_set = true;
      }
      ImGui::SetNextItemWidth(-90.0f);
      ImGui::InputScalarN("min mm", ImGuiDataType_Double, box_min_mm.data(), 3, nullptr, nullptr, "%.1f");
      ImGui::SetNextItemWidth(-90.0f);
      ImGui::InputScalarN("max mm", ImGuiDataType_Double, box_max_mm.data(), 3, nullptr, nullptr, "%.1f");
      tip("starts as the mesh's bounding box: move a side in to cut the shoulders or the floor away");
    } else {
      pick_button("centre", Pick::CropCentre, crop_centre);
      tip("keep the triangles within the radius of this point (default: the bounding box's centre)");
      ImGui::SetNextItemWidth(110.0f);
      ImGui::InputDouble("radius mm", &crop_radius_mm, 0, 0, "%.1f");
    }
    if (ImGui::Button("Crop")) start_step(ctx, PrepareStepKind::Crop);
    ImGui::SameLine();
    ImGui::TextDisabled("(or drag its handles in the view)");
    // The region in the view, with its handles, this frame.
    render::CropGizmo g;
    if (crop_box) {
      g.shape = render::CropGizmo::Shape::Box;
      g.box_min = glm::dvec3(box_min_mm.x(), box_min_mm.y(), box_min_mm.z());
      g.box_max = glm::dvec3(box_max_mm.x(), box_max_mm.y(), box_max_mm.z());
    } else {
      const Eigen::Vector3d c = crop_centre ? *crop_centre : bounding_box(m.V).center().cast<double>();
      g.centre = glm::dvec3(c.x(), c.y(), c.z());
      g.radius = crop_radius_mm;
    }
    ctx.view.crop = g;
    ctx.view.crop_frame = ImGui::GetFrameCount();
    ImGui::TreePop();
  }
  if (ImGui::TreeNodeEx("4 clean", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::Checkbox("keep the largest part only", &keep_largest);
    if (!keep_largest) {
      ImGui::SetNextItemWidth(110.0f);
      ImGui::InputDouble("min part fraction", &min_part_fraction, 0, 0, "%.3f");
    }
    if (ImGui::Button("Clean")) start_step(ctx, PrepareStepKind::Clean);
    tip("weld duplicate vertices (seams stay in the UVs), drop degenerate and duplicate triangles, floaters");
    ImGui::TreePop();
  }
  if (ImGui::TreeNodeEx("5 decimate", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::SetNextItemWidth(110.0f);
    ImGui::InputInt("vertex budget", &decimate_vertices);
    ImGui::SetNextItemWidth(110.0f);
    ImGui::InputDouble("or error mm", &decimate_error_mm, 0, 0, "%.3f");
    tip("> 0: decimate until the error reaches this instead of the budget");
    if (ImGui::Button("Decimate")) start_step(ctx, PrepareStepKind::Decimate);
    ImGui::TreePop();
  }
  if (ImGui::TreeNodeEx("6 repair", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::SetNextItemWidth(110.0f);
    ImGui::InputInt("max hole edges", &fill_max_edges);
    ImGui::SameLine();
    if (ImGui::Button("Fill holes")) start_step(ctx, PrepareStepKind::FillHoles);
    ImGui::SetNextItemWidth(110.0f);
    ImGui::InputInt("iterations", &smooth_iterations);
    ImGui::SameLine();
    if (ImGui::Button("Smooth")) start_step(ctx, PrepareStepKind::Smooth);
    ImGui::TreePop();
  }
  ImGui::SetNextItemWidth(-60.0f);
  ImGui::InputTextWithHint("##save", "/path/to/base.obj or .glb", &save_path);
  ImGui::SameLine();
  if (ImGui::Button("Save", ImVec2(-1.0f, 0.0f))) start_save(ctx);
  ImGui::EndDisabled();

  // Clicks in the view land in ctx.view.picks while a pick button is on; the points show as markers.
  ctx.view.pick_asset.reset();
  if (picking != Pick::Off) ctx.view.pick_asset = a.id;
  for (const meshreel::app::Pick& p : std::exchange(ctx.view.picks, {})) {
    if (p.asset != a.id) continue;
    const Eigen::Vector3d q = p.point.cast<double>();
    switch (picking) {
      case Pick::ScaleA: scale_a = q; break;
      case Pick::ScaleB: scale_b = q; break;
      case Pick::LeftEye: left_eye = q; break;
      case Pick::RightEye: right_eye = q; break;
      case Pick::Chin: chin = q; break;
      case Pick::CropCentre: crop_centre = q; break;
      case Pick::Off: break;
    }
    picking = Pick::Off;
  }
  ctx.view.markers.clear();
  for (const auto* p : {&scale_a, &scale_b, &left_eye, &right_eye, &chin, &crop_centre})
    if (*p) ctx.view.markers.emplace_back((*p)->cast<float>(), p == &crop_centre ? 1 : 0);
}

void ImportPanel::Draw(PanelContext& ctx) {
  ImGui::TextWrapped(
      "Open a base model (OBJ with MTL and texture, PLY, glTF/GLB), a .3ba, an animation (a folder or glob of "
      "OBJ frames, .pc2) or a 16-bit depth PNG, or drop files onto the window.");
  ImGui::Spacing();

  ImGui::SetNextItemWidth(-70.0f);
  const bool entered = ImGui::InputTextWithHint("##path", "/path/to/model.obj", &path,
                                                ImGuiInputTextFlags_EnterReturnsTrue);
  ImGui::SameLine();
  const bool clicked = ImGui::Button("Open", ImVec2(-1.0f, 0.0f));
  const char* unit_items[] = {"guess from size", "mm", "cm", "m"};
  ImGui::SetNextItemWidth(160.0f);
  // The combo's rows: guess, then the units in kUnits' order.
  int unit_row = 0;
  for (size_t i = 0; unit && i < std::size(kUnits); ++i) {
    if (kUnits[i] == *unit) unit_row = static_cast<int>(i) + 1;
  }
  if (ImGui::Combo("file unit when opening", &unit_row, unit_items, IM_ARRAYSIZE(unit_items)))
    unit = unit_row == 0 ? std::nullopt : std::optional<Unit>(kUnits[unit_row - 1]);
  if (ImGui::TreeNode("animations and depth images")) {
    ImGui::Checkbox("glTF as animation", &params.as_animation);
    ImGui::SetNextItemWidth(200.0f);
    ImGui::InputTextWithHint("PC2 topology", "<same name>.obj", &params.topology_path);
    float fps = static_cast<float>(params.fps);
    ImGui::SetNextItemWidth(100.0f);
    if (ImGui::InputFloat("frame rate", &fps, 0, 0, "%.3g") && fps > 0.0f) params.fps = fps;
    ImGui::TextDisabled("depth PNG intrinsics (pixels) and scale:");
    ImGui::SetNextItemWidth(160.0f);
    ImGui::InputInt2("width, height", &params.intrinsics.width);
    double f2[2] = {params.intrinsics.fx, params.intrinsics.fy};
    double c2[2] = {params.intrinsics.cx, params.intrinsics.cy};
    ImGui::SetNextItemWidth(160.0f);
    if (ImGui::InputScalarN("fx, fy", ImGuiDataType_Double, f2, 2)) {
      params.intrinsics.fx = f2[0];
      params.intrinsics.fy = f2[1];
    }
    ImGui::SetNextItemWidth(160.0f);
    if (ImGui::InputScalarN("cx, cy", ImGuiDataType_Double, c2, 2)) {
      params.intrinsics.cx = c2[0];
      params.intrinsics.cy = c2[1];
    }
    ImGui::SetNextItemWidth(100.0f);
    ImGui::InputDouble("units per metre", &params.depth_units_per_metre);
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("1000 for millimetre PNGs (Kinect, OpenNI), 5000 for TUM");
    ImGui::SetNextItemWidth(100.0f);
    ImGui::SliderInt("stride", &params.depth_stride_px, 1, 8, "%d px");
    ImGui::TreePop();
  }
  if ((entered || clicked) && !path.empty()) {
    OpenParams p = params;
    p.unit = unit;
    open_file(ctx.jobs, path, p);
    ctx.log.info("opening " + path);
  }

  if (ImGui::TreeNode("check a photo set")) {
    ImGui::TextWrapped("The camera poses of a reconstruction (a COLMAP text model folder or Meshroom's cameras.sfm), "
                       "judged against the thesis' rules: 15+ photos, 10 deg steps, rings at 45, 90, 135 deg.");
    ImGui::SetNextItemWidth(-60.0f);
    ImGui::InputTextWithHint("##photos", "/path/to/sparse/0 or cameras.sfm", &photos_path);
    ImGui::SameLine();
    ImGui::BeginDisabled(job_running(ctx.jobs, job));
    if (ImGui::Button("Check", ImVec2(-1.0f, 0.0f))) start_photo_check(ctx);
    ImGui::EndDisabled();
    ImGui::TreePop();
  }

  ImGui::Separator();
  const Asset* a = ctx.workspace.selected() ? ctx.workspace.find(*ctx.workspace.selected()) : nullptr;
  if (a && a->photo_check) {
    ImGui::Text("%s", a->name.c_str());
    draw_photo_check(*a->photo_check);
    return;
  }
  if (a == nullptr || a->source_path.empty()) {
    ImGui::TextDisabled("No imported asset selected.");
    return;
  }
  ImGui::Text("%s", a->name.c_str());
  if (a->unit_was_guessed) {
    ImGui::TextWrapped("Unit guessed as %s: the largest side is %.4g file units, %s under that guess.",
                       unit_name(a->file_unit), a->unit_guess.extent_in_file_units,
                       format_length_mm(a->unit_guess.extent_mm).c_str());
  } else {
    ImGui::TextWrapped("Unit: %s (chosen). The bounding box alone would have suggested %s.", unit_name(a->file_unit),
                       unit_name(a->unit_guess.unit));
  }
  // Changing the unit rescales the stored geometry by the ratio of the units; no re-read is needed.
  int current = 0;
  for (int k = 0; k < 3; ++k) {
    if (kUnits[k] == a->file_unit) current = k;
  }
  const char* names[] = {"mm", "cm", "m"};
  ImGui::SetNextItemWidth(100.0f);
  if (ImGui::Combo("the file is in", &current, names, 3) && kUnits[current] != a->file_unit) {
    const Unit before = a->file_unit;
    const uint64_t id = a->id;
    ctx.workspace.set_file_unit(id, kUnits[current]);
    ctx.log.info(std::string("unit of ") + a->name + " changed from " + unit_name(before) + " to " +
                 unit_name(kUnits[current]));
    frame_all(ctx);
    a = ctx.workspace.find(id);
  }
  if (const Mesh* m = a->mesh()) {
    const AlignedBox3 box = bounding_box(m->V);
    const Eigen::Vector3f size = box.size();
    const double per = mm_per_unit(a->file_unit);
    ImGui::Text("size: %.1f x %.1f x %.1f mm", size.x(), size.y(), size.z());
    ImGui::Text("      %.4g x %.4g x %.4g %s in the file", size.x() / per, size.y() / per, size.z() / per,
                unit_name(a->file_unit));
  }
  ImGui::TextDisabled("%s, %s", format_name(a->format), a->source_path.c_str());
  ImGui::TextDisabled("Details and display options are in the asset list below.");
  if (a->kind() == AssetKind::Mesh && a->mesh() && a->mesh()->num_faces() > 0) {
    ImGui::Separator();
    draw_prepare(ctx, *a);
  }
}

}  // namespace meshreel::app
