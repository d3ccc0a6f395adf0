#include "app.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>
#include <imgui_stdlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <utility>

#include <Eigen/LU>

#include "commands.h"
#include "meshreel/capture/depth_source.h"

namespace meshreel::app {

namespace {

constexpr double kAutomationTimeoutS = 300.0;  // a hung load must not hang a test run forever

void on_glfw_error(int code, const char* description) {
  std::fprintf(stderr, "meshreel-studio: GLFW error %d: %s\n", code, description);
}

void on_glfw_close(GLFWwindow* window) {
  if (auto* app = static_cast<App*>(glfwGetWindowUserPointer(window))) app->on_close_request();
}

void on_glfw_drop(GLFWwindow* window, int count, const char** paths) {
  auto* app = static_cast<App*>(glfwGetWindowUserPointer(window));
  std::vector<std::string> list(paths, paths + count);
  if (app) app->on_drop(std::move(list));
}

const Tab kTabs[kTabCount] = {Tab::Capture, Tab::Import, Tab::Register, Tab::Compress, Tab::Play};

}  // namespace

const char* tab_name(Tab tab) {
  switch (tab) {
    case Tab::Capture: return "Capture";
    case Tab::Import: return "Import";
    case Tab::Register: return "Register";
    case Tab::Compress: return "Compress";
    case Tab::Play: return "Play";
  }
  return "?";
}

std::optional<Tab> parse_tab(std::string_view name) {
  for (Tab t : kTabs) {
    const std::string_view n = tab_name(t);
    if (n.size() == name.size() && std::equal(n.begin(), n.end(), name.begin(), [](char a, char b) {
          return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
        })) {
      return t;
    }
  }
  return std::nullopt;
}

App::App(Options options) : options_(std::move(options)) {
  // A three-quarter view from slightly above reads a face's shape better than a straight front view.
  view_.camera.yaw_rad = 0.45f;
  view_.camera.pitch_rad = 0.12f;
}

App::~App() {
  renderer_.reset();  // GL objects go while the context still exists
  if (imgui_ready_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
    ImGui::DestroyContext();
  }
  if (window_) glfwDestroyWindow(window_);
  glfwTerminate();
}

void App::on_drop(std::vector<std::string> paths) {
  for (auto& p : paths) dropped_.push_back(std::move(p));
}

bool App::init_window() {
  glfwSetErrorCallback(on_glfw_error);
  if (!glfwInit()) return false;
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_SAMPLES, 4);  // a soft hint: smooth silhouettes where the display offers it
  // Screenshots are of the whole window at exactly the requested size.
  if (!options_.screenshot.empty()) glfwWindowHint(GLFW_RESIZABLE, GLFW_FALSE);
  window_ = glfwCreateWindow(options_.width, options_.height, "MeshReel Studio", nullptr, nullptr);
  if (!window_) return false;
  glfwMakeContextCurrent(window_);
  // Automated runs render as fast as they can; interactive ones follow the display.
  glfwSwapInterval(options_.frames > 0 ? 0 : 1);
  glfwSetWindowUserPointer(window_, this);
  glfwSetDropCallback(window_, on_glfw_drop);
  glfwSetWindowCloseCallback(window_, on_glfw_close);
  return true;
}

void App::init_imgui() {
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGuiIO& io = ImGui::GetIO();
  io.IniFilename = nullptr;  // the layout is fixed; nothing to remember between runs
  const char* font = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";
  if (std::filesystem::exists(font)) io.Fonts->AddFontFromFileTTF(font, 15.0f);
  ImGui::StyleColorsDark();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 0.0f;
  style.FrameRounding = 3.0f;
  style.WindowBorderSize = 0.0f;
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  imgui_ready_ = true;
}

int App::run() {
  if (!options_.tab.empty()) {
    auto t = parse_tab(options_.tab);
    if (!t) {
      std::fprintf(stderr, "meshreel-studio: unknown tab '%s' (capture, import, register, compress, play)\n",
                   options_.tab.c_str());
      return 2;
    }
    tab_ = *t;
  }
  if (!init_window()) {
    std::fprintf(stderr, "meshreel-studio: cannot open a window (no display?)\n");
    return 1;
  }
  init_imgui();
  renderer_ = std::make_unique<render::Renderer>();
  auto shader_dir = render::locate_shader_dir();
  Status ready = shader_dir ? renderer_->init(*shader_dir) : Status(shader_dir.error());
  if (!ready) {
    std::fprintf(stderr, "meshreel-studio: %s\n", ready.error().message.c_str());
    return 1;
  }
  log_.info("MeshReel Studio on " + renderer_->gl_description());

  // The project first, so the files opened beside it are added to it; then a newer recovery copy is offered.
  if (!options_.open_project.empty()) {
    start_open_project(options_.open_project, false);
    project_path_ = options_.open_project;  // already now: its recovery copy is the one to look for
  }
  if (recovery_is_newer(recovery_dir(), project_path_)) {
    if (options_.recover == "yes") {
      start_open_project(recovery_dir(), true);
    } else if (options_.recover == "no") {
      remove_recovery(recovery_dir());
    } else if (options_.frames > 0) {
      log_.warning("an autosaved copy of unsaved work is at " + recovery_dir() + " (restore it with --recover yes)");
    } else {
      recovery_offer_ = recovery_dir();
    }
  }
  for (const std::string& path : options_.open) open_file(jobs_, path);
  if (options_.capture_frames > 0) {
    capture_.scan_frames = capture_.record_frames = capture_.generate_max_frames = options_.capture_frames;
  }
  if (!options_.capture_record_to.empty()) capture_.record_path = options_.capture_record_to;
  steps_.assign(options_.steps.begin(), options_.steps.end());
  if (!options_.capture_source.empty()) {
    PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
    capture_.open_spec(ctx, options_.capture_source);
  }
  // Automated runs must give the same picture every time: no playback clock unless asked for.
  if (options_.frames > 0) view_.playback.playing = false;
  automation_start_s_ = glfwGetTime();

  while (!glfwWindowShouldClose(window_) && !closing_) {
    frame();
    if (automation_done()) break;
  }
  jobs_.cancel_all();
  saver_.wait();  // a save in flight finishes: its manifest is renamed in place or not at all
  // A clean exit is not a crash: the recovery copy goes (unsaved work was saved or declined). An automated
  // run leaves it for the next one, which is how the recovery tests look at it.
  if (options_.frames <= 0) remove_recovery(recovery_dir());
  {
    PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
    capture_.close(ctx);  // stops the reader thread and frees its texture while GL is still there
  }
  if (options_.list_assets) print_assets();
  return exit_code_;
}

// ---- Projects ------------------------------------------------------------------------------------------

