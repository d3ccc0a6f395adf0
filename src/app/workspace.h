// The workbench's one in-memory asset store. Every tab reads it every frame and changes it only through
// these calls, on the UI thread. Asset data sits behind shared_ptr<const>: a job takes a pointer as its
// immutable input while the UI goes on, and a change replaces the pointer (copy, edit, swap), so a running
// job never sees data move under it.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "meshreel/animation.h"
#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/compressed_animation.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/mesh.h"
#include "meshreel/photo_set.h"
#include "meshreel/point_cloud.h"
#include "meshreel/units.h"

namespace meshreel::app {

// A captured take in the store: one point cloud per frame, in the view frame (what Capture's Generate meshes
// makes; the Register tab tracks it). A tracked animation also holds the frames it was tracked from, shared
// or subsampled, so Play can show them beside it.
// How a take's frames were made from its recording (Capture's Generate meshes): what a project that keeps
// the take by reference needs to make them again when it is opened.
struct TakeGeneration {
  capture::SourceSpec source;  // oni:FILE or images:DIR, with an image folder's intrinsics
  capture::ScanMesh mesh = capture::ScanMesh::Grid;
  double min_depth_mm = 0.0, max_depth_mm = 0.0;
  int max_frames = 0;  // 0: all
};

struct TakeFrames {
  std::vector<std::shared_ptr<const PointCloud>> frames;
  double fps = 30.0;
  std::string source;  // the recording, folder or glob the frames came from
  std::optional<TakeGeneration> generation;  // empty: not made from a recording the app can read again
};

enum class AssetKind { Mesh, PointCloud, Take, Animation };
const char* asset_kind_name(AssetKind kind);

// Which frame an asset's coordinates came in. The store draws everything in one view frame (y up, the subject
// facing +z, like a base model): depth data, in a camera's frame (x right, y down, z away from the sensor), is
// turned into it on the way in (depth_frame.h: view_from_camera), whether it comes from the Capture tab, a
// depth image, or a file that says it is in a camera's frame (kDepthCameraFrameMarker), and the asset says so.
enum class AssetFrame { Model, DepthCamera };
const char* asset_frame_text(AssetFrame frame);

using AssetData = std::variant<std::shared_ptr<const Mesh>, std::shared_ptr<const PointCloud>,
                               std::shared_ptr<const TakeFrames>, std::shared_ptr<const Animation>>;

// One point of a rate-distortion curve: n components give this size and these errors.
struct RatePoint {
  int components = 0;
  double bpfv = 0.0;
  double max_error_mm = 0.0;
  double kg_percent = 0.0;
};

// What a compressed animation asset knows about its encoding (from a .3ba file or a Compress run).
struct CompressionInfo {
  std::string codec;                   // "v1" or "legacy"
  uint64_t file_bytes = 0;             // the .3ba size
  int components = 0;                  // n
  std::optional<ReconstructionError> error;  // against the original, when it is known
  std::shared_ptr<const std::string> v1_bytes;  // the encoded file (v1 runs), saved as is
  std::vector<RatePoint> curve;        // rate-distortion curve of the run (empty for an opened file)
  double bpfv(int64_t frames, int64_t vertices) const {
    return frames > 0 && vertices > 0 ? 8.0 * double(file_bytes) / double(frames * vertices) : 0.0;
  }
};

// Diagnostics of the registration that made a mesh asset, for the Register tab's plot and heatmap.
struct RegistrationInfo {
  std::string method;
  uint64_t source_id = 0, target_id = 0;
  int iterations = 0;
  bool converged = false;
  bool done = false;
  std::vector<double> rms_history_mm;
  std::string message;
  std::string start;                   // how the rigid stage was started
  std::shared_ptr<const Mesh> before;  // the source as it started (the before/after toggle)
};

// How a tracked animation came about, frame by frame (the Register tab's plot; failed frames marked).
struct TrackingInfo {
  std::string method;
  std::string take;          // what was tracked
  std::vector<std::string> frame_names;
  std::vector<uint8_t> ok;   // per frame: 1 registered within the bounds, 0 failed (holds the last good shape)
  std::vector<double> rms_mm, inlier_fraction;
  int frames_failed = 0;
  bool cancelled = false;    // stopped early: the frames done so far
  bool second_pass = false;  // the frames went through the second pass (RegisterSettings::second_pass)
};

// How the viewport colours an asset; mirrors render::ColorMode without making the model depend on render.
enum class Coloring { Auto, Plain, Texture, Scalar, VertexColor };

struct Asset {
  uint64_t id = 0;          // stable while the asset exists, never reused
  std::string name;         // unique within the workspace
  AssetData data;
  uint64_t revision = 0;    // moves on every change to data; the renderer re-uploads when it differs

