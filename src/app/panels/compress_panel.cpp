#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "panels.h"

namespace meshreel::app {

namespace {

bool job_running(const Jobs& jobs, const std::optional<uint64_t>& id) {
  if (!id) return false;
  for (const JobStatus& s : jobs.active()) {
    if (s.id == *id) return true;
  }
  return false;
}

// Bits per frame and vertex against the largest error, one dot per n, on a draw-list plot.
void draw_rate_distortion(const std::vector<RatePoint>& curve, int chosen) {
  if (curve.empty()) return;
  const ImVec2 size(ImGui::GetContentRegionAvail().x, 130.0f);
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("##rd", size);
  ImDrawList* dl = ImGui::GetWindowDrawList();
  dl->AddRectFilled(p0, ImVec2(p0.x + size.x, p0.y + size.y), IM_COL32(30, 30, 34, 255));
  double max_b = 0.0, max_e = 0.0;
  for (const RatePoint& r : curve) {
    max_b = std::max(max_b, r.bpfv);
    max_e = std::max(max_e, r.max_error_mm);
  }
  if (max_b <= 0.0) max_b = 1.0;
  if (max_e <= 0.0) max_e = 1.0;
  const float l = 34.0f, b = 18.0f, t = 6.0f, rgt = 8.0f;
  auto at = [&](const RatePoint& r) {
    return ImVec2(p0.x + l + static_cast<float>(r.bpfv / max_b) * (size.x - l - rgt),
                  p0.y + t + (1.0f - static_cast<float>(r.max_error_mm / max_e)) * (size.y - t - b));
  };
  for (size_t i = 1; i < curve.size(); ++i) dl->AddLine(at(curve[i - 1]), at(curve[i]), IM_COL32(120, 180, 250, 255), 2.0f);
  for (const RatePoint& r : curve) {
    const ImVec2 c = at(r);
    dl->AddCircleFilled(c, r.components == chosen ? 5.0f : 3.0f,
                        r.components == chosen ? IM_COL32(250, 200, 80, 255) : IM_COL32(200, 220, 255, 255));
    char n[16];
    std::snprintf(n, sizeof n, "%d", r.components);
    dl->AddText(ImVec2(c.x + 4.0f, c.y - 14.0f), IM_COL32(200, 200, 200, 200), n);
  }
  char text[64];
  std::snprintf(text, sizeof text, "%.3g mm", max_e);
  dl->AddText(ImVec2(p0.x + 2.0f, p0.y + 2.0f), IM_COL32(200, 200, 200, 255), text);
  std::snprintf(text, sizeof text, "bpfv -> %.3g", max_b);
  const ImVec2 ts = ImGui::CalcTextSize(text);
  dl->AddText(ImVec2(p0.x + size.x - ts.x - 4.0f, p0.y + size.y - 16.0f), IM_COL32(200, 200, 200, 255), text);
  dl->AddText(ImVec2(p0.x + 2.0f, p0.y + size.y - 16.0f), IM_COL32(200, 200, 200, 255), "0");
}

}  // namespace

void CompressPanel::Draw(PanelContext& ctx) {
  Workspace& ws = ctx.workspace;
  const bool busy = job_running(ctx.jobs, job);
  if (!busy) job.reset();

  ImGui::TextWrapped("PCA compression of an animation to .3ba (v1 or the thesis's legacy layout).");
  const Asset* in = input ? ws.find(*input) : nullptr;
  if (in == nullptr || in->animation() == nullptr) {
    input.reset();
    in = nullptr;
    // Default: the selected animation that is not itself a compression result, else the first such.
    for (const Asset& a : ws.assets()) {
      if (a.animation() && !a.compressed && (!in || ws.selected() == a.id)) in = &a;
    }
    if (in) input = in->id;
  }
  ImGui::SetNextItemWidth(220.0f);
  if (ImGui::BeginCombo("frames", in ? in->name.c_str() : "(no animation)")) {
    for (const Asset& a : ws.assets()) {
      if (a.animation() == nullptr) continue;
      if (ImGui::Selectable(a.name.c_str(), input == a.id)) input = a.id;
    }
    ImGui::EndCombo();
  }
  ImGui::SetNextItemWidth(-60.0f);
  ImGui::InputTextWithHint("##frames_path", "or a folder / glob / .pc2", &input_path);
  ImGui::SameLine();
  if (ImGui::Button("Load", ImVec2(-1.0f, 0.0f)) && !input_path.empty()) open_file(ctx.jobs, input_path);
  if (in) {
    const Animation& an = *in->animation();
    ImGui::TextDisabled("%lld frames x %lld vertices, %.1f MB as float32", static_cast<long long>(an.num_frames()),
                        static_cast<long long>(an.num_vertices()),
                        static_cast<double>(an.num_frames()) * static_cast<double>(an.num_vertices()) * 12.0 / 1e6);
  }

  ImGui::Combo("codec", &codec, "v1 (quantised, entropy coded)\0legacy (thesis float32)\0");
  ImGui::Combo("bound", &bound, "components N\0max error (mm)\0KG error (%)\0");
  ImGui::SetNextItemWidth(120.0f);
  if (bound == 0) ImGui::InputInt("components", &components);
  if (bound == 1) ImGui::InputFloat("max error mm", &max_error_mm, 0.0f, 0.0f, "%.3f");
  if (bound == 2) ImGui::InputFloat("KG %", &kg_percent, 0.0f, 0.0f, "%.3f");
  components = std::max(components, 1);
  max_error_mm = std::max(max_error_mm, 0.001f);
  kg_percent = std::max(kg_percent, 0.0001f);
  ImGui::Checkbox("rate-distortion curve (n = 1, 2, 4, ...)", &rate_distortion);

  ImGui::BeginDisabled(in == nullptr || busy);
  if (ImGui::Button("Run")) {
    CompressSettings s;
    s.codec = codec == 0 ? Codec::V1 : Codec::Legacy;
    if (bound == 0) s.components = components;
    if (bound == 1) s.max_error_mm = max_error_mm;
    if (bound == 2) s.kg_percent = kg_percent;
    s.rate_distortion = rate_distortion;
    std::string name = std::filesystem::path(in->name).stem().string();
    job = ctx.jobs.submit("Compress " + in->name, make_compress_job(in->data.index() == 3
                                                                        ? std::get<3>(in->data)
                                                                        : std::shared_ptr<const Animation>(),
                                                                    name, s));
  }
  ImGui::EndDisabled();
  ImGui::SameLine();
  ImGui::BeginDisabled(!busy);
  if (ImGui::Button("Cancel")) ctx.jobs.cancel(*job);
  ImGui::EndDisabled();
  if (busy) {
    for (const JobStatus& st : ctx.jobs.active()) {
      if (st.id == *job) {
        ImGui::SameLine();
        ImGui::ProgressBar(static_cast<float>(st.fraction), ImVec2(-1.0f, 0.0f), st.stage.c_str());
      }
    }
  }

  // The result: the selected compressed asset, else the newest one.
  ImGui::Separator();
  const Asset* out = nullptr;
  for (const Asset& a : ws.assets()) {
    if (a.compressed && (!out || ws.selected() == a.id)) out = &a;
  }
  if (out == nullptr || !out->compression) {
    ImGui::TextDisabled("No compressed animation yet.");
    return;
  }
  const CompressionInfo& c = *out->compression;
  const Animation& an = *out->animation();
  ImGui::Text("%s: %s, n = %d", out->name.c_str(), c.codec.c_str(), c.components);
  const double raw = static_cast<double>(an.num_frames()) * static_cast<double>(an.num_vertices()) * 12.0;
  ImGui::Text("%.1f kB, %.3f bpfv, %.1f : 1", static_cast<double>(c.file_bytes) / 1024.0,
              c.bpfv(an.num_frames(), an.num_vertices()), c.file_bytes ? raw / static_cast<double>(c.file_bytes) : 0.0);
  if (c.error) ImGui::Text("max %.3f mm, RMS %.3f mm, KG %.4f %%", c.error->max_mm, c.error->rms_mm, c.error->kg_percent);
  if (!c.curve.empty()) {
    ImGui::TextDisabled("max error (mm) against bpfv, one dot per n:");
    draw_rate_distortion(c.curve, c.components);
  }
  if (save_path.empty()) save_path = out->name;
  ImGui::SetNextItemWidth(-120.0f);
  ImGui::InputText("##save", &save_path);
  ImGui::SameLine();
  if (ImGui::Button("Save")) {
    std::string p = save_path;
    if (std::filesystem::path(p).extension() != ".3ba") p += ".3ba";
    ctx.jobs.submit("Save " + p, make_save_3ba_job(out->compressed, c.v1_bytes, p));
  }
  ImGui::SameLine();
  if (ImGui::Button("Export .glb")) {
    const std::string p = std::filesystem::path(save_path).replace_extension(".glb").string();
    ctx.jobs.submit("Export " + p, make_export_glb_job(out->compressed, p));
  }
}

}  // namespace meshreel::app
