// glTF 2.0 (.gltf and .glb) static meshes through Debian's tinygltf: every triangle primitive of every mesh
// reached from the default scene (node transforms applied), positions, normals, indices, the UV set of the
// base-colour texture (its KHR_texture_transform baked in) and that texture. Compressed and quantised files
// are read too (KHR_mesh_quantization, EXT_meshopt_compression, KHR_draco_mesh_compression; docs/formats.md);
// a file that requires any other extension is an Error naming it. Positions stay in file units (glTF says
// metres; photogrammetry exports often ignore it).
#pragma once

#include <string>

#include "meshreel/mesh.h"
#include "meshreel/status.h"

namespace meshreel {

Expected<Mesh> read_gltf(const std::string& path);

}  // namespace meshreel
