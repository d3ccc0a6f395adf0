// The workbench: owns the window, the model (Workspace, Jobs, Log), the renderer and the panels, and runs
// the frame loop. main() only parses the command line and hands over.
#pragma once

#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "jobs.h"
#include "log.h"
#include "meshreel/render/renderer.h"
#include "options.h"
#include "panels/panels.h"
#include "project_session.h"
#include "workspace.h"

struct GLFWwindow;

namespace meshreel::app {

enum class Tab { Capture, Import, Register, Compress, Play };
inline constexpr int kTabCount = 5;
const char* tab_name(Tab tab);
std::optional<Tab> parse_tab(std::string_view name);

class App {
 public:
  explicit App(Options options);
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  // Creates the window and GL state, runs until closed (or until the automation flags are done).
  // Returns the process exit code.
  int run();

  // From GLFW's drop callback: files dropped onto the window, opened at the start of the next frame.
  void on_drop(std::vector<std::string> paths);
  // From GLFW's close callback: with unsaved changes the window stays and asks (automation never asks).
  void on_close_request();

 private:
  bool init_window();
  void init_imgui();
  void frame();
  void layout(int window_w, int window_h);
  void draw_ui();
  void apply_job_reports();
  void update_playback(double dt_s);
  void render_scene(int framebuffer_w, int framebuffer_h, float scale_x, float scale_y);
  bool automation_done();
  // --set / --press: runs the next step once the one before has finished; false when a step failed.
  void run_automation();
  bool apply_set(const AutomationStep& step);  // false: the value is wrong (logged)
  bool start_press(const AutomationStep& step);  // false: the button could not start (logged)
  // An asset named `what`, or opened from it; empty while the file is being opened (or when it cannot be).
  std::optional<uint64_t> resolve_asset(const std::string& field, const std::string& what);
  void fail_automation(const std::string& message);
  void print_assets() const;  // --list-assets: one line per asset on stdout

  // Projects (project_session.h). The session is on project_path_ (empty: untitled); it is unsaved while
  // the workspace's change count differs from saved_change_.
  bool unsaved() const { return workspace_.change_count() != saved_change_; }
  std::string recovery_dir() const;
  void update_project();        // each frame: finished saves, the autosave, the window title
  void draw_menu_bar();
  void draw_project_popups();
  bool start_project_save(const std::string& path);  // Save / Save as / --save-project; false: not started
  void start_open_project(const std::string& path, bool from_recovery);
  nlohmann::json settings_json() const;
  void apply_settings(const nlohmann::json& settings);

  Options options_;
  GLFWwindow* window_ = nullptr;
  bool imgui_ready_ = false;

  Workspace workspace_;
  Jobs jobs_;
  Log log_;
  ViewState view_;
  std::unique_ptr<render::Renderer> renderer_;

  Tab tab_ = Tab::Import;
  bool select_tab_ = true;  // push tab_ into the tab bar on the next frame
  CapturePanel capture_;
  ImportPanel import_;
  RegisterPanel register_;
  CompressPanel compress_;
  PlayPanel play_;
  AssetsPanel assets_;
  LogPanel log_panel_;
  ViewportPanel viewport_;

  Rect tabs_rect_, assets_rect_, log_rect_;
  uint64_t seen_structure_ = 0;
  size_t seen_asset_count_ = 0;
  std::vector<std::string> dropped_;

  // Automation: frames rendered since every --open load and --set/--press step finished; -1 before.
  int frames_since_idle_ = -1;
  std::deque<AutomationStep> steps_;
  bool automation_started_ = false;   // the first step has run: failed jobs from here on fail the run
  bool step_waiting_ = false;         // the front step started and waits for its jobs
  std::vector<std::string> opening_;  // files a --set asked for that are being opened
  std::optional<Unit> automation_units_;  // --set register.units: for the files the steps open
  int exit_code_ = 0;
  double automation_start_s_ = 0.0;
  double last_frame_s_ = 0.0;

  ProjectSaver saver_;
  std::string project_path_;
  uint64_t saved_change_ = 0, autosaved_change_ = 0;
  double last_autosave_s_ = 0.0;
  bool autosave_soon_ = false;        // a job finished: autosave at the next chance
  std::string title_;
  float menu_h_ = 0.0f;
  bool close_asked_ = false;          // the close question is showing
  bool close_after_save_ = false;     // its Save: close once the save has landed
  bool closing_ = false;              // leave the frame loop
  std::string recovery_offer_;        // a recovery copy newer than the project, found at start: ask
  std::string dialog_;                // "open" or "save as": the path popup
  std::string dialog_path_;
  std::string pending_save_;          // a Save asked for while an autosave ran: started when it lands
  int save_project_state_ = 0;        // --save-project: 0 not yet, 1 saving, 2 done
};

}  // namespace meshreel::app
