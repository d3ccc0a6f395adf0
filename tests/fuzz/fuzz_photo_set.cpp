// libFuzzer harness: photogrammetry camera poses. The first byte picks COLMAP's text model (then
// cameras.txt, images.txt and points3D.txt cut at kPartSeparator) or Meshroom's cameras.sfm (JSON); whatever
// is read is then checked against the thesis' rules.
#include "fuzz_support.h"
#include "meshreel/photo_set.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  if (size == 0) return 0;
  Expected<PhotoSet> set = Error{""};
  if (data[0] % 2 == 0) {
    const auto parts = fuzz::split_parts(data + 1, size - 1, 3);
    static const char* const kNames[] = {"cameras.txt", "images.txt", "points3D.txt"};
    for (size_t i = 0; i < 3; ++i) {
      if (i < parts.size()) fuzz::write_file(kNames[i], parts[i]);
      else fuzz::remove_file(kNames[i]);
    }
    set = read_colmap_text_model(fuzz::scratch_dir().string());
  } else {
    set = read_meshroom_sfm(fuzz::write_file("in.sfm", {reinterpret_cast<const char*>(data) + 1, size - 1}));
  }
  if (set) (void)check_photo_set(*set);
  return 0;
}
