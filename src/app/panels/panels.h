// The workbench's panels: small structs holding only UI state (text being typed, a chosen option), each
// drawn by its own file. They read the Workspace every frame and change it through its calls or through
// jobs; none of them owns geometry.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <utility>
#include <vector>
#include <optional>
#include <string>

#include "../commands.h"
#include "../jobs.h"
#include "../log.h"
#include "../workspace.h"
#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/depth_fusion.h"
#include "meshreel/render/camera.h"
#include "meshreel/render/crop_gizmo.h"
#include "meshreel/render/renderer.h"
#include "meshreel/render/texture.h"

namespace meshreel::capture {
class LiveCapture;
}

namespace meshreel::app {

// Window-coordinate rectangle (ImGui's), origin at the top-left.
struct Rect {
  float x = 0, y = 0, w = 0, h = 0;
};

// Playback of one animation asset, driven by the Play tab and advanced by the app every frame. The app
// also keeps here what the renderer needs for the frame shown (CPU positions, the error heatmap), so the
// scene items can point at it.
struct Playback {
  std::optional<uint64_t> asset;  // the animation being played (follows the selection)
  double frame = 0.0;             // fractional frame position
  bool playing = true;
  bool loop = true;
  float speed = 1.0f;
  bool show_original = false;     // the frames the compression started from, when known
  bool heatmap = false;           // per-vertex error of the decoded frame against the original
  bool gpu = true;                // reconstruct in the vertex shader; else decode on the CPU and upload
  bool show_take = false;         // a tracked animation: draw the scan of the shown frame beside it
  bool head_motion = false;       // a stabilised animation: play the head's motion too (else the face in the
                                  // model's frame, still; the take's scans then follow the face)
  // Filled by the app each frame.
  int64_t shown_frame = 0;
  int64_t frame_count = 0;
  double fps = 30.0;
  MatrixX3f positions;
  uint64_t positions_key = 0;
  VectorXf error_mm;
  float error_range_mm = 1.0f;
  float error_frame_max_mm = 0.0f;
  uint64_t error_key = 0;
};

// A landmark picked by clicking in the view.
struct Pick {
  uint64_t asset = 0;
  Eigen::Vector3f point = Eigen::Vector3f::Zero();
};

// The shared viewport's state: one camera and one set of display options for every tab.
struct ViewState {
  render::OrbitCamera camera;
  render::ViewOptions options;
  Rect rect;                       // where the 3D view is, in window coordinates
  bool frame_all_requested = false;
  Playback playback;
  // Landmark picking: while `pick_asset` is set, a click in the view ray-casts it and appends to `picks`
  // (the Register tab takes them). `markers` are drawn as numbered dots: (point, 0 source / 1 target).
  std::optional<uint64_t> pick_asset;
  std::vector<Pick> picks;
  std::vector<std::pair<Eigen::Vector3f, int>> markers;
  // The Import tab's crop region, drawn with drag handles in the frame whose number `crop_frame` holds (the
  // tab sets both each frame its crop step shows, so the gizmo goes when the tab or the step closes).
  // A drag moves it and sets `crop_dragged`, and the tab takes the values back into its fields.
  std::optional<render::CropGizmo> crop;
  int crop_frame = -1;
  bool crop_dragged = false;
  int crop_handle = -1;  // the handle being dragged, -1 none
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

// The Capture tab. A live source is read on its own thread (capture::LiveCapture, meshreel/capture/
// live_capture.h): the UI takes the newest frame each draw, colour-maps it into a texture and back-projects it
// into a point-cloud asset.
struct CapturePanel {
  CapturePanel();
  ~CapturePanel();
  capture::SourceKind source_kind = capture::SourceKind::Virtual;
  int device_index = 0;
  std::vector<std::string> device_uris, device_labels;
  bool devices_listed = false;
  std::string oni_path, image_dir, virtual_spec;
  float intrinsics[4] = {525.0f, 525.0f, 319.5f, 239.5f};  // fx, fy, cx, cy
  float units_per_metre = 1000.0f;
  // A device (or its recording) without depth-to-colour registration: where its colour camera sits in the
  // depth camera's frame (mm), so that colour is reprojected with the parallax. Off: at the depth camera.
  bool color_offset_on = false;
  float color_offset_mm[3] = {25.0f, 0.0f, 0.0f};
  // Sets the offset on an OpenNI spec (device, .oni, virtual) when it is on.
  void apply_color_offset(capture::SourceSpec& spec) const;
  std::string source_text;           // the spec being shown (device:URI, oni:FILE, ...)
  std::shared_ptr<capture::LiveCapture> live;
  uint64_t seen_frame = 0;
  std::optional<uint64_t> live_asset;
  std::shared_ptr<void> cloud_scratch;  // the reused OrganizedPointCloud
  // The live cloud as shown (view frame), double-buffered: a frame is written into one that neither the store
  // nor a job still holds, so its buffers are reused instead of freshly faulted in every frame.
  std::array<std::shared_ptr<PointCloud>, 2> live_clouds;
  std::unique_ptr<render::Texture2D> depth_texture;
  std::unique_ptr<render::Texture2D> color_texture;  // the frame's registered colour, where the source has it
  float shown_min_mm = 0, shown_max_mm = 0;
  // Static scan.
  float min_depth_mm = 300.0f, max_depth_mm = 1500.0f;
  int scan_frames = 30, min_samples = 3;
  DepthFusionMethod combine_method = DepthFusionMethod::MeanNearMedian;
  capture::ScanMesh scan_mesh = capture::ScanMesh::None;  // points or a grid mesh
  std::optional<uint64_t> scan_job, record_job, generate_job;
  // Recording.
  int record_frames = 60;
  std::string record_path = "/tmp/meshreel_capture.oni";
  std::shared_ptr<std::atomic<bool>> record_stop;
  int generate_max_frames = 30;
  // Automation (--capture-action): buttons still to press, in order, each once the one before has finished.
  std::deque<std::string> pending_actions;
  void open_spec(PanelContext& ctx, const std::string& spec);
  // What the Scan, Record and Generate meshes buttons do.
  void start_scan(PanelContext& ctx);
  void start_record(PanelContext& ctx);
  void start_generate(PanelContext& ctx);
  void close(PanelContext& ctx);
  // True while a source is opening (no frame and no error yet) or an automated action is still to start:
  // automated runs wait for it.
  bool opening() const;
  // Every frame, whichever tab shows: takes the reader's newest frame (depth image, live cloud asset) and
  // its messages.
  void update(PanelContext& ctx);
  void Draw(PanelContext& ctx);
};

struct ImportPanel {
  std::string path;
  std::optional<Unit> unit;  // the file unit when opening; empty: guessed from the bounding box
  OpenParams params;    // animation and depth-image fields

