// libFuzzer harness: the recorded performance's ARKit blendshape CSV (Live Link Face layout).
#include "fuzz_support.h"
#include "meshreel/arkit_performance.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const std::string path = fuzz::write_file("in.csv", {reinterpret_cast<const char*>(data), size});
  (void)read_arkit_csv(path, 60.0, 100000);
  return 0;
}
