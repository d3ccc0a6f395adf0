// libFuzzer harness: 16-bit depth PNG and TIFF (by the file's magic, as a user's files would be named),
// read and back-projected.
#include "fuzz_support.h"
#include "meshreel/depth_frame.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  const bool tiff = size >= 4 && ((data[0] == 'I' && data[1] == 'I') || (data[0] == 'M' && data[1] == 'M'));
  const std::string path = fuzz::write_file(tiff ? "in.tiff" : "in.png", {reinterpret_cast<const char*>(data), size});
  CameraIntrinsics k;
  k.fx = k.fy = 525;
  k.cx = 319.5;
  k.cy = 239.5;
  auto f = read_depth_image(path, k, 1000.0);
  if (f) (void)back_project(*f);
  return 0;
}
