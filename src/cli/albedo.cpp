// meshreel albedo: bakes a procedural skin albedo (skin_albedo.h) into a head mesh's UV space; how
// data/ict-face/ict_albedo.png was made (docs/data.md).
#include <cstdio>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/skin_albedo.h"
#include "registration_common.h"

namespace meshreel::cli {

namespace {
constexpr const char* kHelp = R"(usage: meshreel albedo MESH --out ALBEDO.png [options]

Bakes a procedural, physically scaled skin albedo into MESH's UV space (UV tile [0, 1]^2): a skin tone with
10-30 mm blotches, lips around the mouth opening, brows above and a lash line along the eye openings, and
freckles if asked. The mouth and eyes are the holes of the face part. Deterministic for a seed.
  --out PNG              the texture to write
  --mtl MTL              also write an MTL whose first material (MATERIAL) maps the texture
  --material NAME        the MTL's material name (default: the OBJ's first usemtl, e.g. M_Face)
  --face-vertices N      the face part is the first N vertices (ICT-FaceKit: 9409; default all)
  --units U              MESH's unit (mm, cm, m, in; default guessed)
  --resolution PX        texture size (default 1024)
  --seed S               noise seed (default 1)
  --freckles PER_CM2     freckle density (default 0: none)
)";
}  // namespace

int cmd_albedo(const Argv& argv) {
  Args args(argv, {"out", "mtl", "material", "face-vertices", "units", "resolution", "seed", "freckles"}, {"help"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("needs MESH (see --help)");
  const auto out = args.get("out");
  if (!out) throw UsageError("needs --out ALBEDO.png");
  ReadMeshParams rp;
  rp.units = unit_option(args, "units");
  auto in = read_mesh(args.positional()[0], rp);
  if (!in) throw UsageError(in.error().message);
  SkinAlbedoParams p;
  p.face_vertices = args.get_int("face-vertices", 0);
  p.resolution_px = args.get_int("resolution", p.resolution_px);
  p.seed = uint64_t(args.get_int("seed", 1));
  p.freckles_per_cm2 = args.get_double("freckles", 0.0);
  if (p.face_vertices < 0 || p.freckles_per_cm2 < 0) throw UsageError("--face-vertices and --freckles must be >= 0");
  auto r = bake_skin_albedo(in->mesh, p);
  if (!r) throw UsageError(args.positional()[0] + ": " + r.error().message);
  if (Status st = write_color_image(*out, r->image); !st) throw UsageError(st.error().message);
  if (auto mtl = args.get("mtl")) {
    const std::string name = args.get("material").value_or(in->mesh.material.name.empty() ? "skin" : in->mesh.material.name);
    const std::string tex = std::filesystem::path(*out).filename().string();
    Status st = write_file_atomically(*mtl, [&](std::ostream& os) -> Status {
      os << "# MeshReel: procedural skin albedo (meshreel albedo, seed " << p.seed << ")\nnewmtl " << name
         << "\nKa 0 0 0\nKd 1 1 1\nKs 0.04 0.04 0.04\nNs 24\nd 1\nillum 2\nmap_Kd " << tex << "\n";
      return Status::Ok();
    }, false);
    if (!st) throw UsageError(st.error().message);
  }
  std::printf("%s -> %s: %dx%d, %s\n", args.positional()[0].c_str(), out->c_str(), r->image.width, r->image.height,
              r->message.c_str());
  return 0;
}

}  // namespace meshreel::cli
