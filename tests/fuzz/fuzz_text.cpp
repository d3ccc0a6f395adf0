// libFuzzer harness: the small text formats. The first byte picks one: --intrinsics "fx,fy,cx,cy", --source
// specs, 4x4 transform files, landmark pair files.
#include "fuzz_support.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/registration_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0: (void)capture::parse_intrinsics(text); break;
    case 1: (void)capture::parse_source_spec(text); break;
    case 2: (void)read_transform(fuzz::write_file("in.txt", text)); break;
    default: (void)read_landmarks(fuzz::write_file("in.txt", text)); break;
  }
  return 0;
}
