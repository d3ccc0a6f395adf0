#include <imgui.h>
#include <imgui_stdlib.h>

#include "../commands.h"
#include "panels.h"

namespace meshreel::app {

namespace {
constexpr Unit kUnits[] = {Unit::Millimetre, Unit::Centimetre, Unit::Metre};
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

  ImGui::Separator();
  const Asset* a = ctx.workspace.selected() ? ctx.workspace.find(*ctx.workspace.selected()) : nullptr;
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
}

}  // namespace meshreel::app
