// meshreel capture: a static scan (frames combined into one point cloud or mesh) or a dynamic recording
// (an .oni through OpenNI2's recorder, or a take folder of depth and colour images) from any depth source.
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "args.h"
#include "commands.h"
#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/capture/rgbd_folder.h"
#include "meshreel/io/mesh_io.h"
#include "progress_bar.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel capture --source SRC --mode static|dynamic --out OUT [options]

Sources (SRC):
  device[:URI]           a live OpenNI2 depth camera (the first one without URI)
  oni:FILE               an .oni recording, played through OpenNI2 frame by frame
  images:DIR             an RGB-D folder: a take folder, TUM, Redwood, the PCL grabber's, or 16-bit PNG/TIFF
                         depth images in natural order (--intrinsics where the folder does not state them)
  virtual:MESH_OR_ANIM   MeshReel's virtual OpenNI2 sensor: a mesh (OBJ/PLY/glTF) rendered with Kinect-like
                         noise, a sensor spec (*.vsensor: mesh + expressions, or an image folder), or an image folder

Options:
  --mode static|dynamic      static: combine frames into OUT (.ply or .obj); dynamic: record OUT (.oni),
                             or a take folder when OUT ends in / (depth/, color/ where the source has
                             colour, intrinsics.json; docs/formats.md)
  --frames N                 frames to combine or record (default 30; dynamic 0: until Ctrl-C)
  --intrinsics fx,fy,cx,cy   pixels; overrides what an OpenNI2 source derives from its field of view
  --color-offset-mm X,Y,Z    an OpenNI2 device without depth-to-colour registration: where its colour camera
                             sits in the depth camera's frame (mm; e.g. 25,0,0), so colour is reprojected
                             with the parallax (default: at the depth camera, and the source says so)
  --depth-scale U            depth units per metre of images (default 1000 = mm; TUM: 5000)
  --min-depth-mm A, --max-depth-mm B   keep readings in [A, B]
  --mesh none|grid|poisson   static output: points with normals, organized grid mesh (default), Poisson
  --poisson-depth D          octree depth of the Poisson mesh (default 8; 6 is quick, 9-10 for detail)
  --combine mean|median      per-pixel combination: mean of the samples near the median (default) or median
  --min-samples K            valid readings a pixel needs (default 3)
  --smooth                   edge-preserving bilateral smoothing of the combined depth
  --timeout-ms T             give up when no frame arrives for T ms (default 2000)
  --list-devices             print the OpenNI2 devices found and exit
)";

// --color-offset-mm X,Y,Z: the colour camera's centre in the depth camera's frame; the pose maps depth-frame
// points into the colour camera's frame (the cameras' axes taken as parallel, as on Kinect-class sensors).
std::optional<Eigen::Isometry3d> color_offset(const Args& args) {
  const auto v = args.get("color-offset-mm");
  if (!v) return std::nullopt;
  auto c = capture::parse_color_offset(*v);
  if (!c) throw UsageError("--color-offset-mm: " + c.error().message);
  return capture::color_pose_from_offset(*c);
}

std::atomic<bool> g_stop{false};
void on_sigint(int) { g_stop = true; }

// Dynamic capture into a take folder: every frame the source delivers (colour with it where it has colour),
// through TakeFolderWriter, which never writes over an existing take. A source that stops mid-take keeps
// the frames so far in a finished folder, and the error says so.
int record_take_folder(const capture::SourceSpec& spec, const std::string& out, const Args& args, int timeout_ms) {
  const int frames = args.get_int("frames", 30);
  if (frames < 0) throw UsageError("--frames must be 0 (until the source ends or Ctrl-C) or more");
  capture::OpenParams op;
  op.timeout_ms = timeout_ms;
  op.color_from_depth_mm = color_offset(args);
  auto src = capture::open_depth_source(spec, op);
  if (!src) throw UsageError(src.error().message);
  const capture::SourceInfo& info = (*src)->info();
  capture::TakeFolderInfo tf;
  tf.intrinsics = info.intrinsics;
  tf.depth_units_per_metre = info.depth_units_per_metre;
  tf.fps = info.fps > 0 ? info.fps : 30.0;
  const std::string dir = out.substr(0, out.size() - 1);
  auto writer = capture::TakeFolderWriter::create(dir, tf);
  if (!writer) throw UsageError(writer.error().message);
  g_stop = false;
  std::signal(SIGINT, on_sigint);
  if (frames == 0) std::fprintf(stderr, "recording until the source ends or Ctrl-C ...\n");
  const int64_t total = frames > 0 ? frames : info.frame_count.value_or(0);
  ProgressBar bar("capture");
  std::string interruption;
  bool with_color = false;
  while (!g_stop && (frames == 0 || writer->frames() < frames)) {
    auto f = (*src)->next_frame(timeout_ms);
    if (!f) {
      interruption = f.error().message;
      break;
    }
    if (!f->has_value()) break;  // a recording or folder that ended
    if (writer->frames() == 0) with_color = !(*f)->color.empty();
    if (Status st = writer->add(**f); !st) throw UsageError(st.error().message);
    bar.update(total > 0 ? double(writer->frames()) / double(total) : 0.5, "frame " + std::to_string(writer->frames()));
  }
  bar.finish();
  (*src)->close();
  if (writer->frames() == 0) throw UsageError(dir + ": the source delivered no frame" + (interruption.empty() ? "" : ": " + interruption));
  if (Status st = writer->finish(); !st) throw UsageError(st.error().message);
  std::printf("recorded take folder %s\n  source   %s\n  frames   %lld%s\n", dir.c_str(), info.description.c_str(),
              static_cast<long long>(writer->frames()), with_color ? ", with colour" : ", depth only");
  if (with_color && !info.color_registration.empty()) std::printf("  colour   %s\n", info.color_registration.c_str());
  if (!interruption.empty())
    throw UsageError(dir + ": the source stopped during the take (" + interruption + "); the " +
                     std::to_string(writer->frames()) + " frames it sent before are kept");
  return 0;
}

}  // namespace

