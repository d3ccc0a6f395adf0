// MeshReel project folders (NAME.mrproj/): a workbench session (scans, base models, takes, tracked and
// compressed animations, the panels' settings) saved and restored. docs/formats.md has the layout.
//
// A folder rather than one file so that saving again is cheap: every array group is a content-addressed
// blob in data/ (its name is the hash of its content), so an unchanged 200 MB scan is recognised by name
// and not rewritten. The manifest project.json is written last, by rename, and blobs it no longer names are
// deleted only after that: a save killed at any instant leaves the old project or the new one, whole.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "meshreel/animation.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/mesh.h"
#include "meshreel/point_cloud.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"
#include "meshreel/units.h"

namespace meshreel {

inline constexpr const char* kProjectExtension = ".mrproj";
inline constexpr const char* kProjectManifestName = "project.json";
inline constexpr int kProjectVersion = 1;

enum class ProjectAssetKind { Mesh, PointCloud, Take, Animation };
// "mesh", "point-cloud", "take", "animation": the manifest's spelling.
const char* project_asset_kind_name(ProjectAssetKind kind);

// A captured take: one point cloud per frame. Shared pointers, so the app's frames go in without copies
// and frames shared by two assets (a take and the animation tracked from it) are stored once.
struct ProjectTake {
  std::vector<std::shared_ptr<const PointCloud>> frames;
  double fps = 30.0;
  std::string source;  // the recording, folder or glob the frames came from (kept as text)
};

struct ProjectAsset {
  std::string name;
  ProjectAssetKind kind = ProjectAssetKind::Mesh;
  // The data, by kind: Mesh needs `mesh`, PointCloud `cloud`, Take `take` (or a take_reference), Animation
  // `animation` or `compressed_v1` (or both: an app may leave out the decoded frames of a compressed
  // animation and decode the .3ba on load). Pointers of the other kinds must be empty.
  std::shared_ptr<const Mesh> mesh;
  std::shared_ptr<const PointCloud> cloud;
  std::shared_ptr<const ProjectTake> take;
  std::shared_ptr<const Animation> animation;
  // Animations only. A v1 compression: the .3ba bytes as encoded, stored as is (they carry their own
  // checksums; decode_v1 reads them back). The frames it was made from, when known. The take it was
  // tracked from (shown beside it in Play).
  std::shared_ptr<const std::string> compressed_v1;
  std::shared_ptr<const Animation> original;
  std::shared_ptr<const ProjectTake> tracked_take;

  // Where it came from (kept as text, never opened by the reader) and how it was read.
  std::string source_path;
  MeshFormat format = MeshFormat::Unknown;
  Unit file_unit = Unit::Millimetre;
  bool unit_was_guessed = false;
  bool visible = true;
  std::string coloring = "auto";    // "auto", "plain", "texture", "scalar" or "vertex-color"
  bool depth_camera_frame = false;  // the data came in a depth camera's frame (app: AssetFrame::DepthCamera)
  // Free-form metadata the app keeps (tracking figures, registration summary, compression info), stored
  // in the manifest as is (invalid UTF-8 in its strings, or in names, is saved as U+FFFD).
  nlohmann::json extra;

  // Large takes are kept by reference unless ProjectSaveParams::embed_takes: the .oni file or frame folder.
  // Saved relative to the project folder; read back as an absolute path, which the reader never opens (the
  // app re-opens the take). With a reference and embed_takes off, the frames are not written and `take`
  // reads back with its fps and source but no frames; with embed_takes on, both are kept.
  // tracked_take_reference does the same for tracked_take.
  std::string take_reference;
  std::string tracked_take_reference;
};

struct Project {
  std::vector<ProjectAsset> assets;
  std::string selected;     // name of the selected asset (empty: none)
  nlohmann::json settings;  // the panels' parameters and landmarks, as the app writes them
};

struct ProjectSaveParams {
  ProgressFn progress;       // false cancels; a cancelled save leaves the project on disk as it was
  bool embed_takes = false;  // also store the frames of takes that have a take_reference
  int zstd_level = 3;        // blobs; 3 keeps saving a 1 GB session in seconds
};

struct ProjectSaveResult {
  uint64_t bytes_written = 0;  // new blobs and the manifest
  int blobs_written = 0;       // new files in data/
  int blobs_reused = 0;        // already in data/ with the same content (not rewritten)
  int blobs_removed = 0;  // in data/ but named by the new manifest no more (deleted after it was in place)
  double seconds = 0.0;
};

// Saves `project` into the folder `dir` (created when missing; normally NAME.mrproj). Errors name the
// asset or file; on any error or cancellation the project previously in `dir`, if any, is unchanged.
Expected<ProjectSaveResult> save_project(const Project& project, const std::string& dir,
                                         const ProjectSaveParams& params = {});

struct ProjectReadParams {
  ProgressFn progress;  // false cancels (an Error results)
  // Off only for fuzzing: lets a mutated blob reach the parser past its checksum and content hash.
  bool verify_checksums = true;
};

// Reads a project folder, or its project.json. Every blob's checksum and content hash are verified; takes
// kept by reference come back as take_reference only.
Expected<Project> read_project(const std::string& dir_or_manifest, const ProjectReadParams& params = {});

// One asset as the manifest describes it (no blob read).
struct ProjectAssetInfo {
  std::string name;
  ProjectAssetKind kind = ProjectAssetKind::Mesh;
  int64_t vertices = 0;  // mesh, animation topology; points of a cloud; total points of a take
  int64_t faces = 0;
  int64_t uvs = 0;
  int64_t frames = 0;  // takes and animations
  bool textured = false;
  bool compressed_v1 = false;
  bool has_original = false;
  bool has_tracked_take = false;
  std::string take_reference;  // absolute, when the take (an animation's: its tracked take) is kept by reference
  int blobs = 0;               // distinct blob files the asset names
  uint64_t blob_bytes = 0;     // their sizes as the manifest records them
  int blobs_missing = 0;       // of those, not in data/ (checked by name only)
};

struct ProjectInfo {
  std::string manifest_path;
  int version = 0;
  uint64_t manifest_bytes = 0;
  std::string selected;
  std::vector<ProjectAssetInfo> assets;
  int blobs = 0;            // distinct blob files named by the whole manifest
  uint64_t blob_bytes = 0;  // their recorded sizes (shared blobs counted once)
};

// Reads and checks the manifest alone (for `meshreel info P.mrproj`): fast on any project size, and works
// when blobs are missing (it reports them).
Expected<ProjectInfo> inspect_project(const std::string& dir_or_manifest);
// Multi-line text for `meshreel info`.
std::string describe_project(const ProjectInfo& info, int indent = 2);

// Where the app keeps its crash-recovery copy of `project_dir`: the folder beside it, NAME.mrproj.recovery
// (itself a project folder, saved with save_project). Beside, not inside, so that the project's own data/
// clean-up never touches it and either can be replaced without the other.
std::string recovery_path(const std::string& project_dir);

// XXH64 (Collet's xxHash, 64-bit, seed 0): the content hash naming the blobs.
uint64_t project_hash(const void* data, size_t size);

}  // namespace meshreel
