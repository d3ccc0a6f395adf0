// The Capture tab: pick a depth source, watch it live (a colour-mapped depth image here and a point cloud in
// the shared viewport), scan a still subject, record a device to .oni and turn a recording into meshes.
//
// Threads: a capture::LiveCapture (meshreel/capture/live_capture.h) owns the open DepthSource and reads it on
// its own thread (next_frame waits, so the UI thread never calls it); the UI takes only the newest frame. Scans
// read frames from the same LiveCapture (through capture::LiveFrames) on the Jobs worker; recording and mesh
// generation are Jobs too.
#include <imgui.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>

#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/capture/live_capture.h"
#include "meshreel/depth_frame.h"
#include "meshreel/render/colormap.h"
#include "panels.h"

namespace meshreel::app {

namespace {

namespace fs = std::filesystem;

void to_view_frame(Mesh& mesh);

// A captured mesh as it enters the store: in the view frame, and a point cloud when it has no faces (the
// Register tab takes either as a target).
AssetData mesh_or_cloud(Mesh mesh) {
  to_view_frame(mesh);
  if (mesh.F.rows() > 0) return std::make_shared<const Mesh>(std::move(mesh));
  auto cloud = std::make_shared<PointCloud>();
  cloud->P = std::move(mesh.V);
  if (mesh.N.rows() == cloud->P.rows()) cloud->N = std::move(mesh.N);
  if (mesh.C.rows() == cloud->P.rows()) cloud->C = std::move(mesh.C);
  return std::shared_ptr<const PointCloud>(std::move(cloud));
}

// The Capture tab's one display convention: depth data comes in the camera frame (x right, y down, z away
// from the camera), and enters the asset store in the view frame (depth_frame.h: turned 180 degrees about x),
// so a scan sits beside its model seen from the front instead of from behind (docs/capture.md).
void to_view_frame(const MatrixX3f& camera, MatrixX3f& view) {
  view = camera;  // same-size assignment keeps the buffer (see back_project)
  camera_to_view(view);
}
void to_view_frame(Mesh& mesh) { camera_to_view(mesh); }

// An image folder has no intrinsics of its own: it takes the tab's fx, fy, cx, cy and depth scale.
void set_image_intrinsics(const float (&fx_fy_cx_cy)[4], float units_per_metre, capture::SourceSpec& spec) {
  if (spec.kind != capture::SourceKind::Images) return;
  CameraIntrinsics k;
  k.fx = fx_fy_cx_cy[0];
  k.fy = fx_fy_cx_cy[1];
  k.cx = fx_fy_cx_cy[2];
  k.cy = fx_fy_cx_cy[3];
  spec.intrinsics = k;
  spec.depth_units_per_metre = units_per_metre;
}

std::string repo_data(const std::string& name) {
#ifdef MESHREEL_SOURCE_DIR
  const fs::path p = fs::path(MESHREEL_SOURCE_DIR) / "data" / "ict-face" / name;
  if (fs::exists(p)) return p.string();
#endif
  return "data/ict-face/" + name;
}

const std::vector<std::array<uint8_t, 3>>& turbo_lut() {
  static const std::vector<std::array<uint8_t, 3>> lut = [] {
    std::vector<std::array<uint8_t, 3>> l(256);
    for (int i = 0; i < 256; ++i) {
      const glm::vec3 c = render::sample_colormap(render::Colormap::Turbo, static_cast<float>(i) / 255.0f);
      l[static_cast<size_t>(i)] = {static_cast<uint8_t>(std::clamp(c.r, 0.0f, 1.0f) * 255.0f + 0.5f),
                                   static_cast<uint8_t>(std::clamp(c.g, 0.0f, 1.0f) * 255.0f + 0.5f),
                                   static_cast<uint8_t>(std::clamp(c.b, 0.0f, 1.0f) * 255.0f + 0.5f)};
    }
    return l;
  }();
  return lut;
}

bool job_active(PanelContext& ctx, const std::optional<uint64_t>& id) {
  if (!id) return false;
  for (const JobStatus& s : ctx.jobs.active()) {
    if (s.id == *id) return true;
  }
  return false;
}

void draw_progress(PanelContext& ctx, std::optional<uint64_t>& id) {
  for (const JobStatus& s : ctx.jobs.active()) {
    if (s.id != *id) continue;
    ImGui::ProgressBar(static_cast<float>(s.fraction), ImVec2(-80.0f, 0.0f), s.stage.c_str());
    ImGui::SameLine();
    ImGui::PushID(static_cast<int>(s.id));
    if (ImGui::Button("Cancel")) ctx.jobs.cancel(s.id);
    ImGui::PopID();
  }
}

}  // namespace

CapturePanel::CapturePanel()
    : virtual_spec(repo_data("ict_face_sensor.vsensor")), cloud_scratch(std::make_shared<OrganizedPointCloud>()) {
  oni_path = repo_data("ict_face_expressions.oni");
}
CapturePanel::~CapturePanel() = default;

bool CapturePanel::opening() const {
  return (live && !live->failed() && seen_frame == 0) || !pending_actions.empty();
}

void CapturePanel::apply_color_offset(capture::SourceSpec& spec) const {
  // Every OpenNI source: a device, its recording, or the virtual sensor standing in for one.
  if (!color_offset_on || spec.kind == capture::SourceKind::Images) return;
  spec.color_from_depth_mm =
      capture::color_pose_from_offset(Eigen::Vector3d(color_offset_mm[0], color_offset_mm[1], color_offset_mm[2]));
}

void CapturePanel::open_spec(PanelContext& ctx, const std::string& text) {
  close(ctx);
  auto spec = capture::parse_source_spec(text);
  if (!spec) {
    ctx.log.error("capture: " + spec.error().message);
    return;
  }
  if (!spec->intrinsics) set_image_intrinsics(intrinsics, units_per_metre, *spec);
  apply_color_offset(*spec);
  // The picker follows what was opened (--capture-source too).
  switch (spec->kind) {
    case capture::SourceKind::Device: source_kind = spec->kind; break;
    case capture::SourceKind::OniFile: source_kind = spec->kind; oni_path = spec->location; break;
    case capture::SourceKind::Images: source_kind = spec->kind; image_dir = spec->location; break;
    case capture::SourceKind::Virtual: source_kind = spec->kind; virtual_spec = spec->location; break;
  }
  source_text = text;
  ctx.log.info("capture: opening " + text);
  live = std::make_shared<capture::LiveCapture>(std::move(*spec));
}

void CapturePanel::close(PanelContext& ctx) {
  if (live) ctx.log.info("capture: closed " + source_text);
  live.reset();  // joins the reader (it waits at most one next_frame timeout)
  seen_frame = 0;
  depth_texture.reset();
  color_texture.reset();
  if (live_asset) ctx.workspace.remove(*live_asset);
  live_asset.reset();
}

void CapturePanel::update(PanelContext& ctx) {
  if (live) {
    for (auto& [error, text] : live->take_messages()) {
      if (error) {
        ctx.log.error("capture: " + text);
      } else {
        ctx.log.info(text);
      }
    }
    DepthFrame frame;
    uint64_t number = 0;
    if (live->newest(seen_frame, frame, number)) {
      seen_frame = number;
      // Colour map: near is warm. The range is the scan limits when set, else the frame's own.
      float lo = min_depth_mm, hi = max_depth_mm;
      const double to_mm = 1000.0 / frame.depth_units_per_metre;
      if (hi <= lo) {
        lo = 1e9f;
        hi = 0;
        for (uint16_t d : frame.depth) {
          if (d == 0) continue;
          lo = std::min(lo, static_cast<float>(d * to_mm));
          hi = std::max(hi, static_cast<float>(d * to_mm));
        }
        if (hi <= lo) hi = lo + 1.0f;
      }
      shown_min_mm = lo;
      shown_max_mm = hi;
      const auto& lut = turbo_lut();
      std::vector<uint8_t> rgba(frame.depth.size() * 4);
      for (size_t i = 0; i < frame.depth.size(); ++i) {
        const double mm = frame.depth[i] * to_mm;
        uint8_t* p = &rgba[i * 4];
        if (frame.depth[i] == 0 || mm < lo || mm > hi) {
          p[0] = p[1] = p[2] = 0;
        } else {
          const int k = std::clamp(static_cast<int>(255.0 * (1.0 - (mm - lo) / (hi - lo))), 0, 255);
          p[0] = lut[static_cast<size_t>(k)][0];
          p[1] = lut[static_cast<size_t>(k)][1];
          p[2] = lut[static_cast<size_t>(k)][2];
        }
        p[3] = 255;
      }
      depth_texture = std::make_unique<render::Texture2D>(
          render::Texture2D::from_rgba(frame.width(), frame.height(), rgba, false));
      if (!frame.color.empty()) {
        std::vector<uint8_t> crgba(frame.color.rgb.size() / 3 * 4, 255);
        for (size_t i = 0; i * 3 < frame.color.rgb.size(); ++i)
          std::copy_n(frame.color.rgb.data() + i * 3, 3, crgba.data() + i * 4);
        color_texture = std::make_unique<render::Texture2D>(
            render::Texture2D::from_rgba(frame.color.width, frame.color.height, crgba, false));
      } else {
        color_texture.reset();
      }
      // The live point cloud, every other pixel, into the reused organized cloud.
      auto& organized = *std::static_pointer_cast<OrganizedPointCloud>(cloud_scratch);
      BackProjectParams bp;
      bp.stride_px = 2;
      if (min_depth_mm > 0) bp.min_depth_mm = min_depth_mm;
      if (max_depth_mm > min_depth_mm) bp.max_depth_mm = max_depth_mm;
      back_project(frame, bp, organized);
      std::shared_ptr<PointCloud>* slot = nullptr;
      for (auto& c : live_clouds) {
        if (!c || c.use_count() == 1) slot = &c;  // held by no one else: the store shows the other one
      }
      if (!slot) {  // both still held (a job took one): let that one go, start a new buffer
        slot = &live_clouds[0];
        *slot = std::make_shared<PointCloud>();
      } else if (!*slot) {
        *slot = std::make_shared<PointCloud>();
      }
      PointCloud& shown = **slot;
      to_view_frame(organized.cloud.P, shown.P);
      to_view_frame(organized.cloud.N, shown.N);
      std::shared_ptr<const PointCloud> cloud = *slot;
      if (live_asset && ctx.workspace.find(*live_asset)) {
        ctx.workspace.set_data(*live_asset, cloud);
      } else {
        Asset a;
        a.name = "live depth";
        a.frame = AssetFrame::DepthCamera;
        a.source_path = source_text;
        a.data = cloud;
        live_asset = ctx.workspace.add(std::move(a));
      }
    }
  }

  // Automation: the next button once no capture job runs; a scan also waits for the source's first frame.
  if (!pending_actions.empty() && !job_active(ctx, scan_job) && !job_active(ctx, record_job) &&
      !job_active(ctx, generate_job)) {
    const std::string action = pending_actions.front();
    if (action == "scan" && (!live || live->failed())) {
      ctx.log.error("capture: --capture-action scan needs an open source (--capture-source)");
      pending_actions.pop_front();
    } else if (action != "scan" || seen_frame > 0) {
      pending_actions.pop_front();
      ctx.log.info("capture: automated " + action);
      if (action == "scan") start_scan(ctx);
      if (action == "record") start_record(ctx);
      if (action == "generate") start_generate(ctx);
    }
  }
}

void CapturePanel::start_scan(PanelContext& ctx) {
  if (!live) {
    ctx.log.error("capture: scan needs an open source");
    return;
  }
  capture::StaticScanParams p;
  p.frames = scan_frames;
  p.min_depth_mm = min_depth_mm;
  p.max_depth_mm = max_depth_mm;
  p.mesh = scan_mesh;
  p.fusion.method = combine_method;
  p.fusion.min_valid_samples = min_samples;
  std::shared_ptr<const capture::LiveCapture> source = live;
  const std::string name = "scan of " + source_text;
  scan_job = ctx.jobs.submit("Static scan", [source, p, name](const ProgressFn& progress) -> JobOutput {
    capture::LiveFrames frames(source);
    auto r = capture::static_scan(frames, p, progress);
    if (!r) return {nullptr, r.error(), ""};
    char summary[128];
    std::snprintf(summary, sizeof summary, "%lld points from %d frames", static_cast<long long>(r->points),
                  r->frames_read);
    auto data = std::make_shared<AssetData>(mesh_or_cloud(std::move(r->mesh)));
    return {[data, name](Workspace& ws) {
              Asset a;
              a.name = name;
              a.frame = AssetFrame::DepthCamera;
              a.data = *data;
              ws.select(ws.add(std::move(a)));
            },
            std::nullopt, summary};
  });
}

void CapturePanel::start_record(PanelContext& ctx) {
  // record_oni opens the device itself: devices and the virtual sensor only.
  std::string uri;
  bool ok = true;
  if (source_kind == capture::SourceKind::Device && !device_uris.empty()) {
    uri = device_uris[static_cast<size_t>(std::clamp(device_index, 0, static_cast<int>(device_uris.size()) - 1))];
  } else if (source_kind == capture::SourceKind::Virtual) {
    auto prepared = capture::prepare_virtual_sensor(virtual_spec, std::nullopt, std::nullopt);
    if (!prepared) {
      ctx.log.error("capture: " + prepared.error().message);
      ok = false;
    }
    uri = capture::kVirtualSensorUri;
  } else {
    ctx.log.error("capture: recording needs a device or the virtual sensor (a file is already a recording)");
    ok = false;
  }
  if (ok) {
    close(ctx);  // the device is opened once, by the recorder
    record_stop = std::make_shared<std::atomic<bool>>(false);
    capture::RecordParams rp;
    rp.frames = record_frames;
    auto stop = record_stop;
    const std::string out = record_path;
    record_job = ctx.jobs.submit("Record", [uri, out, rp, stop](const ProgressFn&) mutable -> JobOutput {
      rp.stop = stop.get();
      auto r = capture::record_oni(uri, out, rp);
      if (!r) return {nullptr, r.error(), ""};
      if (!r->interruption.empty()) return {nullptr, Error{r->interruption}, ""};
      return {[](Workspace&) {}, std::nullopt,
              std::to_string(r->frames_in_file) + " frames to " + out + " at " + std::to_string(int(r->fps)) + " fps"};
    });
  }
}

void CapturePanel::start_generate(PanelContext& ctx) {
  // From the recording just made, or the open .oni / image folder.
  std::string text = source_kind == capture::SourceKind::OniFile  ? "oni:" + oni_path
                     : source_kind == capture::SourceKind::Images ? "images:" + image_dir
                                                                  : "oni:" + record_path;
  auto spec = capture::parse_source_spec(text);
  if (!spec) {
    ctx.log.error("capture: " + spec.error().message);
  } else {
    set_image_intrinsics(intrinsics, units_per_metre, *spec);
    apply_color_offset(*spec);
    TakeGeneration gen;
    gen.source = *spec;
    gen.mesh = scan_mesh;
    gen.min_depth_mm = min_depth_mm;
    gen.max_depth_mm = max_depth_mm;
    gen.max_frames = generate_max_frames;
    const std::string stem = fs::path(spec->location).stem().string();
    generate_job = ctx.jobs.submit("Generate meshes", make_generate_take_job(std::move(gen), stem + " take"));
  }
}

void CapturePanel::Draw(PanelContext& ctx) {
  // ---- source picker ----
  if (ImGui::CollapsingHeader("Source", ImGuiTreeNodeFlags_DefaultOpen)) {
    if (ImGui::RadioButton("device", source_kind == capture::SourceKind::Device)) source_kind = capture::SourceKind::Device;
    ImGui::SameLine();
    if (ImGui::RadioButton(".oni", source_kind == capture::SourceKind::OniFile)) source_kind = capture::SourceKind::OniFile;
    ImGui::SameLine();
    if (ImGui::RadioButton("images", source_kind == capture::SourceKind::Images)) source_kind = capture::SourceKind::Images;
    ImGui::SameLine();
    if (ImGui::RadioButton("virtual", source_kind == capture::SourceKind::Virtual)) source_kind = capture::SourceKind::Virtual;
    std::string spec;
    switch (source_kind) {
      case capture::SourceKind::Device: {
        if (!devices_listed || ImGui::SmallButton("Refresh devices")) {
          devices_listed = true;
          device_uris.clear();
          device_labels.clear();
          auto list = capture::list_openni_devices();
          if (!list) {
            ctx.log.error("capture: " + list.error().message);
          } else {
            for (const auto& d : *list) {
              device_uris.push_back(d.uri);
              device_labels.push_back(d.vendor + " " + d.name + " (" + d.uri + ")");
            }
          }
        }
        if (device_uris.empty()) {
          ImGui::TextDisabled("No OpenNI2 devices found.");
        } else {
          device_index = std::clamp(device_index, 0, static_cast<int>(device_uris.size()) - 1);
          if (ImGui::BeginCombo("device", device_labels[static_cast<size_t>(device_index)].c_str())) {
            for (size_t i = 0; i < device_labels.size(); ++i) {
              if (ImGui::Selectable(device_labels[i].c_str(), static_cast<int>(i) == device_index)) {
                device_index = static_cast<int>(i);
              }
            }
            ImGui::EndCombo();
          }
          spec = "device:" + device_uris[static_cast<size_t>(device_index)];
        }
        break;
      }
      case capture::SourceKind::OniFile:
        ImGui::InputTextWithHint("file", "/path/to/recording.oni", &oni_path);
        if (ImGui::SmallButton("bundled recording")) oni_path = repo_data("ict_face_expressions.oni");
        spec = "oni:" + oni_path;
        break;
      case capture::SourceKind::Images:
        ImGui::InputTextWithHint("folder", "/path/to/depth_pngs", &image_dir);
        ImGui::InputFloat4("fx fy cx cy", intrinsics, "%.1f");
        ImGui::InputFloat("units per metre", &units_per_metre, 0, 0, "%.0f");
        spec = "images:" + image_dir;
        break;
      case capture::SourceKind::Virtual:
        ImGui::InputTextWithHint("spec", "mesh, animation, image folder or .vsensor", &virtual_spec);
        if (ImGui::SmallButton("bundled sensor")) virtual_spec = repo_data("ict_face_sensor.vsensor");
        spec = "virtual:" + virtual_spec;
        break;
    }
    if (source_kind != capture::SourceKind::Images) {
      // Only for sensors whose driver cannot register depth to colour itself (the source's description says
      // which it does); the offset is the colour camera's centre in the depth camera's frame.
      ImGui::Checkbox("colour camera offset", &color_offset_on);
      if (ImGui::IsItemHovered())
        ImGui::SetTooltip("A sensor without depth-to-colour registration: where its colour camera sits beside the\n"
                          "depth camera (mm, depth camera frame: x right, y down, z forward), from its calibration.\n"
                          "Applies when the source is opened and to meshes generated from a recording.");
      if (color_offset_on) {
        ImGui::SameLine();
        ImGui::SetNextItemWidth(180);
        ImGui::InputFloat3("mm##coloffset", color_offset_mm, "%.1f");
        for (float& c : color_offset_mm) c = std::clamp(c, -1000.0f, 1000.0f);
      }
    }
    ImGui::BeginDisabled(spec.empty() || spec.back() == ':');
    if (ImGui::Button("Open")) open_spec(ctx, spec);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!live);
    if (ImGui::Button("Close")) close(ctx);
    ImGui::EndDisabled();
    ImGui::SameLine();
    if (!live) {
      ImGui::TextDisabled("no source open");
    } else if (live->failed()) {
      ImGui::TextColored(ImVec4(1.0f, 0.4f, 0.4f, 1.0f), "failed (see the log)");
    } else if (!live->opened()) {
      ImGui::TextDisabled("opening...");
    } else {
      ImGui::Text("frame %llu", static_cast<unsigned long long>(seen_frame));
    }
  }

