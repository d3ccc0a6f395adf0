// Shared by the glTF static-mesh reader and the glTF animation reader: bounds-checked accessor reading, so a
// hostile accessor cannot read past its buffer, and the loading of compressed files (gltf_decompress.cpp),
// so that neither reader ever sees compressed data.
#pragma once

#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "meshreel/status.h"

namespace meshreel::gltf {

// Reads accessor `index` as `count x components` floats (normalised integer types are scaled to [0,1] or
// [-1,1] as the spec says). Checks the accessor, its buffer view and buffer against each other first.
Expected<std::vector<float>> read_floats(const tinygltf::Model& model, int index, int components,
                                         const std::string& path);
// Reads an index accessor (unsigned byte, short or int scalars).
Expected<std::vector<uint32_t>> read_indices(const tinygltf::Model& model, int index,
                                             const std::string& path);

// Loads a .gltf or .glb with tinygltf, keeping each image's encoded bytes (not decoded pixels) in
// Image::image with as_is set. Refuses a file whose extensionsRequired names an extension MeshReel does not
// read, and returns the model decompressed: EXT_meshopt_compression views hold their decoded bytes and
// KHR_draco_mesh_compression primitives point at plain FLOAT / UNSIGNED_INT accessors.
Expected<tinygltf::Model> load_model(const std::string& path);

// ---- Compressed glTF (gltf_decompress.cpp); load_model is the only caller. ----

// The extensions the readers understand; any other name in extensionsRequired makes the file an error.
inline constexpr std::string_view kSupportedExtensions[] = {
    "KHR_mesh_quantization", "EXT_meshopt_compression", "KHR_draco_mesh_compression",
    "KHR_texture_transform"};
Status check_required_extensions(const std::vector<std::string>& required, const std::string& path);

enum class MeshoptMode { Attributes, Triangles, Indices };
enum class MeshoptFilter { None, Octahedral, Quaternion, Exponential };

// One bufferView's EXT_meshopt_compression object, validated against the extension's rules.
struct MeshoptView {
  size_t view = 0;           // the bufferView whose bytes it produces
  size_t source_buffer = 0;  // the buffer holding the compressed bytes
  uint64_t byte_offset = 0;  // of the compressed bytes in source_buffer
  uint64_t byte_length = 0;  // of the compressed bytes
  uint64_t byte_stride = 0;  // of one decoded element
  uint64_t count = 0;        // decoded elements
  MeshoptMode mode = MeshoptMode::Attributes;
  MeshoptFilter filter = MeshoptFilter::None;
};

// One primitive's KHR_draco_mesh_compression object.
struct DracoPrimitive {
  size_t mesh = 0, primitive = 0;
  size_t buffer_view = 0;                                    // the Draco bitstream
  std::vector<std::pair<std::string, uint32_t>> attributes;  // glTF semantic -> Draco attribute unique id
};

// What the JSON says about compressed data, read before tinygltf parses it.
struct CompressionPlan {
  std::vector<MeshoptView> meshopt;
  std::vector<DracoPrimitive> draco;
  // EXT_meshopt_compression fallback buffers, given a 1-byte stand-in so that tinygltf loads the file.
  std::vector<size_t> placeholder_buffers;
};

// Reads the glTF JSON (a .gltf's text or a .glb's JSON chunk) when it mentions compression or required
// extensions: refuses unsupported required extensions, fills `plan`, and rewrites what tinygltf 2.7 would
// reject: a fallback buffer with no data becomes a 1-byte stand-in, and a Draco primitive's index accessor
// (which has no bufferView) is detached from the primitive. Returns the JSON to give tinygltf, or an empty
// string when the original is fine as it is.
Expected<std::string> prepare_compressed_json(std::string_view json, bool glb, CompressionPlan* plan,
                                              const std::string& path);

// After tinygltf has parsed the prepared JSON: decodes each planned meshopt view into a buffer of its own and
// each planned Draco primitive into new plain accessors (so the accessor readers above see only plain data).
Status decompress(tinygltf::Model& model, const CompressionPlan& plan, const std::string& path);

}  // namespace meshreel::gltf
