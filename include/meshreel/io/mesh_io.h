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

struct ImportedMesh {
  Mesh mesh;                // in millimetres
  MeshFormat format = MeshFormat::Unknown;
  Unit file_unit = Unit::Millimetre;
  bool unit_was_guessed = false;
  UnitGuess guess;          // what the bounding box suggested (filled even when overridden)
};

Expected<ImportedMesh> read_mesh(const std::string& path, const ReadMeshParams& params = {});

struct WriteMeshParams {
  Unit units = Unit::Millimetre;  // the unit to write positions in (the mesh itself is in mm)
  bool ply_ascii = false;
};

// Writes OBJ, PLY or binary glTF (.glb, texture embedded) by extension.
Status write_mesh(const std::string& path, const Mesh& mesh, const WriteMeshParams& params = {});

}  // namespace meshreel
