// libFuzzer harness: point files. The first byte picks the extension (so the reader): ASCII .xyz, .csv,
// .pts, .xyzc, or binary .bin / .xyzcb; the rest is the file.
#include "fuzz_support.h"
#include "meshreel/io/point_file.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  if (size == 0) return 0;
  static const char* const kNames[] = {"in.xyz", "in.csv", "in.pts", "in.xyzc", "in.bin", "in.xyzcb"};
  const std::string path = fuzz::write_file(kNames[data[0] % 6], {reinterpret_cast<const char*>(data) + 1, size - 1});
  (void)read_point_file(path);
  return 0;
}
