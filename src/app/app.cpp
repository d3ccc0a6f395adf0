#include "app.h"

#include <GLFW/glfw3.h>
#include <imgui.h>
#include <imgui_impl_glfw.h>
#include <imgui_impl_opengl3.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "commands.h"

namespace meshreel::app {

namespace {

constexpr double kAutomationTimeoutS = 300.0;  // a hung load must not hang a test run forever

void on_glfw_error(int code, const char* description) {
  std::fprintf(stderr, "meshreel-studio: GLFW error %d: %s\n", code, description);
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

  for (const std::string& path : options_.open) open_file(jobs_, path);
  if (options_.capture_frames > 0) {
    capture_.scan_frames = capture_.record_frames = capture_.generate_max_frames = options_.capture_frames;
  }
  if (!options_.capture_record_to.empty()) capture_.record_path = options_.capture_record_to;
  capture_.pending_actions.assign(options_.capture_actions.begin(), options_.capture_actions.end());
  if (!options_.capture_source.empty()) {
    PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
    capture_.open_spec(ctx, options_.capture_source);
  }
  // Automated runs must give the same picture every time: no playback clock unless asked for.
  if (options_.frames > 0) view_.playback.playing = false;
  automation_start_s_ = glfwGetTime();

  while (!glfwWindowShouldClose(window_)) {
    frame();
    if (automation_done()) break;
  }
  jobs_.cancel_all();
  {
    PanelContext ctx{workspace_, jobs_, log_, view_, *renderer_};
    capture_.close(ctx);  // stops the reader thread and frees its texture while GL is still there
  }
  if (options_.list_assets) print_assets();
  return 0;
}

void App::print_assets() const {
  for (const Asset& a : workspace_.assets()) {
    const AssetStats st = asset_stats(a);
    const Eigen::Vector3f lo = st.box.min, hi = st.box.max;
    std::printf("asset: %s | %s | %lld points | %lld faces | %lld frames | normals %s | box mm %.1f %.1f %.1f .. %.1f %.1f %.1f\n",
                a.name.c_str(), asset_kind_name(a.kind()), static_cast<long long>(st.vertices),
                static_cast<long long>(st.faces), static_cast<long long>(st.frames), st.has_normals ? "yes" : "no",
                lo.x(), lo.y(), lo.z(), hi.x(), hi.y(), hi.z());
  }
  std::fflush(stdout);
}

void App::apply_job_reports() {
  for (const JobReport& r : jobs_.poll(workspace_)) {
    char timing[32];
    std::snprintf(timing, sizeof timing, " (%.2f s)", r.seconds);
    switch (r.state) {
      case JobState::Done: log_.info(r.name + ": " + r.message + timing); break;
      case JobState::Cancelled: log_.warning(r.name + ": cancelled"); break;
      default: log_.error(r.name + " failed: " + r.message); break;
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
  const float w = static_cast<float>(window_w), h = static_cast<float>(window_h);
  const float left_w = std::clamp(w * 0.3f, 300.0f, 430.0f);
  const float log_h = std::clamp(h * 0.2f, 90.0f, 190.0f);
  const float tabs_h = std::floor(h * 0.46f);
  tabs_rect_ = {0, 0, left_w, tabs_h};
  assets_rect_ = {0, tabs_h, left_w, h - tabs_h};
  log_rect_ = {left_w, h - log_h, w - left_w, log_h};
  view_.rect = {left_w, 0, w - left_w, h - log_h};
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
    if (!item.mesh && !item.cloud) continue;  // recordings have nothing to draw yet
    item.visible = a.visible;
    item.color = static_cast<render::ColorMode>(a.coloring);
    Playback& pb = view_.playback;
    if (pb.asset == a.id && a.animation() != nullptr) {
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

  // Counting starts on the first frame drawn with every load applied.
  if (frames_since_idle_ < 0 && jobs_.idle() && !capture_.opening()) frames_since_idle_ = 0;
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
  if (frames_since_idle_ < 0 && glfwGetTime() - automation_start_s_ > kAutomationTimeoutS) {
    log_.error("loading did not finish in time; cancelling and going on without it");
    jobs_.cancel_all();
    frames_since_idle_ = 0;  // a read cannot be interrupted, so do not wait for it to notice
  }
  return frames_since_idle_ >= options_.frames;
}

}  // namespace meshreel::app
