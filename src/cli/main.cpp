// meshreel: the batch command line over meshreel_core. Exit codes: 0 success, 1 user error (bad arguments,
// unreadable or invalid files), with one line on stderr and no stack trace.
#include <cstdio>
#include <exception>
#include <map>
#include <string>

#include "args.h"
#include "commands.h"
#include "meshreel/capture/depth_source.h"

namespace {

constexpr const char* kUsage = R"(meshreel: depth scans and a base model to a compact facial animation

usage: meshreel <command> [options]    (meshreel <command> --help for each)

commands:
  info FILE...            what a mesh or point file holds: counts, UVs, normals, bounding box, unit
  convert IN OUT          convert between OBJ and PLY (reads glTF too), keeping or changing the unit
  capture --source SRC    static scan (combined frames to PLY/OBJ) or dynamic recording (.oni) from a depth
                          camera, an .oni recording, a depth image folder or the virtual sensor
  frames REC.oni|DIR      one point cloud or grid mesh per frame (OBJ or PLY)
  demo [--out DIR]        run the pipeline headless on the bundled sample and print a summary
  compress --in X --out A.3ba   PCA-compress an animation (OBJ frames, PC2, glTF) into .3ba (v1 or legacy)
  decompress A.3ba --out-dir D  write a .3ba's frames back as OBJ or PC2
  export A.3ba --out A.glb      glTF 2.0 binary with morph targets and a weights animation; or, with
                                --out take.html / --format web, the web player with the file (docs/web.md)
  register --source S --target T [--method rigid|affine|rbf|graph]   register a model onto a scan
  smooth IN OUT           Laplacian / Taubin smoothing, keeping the mesh layout
  albedo MESH             bake a procedural skin albedo into a head mesh's UVs
  repair IN OUT           fill holes, rebuild from points by screened Poisson, smooth (mesh or point files)
  photos MODEL            check a photogrammetry shoot's photos (COLMAP text model or Meshroom cameras.sfm)
                          against the thesis' rules: count, rings, gaps, focal length, coverage
  prepare IN OUT          a photogrammetry scan to a base model: scale, orient, crop, clean, decimate, keeping
                          its texture
  merge SCAN1 SCAN2... --out M.ply   align static scans from several views (rigid ICP) and merge them
  track --source S --targets DIR --out-dir D [--method graph|rigid] [--resume]   register to a sequence
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace meshreel::cli;
  if (argc < 2) {
    std::fputs(kUsage, stderr);
    return 1;
  }
  const std::string cmd = argv[1];
  if (cmd == "--help" || cmd == "-h" || cmd == "help") {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (cmd == "--version") {
    std::puts("meshreel 0.1.0");
    return 0;
  }
  const std::map<std::string, int (*)(const Argv&)> commands = {
      {"info", cmd_info},         {"convert", cmd_convert},       {"demo", cmd_demo},
      {"compress", cmd_compress}, {"decompress", cmd_decompress}, {"export", cmd_export},
      {"register", cmd_register}, {"smooth", cmd_smooth}, {"albedo", cmd_albedo},         {"capture", cmd_capture},
      {"frames", cmd_frames},     {"repair", cmd_repair},         {"track", cmd_track},
      {"merge", cmd_merge},       {"prepare", cmd_prepare},       {"photos", cmd_photos}};
  // Commands that use OpenNI2 restart once with its private driver folder (for the virtual sensor); a failure
  // there leaves the system drivers, which is enough for cameras and recordings.
  if (cmd == "capture" || cmd == "frames" || cmd == "demo") {
    if (meshreel::Status st = meshreel::capture::reexec_with_private_openni(argc, argv); !st)
      std::fprintf(stderr, "meshreel: note: %s\n", st.error().message.c_str());
  }
  auto it = commands.find(cmd);
  if (it == commands.end()) {
    std::fprintf(stderr, "meshreel: unknown command '%s' (see meshreel --help)\n", cmd.c_str());
    return 1;
  }
  try {
    return it->second(Argv(argv + 2, argv + argc));
  } catch (const UsageError& e) {
    std::fprintf(stderr, "meshreel %s: %s\n", cmd.c_str(), e.what());
    return 1;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "meshreel %s: out of memory\n", cmd.c_str());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "meshreel %s: %s\n", cmd.c_str(), e.what());
    return 1;
  }
}
