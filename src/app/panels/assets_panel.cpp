#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "panels.h"

namespace meshreel::app {

std::string format_length_mm(double mm) {
  char text[64];
  if (std::abs(mm) >= 1000.0) {
    std::snprintf(text, sizeof text, "%.3g m", mm / 1000.0);
  } else if (std::abs(mm) >= 10.0) {
    std::snprintf(text, sizeof text, "%.1f mm", mm);
  } else {
    std::snprintf(text, sizeof text, "%.3g mm", mm);
  }
  return text;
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

void draw_asset_summary(const Asset& a) {
  const AssetStats s = asset_stats(a);
  const Mesh* m = a.mesh();
  const char* kind = asset_kind_name(a.kind());
  if (a.kind() == AssetKind::Mesh && m && m->num_faces() == 0) kind = "mesh without faces (shown as points)";
  if (ImGui::BeginTable("##info", 2, ImGuiTableFlags_SizingFixedFit | ImGuiTableFlags_RowBg)) {
    auto row = [](const char* key, const char* fmt, auto... args) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextDisabled("%s", key);
      ImGui::TableNextColumn();
      ImGui::Text(fmt, args...);
    };
    row("kind", "%s", kind);
    if (a.kind() == AssetKind::Mesh || a.kind() == AssetKind::Animation) {
      row("vertices", "%lld", static_cast<long long>(s.vertices));
      row("faces", "%lld", static_cast<long long>(s.faces));
      if (m && m->source_polygon_count > 0 && m->source_polygon_count != s.faces) {
        row("in the file", "%lld polygons", static_cast<long long>(m->source_polygon_count));
      }
      row("UVs", "%s", s.uvs > 0 ? std::to_string(s.uvs).c_str() : "none");
      row("normals", "%s", s.has_normals ? "from the file" : "none (computed for display)");
      if (s.has_colors) row("colours", "%s", "per vertex");
      if (s.has_scalar) row("scalar", "per vertex (%.4g .. %.4g)", m->Q.minCoeff(), m->Q.maxCoeff());
      if (m && !m->material.texture_path.empty()) row("texture", "%s", m->material.texture_path.c_str());
    } else if (a.kind() == AssetKind::PointCloud) {
      row("points", "%lld", static_cast<long long>(s.vertices));
      row("normals", "%s", s.has_normals ? "yes" : "no");
      row("confidence", "%s", s.has_scalar ? "yes" : "no");
    }
    if (s.frames > 0) row("frames", "%lld", static_cast<long long>(s.frames));
    row("frame", "%s", asset_frame_text(a.frame));
    if (const Animation* anim = a.animation(); anim && !anim->head_poses.empty()) {
      row("head track", "%zu poses (stabilised: the face in the model's frame, the head's motion apart)",
          anim->head_poses.size());
    }
    if (!s.box.empty && !a.photo_check) {
      const Eigen::Vector3f size = s.box.size();
      const double per = mm_per_unit(a.file_unit);
      row("size (mm)", "%.1f x %.1f x %.1f", size.x(), size.y(), size.z());
      row("size (file)", "%.4g x %.4g x %.4g %s", size.x() / per, size.y() / per, size.z() / per,
          unit_name(a.file_unit));
      row("box min (mm)", "%.1f, %.1f, %.1f", s.box.min.x(), s.box.min.y(), s.box.min.z());
      row("box max (mm)", "%.1f, %.1f, %.1f", s.box.max.x(), s.box.max.y(), s.box.max.z());
    }
    if (!a.source_path.empty() && a.photo_check) {
      // A reconstruction's camera poses: structure from motion has no scale, so no unit to show or choose.
      row("file", "%s", a.source_path.c_str());
      row("units", "%s", "the reconstruction's own (no scale)");
    } else if (!a.source_path.empty()) {
      row("file", "%s", a.source_path.c_str());
      row("format", "%s", format_name(a.format));
      row("file unit", "%s (%s)", unit_name(a.file_unit), a.unit_was_guessed ? "guessed" : "chosen");
    }
    ImGui::EndTable();
  }
}

void AssetsPanel::Draw(PanelContext& ctx) {
  Workspace& ws = ctx.workspace;
  if (ws.empty()) {
    ImGui::TextDisabled("No assets yet: open a file in the Import tab.");
    return;
  }
  std::optional<uint64_t> to_remove;
  const float list_h = std::min(ImGui::GetTextLineHeightWithSpacing() * (ws.assets().size() + 1.5f), 150.0f);
  if (ImGui::BeginChild("##asset_list", ImVec2(0, list_h), true)) {
    for (const Asset& a : ws.assets()) {
      ImGui::PushID(static_cast<int>(a.id));
      bool visible = a.visible;
      if (ImGui::Checkbox("##visible", &visible)) ws.set_visible(a.id, visible);
      if (ImGui::IsItemHovered()) ImGui::SetTooltip("show in the viewport");
      ImGui::SameLine();
      char label[256];
      std::snprintf(label, sizeof label, "%s  [%s]", a.name.c_str(), asset_kind_name(a.kind()));
      if (ImGui::Selectable(label, ws.selected() == a.id)) ws.select(a.id);
      if (ImGui::BeginPopupContextItem()) {
        if (ImGui::MenuItem("Remove")) to_remove = a.id;
        ImGui::EndPopup();
      }
      ImGui::PopID();
    }
  }
  ImGui::EndChild();
  if (to_remove) ws.remove(*to_remove);

  const Asset* a = ws.selected() ? ws.find(*ws.selected()) : nullptr;
  if (a == nullptr) {
    ImGui::TextDisabled("Select an asset to see its details.");
    return;
  }
  const char* modes[] = {"auto", "plain", "texture", "scalar (colormap)", "vertex colour"};
  int mode = static_cast<int>(a->coloring);
  ImGui::SetNextItemWidth(170.0f);
  if (ImGui::Combo("colour by", &mode, modes, IM_ARRAYSIZE(modes))) {
    ws.set_coloring(a->id, static_cast<Coloring>(mode));
  }
  ImGui::SameLine();
  if (ImGui::SmallButton("Remove")) {
    ws.remove(a->id);
    return;
  }
  draw_asset_summary(*a);
}

}  // namespace meshreel::app
