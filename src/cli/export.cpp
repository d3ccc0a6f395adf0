#include <cstdio>

#include "args.h"
#include "commands.h"
#include "meshreel/gltf_export.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/three_ba.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel export ANIM.3ba --out ANIM.glb [--no-texture]

Writes a glTF 2.0 binary: the base mesh (frame 0), its texture, and the animation as morph targets (one per
principal component and axis) with a weights animation and the mean trajectory as the node's translation.
Positions in metres. Plays in three.js, Blender and Babylon.js.
)";

}  // namespace

int cmd_export(const Argv& argv) {
  Args args(argv, {"out"}, {"help", "no-texture"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("needs one ANIM.3ba (see --help)");
  const auto out = args.get("out");
  if (!out) throw UsageError("needs --out ANIM.glb");
  auto c = read_3ba(args.positional()[0]);
  if (!c) throw UsageError(c.error().message);
  GltfExportParams p;
  p.embed_texture = !args.flag("no-texture");
  auto r = export_glb(*c, p);
  if (!r) throw UsageError(r.error().message);
  const std::string& bytes = r->bytes;
  if (Status st = write_file_atomically(*out, [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); return Status::Ok(); }); !st) {
    throw UsageError(st.error().message);
  }
  std::printf("%s -> %s: %lld vertices after the seam split, %d morph targets, %lld frames, %zu bytes\n",
              args.positional()[0].c_str(), out->c_str(), (long long)r->vertices, r->morph_targets,
              (long long)c->pca.num_frames(), bytes.size());
  return 0;
}

}  // namespace meshreel::cli
