// libFuzzer harness: both .3ba layouts (the thesis' legacy layout and v1), read and then decoded: whatever
// the reader accepts must decode without reading out of bounds.
#include "fuzz_support.h"
#include "meshreel/compressed_animation.h"
#include "meshreel/io/three_ba.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const std::string path = fuzz::write_file("in.3ba", {reinterpret_cast<const char*>(data), size});
  (void)inspect_3ba(path);
  auto a = read_3ba(path);
  if (a) (void)decode_animation(*a);
  return 0;
}
