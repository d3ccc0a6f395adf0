// libFuzzer harness: PC2 point caches.
#include "fuzz_support.h"
#include "meshreel/animation_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const std::string path = fuzz::write_file("in.pc2", {reinterpret_cast<const char*>(data), size});
  double rate = 0;
  (void)read_pc2_frames(path, &rate);
  return 0;
}
