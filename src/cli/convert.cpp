#include <cstdio>

#include "args.h"
#include "commands.h"
#include "meshreel/io/mesh_io.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel convert IN OUT [--units U] [--out-units U] [--ascii]

Converts a mesh or point file. IN: .obj, .ply, .gltf or .glb. OUT: .obj or .ply (binary unless --ascii).
  --units U       IN's unit (mm, cm, m) instead of the guess from its size
  --out-units U   OUT's unit; by default OUT is written in IN's unit, so a round trip never rescales
  --ascii         write an ascii PLY
)";

}  // namespace

int cmd_convert(const Argv& argv) {
  Args args(argv, {"units", "out-units"}, {"help", "ascii"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 2) throw UsageError("needs IN and OUT (see --help)");
  const std::string& in = args.positional()[0];
  const std::string& out = args.positional()[1];
  ReadMeshParams rp;
  rp.units = unit_option(args, "units");
  auto imported = read_mesh(in, rp);
  if (!imported) throw UsageError(imported.error().message);
  WriteMeshParams wp;
  wp.units = unit_option(args, "out-units").value_or(imported->file_unit);
  wp.ply_ascii = args.flag("ascii");
  if (Status st = write_mesh(out, imported->mesh, wp); !st) throw UsageError(st.error().message);
  std::printf("%s -> %s: %lld vertices, %lld triangles, written in %s%s\n", in.c_str(), out.c_str(),
              (long long)imported->mesh.num_vertices(), (long long)imported->mesh.num_faces(), unit_name(wp.units),
              imported->unit_was_guessed ? " (input unit guessed)" : "");
  return 0;
}

}  // namespace meshreel::cli
