// Wavefront OBJ (+ MTL). Reads v, vt, vn, f (any polygon size, fan-triangulated; negative indices;
// v, v/vt, v//vn, v/vt/vn), mtllib/usemtl and the first material's map_Kd. Positions stay in file units.
#pragma once

#include <string>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"

namespace meshreel {

struct ObjReadParams {
  bool read_material = true;  // parse the .mtl named by mtllib for map_Kd and Kd
  ProgressFn progress;        // fraction of the file parsed; returning false cancels (an Error results)
};

Expected<Mesh> read_obj(const std::string& path, const ObjReadParams& params = {});

struct ObjWriteParams {
  int significant_digits = 9;  // 9 round-trips any float exactly
  std::string mtl_name;        // when set (and the mesh has a material or texture) also writes this .mtl
  std::string header_comment;  // one more `#` line in the header (e.g. kDepthCameraFrameMarker)
};

// Writes V, UV/FUV, N and F as stored (no unit conversion: scale the mesh first).
Status write_obj(const std::string& path, const Mesh& mesh, const ObjWriteParams& params = {});

}  // namespace meshreel
