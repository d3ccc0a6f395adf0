// libFuzzer harness: RGB-D folders (rgbd_folder.h). The first byte picks the layout; the rest is cut at
// kPartSeparator into that layout's files, written into a fresh folder: a take folder (intrinsics.json,
// depth/000000.png, color/000000.png), TUM (depth.txt, rgb.txt, depth/1.png, rgb/1.png), Redwood
// (camera.json, 00000.png, color/00000.jpg) or the PCL grabber (NAME.xml, NAME_depth.tiff, NAME_rgb.tiff).
// The folder is scanned, then its first frame read with its colour.
#include <filesystem>

#include "fuzz_support.h"
#include "meshreel/capture/rgbd_folder.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace meshreel;
  namespace fs = std::filesystem;
  if (size == 0) return 0;
  static const char* const kFiles[4][4] = {
      {"intrinsics.json", "depth/000000.png", "color/000000.png", nullptr},
      {"depth.txt", "rgb.txt", "depth/1.png", "rgb/1.png"},
      {"camera.json", "00000.png", "color/00000.jpg", nullptr},
      {"frame_20121214T142255.814212.xml", "frame_20121214T142255.814212_depth.tiff",
       "frame_20121214T142255.814212_rgb.tiff", nullptr},
  };
  const int layout = data[0] % 4;
  const fs::path dir = fuzz::scratch_dir() / "rgbd";
  std::error_code ec;
  fs::remove_all(dir, ec);
  const auto parts = fuzz::split_parts(data + 1, size - 1, 4);
  for (size_t i = 0; i < 4 && kFiles[layout][i]; ++i) {
    if (i >= parts.size()) break;
    const std::string name = std::string("rgbd/") + kFiles[layout][i];
    fs::create_directories((fuzz::scratch_dir() / name).parent_path(), ec);
    fuzz::write_file(name, parts[i]);
  }
  auto folder = capture::scan_rgbd_folder(dir.string());
  if (!folder) return 0;
  const CameraIntrinsics k = folder->intrinsics.value_or(CameraIntrinsics{});
  (void)capture::read_rgbd_frame(*folder, 0, k, folder->depth_units_per_metre.value_or(1000.0));
  return 0;
}
