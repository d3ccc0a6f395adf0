#include <imgui.h>

#include <cstdio>

#include "panels.h"

namespace meshreel::app {

void PlayPanel::Draw(PanelContext& ctx) {
  Playback& pb = ctx.view.playback;
  const Asset* a = pb.asset ? ctx.workspace.find(*pb.asset) : nullptr;
  if (a == nullptr || a->animation() == nullptr) {
    ImGui::TextWrapped(
        "No animation in the workspace. Open a .3ba, a folder or glob of OBJ frames, or a .pc2 (with its "
        "topology OBJ beside it) in the Import tab, or compress one in the Compress tab.");
    return;
  }
  const Animation& anim = *a->animation();
  ImGui::Text("%s", a->name.c_str());
  ImGui::TextDisabled("%lld frames x %lld vertices at %.3g fps (%.2f s)", static_cast<long long>(pb.frame_count),
                      static_cast<long long>(anim.num_vertices()), pb.fps,
                      pb.fps > 0 ? static_cast<double>(pb.frame_count) / pb.fps : 0.0);
  ImGui::Separator();

  // Timeline.
  if (ImGui::Button(pb.playing ? "Pause" : "Play", ImVec2(60.0f, 0.0f))) {
    if (!pb.playing && pb.frame >= static_cast<double>(pb.frame_count - 1)) pb.frame = 0.0;
    pb.playing = !pb.playing;
  }
  ImGui::SameLine();
  if (ImGui::Button("|<")) pb.frame = 0.0;
  ImGui::SameLine();
  if (ImGui::Button("<")) pb.frame = std::max(0.0, static_cast<double>(pb.shown_frame - 1));
  ImGui::SameLine();
  if (ImGui::Button(">")) pb.frame = static_cast<double>(std::min(pb.shown_frame + 1, pb.frame_count - 1));
  ImGui::SameLine();
  ImGui::Checkbox("loop", &pb.loop);
  int frame = static_cast<int>(pb.shown_frame);
  ImGui::SetNextItemWidth(-1.0f);
  if (ImGui::SliderInt("##frame", &frame, 0, static_cast<int>(std::max<int64_t>(pb.frame_count - 1, 0)),
                       "frame %d")) {
    pb.frame = frame;
    pb.playing = false;
  }
  ImGui::SetNextItemWidth(140.0f);
  ImGui::SliderFloat("speed", &pb.speed, 0.1f, 4.0f, "%.2fx", ImGuiSliderFlags_Logarithmic);
  ImGui::Text("frame %lld / %lld   t = %.2f s   display %.0f fps", static_cast<long long>(pb.shown_frame),
              static_cast<long long>(pb.frame_count), pb.fps > 0 ? pb.shown_frame / pb.fps : 0.0,
              ImGui::GetIO().Framerate);
  ImGui::Separator();

  // What is shown.
  const bool has_original = a->original != nullptr;
  if (a->compressed) {
    ImGui::Checkbox("GPU reconstruction", &pb.gpu);
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip(
          "On: the vertex shader reconstructs each vertex from its PCA coefficients (uploaded once) and the\n"
          "frame's basis row; nothing is uploaded per frame; faceted derivative normals.\n"
          "Off: the frame is decoded on the CPU and uploaded with smooth normals (the comparison path).");
    }
  } else {
    ImGui::TextDisabled("Uncompressed frames: played by uploading each frame.");
  }
  ImGui::BeginDisabled(!has_original);
  int which = pb.show_original ? 1 : 0;
  ImGui::RadioButton("decoded", &which, 0);
  ImGui::SameLine();
  ImGui::RadioButton("original", &which, 1);
  pb.show_original = which == 1;
  ImGui::SameLine();
  bool heat = pb.heatmap;
  if (ImGui::Checkbox("error heatmap", &heat)) {
    pb.heatmap = heat;
    ctx.workspace.set_coloring(a->id, heat ? Coloring::Scalar : Coloring::Auto);
  }
  ImGui::EndDisabled();
  if (!has_original) ImGui::TextDisabled("(original frames not in the store: compress an animation to compare)");
  if (a->tracked_take) {
    ImGui::Checkbox("show the take's scans", &pb.show_take);
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip("draw the scan each frame was tracked onto beside it (%zu frames from %s)",
                        a->tracked_take->frames.size(), a->tracked_take->source.c_str());
    }
  }
  if (!anim.head_poses.empty()) {
    ImGui::Checkbox("show the head's motion", &pb.head_motion);
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip(
          "a stabilised animation: its frames are the face in the base model's frame, the head's pose per frame\n"
          "a track of its own. On: the face moves with the head, where it was seen. Off: the face alone, still.");
    }
  }
  if (a->tracking) {
    const TrackingInfo& t = *a->tracking;
    const size_t f = static_cast<size_t>(pb.shown_frame);
    if (f < t.ok.size()) {
      ImGui::Text("tracked frame %s: %s, RMS %.3f mm, inliers %.0f%%", t.frame_names[f].c_str(),
                  t.ok[f] ? "ok" : "FAILED (holds the last good shape)", t.rms_mm[f], 100 * t.inlier_fraction[f]);
    }
  }

  if (a->compression) {
    const CompressionInfo& c = *a->compression;
    ImGui::Separator();
    ImGui::Text("%s .3ba, n = %d components", c.codec.c_str(), c.components);
    ImGui::Text("file size %.1f kB, %.3f bpfv", static_cast<double>(c.file_bytes) / 1024.0,
                c.bpfv(anim.num_frames(), anim.num_vertices()));
    const double raw = static_cast<double>(anim.num_frames()) * static_cast<double>(anim.num_vertices()) * 12.0;
    if (c.file_bytes > 0) ImGui::Text("ratio %.1f : 1 against float32 frames", raw / static_cast<double>(c.file_bytes));
    if (c.error) {
      ImGui::Text("KG error %.4f %%, max %.3f mm, RMS %.3f mm", c.error->kg_percent, c.error->max_mm, c.error->rms_mm);
    } else {
      ImGui::TextDisabled("errors: unknown (no original)");
    }
    if (pb.heatmap) ImGui::Text("this frame: max %.3f mm (colour bar 0 .. %.3f mm)", pb.error_frame_max_mm, pb.error_range_mm);
  }
}

}  // namespace meshreel::app
