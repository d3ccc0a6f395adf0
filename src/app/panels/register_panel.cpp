#include <imgui.h>

#include "panels.h"

namespace meshreel::app {

namespace {
// A combo over the assets that have geometry; keeps the choice by id so renames and removals are safe.
void pick_geometry(const char* label, const Workspace& ws, std::optional<uint64_t>& choice) {
  const Asset* current = choice ? ws.find(*choice) : nullptr;
  if (current == nullptr) choice.reset();
  if (ImGui::BeginCombo(label, current ? current->name.c_str() : "(choose)")) {
    for (const Asset& a : ws.assets()) {
      if (a.mesh() == nullptr && a.point_cloud() == nullptr) continue;
      if (ImGui::Selectable(a.name.c_str(), choice == a.id)) choice = a.id;
    }
    ImGui::EndCombo();
  }
}
}  // namespace

void RegisterPanel::Draw(PanelContext& ctx) {
  ImGui::TextWrapped(
      "Rigid (ICP + Kabsch) then non-rigid (affine, RBF, deformation graph) registration of the base model "
      "to each scan arrives with the registration issue. The pickers below already choose from the workspace.");
  ImGui::Separator();
  ImGui::SetNextItemWidth(220.0f);
  pick_geometry("model (source)", ctx.workspace, source);
  ImGui::SetNextItemWidth(220.0f);
  pick_geometry("scan (target)", ctx.workspace, target);
  ImGui::BeginDisabled();
  ImGui::Button("Align rigidly");
  ImGui::SameLine();
  ImGui::Button("Track frames");
  ImGui::EndDisabled();
}

}  // namespace meshreel::app
