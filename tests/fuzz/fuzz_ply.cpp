// libFuzzer harness: the PLY reader (ASCII and both binary byte orders) as meshes and as point files.
#include "fuzz_support.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/point_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const std::string path = fuzz::write_file("in.ply", {reinterpret_cast<const char*>(data), size});
  auto m = read_mesh(path);
  if (m) (void)read_point_file(path);
  return 0;
}