std::string App::recovery_dir() const {
  return project_path_.empty() ? untitled_recovery_path() : recovery_path(project_path_);
}

void App::on_close_request() {
  // Automation never waits for an answer; nothing unsaved, nothing to ask.
  if (options_.frames > 0 || !unsaved()) return;
  glfwSetWindowShouldClose(window_, GLFW_FALSE);
  close_asked_ = true;
}

nlohmann::json App::settings_json() const {
  // The panels' parameters as --set fields (so they go back through apply_set, which validates them) and the
  // landmarks. Asset fields (register.source, ...) are not kept: names may change, and a project reopened
  // starts with nothing picked.
  auto num = [](double x) {
    char b[32];
    std::snprintf(b, sizeof b, "%.9g", x);
    return std::string(b);
  };
  // A smoothing width: "auto" (negative) or frames.
  auto sigma = [&](double x) { return x < 0 ? std::string("auto") : num(x); };
  nlohmann::json set = {
      {"register.method", method_name(register_.settings.plan.method)},
      {"register.start", start_kind_name(register_.settings.plan.start.kind)},
      {"register.node_spacing_mm", num(register_.settings.plan.graph.node_spacing_mm)},
      {"register.evidence_z", num(register_.settings.plan.graph.evidence_z_start) + ":" +
                                  num(register_.settings.plan.graph.evidence_z_full)},
      {"register.max_rms_mm", num(register_.settings.track.max_rms_mm)},
      {"register.denoise_mm", num(register_.settings.target.denoise_radius_mm)},
      {"register.stabilize", register_.settings.stabilize ? "on" : "off"},
      {"register.second_pass", register_.settings.second_pass ? "on" : "off"},
      {"register.source_pose", register_.settings.track.source_pose_candidate ? "on" : "off"},
      {"register.rigid_when_still", register_.settings.track.rigid_when_nothing_moved ? "on" : "off"},
      {"register.measurement_refit", register_.settings.plan.refine_on_measurements ? "on" : "off"},
      {"register.head_smooth_frames", sigma(register_.settings.head_smooth.sigma_frames)},
      {"register.smooth_expression", sigma(register_.settings.expression_smooth.sigma_frames)},
      {"register.keep_onsets", register_.settings.expression_smooth.kink_ratio > 0 ? "on" : "off"},
      {"register.background_gap_mm", num(register_.settings.background_gap_mm)},
      {"register.color", register_.settings.plan.graph.texture.w_texture > 0 ? "on" : "off"},
      {"compress.codec", compress_.codec == Codec::V1 ? "v1" : "legacy"},
      {"capture.min_depth_mm", num(capture_.min_depth_mm)},
      {"play.take", view_.playback.show_take ? "on" : "off"},
      {"play.head_motion", view_.playback.head_motion ? "on" : "off"}};
  if (capture_.max_depth_mm > 0) set["capture.max_depth_mm"] = num(capture_.max_depth_mm);
  set["capture.color_offset_mm"] = capture_.color_offset_on ? num(capture_.color_offset_mm[0]) + "," +
                                                                  num(capture_.color_offset_mm[1]) + "," +
                                                                  num(capture_.color_offset_mm[2])
                                                            : "off";
  if (compress_.bound == CompressPanel::Bound::Components) set["compress.components"] = std::to_string(compress_.components);
  else set["compress.max_error_mm"] = num(compress_.max_error_mm);
  auto points = [](const std::vector<Eigen::Vector3f>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const Eigen::Vector3f& p : v) a.push_back({p.x(), p.y(), p.z()});
    return a;
  };
  return {{"set", set},
          {"landmarks", {{"source", points(register_.source_landmarks)}, {"target", points(register_.target_landmarks)}}},
          {"tab", tab_name(tab_)}};
}

void App::apply_settings(const nlohmann::json& s) {
  if (!s.is_object()) return;
  if (s.contains("set") && s["set"].is_object()) {
    for (const auto& [key, value] : s["set"].items()) {
      const size_t dot = key.find('.');
      if (dot == std::string::npos || !value.is_string()) continue;
      if (std::find(known_set_fields().begin(), known_set_fields().end(), key) == known_set_fields().end()) continue;
      apply_set({AutomationStep::Kind::Set, key.substr(0, dot), key.substr(dot + 1), value.get<std::string>()});
    }
  }
  auto points = [](const nlohmann::json& a, std::vector<Eigen::Vector3f>& out) {
    out.clear();
    if (!a.is_array()) return;
    for (const auto& p : a) {
      if (p.is_array() && p.size() == 3 && p[0].is_number() && p[1].is_number() && p[2].is_number())
        out.emplace_back(p[0].get<float>(), p[1].get<float>(), p[2].get<float>());
    }
  };
  if (s.contains("landmarks") && s["landmarks"].is_object()) {
    points(s["landmarks"].value("source", nlohmann::json()), register_.source_landmarks);
    points(s["landmarks"].value("target", nlohmann::json()), register_.target_landmarks);
  }
  if (s.contains("tab") && s["tab"].is_string() && options_.tab.empty()) {
    if (auto t = parse_tab(s["tab"].get<std::string>())) {
      tab_ = *t;
      select_tab_ = true;
    }
  }
}

bool App::start_project_save(const std::string& path_in) {
  std::string path = path_in;
  if (std::filesystem::path(path).extension() != kProjectExtension) path += kProjectExtension;
  if (saver_.busy()) {
    if (!saver_.busy_autosaving()) {
      log_.error("project: a save is already running");
      return false;
    }
    // Not waited for here (the UI thread would freeze for the autosave's length): update_project starts it
    // once the autosave has landed, from a snapshot taken then.
    pending_save_ = path;
    log_.info("project: saving " + path + " once the autosave has finished");
    return true;
  }
  log_.info("project: saving " + path);
  return saver_.start(snapshot_project(workspace_, settings_json()), path, false, workspace_.change_count());
}

