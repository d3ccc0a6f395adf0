// The headless pipeline demo: what `scripts/run` shows on a machine without a display. Each issue extends
// it by its stage; today it loads the bundled sample, reports it, writes a converted copy and checks it.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/mesh_report.h"
#include "progress_bar.h"

namespace meshreel::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHelp = R"(usage: meshreel demo [--out DIR] [--data DIR]

Runs the MeshReel pipeline headless on the bundled sample (data/) and prints a summary of each stage.
  --out DIR    where results go (default: meshreel-demo in the current folder)
  --data DIR   the sample folder (default: the repository's data/, or $MESHREEL_DATA_DIR)
)";

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

std::string sample_data_dir() {
  if (const char* env = std::getenv("MESHREEL_DATA_DIR")) return env;
  return std::string(MESHREEL_SOURCE_DIR) + "/data";
}

int cmd_demo(const Argv& argv) {
  Args args(argv, {"out", "data"}, {"help"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const std::string data = args.get("data").value_or(sample_data_dir());
  const fs::path out = args.get("out").value_or("meshreel-demo");
  const std::string sample = data + "/ict-face/ict_neutral.obj";
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw UsageError("cannot create output folder " + out.string() + ": " + ec.message());

  std::printf("MeshReel demo (headless)\n  sample  %s\n  output  %s\n\n", sample.c_str(), out.string().c_str());
  ProgressBar bar("demo");
  const auto t0 = std::chrono::steady_clock::now();

  bar.update(0.0, "import base model");
  auto imported = read_mesh(sample);
  if (!imported) throw UsageError(imported.error().message);
  const double t_import = seconds_since(t0);
  bar.update(0.5, "write converted copy");
  const fs::path copy = out / "ict_neutral.ply";
  WriteMeshParams wp;
  wp.units = imported->file_unit;
  if (Status st = write_mesh(copy.string(), imported->mesh, wp); !st) throw UsageError(st.error().message);
  bar.update(0.8, "verify copy");
  ReadMeshParams rp;
  rp.units = imported->file_unit;
  auto back = read_mesh(copy.string(), rp);
  if (!back) throw UsageError(back.error().message);
  const bool same = back->mesh.V.rows() == imported->mesh.V.rows() && back->mesh.F == imported->mesh.F &&
                    (back->mesh.V - imported->mesh.V).cwiseAbs().maxCoeff() < 1e-3f;
  bar.update(1.0, "done");
  bar.finish();

  std::printf("1. import base model (%.2f s)\n%s", t_import, describe_import(*imported, 5).c_str());
  std::printf("2. capture, register, compress: arrive with their issues (see docs/)\n");
  std::printf("3. converted copy  %s (PLY, %s): %s\n", copy.string().c_str(), unit_name(wp.units),
              same ? "read back identical" : "MISMATCH on read-back");
  std::printf("\ndemo finished in %.2f s\n", seconds_since(t0));
  return same ? 0 : 1;
}

}  // namespace meshreel::cli