  // Where it came from and in which unit the file was (geometry is always millimetres here).
  std::string source_path;
  MeshFormat format = MeshFormat::Unknown;
  Unit file_unit = Unit::Millimetre;
  bool unit_was_guessed = false;
  UnitGuess unit_guess;

  bool visible = true;
  Coloring coloring = Coloring::Auto;
  AssetFrame frame = AssetFrame::Model;

  // Animation assets from a .3ba or a Compress run: the PCA form the GPU plays, how it was coded, and the
  // frames it was made from (when known: the original for the toggle and the error heatmap).
  std::shared_ptr<const CompressedAnimation> compressed;
  std::optional<CompressionInfo> compression;
  std::shared_ptr<const Animation> original;
  std::shared_ptr<const RegistrationInfo> registration;
  // Tracked animations: the take's frames (for display beside it) and per-frame figures.
  std::shared_ptr<const TakeFrames> tracked_take;
  std::shared_ptr<const TrackingInfo> tracking;
  // Edits (the Import tab's preparation steps): the data before each edit, for undo, and the undone ones.
  struct Edit {
    std::string label;  // what the edit did ("decimate: 264000 -> 20000 vertices, ...")
    AssetData data;
  };
  std::vector<Edit> undo, redo;
  // A photo set's cameras (the Import tab's check): the verdicts, shown when the frusta asset is selected.
  std::shared_ptr<const PhotoCheckResult> photo_check;

  AssetKind kind() const { return static_cast<AssetKind>(data.index()); }
  const Mesh* mesh() const;              // also an animation's topology
  const PointCloud* point_cloud() const;
  const Animation* animation() const;
  const TakeFrames* take() const;
};

// Counts and extents an info panel shows; computed on demand (cheap next to a file read).
struct AssetStats {
  int64_t vertices = 0;       // points for a cloud
  int64_t faces = 0;
  int64_t uvs = 0;
  bool has_normals = false;
  bool has_colors = false;
  bool has_scalar = false;
  int64_t frames = 0;         // animations and recordings
  AlignedBox3 box;            // millimetres
};
AssetStats asset_stats(const Asset& asset);

class Workspace {
 public:
  // Adds the asset (its id and revision are assigned here; a taken name gets " (2)", " (3)", ...).
  uint64_t add(Asset asset);
  bool remove(uint64_t id);
  void clear();

  const Asset* find(uint64_t id) const;
  const std::vector<Asset>& assets() const { return assets_; }
  bool empty() const { return assets_.empty(); }

  // Replaces the data and moves the revision.
  bool set_data(uint64_t id, AssetData data);
  // Replaces the data as an undoable edit (the redo list is dropped; the oldest of more than kMaxUndo
  // edits is forgotten, since each holds a whole mesh).
  static constexpr size_t kMaxUndo = 16;
  bool apply_edit(uint64_t id, AssetData data, std::string label);
  // Steps back or forward through the edits; the label of the edit undone or redone, or nothing.
  std::optional<std::string> undo(uint64_t id);
  std::optional<std::string> redo(uint64_t id);
  bool set_visible(uint64_t id, bool visible);
  bool set_coloring(uint64_t id, Coloring coloring);
  bool set_registration(uint64_t id, std::shared_ptr<const RegistrationInfo> info);
  // An animation's scans (Play shows them beside it): a project's tracked take read again on open.
  bool set_tracked_take(uint64_t id, std::shared_ptr<const TakeFrames> take);
  // Reinterprets the file's unit: geometry is rescaled by the ratio of the units (a mesh read as cm and now
  // declared mm shrinks tenfold), and the unit no longer counts as guessed.
  bool set_file_unit(uint64_t id, Unit unit);

  std::optional<uint64_t> selected() const { return selected_; }
  void select(std::optional<uint64_t> id);

  // Moves on every add and remove, so views can notice new assets (the app frames the view on a load).
  uint64_t structure_revision() const { return structure_revision_; }
  // Moves on every change a project save would record (data, assets, visibility, colouring, unit,
  // registration); the window's unsaved mark and the autosave compare it with the value at the last save.
  uint64_t change_count() const { return structure_revision_ + next_revision_ + changes_; }
  // Union of the visible assets' boxes (empty when nothing visible has geometry).
  AlignedBox3 visible_bounds() const;

 private:
  Asset* find_mutable(uint64_t id);
  std::optional<std::string> step_edit(uint64_t id, bool forward);  // redo when forward, else undo
  std::string unique_name(const std::string& wanted) const;

  std::vector<Asset> assets_;
  std::optional<uint64_t> selected_;
  uint64_t next_id_ = 1;
  uint64_t next_revision_ = 1;  // one counter for all assets: a re-added asset never repeats a revision
  uint64_t structure_revision_ = 0;
  uint64_t changes_ = 0;  // settings changes that move no revision (visibility, colouring, ...)
};

}  // namespace meshreel::app