int cmd_capture(const Argv& argv) {
  Args args(argv,
            {"source", "intrinsics", "color-offset-mm", "depth-scale", "mode", "frames", "min-depth-mm", "max-depth-mm", "mesh", "poisson-depth", "out",
             "combine", "min-samples", "timeout-ms"},
            {"help", "smooth", "list-devices"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.flag("list-devices")) {
    auto list = capture::list_openni_devices();
    if (!list) throw UsageError(list.error().message);
    if (list->empty()) std::printf("no OpenNI2 devices found\n");
    for (const auto& d : *list) std::printf("%s\t%s %s\n", d.uri.c_str(), d.vendor.c_str(), d.name.c_str());
    return 0;
  }
  if (!args.positional().empty()) throw UsageError("unexpected argument '" + args.positional()[0] + "' (see --help)");
  const auto src_text = args.get("source");
  if (!src_text) throw UsageError("needs --source (see --help)");
  auto spec = capture::parse_source_spec(*src_text);
  if (!spec) throw UsageError(spec.error().message);
  if (auto k = args.get("intrinsics")) {
    auto K = capture::parse_intrinsics(*k);
    if (!K) throw UsageError(K.error().message);
    spec->intrinsics = *K;
  }
  if (args.get("depth-scale")) {
    const double s = args.get_double("depth-scale", 1000);
    if (!(s > 0)) throw UsageError("--depth-scale must be positive");
    spec->depth_units_per_metre = s;
  }
  const std::string mode = args.get("mode").value_or("static");
  const auto out = args.get("out");
  if (!out) throw UsageError("needs --out (see --help)");
  {
    std::error_code ec;
    const std::filesystem::path parent = std::filesystem::path(*out).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    if (ec) throw UsageError("cannot create folder " + parent.string() + ": " + ec.message());
  }
  const int timeout_ms = args.get_int("timeout-ms", 2000);
  if (timeout_ms < 1) throw UsageError("--timeout-ms must be positive");

  if (mode == "dynamic" && !out->empty() && out->back() == '/') return record_take_folder(*spec, *out, args, timeout_ms);
  if (mode == "dynamic") {
    if (format_from_path(*out) != MeshFormat::Unknown || out->size() < 4 || out->substr(out->size() - 4) != ".oni")
      throw UsageError("dynamic mode records an .oni file or a take folder: --out must end in .oni or /");
    std::string uri;
    switch (spec->kind) {
      case capture::SourceKind::OniFile:
        throw UsageError("oni:" + spec->location + " is already a recording; convert it with meshreel frames");
      case capture::SourceKind::Device:
        uri = spec->location;
        break;
      case capture::SourceKind::Images:
        if (!spec->intrinsics) throw UsageError("images:" + spec->location + ": intrinsics missing: needs --intrinsics fx,fy,cx,cy");
        [[fallthrough]];  // an image folder is recorded through the virtual sensor
      case capture::SourceKind::Virtual: {
        auto p = capture::prepare_virtual_sensor(spec->location, spec->intrinsics, spec->depth_units_per_metre);
        if (!p) throw UsageError(p.error().message);
        uri = capture::kVirtualSensorUri;
        break;
      }
    }
    capture::RecordParams rp;
    rp.frames = args.get_int("frames", 30);
    if (rp.frames < 0) throw UsageError("--frames must be 0 (until Ctrl-C) or more");
    rp.frame_timeout_ms = timeout_ms;
    rp.stop = &g_stop;
    std::signal(SIGINT, on_sigint);
    if (rp.frames == 0) std::fprintf(stderr, "recording until Ctrl-C ...\n");
    auto r = capture::record_oni(uri, *out, rp);
    if (!r) throw UsageError(r.error().message);
    std::printf("recorded %s\n  source   %s\n  frames   %lld delivered by the sensor, %lld in the file (%lld not read live; "
                "the recorder still got them)\n"
                "  rate     %.1f fps over %.2f s\n  colour   %s\n",
                out->c_str(), r->description.c_str(), static_cast<long long>(r->frames_seen),
                static_cast<long long>(r->frames_in_file), static_cast<long long>(r->index_gaps), r->fps, r->seconds,
                r->color ? "recorded (JPEG), registered to depth" : "none (the device has no colour stream)");
    if (!r->interruption.empty()) throw UsageError(*out + ": " + r->interruption);
    return 0;
  }
  if (mode != "static") throw UsageError("--mode must be static or dynamic, got '" + mode + "'");

  const MeshFormat fmt = format_from_path(*out);
  if (fmt != MeshFormat::Obj && fmt != MeshFormat::Ply) throw UsageError("static mode writes a .ply or .obj: --out " + *out);
  capture::StaticScanParams sp;
  sp.frames = args.get_int("frames", 30);
  if (sp.frames < 1) throw UsageError("--frames must be at least 1");
  sp.min_depth_mm = args.get_double("min-depth-mm", 0.0);
  sp.max_depth_mm = args.get_double("max-depth-mm", 0.0);
  if (sp.max_depth_mm > 0 && sp.max_depth_mm <= sp.min_depth_mm) throw UsageError("--max-depth-mm must exceed --min-depth-mm");
  auto mesh = capture::parse_scan_mesh(args.get("mesh").value_or("grid"));
  if (!mesh) throw UsageError(mesh.error().message);
  sp.mesh = *mesh;
  const std::string combine = args.get("combine").value_or("mean");
  if (combine == "median") sp.fusion.method = DepthFusionMethod::Median;
  else if (combine != "mean") throw UsageError("--combine must be mean or median");
  sp.fusion.min_valid_samples = args.get_int("min-samples", 3);
  sp.poisson_depth = args.get_int("poisson-depth", 8);
  if (sp.poisson_depth < 2 || sp.poisson_depth > 12) throw UsageError("--poisson-depth must be 2..12");
  sp.smooth = args.flag("smooth");
  sp.frame_timeout_ms = timeout_ms;

  capture::OpenParams op;
  op.timeout_ms = timeout_ms;
  op.color_from_depth_mm = color_offset(args);
  auto source = capture::open_depth_source(*spec, op);
  if (!source) throw UsageError(source.error().message);
  const capture::SourceInfo info = (*source)->info();
  ProgressBar bar("capture");
  auto scan = capture::static_scan(**source, sp, bar.callback());
  (*source)->close();
  bar.finish();
  if (!scan) throw UsageError(scan.error().message);
  WriteMeshParams wm;
  wm.depth_camera_frame = true;  // as the sensor sees it; the workbench shows it upright
  if (Status st = write_mesh(*out, scan->mesh, wm); !st) throw UsageError(st.error().message);
  const CameraIntrinsics& K = info.intrinsics;
  std::printf("static scan %s\n  source     %s\n  intrinsics %dx%d fx=%.2f fy=%.2f cx=%.2f cy=%.2f, %.0f units/m\n"
              "  frames     %d combined (%s, >= %d samples), read in %.2f s, combined in %.3f s\n"
              "  result     %lld points, %lld triangles, %lld pixels filled (mm, camera frame)\n",
              out->c_str(), info.description.c_str(), K.width, K.height, K.fx, K.fy, K.cx, K.cy,
              info.depth_units_per_metre, scan->frames_read, combine == "median" ? "median" : "mean near median",
              sp.fusion.min_valid_samples, scan->seconds_read, scan->seconds_combine,
              static_cast<long long>(scan->points), static_cast<long long>(scan->mesh.F.rows()),
              static_cast<long long>(scan->fusion.pixels_filled));
  if (scan->frames_read < sp.frames)
    std::printf("  note       the source ended after %d of %d frames\n", scan->frames_read, sp.frames);
  return 0;
}

}  // namespace meshreel::cli
