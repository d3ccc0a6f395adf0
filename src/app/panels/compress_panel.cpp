#include <imgui.h>

#include "panels.h"

namespace meshreel::app {

void CompressPanel::Draw(PanelContext& ctx) {
  ImGui::TextWrapped(
      "PCA compression of a tracked animation to .3ba arrives with the compression issue. Animations in the "
      "workspace are listed here.");
  ImGui::Separator();
  int count = 0;
  for (const Asset& a : ctx.workspace.assets()) {
    if (const Animation* anim = a.animation()) {
      ++count;
      const double mb = static_cast<double>(anim->num_frames()) * anim->num_vertices() * 3 * 4 / 1e6;
      ImGui::BulletText("%s: %lld frames x %lld vertices, %.1f MB uncompressed", a.name.c_str(),
                        static_cast<long long>(anim->num_frames()), static_cast<long long>(anim->num_vertices()),
                        mb);
    }
  }
  if (count == 0) ImGui::TextDisabled("No animations in the workspace.");
}

}  // namespace meshreel::app
