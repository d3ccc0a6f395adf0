// The headless pipeline demo: what `scripts/run` shows on a machine without a display. Each issue extends
// it by its stage; today it loads the bundled sample, reports it, writes a converted copy and checks it, and
// captures: it plays the bundled recording (made by the virtual sensor from the ICT face) through OpenNI2,
// combines its still frames into one grid mesh and writes it as PLY.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "args.h"
#include "commands.h"
#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/mesh_report.h"
#include "meshreel/registration_target.h"
#include "meshreel/rigid_icp.h"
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
  // Capture: the bundled .oni through OpenNI2 (the same path as a camera's recording).
  const std::string recording = data + "/ict-face/ict_face_expressions.oni";
  const fs::path scan_path = out / "ict_face_scan.ply";
  bool capture_ok = false;
  std::printf("2. capture from %s\n", recording.c_str());
  {
    const auto tc = std::chrono::steady_clock::now();
    auto src = capture::open_oni_file(recording);
    if (!src) {
      std::printf("   FAILED: %s\n", src.error().message.c_str());
    } else {
      const capture::SourceInfo info = (*src)->info();
      capture::StaticScanParams sp;
      sp.frames = 10;           // the recording holds the neutral face still for its first 10 frames
      sp.max_depth_mm = 800;    // the face, not the wall 250 mm behind it
      sp.mesh = capture::ScanMesh::Grid;
      auto scan = capture::static_scan(**src, sp);
      (*src)->close();
      if (!scan) {
        std::printf("   FAILED: %s\n", scan.error().message.c_str());
      } else if (Status st = write_mesh(scan_path.string(), scan->mesh); !st) {
        std::printf("   FAILED: %s\n", st.error().message.c_str());
      } else {
        const AlignedBox3 box = bounding_box(scan->mesh.V);
        double spread = 0;
        int64_t n = 0;
        for (size_t i = 0; i < scan->fusion.stddev_mm.size(); ++i)
          if (scan->fusion.frame.depth[i] > 0) {
            spread += scan->fusion.stddev_mm[i];
            ++n;
          }
        std::printf("   source       %s, %.0f fps, fx=%.1f (from the stream's field of view)\n",
                    info.description.c_str(), info.fps, info.intrinsics.fx);
        std::printf("   static scan  %d frames combined per pixel (mean near median) in %.3f s; per-frame noise "
                    "%.2f mm -> %.2f mm expected combined (sigma / sqrt N)\n",
                    scan->frames_read, scan->seconds_combine, n ? spread / n : 0.0,
                    n ? spread / n / std::sqrt(static_cast<double>(scan->frames_read)) : 0.0);
        std::printf("   result       %s: %lld points, %lld triangles (grid, cut at depth jumps), %.0f x %.0f x %.0f mm, "
                    "%.2f s\n",
                    scan_path.string().c_str(), static_cast<long long>(scan->points),
                    static_cast<long long>(scan->mesh.F.rows()), box.size().x(), box.size().y(), box.size().z(),
                    seconds_since(tc));
        capture_ok = scan->points > 1000 && scan->mesh.F.rows() > 1000;
        // Register the base model onto the scan as `meshreel register --method rigid` does: the model faces
        // another way than the camera-frame scan, so the automatic start orientation search comes first.
        const auto tr = std::chrono::steady_clock::now();
        auto target = make_target(scan->mesh);
        if (!target) {
          std::printf("   register     FAILED: %s\n", target.error().message.c_str());
        } else {
          const PointCloud source = registration_source(imported->mesh);
          const AutoOrientResult start = find_initial_orientation(*target, source);
          const RigidIcpResult fit = align_rigid(*target, source, start.T_target_source);
          std::printf("   register     base model onto the scan, rigid ICP from the best of %zu start orientations: "
                      "%d iterations, RMS %.2f mm over %.0f%% of the model, %s, %.2f s\n",
                      start.scores.size(), fit.iterations, fit.rms_mm, 100.0 * fit.inlier_fraction,
                      fit.converged ? "converged" : "not converged", seconds_since(tr));
        }
      }
    }
  }
  std::printf("   non-rigid tracking and compression: `meshreel track`, `meshreel compress` (docs/cli.md)\n");
  std::printf("3. converted copy  %s (PLY, %s): %s\n", copy.string().c_str(), unit_name(wp.units),
              same ? "read back identical" : "MISMATCH on read-back");
  std::printf("\ndemo finished in %.2f s\n", seconds_since(t0));
  return same && capture_ok ? 0 : 1;
}

}  // namespace meshreel::cli
