// The facts `meshreel info` prints and the workbench's asset panel shows, computed once in core so that
// both say the same thing.
#pragma once

#include <string>

#include "meshreel/io/mesh_io.h"

namespace meshreel {

// Multi-line human-readable report: kind, counts, texture, unit (and whether it was guessed), bounding box
// and size in the file's unit and in mm. Lines are indented by `indent` spaces.
std::string describe_import(const ImportedMesh& imported, int indent = 2);

// The same facts as one JSON object (for scripts).
std::string describe_import_json(const std::string& path, const ImportedMesh& imported);

}  // namespace meshreel