  // Preparing the selected mesh as a base model (prepare_model.h), step by step on the worker, each step an
  // undoable edit of the asset. Points are in the mesh's current coordinates (mm), picked in the view or set.
  enum class Pick { Off, ScaleA, ScaleB, LeftEye, RightEye, Chin, CropCentre };
  Pick picking = Pick::Off;
  std::optional<Eigen::Vector3d> scale_a, scale_b, left_eye, right_eye, chin, crop_centre;
  uint64_t points_revision = 0;      // the asset revision the points were picked on (an edit forgets them)
  uint64_t points_asset = 0;
  double scale_true_mm = 90.0;       // the outer eye corners' distance, an adult's typical (see the presets)
  int scale_preset = 0;
  double crop_radius_mm = 130.0;
  bool crop_box = false;             // a box instead of the sphere
  Eigen::Vector3d box_min_mm = Eigen::Vector3d::Zero(), box_max_mm = Eigen::Vector3d::Zero();
  bool box_set = false;              // the box fields hold a box for this mesh (else: its bounding box)
  bool keep_largest = true;
  double min_part_fraction = 0.0;
  int decimate_vertices = 20000;
  double decimate_error_mm = 0.0;    // > 0: decimate to this error instead of the budget
  int fill_max_edges = 100;
  int smooth_iterations = 5;
  std::string save_path;
  std::string photos_path;           // a COLMAP text model folder or a Meshroom cameras.sfm
  std::optional<uint64_t> job;       // the running step or save

