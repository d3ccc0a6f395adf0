#include <cstdio>

#include "args.h"
#include "commands.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/mesh_report.h"
#include "meshreel/io/project.h"
#include "meshreel/io/three_ba.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel info FILE... [--units mm|cm|m] [--json]

A workbench project (NAME.mrproj) lists its assets: kind, counts, frames, how its data is stored (blob
bytes, a take kept by reference to its recording) and which blobs are missing; nothing else is read.

Prints for each file its kind (for .3ba animations: the header: layout, frames, vertices, components,
quantisation, sections), vertex, face and UV counts, whether it has normals and colours, its bounding
box and size in the file's unit (guessed from the size unless --units says it) and in millimetres.
  --units U   the files' unit instead of the guess
  --json      one JSON object per line instead of text
Exit code 1 if any file cannot be read (the others are still reported).
)";

}  // namespace

int cmd_info(const Argv& argv) {
  Args args(argv, {"units"}, {"help", "json"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().empty()) throw UsageError("needs at least one FILE (see --help)");
  ReadMeshParams params;
  if (auto u = args.get("units")) {
    params.units = parse_unit(*u);
    if (!params.units) throw UsageError("--units must be mm, cm or m, got '" + *u + "'");
  }
  int rc = 0;
  for (const std::string& path : args.positional()) {
    const std::string trimmed = path.back() == '/' ? path.substr(0, path.size() - 1) : path;
    if (trimmed.size() > 7 && trimmed.compare(trimmed.size() - 7, 7, kProjectExtension) == 0) {
      auto info = inspect_project(trimmed);
      if (!info) {
        std::fprintf(stderr, "meshreel info: %s\n", info.error().message.c_str());
        rc = 1;
        continue;
      }
      std::printf("%s\n%s", trimmed.c_str(), describe_project(*info).c_str());
      continue;
    }
    if (path.size() > 4 && path.compare(path.size() - 4, 4, ".3ba") == 0) {
      auto info = inspect_3ba(path);
      if (!info) {
        std::fprintf(stderr, "meshreel info: %s\n", info.error().message.c_str());
        rc = 1;
        continue;
      }
      std::printf("%s\n%s", path.c_str(), describe_3ba(*info).c_str());
      continue;
    }
    auto imported = read_mesh(path, params);
    if (!imported) {
      std::fprintf(stderr, "meshreel info: %s\n", imported.error().message.c_str());
      rc = 1;
      continue;
    }
    if (args.flag("json")) {
      std::printf("%s\n", describe_import_json(path, *imported).c_str());
    } else {
      std::printf("%s\n%s", path.c_str(), describe_import(*imported).c_str());
    }
  }
  return rc;
}

}  // namespace meshreel::cli
