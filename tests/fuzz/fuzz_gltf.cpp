// libFuzzer harness: glTF and GLB (tinygltf, then MeshReel's own accessor, quantization, meshopt and Draco
// decoding) as a mesh and as an animation (morph targets, skins, node animation).
#include "fuzz_support.h"
#include "meshreel/animation_io.h"
#include "meshreel/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const bool glb = size >= 4 && data[0] == 'g' && data[1] == 'l' && data[2] == 'T' && data[3] == 'F';
  const std::string path = fuzz::write_file(glb ? "in.glb" : "in.gltf", {reinterpret_cast<const char*>(data), size});
  (void)read_mesh(path);
  (void)load_animation(path);
  return 0;
}