  // ---- the live depth image, and the colour image beside it where the source has colour ----
  if (depth_texture && depth_texture->valid()) {
    const bool color = color_texture && color_texture->valid();
    const float avail = ImGui::GetContentRegionAvail().x;
    const float w = std::min(color ? 0.5f * (avail - ImGui::GetStyle().ItemSpacing.x) : avail, 360.0f);
    const float h = w * static_cast<float>(depth_texture->height()) / static_cast<float>(std::max(1, depth_texture->width()));
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<uintptr_t>(depth_texture->id())), ImVec2(w, h));
    if (color) {
      ImGui::SameLine();
      ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<uintptr_t>(color_texture->id())), ImVec2(w, h));
    }
    ImGui::TextDisabled("%s  %.0f..%.0f mm (turbo, near is red)", live ? live->info().description.c_str() : "",
                        shown_min_mm, shown_max_mm);
  }

  const bool have_frames = live && live->opened() && !live->failed();
  // ---- static scan ----
  if (ImGui::CollapsingHeader("Static scan", ImGuiTreeNodeFlags_DefaultOpen)) {
    ImGui::InputFloat("min depth mm", &min_depth_mm, 10, 100, "%.0f");
    ImGui::InputFloat("max depth mm", &max_depth_mm, 10, 100, "%.0f");
    ImGui::InputInt("frames to combine", &scan_frames);
    scan_frames = std::clamp(scan_frames, 1, 1000);
    ImGui::Combo("combine", reinterpret_cast<int*>(&combine_method), "median\0mean near median\0");
    ImGui::InputInt("min samples", &min_samples);
    min_samples = std::clamp(min_samples, 1, scan_frames);
    ImGui::Combo("mesh", reinterpret_cast<int*>(&scan_mesh), "points\0grid\0");
    if (job_active(ctx, scan_job)) {
      draw_progress(ctx, scan_job);
    } else {
      scan_job.reset();
      ImGui::BeginDisabled(!have_frames);
      if (ImGui::Button("Scan")) start_scan(ctx);
      ImGui::EndDisabled();
      if (!have_frames) {
        ImGui::SameLine();
        ImGui::TextDisabled("open a source first");
      }
    }
  }

  // ---- recording ----
  if (ImGui::CollapsingHeader("Record")) {
    ImGui::InputInt("frames", &record_frames);
    record_frames = std::max(record_frames, 0);
    ImGui::InputText("to .oni", &record_path);
    if (job_active(ctx, record_job)) {
      if (ImGui::Button("Stop") && record_stop) record_stop->store(true);
      ImGui::SameLine();
      ImGui::TextDisabled("recording...");
    } else {
      record_job.reset();
      if (ImGui::Button("Record")) start_record(ctx);
    }
    ImGui::InputInt("max frames", &generate_max_frames);
    generate_max_frames = std::max(generate_max_frames, 0);
    if (job_active(ctx, generate_job)) {
      draw_progress(ctx, generate_job);
    } else {
      generate_job.reset();
      if (ImGui::Button("Generate meshes")) start_generate(ctx);
    }
  }

  // ---- photographing the base model (docs/capture.md) ----
  if (ImGui::CollapsingHeader("Photographing the base model")) {
    auto item = [](const char* text) {
      ImGui::Bullet();
      ImGui::TextWrapped("%s", text);
    };
    item("ISO 100, f/8 or smaller, 1/100 s, fixed 50 mm lens (no zoom), studio flash.");
    item("At least 15 photos ~10 degrees apart, in three rings at 45, 90 and 135 degrees.");
    item("A textured background or coded targets, so photos can be aligned.");
    item("Head resting against a wall (it must not move), eyes closed.");
  }
}

}  // namespace meshreel::app
