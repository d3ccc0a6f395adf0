// Stanford PLY: ascii, binary_little_endian and binary_big_endian. Vertex x y z, nx ny nz, red green blue
// (uchar 0-255 or float 0-1), alpha ignored, quality/confidence/intensity into Mesh::Q; faces as
// vertex_indices/vertex_index lists of any size (fan-triangulated), texcoord lists per face corner.
// Every other property is skipped by size. Positions stay in file units.
#pragma once

#include <string>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"

namespace meshreel {

// `progress` gets the fraction of elements read; returning false cancels (an Error results).
Expected<Mesh> read_ply(const std::string& path, const ProgressFn& progress = {});

enum class PlyFormat { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyWriteParams {
  PlyFormat format = PlyFormat::BinaryLittleEndian;
  std::string header_comment;  // one more `comment` line in the header (e.g. kDepthCameraFrameMarker)
};

// Writes x y z, optional normals, colours (uchar), Q as `quality`, and faces (uchar count, int indices).
Status write_ply(const std::string& path, const Mesh& mesh, const PlyWriteParams& params = {});

}  // namespace meshreel