void App::start_open_project(const std::string& path, bool from_recovery) {
  std::string dir = path;
  if (std::filesystem::path(dir).filename() == kProjectManifestName) dir = std::filesystem::path(dir).parent_path().string();
  const std::string project = from_recovery ? project_path_ : dir;
  jobs_.submit(
      from_recovery ? "Restore autosaved work" : "Open project",
      [this, dir, project, from_recovery](const ProgressFn& progress) -> JobOutput {
        ProjectReadParams rp;
        rp.progress = progress;
        auto read = read_project(dir, rp);
        if (!read) return {nullptr, read.error(), ""};
        auto restored = std::make_shared<RestoredProject>(restore_project(*read));
        JobOutput out;
        out.summary = dir + ": " + std::to_string(restored->assets.size()) + " assets";
        // Runs on the UI thread, where the App may be changed.
        out.apply = [this, restored, dir, project, from_recovery](Workspace& ws) {
          ws.clear();
          std::vector<uint64_t> ids;
          for (Asset& a : restored->assets) ids.push_back(ws.add(std::move(a)));
          if (restored->selected) ws.select(ids[*restored->selected]);
          for (const std::string& w : restored->warnings) log_.warning("project: " + w);
          apply_settings(restored->settings);
          project_path_ = project;
          // A recovered session differs from the saved project: it stays marked unsaved.
          saved_change_ = from_recovery ? ~uint64_t(0) : ws.change_count();
          autosaved_change_ = ws.change_count();
          if (!from_recovery && !project.empty()) note_recent_project(project);
          for (const RestoredProject::Regenerate& r : restored->regenerate) {
            std::vector<uint64_t> takes, tracked;
            for (size_t i : r.take_assets) takes.push_back(ids[i]);
            for (size_t i : r.tracked_by) tracked.push_back(ids[i]);
            const std::string label = ws.find(takes.empty() ? tracked.front() : takes.front())->name;
            jobs_.submit("Read take " + label, [this, gen = r.generation, takes, tracked](const ProgressFn& p) -> JobOutput {
              auto take = generate_take(gen, p);
              if (!take) return {nullptr, take.error(), ""};
              JobOutput o;
              o.summary = std::to_string((*take)->frames.size()) + " frames read again from " + gen.source.location;
              o.apply = [this, take = *take, takes, tracked](Workspace& w) {
                // Frames made again from the recording are what the project holds: no unsaved mark for them.
                const bool clean = !unsaved();
                for (uint64_t id : takes) w.set_data(id, take);
                for (uint64_t id : tracked) w.set_tracked_take(id, take);
                if (clean) saved_change_ = autosaved_change_ = w.change_count();
              };
              return o;
            });
          }
        };
        return out;
      });
}

void App::update_project() {
  const double now = glfwGetTime();
  while (auto done = saver_.poll()) {
    if (!done->result) {
      log_.error(std::string(done->autosave ? "autosave" : "project") + ": " + done->result.error().message);
      if (!done->autosave && save_project_state_ == 1) fail_automation("--save-project: " + done->result.error().message);
      close_after_save_ = false;
      continue;
    }
    const ProjectSaveResult& r = *done->result;
    char figures[160];
    std::snprintf(figures, sizeof figures, "%d blobs written, %d reused, %d removed, %.1f MB, %.2f s", r.blobs_written,
                  r.blobs_reused, r.blobs_removed, static_cast<double>(r.bytes_written) / 1e6, r.seconds);
    if (done->autosave) {
      autosaved_change_ = done->change_count;
      continue;
    }
    log_.info("project: saved " + done->dir + " (" + figures + ")");
    project_path_ = done->dir;
    saved_change_ = autosaved_change_ = done->change_count;
    remove_recovery(recovery_path(done->dir));
    remove_recovery(untitled_recovery_path());
    note_recent_project(done->dir);
    if (save_project_state_ == 1) save_project_state_ = 2;
    if (close_after_save_ && !unsaved()) closing_ = true;
  }
  if (!pending_save_.empty() && !saver_.busy()) start_project_save(std::exchange(pending_save_, std::string()));
  // --save-project: once the loads and steps are done.
  if (!options_.save_project.empty() && save_project_state_ == 0 && steps_.empty() && jobs_.idle() && opening_.empty() &&
      !capture_.opening()) {
    save_project_state_ = start_project_save(options_.save_project) ? 1 : 2;
    if (save_project_state_ == 2) fail_automation("--save-project: the save could not start");
  }
  // Autosave: after a finished job, or every autosave_seconds, when something changed since the last save.
  const double every = options_.autosave_seconds > 0 ? options_.autosave_seconds : (options_.frames > 0 ? 0.0 : 180.0);
  if (every > 0 && !saver_.busy() && unsaved() && workspace_.change_count() != autosaved_change_ &&
      (autosave_soon_ || now - last_autosave_s_ >= every)) {
    if (saver_.start(snapshot_project(workspace_, settings_json()), recovery_dir(), true, workspace_.change_count())) {
      last_autosave_s_ = now;
      autosave_soon_ = false;
    }
  }
  // The title names the project and marks unsaved work.
  std::string title = "MeshReel Studio - " +
                      (project_path_.empty() ? std::string("untitled") : std::filesystem::path(project_path_).filename().string()) +
                      (unsaved() ? " *" : "");
  if (title != title_) {
    title_ = title;
    glfwSetWindowTitle(window_, title_.c_str());
  }
}

void App::draw_menu_bar() {
  if (!ImGui::BeginMainMenuBar()) return;
  menu_h_ = ImGui::GetWindowSize().y;
  if (ImGui::BeginMenu("File")) {
    if (ImGui::MenuItem("Open project...")) {
      dialog_ = "open";
      dialog_path_ = project_path_;
    }
    if (ImGui::BeginMenu("Recent projects")) {
      const std::vector<std::string> recent = recent_projects();
      if (recent.empty()) ImGui::TextDisabled("none yet");
      for (const std::string& p : recent) {
        if (ImGui::MenuItem(p.c_str())) start_open_project(p, false);
      }
      ImGui::EndMenu();
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Save", "Ctrl+S", false, !saver_.busy() || saver_.busy_autosaving())) {
      if (project_path_.empty()) {
        dialog_ = "save as";
        dialog_path_ = "session.mrproj";
      } else {
        start_project_save(project_path_);
      }
    }
    if (ImGui::MenuItem("Save as...")) {
      dialog_ = "save as";
      dialog_path_ = project_path_.empty() ? "session.mrproj" : project_path_;
    }
    ImGui::Separator();
    if (ImGui::MenuItem("Quit")) {
      if (unsaved() && options_.frames <= 0) close_asked_ = true;
      else closing_ = true;
    }
    ImGui::EndMenu();
  }
  // Where the session stands, at the right of the bar.
  std::string status = project_path_.empty() ? "untitled" : project_path_;
  if (saver_.busy()) {
    char b[64];
    std::snprintf(b, sizeof b, "  %s %.0f%%", saver_.busy_autosaving() ? "autosaving" : "saving", 100.0 * saver_.fraction());
    status += b;
  } else if (unsaved()) {
    status += "  (unsaved changes)";
  }
  ImGui::SameLine(std::max(ImGui::GetCursorPosX() + 20.0f, ImGui::GetWindowWidth() - ImGui::CalcTextSize(status.c_str()).x - 16.0f));
  ImGui::TextDisabled("%s", status.c_str());
  ImGui::EndMainMenuBar();
  const ImGuiIO& io = ImGui::GetIO();
  if (io.KeyCtrl && ImGui::IsKeyPressed(GLFW_KEY_S, false)  /* imgui 1.86: GLFW key codes */ && !io.WantTextInput) {
    if (project_path_.empty()) {
      dialog_ = "save as";
      dialog_path_ = "session.mrproj";
    } else {
      start_project_save(project_path_);
    }
  }
}

