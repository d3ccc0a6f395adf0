#include <cstdio>
#include <filesystem>

#include "args.h"
#include "meshreel/register_pipeline.h"
#include "commands.h"
#include "meshreel/animation_io.h"
#include "meshreel/io/obj.h"
#include "meshreel/io/three_ba.h"
#include "progress_bar.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel decompress ANIM.3ba --out-dir DIR [--format obj|pc2] [--units U] [--repose]

Decodes a .3ba (legacy or v1) and writes its frames back.
  --out-dir DIR   created when missing
  --format obj    DIR/frame_00000.obj ... with triangles and UVs (default)
  --format pc2    DIR/animation.pc2 and DIR/topology.obj (frame 0)
  --units U       the unit to write (mm, cm, m; default mm)
  --repose        a stabilised take (v1 with a head track): the frames moved back by the head's pose of each
                  frame, where the camera saw them (default: the stabilised frames, in the model's frame)
)";

}  // namespace

int cmd_decompress(const Argv& argv) {
  Args args(argv, {"out-dir", "format", "units"}, {"help", "repose"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("needs one ANIM.3ba (see --help)");
  const auto dir = args.get("out-dir");
  if (!dir) throw UsageError("needs --out-dir DIR");
  const std::string format = args.get("format").value_or("obj");
  if (format != "obj" && format != "pc2") throw UsageError("--format must be obj or pc2, got '" + format + "'");
  const Unit units = unit_option(args, "units").value_or(Unit::Millimetre);
  auto c = read_3ba(args.positional()[0]);
  if (!c) throw UsageError(c.error().message);
  Animation a = decode_animation(*c);
  if (args.flag("repose")) {
    if (a.head_poses.size() != a.frames.size())
      throw UsageError(args.positional()[0] + ": --repose needs a head track, and this file has none");
    for (size_t f = 0; f < a.frames.size(); ++f) a.frames[f] = transform_points(a.frames[f], a.head_poses[f]);
    if (!a.frames.empty()) a.topology.V = a.frames[0];
  }
  ProgressBar bar("decompress");
  if (format == "obj") {
    if (Status st = write_obj_frames(*dir, a, units, bar.callback()); !st) throw UsageError(st.error().message);
  } else {
    std::error_code ec;
    std::filesystem::create_directories(*dir, ec);
    if (ec) throw UsageError(*dir + ": cannot create the folder (" + ec.message() + ")");
    if (Status st = write_pc2(*dir + "/animation.pc2", a, units); !st) throw UsageError(st.error().message);
    Mesh topo = a.topology;
    scale_mesh(topo, 1.0 / mm_per_unit(units));
    if (Status st = write_obj(*dir + "/topology.obj", topo); !st) throw UsageError(st.error().message);
  }
  bar.finish();
  std::printf("%s -> %s: %lld frames of %lld vertices (%s, %s)\n", args.positional()[0].c_str(), dir->c_str(),
              (long long)a.num_frames(), (long long)a.num_vertices(), format.c_str(), unit_name(units));
  return 0;
}

}  // namespace meshreel::cli
