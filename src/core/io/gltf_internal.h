// Shared by the glTF static-mesh reader and (later) the glTF animation reader: bounds-checked accessor
// reading, so a hostile accessor cannot read past its buffer.
#pragma once

#include <tiny_gltf.h>

#include <string>
#include <vector>

#include "meshreel/status.h"

namespace meshreel::gltf {

// Reads accessor `index` as `count x components` floats (normalised integer types are scaled to [0,1] or
// [-1,1] as the spec says). Checks the accessor, its buffer view and buffer against each other first.
Expected<std::vector<float>> read_floats(const tinygltf::Model& model, int index, int components,
                                         const std::string& path);
// Reads an index accessor (unsigned byte, short or int scalars).
Expected<std::vector<uint32_t>> read_indices(const tinygltf::Model& model, int index, const std::string& path);

// Loads a .gltf or .glb with tinygltf, keeping each image's encoded bytes (not decoded pixels) in
// Image::image with as_is set.
Expected<tinygltf::Model> load_model(const std::string& path);

}  // namespace meshreel::gltf