void App::draw_project_popups() {
  if (!dialog_.empty()) ImGui::OpenPopup("Project");
  if (ImGui::BeginPopupModal("Project", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::Text("%s", dialog_ == "open" ? "Open the project folder (NAME.mrproj):" : "Save the session as the project folder:");
    ImGui::SetNextItemWidth(460.0f);
    const bool enter = ImGui::InputText("##project_path", &dialog_path_, ImGuiInputTextFlags_EnterReturnsTrue);
    if (ImGui::Button(dialog_ == "open" ? "Open" : "Save") || enter) {
      if (dialog_ == "open") start_open_project(dialog_path_, false);
      else start_project_save(dialog_path_);
      dialog_.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel")) {
      dialog_.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }

  if (!recovery_offer_.empty()) ImGui::OpenPopup("Restore unsaved work?");
  if (ImGui::BeginPopupModal("Restore unsaved work?", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::Text("MeshReel did not close cleanly last time. An autosaved copy of the unsaved work is at");
    ImGui::TextDisabled("%s", recovery_offer_.c_str());
    if (ImGui::Button("Restore")) {
      start_open_project(recovery_offer_, true);
      recovery_offer_.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Discard it")) {
      remove_recovery(recovery_offer_);
      recovery_offer_.clear();
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }

  if (close_asked_) ImGui::OpenPopup("Unsaved changes");
  if (ImGui::BeginPopupModal("Unsaved changes", nullptr, ImGuiWindowFlags_AlwaysAutoResize)) {
    ImGui::Text("Save the changes to %s before closing?", project_path_.empty() ? "this session" : project_path_.c_str());
    if (ImGui::Button("Save")) {
      close_asked_ = false;
      if (project_path_.empty()) {
        dialog_ = "save as";
        dialog_path_ = "session.mrproj";
      } else if (start_project_save(project_path_)) {
        close_after_save_ = true;
      }
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Don't save")) {
      close_asked_ = false;
      closing_ = true;
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel")) {
      close_asked_ = false;
      ImGui::CloseCurrentPopup();
    }
    ImGui::EndPopup();
  }
}

void App::print_assets() const {
  for (const Asset& a : workspace_.assets()) {
    const AssetStats st = asset_stats(a);
    const Eigen::Vector3f lo = st.box.min, hi = st.box.max;
    // scans: the frames of the take an animation was tracked from (Play shows them beside it).
    std::printf("asset: %s | %s | %lld points | %lld faces | %lld frames | normals %s | box mm %.1f %.1f %.1f .. %.1f %.1f %.1f | scans %zu\n",
                a.name.c_str(), asset_kind_name(a.kind()), static_cast<long long>(st.vertices),
                static_cast<long long>(st.faces), static_cast<long long>(st.frames), st.has_normals ? "yes" : "no",
                lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z(), a.tracked_take ? a.tracked_take->frames.size() : size_t(0));
  }
  std::fflush(stdout);
}

void App::apply_job_reports() {
  for (const JobReport& r : jobs_.poll(workspace_)) {
    autosave_soon_ = true;
    char timing[32];
    std::snprintf(timing, sizeof timing, " (%.2f s)", r.seconds);
    switch (r.state) {
      case JobState::Done: log_.info(r.name + ": " + r.message + timing); break;
      case JobState::Cancelled: log_.warning(r.name + ": cancelled"); break;
      default:
        log_.error(r.name + " failed: " + r.message);
        if (automation_started_) fail_automation(r.name + " failed: " + r.message);
        break;
    }
  }
  // A new asset is what the user wants to look at: frame the view on it.
  if (workspace_.structure_revision() != seen_structure_) {
    if (workspace_.assets().size() > seen_asset_count_) view_.frame_all_requested = true;
    seen_structure_ = workspace_.structure_revision();
    seen_asset_count_ = workspace_.assets().size();
  }
}

void App::update_playback(double dt_s) {
  Playback& pb = view_.playback;
  // The Play tab follows the selection; otherwise the first animation plays.
  const Asset* played = nullptr;
  if (auto sel = workspace_.selected()) {
    const Asset* a = workspace_.find(*sel);
    if (a && a->animation()) played = a;
  }
  if (!played && pb.asset) {
    played = workspace_.find(*pb.asset);
    if (played && !played->animation()) played = nullptr;
  }
  if (!played) {
    for (const Asset& a : workspace_.assets()) {
      if (a.animation()) {
        played = &a;
        break;
      }
    }
  }
  if (!played) {
    pb.asset.reset();
    pb.positions_key = pb.error_key = 0;
    pb.frame_count = 0;
    return;
  }
  if (pb.asset != played->id) pb.frame = 0.0;
  pb.asset = played->id;
  const Animation& anim = *played->animation();
  pb.frame_count = anim.num_frames();
  pb.fps = anim.fps > 0 ? anim.fps : 30.0;
  if (pb.frame_count == 0) {
    pb.positions_key = pb.error_key = 0;
    return;
  }
  if (options_.play_frame >= 0) {
    pb.frame = static_cast<double>(options_.play_frame);
    pb.playing = false;
  } else if (pb.playing) {
    pb.frame += dt_s * pb.fps * pb.speed;
  }
  const double n = static_cast<double>(pb.frame_count);
  if (pb.frame >= n || pb.frame < 0.0) {
    if (pb.loop && pb.playing) {
      pb.frame = std::fmod(std::fmod(pb.frame, n) + n, n);
    } else {
      pb.frame = std::clamp(pb.frame, 0.0, n - 1.0);
      if (pb.playing && options_.play_frame < 0) pb.playing = false;
    }
  }
  pb.shown_frame = std::clamp<int64_t>(static_cast<int64_t>(pb.frame), 0, pb.frame_count - 1);
  const int64_t f = pb.shown_frame;

  const Animation* original = played->original.get();
  const bool original_ok = original && original->num_frames() == pb.frame_count &&
                           original->num_vertices() == anim.num_vertices();
  if (!original_ok) pb.show_original = false;
  // Keys change whenever what is shown changes; the renderer re-uploads only then.
  const uint64_t base = (played->revision * 8 + (pb.show_original ? 1 : 0) + (pb.gpu ? 2 : 0)) * 1000003ull;
  const bool cpu = pb.show_original || !pb.gpu || !played->compressed;
  if (cpu) {
    const uint64_t key = base + static_cast<uint64_t>(f) + 1;
    if (key != pb.positions_key) {
      pb.positions = pb.show_original ? original->frames[static_cast<size_t>(f)] : anim.frames[static_cast<size_t>(f)];
      pb.positions_key = key;
    }
  } else {
    pb.positions_key = 0;
  }
  if (pb.heatmap && original_ok) {
    const uint64_t key = played->revision * 1000003ull + static_cast<uint64_t>(f) + 1;
    if (key != pb.error_key) {
      const MatrixX3f& a = anim.frames[static_cast<size_t>(f)];
      const MatrixX3f& b = original->frames[static_cast<size_t>(f)];
      pb.error_mm = (a - b).rowwise().norm();
      pb.error_frame_max_mm = pb.error_mm.size() ? pb.error_mm.maxCoeff() : 0.0f;
      // One range for the whole animation, so colours mean the same on every frame.
      float range = played->compression && played->compression->error ? static_cast<float>(played->compression->error->max_mm)
                                                                       : pb.error_frame_max_mm;
      pb.error_range_mm = range > 0.0f ? range : 1.0f;
      pb.error_key = key;
    }
  } else {
    pb.heatmap = pb.heatmap && original_ok;
    pb.error_key = 0;
  }
}

void App::layout(int window_w, int window_h) {
  // Left column: tabs above the asset list; bottom strip: log; the rest is the 3D view.
  // The main menu bar's row on top (its height is known after the first frame; the font's before).
  const float top = menu_h_ > 0.0f ? menu_h_ : (imgui_ready_ ? ImGui::GetFrameHeight() : 0.0f);
  const float w = static_cast<float>(window_w), h = static_cast<float>(window_h) - top;
  const float left_w = std::clamp(w * 0.3f, 300.0f, 430.0f);
  const float log_h = std::clamp(h * 0.2f, 90.0f, 190.0f);
  const float tabs_h = std::floor(h * 0.46f);
  tabs_rect_ = {0, top, left_w, tabs_h};
  assets_rect_ = {0, top + tabs_h, left_w, h - tabs_h};
  log_rect_ = {left_w, top + h - log_h, w - left_w, log_h};
  view_.rect = {left_w, top, w - left_w, h - log_h};
}

void App::draw_ui() {
  PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
  capture_.update(ctx);
  if (view_.frame_all_requested) {
    frame_all(ctx);
    view_.frame_all_requested = false;
  }
  const ImGuiWindowFlags fixed = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                 ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings;
  auto place = [](const Rect& r) {
    ImGui::SetNextWindowPos(ImVec2(r.x, r.y));
    ImGui::SetNextWindowSize(ImVec2(r.w, r.h));
  };

  draw_menu_bar();
  draw_project_popups();
  place(tabs_rect_);
  if (ImGui::Begin("MeshReel", nullptr, fixed | ImGuiWindowFlags_NoTitleBar)) {
    if (ImGui::BeginTabBar("##tabs")) {
      for (Tab t : kTabs) {
        const ImGuiTabItemFlags flags = (select_tab_ && t == tab_) ? ImGuiTabItemFlags_SetSelected : 0;
        if (ImGui::BeginTabItem(tab_name(t), nullptr, flags)) {
          if (!select_tab_) tab_ = t;
          switch (t) {
            case Tab::Capture: capture_.Draw(ctx); break;
            case Tab::Import: import_.Draw(ctx); break;
            case Tab::Register: register_.Draw(ctx); break;
            case Tab::Compress: compress_.Draw(ctx); break;
            case Tab::Play: play_.Draw(ctx); break;
          }
          ImGui::EndTabItem();
        }
      }
      ImGui::EndTabBar();
    }
    select_tab_ = false;
  }
  ImGui::End();

  place(assets_rect_);
  if (ImGui::Begin("Assets", nullptr, fixed)) assets_.Draw(ctx);
  ImGui::End();

  place(log_rect_);
  if (ImGui::Begin("Log", nullptr, fixed)) log_panel_.Draw(ctx);
  ImGui::End();

  viewport_.Draw(ctx);
}

void App::render_scene(int framebuffer_w, int framebuffer_h, float scale_x, float scale_y) {
  std::vector<render::SceneItem> items;
  items.reserve(workspace_.assets().size());
  for (const Asset& a : workspace_.assets()) {
    render::SceneItem item;
    item.key = a.id;
    item.revision = a.revision;
    item.mesh = a.mesh();
    item.cloud = a.point_cloud();
    if (const TakeFrames* take = a.take(); take && !take->frames.empty()) {
      // A take shows one frame: the played animation's frame when it was tracked from this take, else the first.
      const Asset* played = view_.playback.asset ? workspace_.find(*view_.playback.asset) : nullptr;
      int64_t f = 0;
      if (played && played->tracked_take && played->tracked_take->frames.size() == take->frames.size() &&
          played->tracked_take->frames.front() == take->frames.front()) {
        f = std::min<int64_t>(view_.playback.shown_frame, static_cast<int64_t>(take->frames.size()) - 1);
      }
      item.cloud = take->frames[static_cast<size_t>(f)].get();
      item.revision = a.revision * 1000003ull + static_cast<uint64_t>(f);
    }
    if (!item.mesh && !item.cloud) continue;
    item.visible = a.visible;
    item.color = static_cast<render::ColorMode>(a.coloring);
    Playback& pb = view_.playback;
    // A stabilised animation: its frames are in the model's frame; the head's pose (a depth camera's frame,
    // turned into the view frame like the scans) places it where it was seen.
    std::optional<Eigen::Matrix4f> head;
    if (pb.asset == a.id && a.animation() != nullptr) {
      const auto& poses = a.animation()->head_poses;
      if (!poses.empty()) {
        const size_t f = static_cast<size_t>(std::clamp<int64_t>(pb.shown_frame, 0, static_cast<int64_t>(poses.size()) - 1));
        head = (view_from_camera() * poses[f]).cast<float>();
      }
      if (head && pb.head_motion) item.model = *head;
      if (pb.positions_key != 0) {
        item.positions = &pb.positions;
        item.positions_key = pb.positions_key;
      } else if (a.compressed) {
        item.pca = &a.compressed->pca;
        item.frame = pb.shown_frame;
      }
      if (pb.error_key != 0) {
        item.scalar = &pb.error_mm;
        item.scalar_min = 0.0f;
        item.scalar_max = pb.error_range_mm;
        item.scalar_key = pb.error_key;
        item.color = render::ColorMode::Scalar;
      }
    }
    items.push_back(item);
    // The scan of the shown frame beside a tracked animation, so the fit can be judged frame by frame.
    if (pb.asset == a.id && pb.show_take && a.tracked_take && !a.tracked_take->frames.empty() && a.visible) {
      const auto& frames = a.tracked_take->frames;
      const int64_t f = std::clamp<int64_t>(pb.shown_frame, 0, static_cast<int64_t>(frames.size()) - 1);
      render::SceneItem scan;
      scan.key = a.id | (1ull << 62);  // asset ids never reach bit 62
      scan.revision = a.revision * 1000003ull + static_cast<uint64_t>(f);
      scan.cloud = frames[static_cast<size_t>(f)].get();
      // Beside the still face, the scan is moved with it (the inverse head pose), so the fit reads either way.
      if (head && !pb.head_motion) scan.model = head->inverse();
      scan.visible = true;
      scan.color = render::ColorMode::Plain;
      items.push_back(scan);
    }
  }
  const render::PixelRect rect{static_cast<int>(view_.rect.x * scale_x), static_cast<int>(view_.rect.y * scale_y),
                               static_cast<int>(view_.rect.w * scale_x), static_cast<int>(view_.rect.h * scale_y)};
  renderer_->clear(framebuffer_w, framebuffer_h);
  renderer_->draw(items, view_.camera, rect, framebuffer_h, view_.options);
  for (std::string& m : renderer_->take_messages()) log_.error(std::move(m));
}

void App::frame() {
  glfwPollEvents();
  if (!dropped_.empty()) {
    for (const std::string& p : std::exchange(dropped_, {})) {
      log_.info("dropped " + p);
      open_file(jobs_, p);
    }
    tab_ = Tab::Import;
    select_tab_ = true;
  }
  apply_job_reports();
  update_project();
  const double now = glfwGetTime();
  update_playback(last_frame_s_ > 0.0 ? std::min(now - last_frame_s_, 0.25) : 0.0);
  last_frame_s_ = now;

  int window_w = 0, window_h = 0, fb_w = 0, fb_h = 0;
  glfwGetWindowSize(window_, &window_w, &window_h);
  glfwGetFramebufferSize(window_, &fb_w, &fb_h);
  layout(window_w, window_h);

  ImGui_ImplOpenGL3_NewFrame();
  ImGui_ImplGlfw_NewFrame();
  ImGui::NewFrame();
  draw_ui();
  ImGui::Render();

  if (fb_w > 0 && fb_h > 0) {
    const float sx = window_w > 0 ? static_cast<float>(fb_w) / window_w : 1.0f;
    const float sy = window_h > 0 ? static_cast<float>(fb_h) / window_h : 1.0f;
    render_scene(fb_w, fb_h, sx, sy);
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }

  run_automation();
  // Counting starts on the first frame drawn with every load applied and every step done.
  if (frames_since_idle_ < 0 && jobs_.idle() && !capture_.opening() && steps_.empty() && opening_.empty())
    frames_since_idle_ = 0;
  if (frames_since_idle_ >= 0) ++frames_since_idle_;
  if (options_.frames > 0 && !options_.screenshot.empty() && frames_since_idle_ == options_.frames) {
    // The back buffer holds the finished frame until the swap.
    const std::vector<uint8_t> rgb = render::read_framebuffer_rgb(fb_w, fb_h);
    Status saved = render::write_png_rgb(options_.screenshot, fb_w, fb_h, rgb);
    if (saved) {
      log_.info("screenshot saved to " + options_.screenshot);
    } else {
      log_.error(saved.error().message);
    }
  }
  glfwSwapBuffers(window_);
}

bool App::automation_done() {
  if (options_.frames <= 0) return false;
  // The time limit is for the --open loads only: a --press may start a long job (a take of many frames).
  if (frames_since_idle_ < 0 && !automation_started_ && glfwGetTime() - automation_start_s_ > kAutomationTimeoutS) {
    log_.error("loading did not finish in time; cancelling and going on without it");
    jobs_.cancel_all();
    frames_since_idle_ = 0;  // a read cannot be interrupted, so do not wait for it to notice
  }
  // --save-project: the run ends once the save has landed (its result is the run's).
  if (!options_.save_project.empty() && save_project_state_ != 2) return false;
  return frames_since_idle_ >= options_.frames;
}

void App::fail_automation(const std::string& message) {
  if (exit_code_ == 0) std::fprintf(stderr, "meshreel-studio: %s\n", message.c_str());
  exit_code_ = 1;
  steps_.clear();  // nothing after a failed step runs; --frames still counts, so the run ends
  step_waiting_ = false;
  opening_.clear();
}

void App::run_automation() {
  // Each step waits for everything before it: the --open loads, the job of the press before, a capture
  // source's first frame, the files a --set opened.
  while (!steps_.empty()) {
    if (!jobs_.idle() || capture_.opening()) return;
    const AutomationStep& step = steps_.front();
    automation_started_ = true;
    if (step_waiting_) {  // its jobs have ended (a failure was reported by apply_job_reports)
      step_waiting_ = false;
      steps_.pop_front();
      continue;
    }
    const std::string key = step.tab + "." + step.name;
    if (step.kind == AutomationStep::Kind::Set) {
      if (!apply_set(step)) {
        fail_automation("--set " + key + "=" + step.value + ": " + (log_.entries().empty() ? "" : log_.entries().back().text));
        return;
      }
      if (!opening_.empty()) {  // a file is being opened for it: come back once it has landed
        step_waiting_ = false;
        return;
      }
      steps_.pop_front();
      continue;
    }
    log_.info("automation: --press " + key);
    if (!start_press(step)) {
      fail_automation("--press " + key + " failed: " + (log_.entries().empty() ? "" : log_.entries().back().text));
      return;
    }
    step_waiting_ = true;
    return;  // the job has only been queued: the next frame sees it running
  }
}

std::optional<uint64_t> App::resolve_asset(const std::string& field, const std::string& what) {
  namespace fs = std::filesystem;
  std::error_code ec;
  auto same_file = [&](const std::string& p) { return !p.empty() && fs::equivalent(p, what, ec); };
  for (const Asset& a : workspace_.assets()) {
    if (a.name == what || same_file(a.source_path)) return a.id;
  }
  if (std::find(opening_.begin(), opening_.end(), what) != opening_.end()) {
    log_.error(field + ": " + what + " did not open");  // the open job's own error is logged before this
    return std::nullopt;
  }
  if (fs::exists(what, ec)) {
    OpenParams p;
    p.unit = automation_units_;
    open_file(jobs_, what, p);
    opening_.push_back(what);
    return std::nullopt;
  }
  log_.error(field + ": no asset named '" + what + "' and no such file");
  return std::nullopt;
}

bool App::apply_set(const AutomationStep& step) {
  const std::string& v = step.value;
  const std::string key = step.tab + "." + step.name;
  PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
  auto number = [&](double& out, double min) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (v.empty() || *end != '\0' || !(x >= min)) {
      log_.error(key + ": '" + v + "' is not a number >= " + std::to_string(min));
      return false;
    }
    out = x;
    return true;
  };
  auto asset_field = [&](std::optional<uint64_t>& slot) {
    const auto opening = [&] { return std::find(opening_.begin(), opening_.end(), v); };
    const bool was_opening = opening() != opening_.end();
    if (auto id = resolve_asset(key, v)) {
      slot = id;
      if (was_opening) opening_.erase(opening());
      return true;
    }
    if (was_opening) {
      opening_.erase(opening());
      return false;
    }
    return opening() != opening_.end();  // being opened now: the step runs again once it has landed
  };
  // "X,Y,Z:X,Y,Z:..." (mm) with `count` points.
  auto points = [&](size_t count, size_t extra, std::vector<double>& out) {
    out.clear();
    std::string text = v;
    for (char& c : text)
      if (c == ':') c = ',';
    size_t start = 0;
    while (start <= text.size()) {
      const size_t comma = text.find(',', start);
      const std::string item = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      if (item.empty() || *end != '\0' || !std::isfinite(x)) {
        log_.error(key + ": '" + item + "' in '" + v + "' is not a number");
        return false;
      }
      out.push_back(x);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (out.size() != 3 * count + extra) {
      log_.error(key + ": expected " + std::to_string(count) + " point(s) X,Y,Z" + (extra ? " and a radius" : "") +
                 " (mm), got '" + v + "'");
      return false;
    }
    return true;
  };
  // Points for the Import tab belong to the selected mesh as it is now (an edit forgets them).
  auto import_points_here = [&] {
    const Asset* a = workspace_.selected() ? workspace_.find(*workspace_.selected()) : nullptr;
    import_.points_asset = a ? a->id : 0;
    import_.points_revision = a ? a->revision : 0;
  };
  auto on_off = [&](bool& out) {
    if (v != "on" && v != "off") {
      log_.error(key + ": '" + v + "' is not on or off");
      return false;
    }
    out = v == "on";
    return true;
  };
  std::vector<double> p;
  double x = 0;
  if (step.tab == "import") {
    if (key == "import.scale_points") {
      if (!points(2, 0, p)) return false;
      import_points_here();
      import_.scale_a = Eigen::Vector3d(p[0], p[1], p[2]);
      import_.scale_b = Eigen::Vector3d(p[3], p[4], p[5]);
    } else if (key == "import.scale_mm") {
      if (!number(x, 1e-6)) return false;
      import_.scale_true_mm = x;
    } else if (key == "import.orient_points") {
      if (!points(3, 0, p)) return false;
      import_points_here();
      import_.left_eye = Eigen::Vector3d(p[0], p[1], p[2]);
      import_.right_eye = Eigen::Vector3d(p[3], p[4], p[5]);
      import_.chin = Eigen::Vector3d(p[6], p[7], p[8]);
    } else if (key == "import.crop_sphere") {
      if (!points(1, 1, p)) return false;
      if (!(p[3] > 0)) {
        log_.error(key + ": the radius must be positive");
        return false;
      }
      import_points_here();
      import_.crop_box = false;
      import_.crop_centre = Eigen::Vector3d(p[0], p[1], p[2]);
      import_.crop_radius_mm = p[3];
    } else if (key == "import.crop_box") {
      if (!points(2, 0, p)) return false;
      import_points_here();
      import_.crop_box = true;
      import_.box_set = true;
      import_.box_min_mm = Eigen::Vector3d(p[0], p[1], p[2]);
      import_.box_max_mm = Eigen::Vector3d(p[3], p[4], p[5]);
    } else if (key == "import.keep_largest") {
      return on_off(import_.keep_largest);
    } else if (key == "import.min_part_fraction") {
      if (!number(x, 0.0) || x >= 1.0) return false;
      import_.keep_largest = false;
      import_.min_part_fraction = x;
    } else if (key == "import.decimate") {
      if (!number(x, 3.0)) return false;
      import_.decimate_vertices = static_cast<int>(x);
      import_.decimate_error_mm = 0.0;
    } else if (key == "import.decimate_error_mm") {
      if (!number(x, 1e-9)) return false;
      import_.decimate_error_mm = x;
    } else if (key == "import.fill_holes") {
      if (!number(x, 3.0)) return false;
      import_.fill_max_edges = static_cast<int>(x);
    } else if (key == "import.smooth") {
      if (!number(x, 1.0)) return false;
      import_.smooth_iterations = static_cast<int>(x);
    } else if (key == "import.save_to") {
      import_.save_path = v;
    } else if (key == "import.photos") {
      import_.photos_path = v;
    } else {
      log_.error(key + ": not a field");
      return false;
    }
    return true;
  }
  if (key == "capture.source") {
    capture_.open_spec(ctx, v);
  } else if (key == "capture.color_offset_mm") {
    // Before capture.source (which opens at once): "X,Y,Z", or "off".
    if (v == "off") {
      capture_.color_offset_on = false;
    } else {
      auto c = capture::parse_color_offset(v);
      if (!c) {
        log_.error(key + ": " + c.error().message);
        return false;
      }
      for (int i = 0; i < 3; ++i) capture_.color_offset_mm[i] = static_cast<float>((*c)[i]);
      capture_.color_offset_on = true;
    }
  } else if (key == "capture.frames") {
    if (!number(x, 1)) return false;
    capture_.scan_frames = capture_.record_frames = capture_.generate_max_frames = static_cast<int>(x);
  } else if (key == "capture.record_to") {
    capture_.record_path = v;
  } else if (key == "capture.min_depth_mm") {
    if (!number(x, 0.0)) return false;
    capture_.min_depth_mm = static_cast<float>(x);
  } else if (key == "capture.max_depth_mm") {
    if (!number(x, 1.0)) return false;
    capture_.max_depth_mm = static_cast<float>(x);
  } else if (key == "register.source") {
    return asset_field(register_.source);
  } else if (key == "register.target") {
    register_.target_mode = RegisterPanel::TargetMode::Scan;
    return asset_field(register_.target);
  } else if (key == "register.take") {
    register_.target_mode = RegisterPanel::TargetMode::Take;
    register_.take_asset.reset();
    register_.take_path.clear();
    for (const Asset& a : workspace_.assets()) {
      if (a.take() && a.name == v) register_.take_asset = a.id;
    }
    if (!register_.take_asset) register_.take_path = v;
  } else if (key == "register.method") {
    auto m = parse_method(v);
    if (!m) {
      log_.error(key + ": '" + v + "' is not " + kMethodChoices);
      return false;
    }
    register_.settings.plan.method = *m;
  } else if (key == "register.start") {
    bool found = false;
    for (StartKind k : {StartKind::Automatic, StartKind::Centroid, StartKind::Given, StartKind::Landmarks}) {
      if (v == start_kind_name(k)) {
        register_.settings.plan.start.kind = k;
        found = true;
      }
    }
    if (!found) {
      log_.error(key + ": '" + v + "' is not automatic, centroid, given or landmarks");
      return false;
    }
  } else if (key == "register.units") {
    auto u = parse_unit(v);
    if (!u) {
      log_.error(key + ": '" + v + "' is not mm, cm or m");
      return false;
    }
    automation_units_ = *u;
    register_.take_units = *u;
  } else if (key == "register.node_spacing_mm") {
    if (!number(x, 0.1)) return false;
    register_.settings.plan.graph.node_spacing_mm = x;
  } else if (key == "register.evidence_z") {
    const auto z = parse_evidence_z(v);
    if (!z) {
      log_.error(key + ": '" + v + "' is not A:B with 0 <= A < B (0:0: off)");
      return false;
    }
    register_.settings.plan.graph.evidence_z_start = z->first;
    register_.settings.plan.graph.evidence_z_full = z->second;
  } else if (key == "register.max_rms_mm") {
    if (!number(x, 0.0)) return false;
    register_.settings.track.max_rms_mm = x;
  } else if (key == "register.denoise_mm") {
    if (!number(x, 0.0)) return false;
    register_.settings.target.denoise_radius_mm = x;
  } else if (key == "register.background_gap_mm") {
    if (!number(x, 0.0)) return false;
    register_.settings.background_gap_mm = x;
  } else if (key == "register.max_depth_mm") {
    if (!number(x, 1.0)) return false;
    register_.take_max_depth_mm = x;
  } else if (key == "register.depth_scale") {
    if (!number(x, 1.0)) return false;
    register_.take_units_per_metre = x;
  } else if (key == "register.intrinsics") {
    auto K = capture::parse_intrinsics(v);
    if (!K) {
      log_.error(key + ": " + K.error().message);
      return false;
    }
    register_.take_intrinsics[0] = static_cast<float>(K->fx);
    register_.take_intrinsics[1] = static_cast<float>(K->fy);
    register_.take_intrinsics[2] = static_cast<float>(K->cx);
    register_.take_intrinsics[3] = static_cast<float>(K->cy);
  } else if (key == "compress.codec") {
    if (v != "v1" && v != "legacy") {
      log_.error(key + ": '" + v + "' is not v1 or legacy");
      return false;
    }
    compress_.codec = v == "v1" ? Codec::V1 : Codec::Legacy;
  } else if (key == "register.head_smooth_frames" || key == "register.smooth_expression") {
    // "auto" (the cross-validated choice) or a width in frames, 0 for off.
    if (v == "auto") x = -1;
    else if (!number(x, 0)) return false;
    (key == "register.head_smooth_frames" ? register_.settings.head_smooth.sigma_frames
                                          : register_.settings.expression_smooth.sigma_frames) = x;
  } else if (key == "compress.max_error_mm") {
    if (!number(x, 0.001)) return false;
    compress_.bound = CompressPanel::Bound::MaxError;
    compress_.max_error_mm = static_cast<float>(x);
  } else if (key == "compress.components") {
    if (!number(x, 1)) return false;
    compress_.bound = CompressPanel::Bound::Components;
    compress_.components = static_cast<int>(x);
  } else if (key == "compress.save_to") {
    compress_.save_path = v;
  } else if (key == "compress.export_to") {
    compress_.export_path = v;
  } else if (key == "play.take" || key == "play.head_motion" || key == "register.stabilize" || key == "register.color" ||
             key == "register.second_pass" || key == "register.source_pose" || key == "register.measurement_refit" ||
             key == "register.keep_onsets" || key == "register.rigid_when_still") {
    if (v != "on" && v != "off") {
      log_.error(key + ": '" + v + "' is not on or off");
      return false;
    }
    if (key == "play.take") view_.playback.show_take = v == "on";
    else if (key == "play.head_motion") view_.playback.head_motion = v == "on";
    else if (key == "register.color") register_.settings.plan.graph.texture.w_texture = v == "on" ? TextureTermParams{}.w_texture : 0.0;
    else if (key == "register.second_pass") register_.settings.second_pass = v == "on";
    else if (key == "register.source_pose") register_.settings.track.source_pose_candidate = v == "on";
    else if (key == "register.rigid_when_still") register_.settings.track.rigid_when_nothing_moved = v == "on";
    else if (key == "register.measurement_refit") register_.settings.plan.refine_on_measurements = v == "on";
    else if (key == "register.keep_onsets") register_.settings.expression_smooth.kink_ratio = v == "on" ? 4.0 : 0.0;
    else register_.settings.stabilize = v == "on";
  } else {
    log_.error(key + ": not a field");  // parse_options knows the same list
    return false;
  }
  return true;
}

bool App::start_press(const AutomationStep& step) {
  PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
  if (step.tab == "capture") {
    capture_.pending_actions.push_back(step.name);  // started by the tab once its source is ready
    return true;
  }
  std::optional<uint64_t> job;
  if (step.tab == "import") {
    static const std::pair<const char*, PrepareStepKind> steps[] = {
        {"scale", PrepareStepKind::Scale},         {"orient", PrepareStepKind::Orient},
        {"crop", PrepareStepKind::Crop},           {"clean", PrepareStepKind::Clean},
        {"decimate", PrepareStepKind::Decimate},   {"fill_holes", PrepareStepKind::FillHoles},
        {"smooth", PrepareStepKind::Smooth}};
    for (const auto& [name, kind] : steps)
      if (step.name == name) return import_.start_step(ctx, kind).has_value();
    if (step.name == "undo") return import_.undo(ctx);
    if (step.name == "redo") return import_.redo(ctx);
    if (step.name == "save") return import_.start_save(ctx).has_value();
    if (step.name == "photos") return import_.start_photo_check(ctx).has_value();
  }
  if (step.tab == "register" && step.name == "run") job = register_.start_run(ctx, 0);
  else if (step.tab == "register" && step.name == "step") job = register_.start_run(ctx, 1);
  else if (step.tab == "register" && step.name == "track") job = register_.start_track(ctx);
  else if (step.tab == "compress" && step.name == "run") job = compress_.start_compress(ctx);
  else if (step.tab == "compress" && step.name == "save") job = compress_.start_save(ctx);
  else if (step.tab == "compress" && step.name == "export") job = compress_.start_export(ctx);
  else log_.error(step.tab + "." + step.name + ": not an action");
  return job.has_value();
}

}  // namespace meshreel::app
