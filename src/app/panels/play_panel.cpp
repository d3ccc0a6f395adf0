#include <imgui.h>

#include "panels.h"

namespace meshreel::app {

void PlayPanel::Draw(PanelContext& ctx) {
  ImGui::TextWrapped(
      "Playback of animations and .3ba files in the viewport (positions streamed into the GPU mesh each "
      "frame) arrives with the playback issue.");
  ImGui::Separator();
  int count = 0;
  for (const Asset& a : ctx.workspace.assets()) {
    if (const Animation* anim = a.animation()) {
      ++count;
      ImGui::BulletText("%s: %lld frames at %.3g fps (%.2f s)", a.name.c_str(),
                        static_cast<long long>(anim->num_frames()), anim->fps,
                        anim->fps > 0 ? static_cast<double>(anim->num_frames()) / anim->fps : 0.0);
    }
  }
  if (count == 0) ImGui::TextDisabled("No animations in the workspace.");
}

}  // namespace meshreel::app
