#include <cstdio>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "export_web.h"
#include "meshreel/codec_v1.h"
#include "meshreel/gltf_export.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/project.h"
#include "meshreel/io/three_ba.h"
#include "meshreel/legacy_3ba.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp =
    R"(usage: meshreel export ANIM.3ba --out OUT [--format glb|html|web] [--texture IMG] [--no-texture]
       meshreel export P.mrproj:ASSET --out OUT ...

  ANIM.3ba        a .3ba file, or a compressed animation of a workbench project: the project folder, a colon
                  and the asset's name as `meshreel info P.mrproj` lists it (it must be a v1 compression)

  --format glb    (default, or when OUT ends in .glb) a glTF 2.0 binary: the base mesh (frame 0), its texture,
                  and the animation as morph targets (one per principal component and axis) with a weights
                  animation and the mean trajectory as the node's translation. Positions in metres. Plays in
                  three.js, Blender and Babylon.js.
  --format html   (default when OUT ends in .html) MeshReel's web player as one self-contained page: player,
                  decoders, the .3ba and its texture inlined. Opens from disk by double-click, no server,
                  no network. The file is played as it is (100-200x smaller than the glTF's morph targets).
  --format web    the web player as a folder OUT/ (index.html, player.js, decode-worker.js, vendor/) with the
                  .3ba beside it, for a web server; OUT/index.html plays it. docs/web.md.
  --texture IMG   html, web: a PNG or JPEG to show on the take (legacy files carry none; replaces a v1
                  file's embedded texture)
  --no-texture    glb: leave the texture out
)";

std::string format_for(const Args& args, const std::string& out) {
  if (auto f = args.get("format")) {
    if (*f != "glb" && *f != "html" && *f != "web")
      throw UsageError("--format must be glb, html or web, got '" + *f + "'");
    return *f;
  }
  const std::string ext = std::filesystem::path(out).extension().string();
  return ext == ".html" || ext == ".htm" ? "html" : "glb";
}

bool is_png_or_jpeg(const std::string& b) {
  return (b.size() > 8 && b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) ||
         (b.size() > 3 && b.compare(0, 3, "\xff\xd8\xff") == 0);
}

// The .3ba bytes of `in`: a file, or PROJECT.mrproj:ASSET (the asset's v1 bytes as the workbench saved them).
Expected<std::string> read_3ba_input(const std::string& in) {
  const size_t colon = in.find(std::string(kProjectExtension) + ":");
  if (colon == std::string::npos) return read_file_bytes(in);
  const std::string dir = in.substr(0, colon + std::string(kProjectExtension).size());
  const std::string name = in.substr(colon + std::string(kProjectExtension).size() + 1);
  auto project = read_project(dir);
  if (!project) return project.error();
  std::string names;
  for (const ProjectAsset& a : project->assets) {
    if (a.name != name) {
      names += (names.empty() ? "" : ", ") + a.name;
      continue;
    }
    if (a.kind != ProjectAssetKind::Animation || !a.compressed_v1) {
      return Error{dir + ": asset '" + name + "' is a " + project_asset_kind_name(a.kind) +
                   (a.kind == ProjectAssetKind::Animation ? " without a v1 compression (compress it in the workbench first)" : ", not a compressed animation")};
    }
    return *a.compressed_v1;
  }
  return Error{dir + ": no asset named '" + name + "' (it has: " + (names.empty() ? "none" : names) + ")"};
}

int export_web(const Args& args, const std::string& in, const std::string& out, const std::string& format) {
  if (args.flag("no-texture"))
    throw UsageError("--no-texture is for --format glb; the web player has a texture toggle");
  auto bytes = read_3ba_input(in);
  if (!bytes) throw UsageError(bytes.error().message);
  // Decoded here only to refuse a file the player would refuse, with the same message, before writing.
  auto c = is_v1(*bytes) ? decode_v1(*bytes, in) : parse_legacy_3ba(*bytes, in);
  if (!c) throw UsageError(c.error().message);
  WebTake take;
  take.name = std::filesystem::path(in.substr(in.find_last_of(":/") + 1)).filename().string();
  take.bytes = std::move(*bytes);
  if (auto tex = args.get("texture")) {
    auto t = read_file_bytes(*tex, size_t(256) << 20);
    if (!t) throw UsageError(t.error().message);
    if (!is_png_or_jpeg(*t)) throw UsageError(*tex + ": not a PNG or JPEG image");
    take.texture_name = std::filesystem::path(*tex).filename().string();
    take.texture_bytes = std::move(*t);
  }
  std::string where = out;
  std::string what = "a player folder";
  if (format == "html") {
    const std::string page = player_page(take);
    if (Status st = write_file_atomically(out,
                                          [&](std::ostream& o) {
                                            o.write(page.data(), std::streamsize(page.size()));
                                            return Status::Ok();
                                          });
        !st) {
      throw UsageError(st.error().message);
    }
    what = "one self-contained page of " + std::to_string(page.size()) + " bytes";
  } else {
    if (Status st = write_player_folder(out, take); !st) throw UsageError(st.error().message);
    where = (std::filesystem::path(out) / "index.html").string();
  }
  const bool textured = !take.texture_bytes.empty() || !c->topology.material.texture_data.empty();
  std::printf("%s -> %s: %s playing the %s .3ba (%zu bytes, %lld frames of %lld vertices, %s)\n", in.c_str(),
              where.c_str(), what.c_str(), is_v1(take.bytes) ? "v1" : "legacy", take.bytes.size(),
              (long long)c->pca.num_frames(), (long long)c->pca.num_vertices(),
              textured ? "textured" : "untextured");
  return 0;
}

}  // namespace

int cmd_export(const Argv& argv) {
  Args args(argv, {"out", "format", "texture"}, {"help", "no-texture"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 1) throw UsageError("needs one ANIM.3ba (see --help)");
  const auto out = args.get("out");
  if (!out) throw UsageError("needs --out OUT (ANIM.glb, take.html or a folder with --format web)");
  const std::string& in = args.positional()[0];
  const std::string format = format_for(args, *out);
  if (format != "glb") return export_web(args, in, *out, format);
  if (args.get("texture")) throw UsageError("--texture is for --format html and web");
  auto file = read_3ba_input(in);
  if (!file) throw UsageError(file.error().message);
  auto c = is_v1(*file) ? decode_v1(*file, in) : parse_legacy_3ba(*file, in);
  if (!c) throw UsageError(c.error().message);
  GltfExportParams p;
  p.embed_texture = !args.flag("no-texture");
  auto r = export_glb(*c, p);
  if (!r) throw UsageError(r.error().message);
  const std::string& bytes = r->bytes;
  if (Status st = write_file_atomically(*out,
                                        [&](std::ostream& o) {
                                          o.write(bytes.data(), std::streamsize(bytes.size()));
                                          return Status::Ok();
                                        });
      !st) {
    throw UsageError(st.error().message);
  }
  std::printf("%s -> %s: %lld vertices after the seam split, %d morph targets, %lld frames, %zu bytes\n",
              in.c_str(), out->c_str(), (long long)r->vertices, r->morph_targets,
              (long long)c->pca.num_frames(), bytes.size());
  return 0;
}

}  // namespace meshreel::cli
