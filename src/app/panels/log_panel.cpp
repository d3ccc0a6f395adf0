#include <imgui.h>

#include "panels.h"

namespace meshreel::app {

void LogPanel::Draw(PanelContext& ctx) {
  ImGui::Checkbox("errors only", &errors_only);
  ImGui::SameLine();
  if (ImGui::SmallButton("Clear")) {
    ctx.log.clear();
    seen = 0;
  }
  ImGui::Separator();
  if (ImGui::BeginChild("##log_lines", ImVec2(0, 0), false, ImGuiWindowFlags_HorizontalScrollbar)) {
    for (const LogEntry& e : ctx.log.entries()) {
      if (errors_only && e.level != LogLevel::Error) continue;
      const ImVec4 colour = e.level == LogLevel::Error     ? ImVec4(1.0f, 0.45f, 0.4f, 1.0f)
                            : e.level == LogLevel::Warning ? ImVec4(1.0f, 0.8f, 0.35f, 1.0f)
                                                           : ImVec4(0.85f, 0.85f, 0.85f, 1.0f);
      ImGui::TextDisabled("%s", format_clock(e.time).c_str());
      ImGui::SameLine();
      ImGui::TextColored(colour, "%s", e.text.c_str());
    }
    // Follow new messages, unless the user scrolled up to read older ones.
    if (ctx.log.entries().size() != seen && ImGui::GetScrollY() >= ImGui::GetScrollMaxY() - 20.0f) {
      ImGui::SetScrollHereY(1.0f);
    }
    seen = ctx.log.entries().size();
  }
  ImGui::EndChild();
}

}  // namespace meshreel::app
