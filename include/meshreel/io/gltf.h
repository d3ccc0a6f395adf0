// glTF 2.0 (.gltf and .glb) static meshes through Debian's tinygltf: every triangle primitive of every mesh
// reached from the default scene (node transforms applied), positions, indices, TEXCOORD_0 and the
// base-colour texture. Positions stay in file units (glTF says metres; photogrammetry exports often ignore it).
#pragma once

#include <string>

#include "meshreel/mesh.h"
#include "meshreel/status.h"

namespace meshreel {

Expected<Mesh> read_gltf(const std::string& path);

}  // namespace meshreel
