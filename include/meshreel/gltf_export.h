// glTF 2.0 binary (.glb) export of a PCA-compressed animation, and of a static textured mesh (below): the base mesh (frame 0, split at texture
// seams so each vertex has one UV), its texture, and the animation as morph targets with a weights
// animation. The trajectory basis maps onto morph targets directly: component k along axis c is a target
// whose displacement is C[k, v] on that axis, with weight EVn[3f + c, k] - EVn[c, k] at frame f; the mean
// trajectory becomes the node's translation animation. Positions are written in metres (glTF's unit).
#pragma once

#include <string>

#include "meshreel/compressed_animation.h"
#include "meshreel/status.h"

namespace meshreel {

struct GltfExportParams {
  bool embed_texture = true;   // the topology's texture bytes (or texture_path file), PNG or JPEG
  double metres_per_mm = 0.001;
};

struct GltfExportResult {
  std::string bytes;      // the .glb
  int morph_targets = 0;
  int64_t vertices = 0;   // after the seam split
};

Expected<GltfExportResult> export_glb(const CompressedAnimation& compressed, const GltfExportParams& params = {});
Status write_glb(const std::string& path, const CompressedAnimation& compressed, const GltfExportParams& params = {});

// A static mesh as .glb: positions (split at texture seams), normals, TEXCOORD_0 and the base-colour texture
// embedded (the material's encoded bytes, or its texture file when that is PNG or JPEG).
struct GlbMeshParams {
  double file_units_per_mm = 0.001;  // glTF's metres; write_mesh passes the unit asked for
  bool embed_texture = true;
};
Expected<std::string> export_glb_mesh(const Mesh& mesh, const GlbMeshParams& params = {});
Status write_glb_mesh(const std::string& path, const Mesh& mesh, const GlbMeshParams& params = {});

}  // namespace meshreel
