#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "panels.h"

namespace meshreel::app {

namespace {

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

const Asset* CompressPanel::input_asset(const Workspace& ws) {
  const Asset* in = input ? ws.find(*input) : nullptr;
  if (in == nullptr || in->animation() == nullptr) {
    input.reset();
    in = nullptr;
  }
  // Default: the selected animation that is not itself a compression result (a take just tracked is
  // selected), else the one already chosen, else the first such.
  if (const auto sel = ws.selected(); sel && sel != last_selected) {
    last_selected = sel;
    const Asset* a = ws.find(*sel);
    if (a && a->animation() && !a->compressed) in = a;
  }
  if (!in) {
    for (const Asset& a : ws.assets()) {
      if (a.animation() && !a.compressed) {
        in = &a;
        break;
      }
    }
  }
  if (in) input = in->id;
  return in;
}

const Asset* CompressPanel::output_asset(const Workspace& ws) const {
  // The selected compressed asset, else the newest one.
  const Asset* out = nullptr;
  for (const Asset& a : ws.assets()) {
    if (a.compressed && a.compression && (!out || ws.selected() == a.id)) out = &a;
  }
  return out;
}

std::optional<uint64_t> CompressPanel::start_compress(PanelContext& ctx) {
  const Asset* in = input_asset(ctx.workspace);
  if (!in) {
    ctx.log.error("Compress: no animation to compress (track a take, or open frames)");
    return std::nullopt;
  }
  if (job_running(ctx.jobs, job)) return std::nullopt;
  CompressSettings s;
  s.codec = codec;
  if (bound == Bound::Components) s.components = components;
  if (bound == Bound::MaxError) s.max_error_mm = max_error_mm;
  if (bound == Bound::KgError) s.kg_percent = kg_percent;
  s.rate_distortion = rate_distortion;
  const std::string name = std::filesystem::path(in->name).stem().string();
  job = ctx.jobs.submit("Compress " + in->name,
                        make_compress_job(std::get<std::shared_ptr<const Animation>>(in->data), name, s, in->tracked_take));
  return job;
}

std::optional<uint64_t> CompressPanel::start_save(PanelContext& ctx) {
  const Asset* out = output_asset(ctx.workspace);
  if (!out) {
    ctx.log.error("Compress: nothing to save yet (run a compression first)");
    return std::nullopt;
  }
  std::string p = save_path.empty() ? out->name : save_path;
  if (std::filesystem::path(p).extension() != ".3ba") p += ".3ba";
  return ctx.jobs.submit("Save " + p, make_save_3ba_job(out->compressed, out->compression->v1_bytes, p));
}

std::optional<uint64_t> CompressPanel::start_export(PanelContext& ctx) {
  const Asset* out = output_asset(ctx.workspace);
  if (!out) {
    ctx.log.error("Compress: nothing to export yet (run a compression first)");
    return std::nullopt;
  }
  std::string p = export_path;
  if (p.empty()) p = std::filesystem::path(save_path.empty() ? out->name : save_path).replace_extension(".glb").string();
  return ctx.jobs.submit("Export " + p, make_export_glb_job(out->compressed, p));
}

void CompressPanel::Draw(PanelContext& ctx) {
  Workspace& ws = ctx.workspace;
  const bool busy = job_running(ctx.jobs, job);
  if (!busy) job.reset();

  ImGui::TextWrapped("PCA compression of an animation to .3ba (v1 or the thesis's legacy layout).");
  const Asset* in = input_asset(ws);
  ImGui::SetNextItemWidth(220.0f);
  if (ImGui::BeginCombo("frames", in ? in->name.c_str() : "(no animation)")) {
    for (const Asset& a : ws.assets()) {
      if (a.animation() == nullptr) continue;
      if (ImGui::Selectable(a.name.c_str(), input == a.id)) {
        input = a.id;
        in = &a;
      }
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

  ImGui::Combo("codec", reinterpret_cast<int*>(&codec), "v1 (quantised, entropy coded)\0legacy (thesis float32)\0");
  ImGui::Combo("bound", reinterpret_cast<int*>(&bound), "components N\0max error (mm)\0KG error (%)\0");
  ImGui::SetNextItemWidth(120.0f);
  if (bound == Bound::Components) ImGui::InputInt("components", &components);
  if (bound == Bound::MaxError) ImGui::InputFloat("max error mm", &max_error_mm, 0.0f, 0.0f, "%.3f");
  if (bound == Bound::KgError) ImGui::InputFloat("KG %", &kg_percent, 0.0f, 0.0f, "%.3f");
  components = std::max(components, 1);
  max_error_mm = std::max(max_error_mm, 0.001f);
  kg_percent = std::max(kg_percent, 0.0001f);
  ImGui::Checkbox("rate-distortion curve (n = 1, 2, 4, ...)", &rate_distortion);

  ImGui::BeginDisabled(in == nullptr || busy);
  if (ImGui::Button("Run")) start_compress(ctx);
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

  ImGui::Separator();
  const Asset* out = output_asset(ws);
  if (out == nullptr) {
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
  if (ImGui::Button("Save")) start_save(ctx);
  ImGui::SameLine();
  if (ImGui::Button("Export .glb")) start_export(ctx);
}

}  // namespace meshreel::app
