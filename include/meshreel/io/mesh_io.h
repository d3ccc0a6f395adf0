// Format-independent reading and writing with unit handling: the entry point for the CLI and the app.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"
#include "meshreel/units.h"

namespace meshreel {

enum class MeshFormat { Unknown, Obj, Ply, Gltf };

// By extension (case-insensitive): .obj, .ply, .gltf/.glb.
MeshFormat format_from_path(const std::string& path);
const char* format_name(MeshFormat format);

struct ReadMeshParams {
  std::optional<Unit> units;  // the file's unit; guessed from the bounding box when empty
  ProgressFn progress;        // reading progress; returning false cancels the read (an Error results)
};

// Files in a depth camera's frame (x right, y down, z away from the sensor: scans, unstabilised tracked
// frames) carry this text in a header comment (OBJ `#`, PLY `comment`), so a viewer can show them upright.
// A comment, not a transform: the coordinates stay as the sensor gave them.
inline constexpr const char* kDepthCameraFrameMarker = "meshreel frame: depth camera (x right, y down, z away from the sensor)";
// True when the file's first lines (its header) carry kDepthCameraFrameMarker. False for unreadable files.
bool file_in_depth_camera_frame(const std::string& path);

struct ImportedMesh {
  Mesh mesh;                // in millimetres
  bool depth_camera_frame = false;  // the file says it is in a depth camera's frame (kDepthCameraFrameMarker)
  MeshFormat format = MeshFormat::Unknown;
  Unit file_unit = Unit::Millimetre;
  bool unit_was_guessed = false;
  UnitGuess guess;          // what the bounding box suggested (filled even when overridden)
};

Expected<ImportedMesh> read_mesh(const std::string& path, const ReadMeshParams& params = {});

struct WriteMeshParams {
  Unit units = Unit::Millimetre;  // the unit to write positions in (the mesh itself is in mm)
  bool ply_ascii = false;
  bool depth_camera_frame = false;  // OBJ/PLY: write kDepthCameraFrameMarker in the header
};

// Writes OBJ, PLY or binary glTF (.glb, texture embedded) by extension.
Status write_mesh(const std::string& path, const Mesh& mesh, const WriteMeshParams& params = {});

// Before writing `out_path` as OBJ: puts the mesh's texture beside it (the .mtl names it relative to itself):
// embedded bytes (a glTF's) are written out as STEM_texture.png/.jpg, a texture file elsewhere is copied;
// mesh.material then points at the placed image. Returns its path, or empty when there is no texture.
Expected<std::string> place_texture_beside(Mesh& mesh, const std::string& out_path);

}  // namespace meshreel
