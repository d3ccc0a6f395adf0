// libFuzzer harness: the OBJ reader with its MTL (an input is the .obj, then optionally kPartSeparator and
// the .mtl it may name as `mtllib in.mtl`), through read_mesh (unit guess, camera-frame marker).
#include "fuzz_support.h"
#include "meshreel/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const auto parts = fuzz::split_parts(data, size, 2);
  if (parts.size() > 1) fuzz::write_file("in.mtl", parts[1]);
  else fuzz::remove_file("in.mtl");
  const std::string path = fuzz::write_file("in.obj", parts[0]);
  auto m = read_mesh(path);
  if (m) (void)m->mesh.V.rows();
  return 0;
}
