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
#include "meshreel/io/mesh_io.h"
#include "meshreel/mesh.h"
#include "meshreel/point_cloud.h"
#include "meshreel/units.h"

namespace meshreel::app {

// Placeholder until capture lands: where the recording is and what is known about it.
struct DepthRecording {
  std::string path;
  int64_t frame_count = 0;
  int width = 0, height = 0;
};

enum class AssetKind { Mesh, PointCloud, DepthRecording, Animation };
const char* asset_kind_name(AssetKind kind);

using AssetData = std::variant<std::shared_ptr<const Mesh>, std::shared_ptr<const PointCloud>,
                               std::shared_ptr<const DepthRecording>, std::shared_ptr<const Animation>>;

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

  AssetKind kind() const { return static_cast<AssetKind>(data.index()); }
  const Mesh* mesh() const;              // also an animation's topology
  const PointCloud* point_cloud() const;
  const Animation* animation() const;
  const DepthRecording* depth_recording() const;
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
  bool set_visible(uint64_t id, bool visible);
  bool set_coloring(uint64_t id, Coloring coloring);
  // Reinterprets the file's unit: geometry is rescaled by the ratio of the units (a mesh read as cm and now
  // declared mm shrinks tenfold), and the unit no longer counts as guessed.
  bool set_file_unit(uint64_t id, Unit unit);

  std::optional<uint64_t> selected() const { return selected_; }
  void select(std::optional<uint64_t> id);

  // Moves on every add and remove, so views can notice new assets (the app frames the view on a load).
  uint64_t structure_revision() const { return structure_revision_; }
  // Union of the visible assets' boxes (empty when nothing visible has geometry).
  AlignedBox3 visible_bounds() const;

 private:
  Asset* find_mutable(uint64_t id);
  std::string unique_name(const std::string& wanted) const;

  std::vector<Asset> assets_;
  std::optional<uint64_t> selected_;
  uint64_t next_id_ = 1;
  uint64_t next_revision_ = 1;  // one counter for all assets: a re-added asset never repeats a revision
  uint64_t structure_revision_ = 0;
};

}  // namespace meshreel::app
