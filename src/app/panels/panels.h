// The workbench's panels: small structs holding only UI state (text being typed, a chosen option), each
// drawn by its own file. They read the Workspace every frame and change it through its calls or through
// jobs; none of them owns geometry.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "../jobs.h"
#include "../log.h"
#include "../workspace.h"
#include "meshreel/render/camera.h"
#include "meshreel/render/renderer.h"

namespace meshreel::app {

// Window-coordinate rectangle (ImGui's), origin at the top-left.
struct Rect {
  float x = 0, y = 0, w = 0, h = 0;
};

// The shared viewport's state: one camera and one set of display options for every tab.
struct ViewState {
  render::OrbitCamera camera;
  render::ViewOptions options;
  Rect rect;                       // where the 3D view is, in window coordinates
  bool frame_all_requested = false;
};

struct PanelContext {
  Workspace& workspace;
  Jobs& jobs;
  Log& log;
  ViewState& view;
  render::Renderer& renderer;
};

// Fits the camera to everything visible (the F key, the Frame button, and each load).
void frame_all(PanelContext& ctx);

struct CapturePanel {
  void Draw(PanelContext& ctx);
};

struct ImportPanel {
  std::string path;
  int unit_choice = 0;  // 0: guess from the bounding box; 1..3: mm, cm, m
  void Draw(PanelContext& ctx);
};

struct RegisterPanel {
  std::optional<uint64_t> source, target;
  void Draw(PanelContext& ctx);
};

struct CompressPanel {
  void Draw(PanelContext& ctx);
};

struct PlayPanel {
  void Draw(PanelContext& ctx);
};

struct AssetsPanel {
  void Draw(PanelContext& ctx);
};

struct LogPanel {
  bool errors_only = false;
  size_t seen = 0;  // entries already scrolled to, so new ones scroll into view
  void Draw(PanelContext& ctx);
};

// Not a tab: the 3D view's mouse handling and overlays (toolbar, colour bar, axes, job progress, error banner).
struct ViewportPanel {
  size_t dismissed_errors = 0;  // errors up to this count no longer show in the banner
  void Draw(PanelContext& ctx);
};

// Shared helpers for the info views.
std::string format_length_mm(double mm);
void draw_asset_summary(const Asset& asset);  // kind, counts, box in mm and file unit, path, unit

}  // namespace meshreel::app
