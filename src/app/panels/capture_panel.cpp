#include <imgui.h>

#include "panels.h"

namespace meshreel::app {

void CapturePanel::Draw(PanelContext& ctx) {
  ImGui::TextWrapped(
      "Recording from a depth camera (OpenNI2 device, .oni file or image sequence) arrives with the capture "
      "issue (src/capture). Until then, point clouds and scans can be opened in the Import tab.");
  ImGui::Separator();
  int recordings = 0;
  for (const Asset& a : ctx.workspace.assets()) {
    if (a.kind() != AssetKind::DepthRecording) continue;
    ++recordings;
    const DepthRecording* r = a.depth_recording();
    ImGui::BulletText("%s: %lld frames, %dx%d", a.name.c_str(), static_cast<long long>(r ? r->frame_count : 0),
                      r ? r->width : 0, r ? r->height : 0);
  }
  if (recordings == 0) ImGui::TextDisabled("No depth recordings in the workspace.");
}

}  // namespace meshreel::app