  // What the step buttons (and --press import.NAME) do: the job, or nothing with the reason in the log.
  std::optional<uint64_t> start_step(PanelContext& ctx, PrepareStepKind kind);
  std::optional<uint64_t> start_save(PanelContext& ctx);
  std::optional<uint64_t> start_photo_check(PanelContext& ctx);
  bool undo(PanelContext& ctx) { return step_edit(ctx, false); }
  bool redo(PanelContext& ctx) { return step_edit(ctx, true); }
  void Draw(PanelContext& ctx);

 private:
  bool step_edit(PanelContext& ctx, bool forward);  // redo when forward, else undo; false: nothing to do
  void draw_prepare(PanelContext& ctx, const Asset& a);
};

struct RegisterPanel {
  enum class TargetMode { Scan, Take };
  enum class Picking { Off, Source, Target };
  std::optional<uint64_t> source, target;
  TargetMode target_mode = TargetMode::Scan;
  RegisterSettings settings;
  std::shared_ptr<RegisterSession> session;
  uint64_t session_source = 0, session_target = 0;  // what the session was made for
  std::optional<uint64_t> job;       // the Step or Run job on the session, while it runs
  Picking picking = Picking::Off;
  std::vector<Eigen::Vector3f> source_landmarks, target_landmarks;
  bool show_before = false;
  // Tracking: a take asset, or a recording / folder / glob read frame by frame.
  std::optional<uint64_t> take_asset;
  std::string take_path;
  std::optional<Unit> take_units;    // scans: their unit (empty: guessed)
  float take_intrinsics[4] = {525.0f, 525.0f, 319.5f, 239.5f};  // depth images: fx, fy, cx, cy
  double take_units_per_metre = 1000.0;
  double take_min_depth_mm = 0.0, take_max_depth_mm = 1.0e7;
  double take_fps = 30.0;
  std::optional<uint64_t> track_job;
  std::shared_ptr<TrackLive> live;   // the running (or last) Track job's per-frame figures
  uint64_t live_seen = 0;
  std::optional<uint64_t> preview_asset;  // the newest tracked frame while Track runs
  std::unique_ptr<render::Texture2D> color_texture;  // the colour image of the frame being tracked, if any

  // What Run / Step and Track do (buttons and --press); the job, or nothing with the reason in the log.
  std::optional<uint64_t> start_run(PanelContext& ctx, int max_steps);
  std::optional<uint64_t> start_track(PanelContext& ctx);
  void Draw(PanelContext& ctx);

 private:
  const Asset* source_asset(const Workspace& ws) const;
  void update_preview(PanelContext& ctx);
  void draw_track_plot(PanelContext& ctx);
};

struct CompressPanel {
  enum class Bound { Components, MaxError, KgError };
  std::optional<uint64_t> input;
  std::optional<uint64_t> last_selected;  // a new selection of an animation makes it the input
  std::string input_path;            // a folder, glob or PC2 to load instead of an asset
  Codec codec = Codec::V1;
  Bound bound = Bound::MaxError;
  int components = 16;
  float max_error_mm = 0.5f;
  float kg_percent = 0.5f;
  bool rate_distortion = true;
  std::optional<uint64_t> job;
  std::string save_path;             // .3ba (empty: the result's name)
  std::string export_path;           // .glb (empty: the .3ba path's stem)
  // What Run, Save and Export .glb do (buttons and --press); the job, or nothing with the reason logged.
  std::optional<uint64_t> start_compress(PanelContext& ctx);
  std::optional<uint64_t> start_save(PanelContext& ctx);
  std::optional<uint64_t> start_export(PanelContext& ctx);
  void Draw(PanelContext& ctx);

 private:
  const Asset* input_asset(const Workspace& ws);
  const Asset* output_asset(const Workspace& ws) const;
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
// The hovered item's tooltip.
void tip(const char* text);
// Whether the job `id` is queued or running.
bool job_running(const Jobs& jobs, const std::optional<uint64_t>& id);
void draw_asset_summary(const Asset& asset);  // kind, counts, box in mm and file unit, path, unit

}  // namespace meshreel::app
