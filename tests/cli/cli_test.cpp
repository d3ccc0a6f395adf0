// Runs the real `meshreel` executable: exit codes, messages and outputs as a user sees them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cmath>
#include <iterator>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_support.h"
#include "meshreel/io/mesh_io.h"

namespace fs = std::filesystem;

namespace {

using RunResult = meshreel::cli_test::CliRun;
RunResult run(const std::string& args) { return meshreel::cli_test::run_cli(args); }
fs::path temp_dir(const std::string& name) { return meshreel::cli_test::fresh_temp_dir("meshreel_cli_", name); }

const std::string kSample = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_neutral.obj";

int count_lines(const std::string& s) { return int(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Cli, HelpAndUnknownCommand) {
  EXPECT_EQ(run("--help").exit_code, 0);
  for (const char* cmd : {"info", "convert", "demo"}) {
    const RunResult r = run(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd;
    EXPECT_NE(r.out.find("usage: meshreel " + std::string(cmd)), std::string::npos) << r.out;
  }
  const RunResult bad = run("frobnicate");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("unknown command"), std::string::npos);
  EXPECT_EQ(count_lines(bad.out), 1) << bad.out;
}

TEST(Cli, UserErrorsAreOneLineAndExitOne) {
  const fs::path d = temp_dir("errors");
  const RunResult missing = run("info " + (d / "nope.obj").string());
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.out.find("nope.obj"), std::string::npos);
  EXPECT_EQ(count_lines(missing.out), 1) << missing.out;

  const RunResult bad_unit = run("info " + kSample + " --units furlong");
  EXPECT_EQ(bad_unit.exit_code, 1);
  EXPECT_NE(bad_unit.out.find("--units"), std::string::npos);

  const RunResult bad_opt = run("convert a.obj b.ply --frobnicate");
  EXPECT_EQ(bad_opt.exit_code, 1);
  EXPECT_NE(bad_opt.out.find("--frobnicate"), std::string::npos);

  std::ofstream(d / "broken.obj") << "v 1 2 3\nv 1 2\n";
  const RunResult broken = run("convert " + (d / "broken.obj").string() + " " + (d / "out.ply").string());
  EXPECT_EQ(broken.exit_code, 1);
  EXPECT_NE(broken.out.find("broken.obj:2"), std::string::npos) << broken.out;
  EXPECT_FALSE(fs::exists(d / "out.ply"));
}

TEST(Cli, InfoReportsTheSample) {
  const RunResult r = run("info " + kSample);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("vertices    26719"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("26384 polygons"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("UVs         28911"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("unit        cm (guessed"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mm)"), std::string::npos) << r.out;

  const RunResult j = run("info --json --units mm " + kSample);
  ASSERT_EQ(j.exit_code, 0) << j.out;
  EXPECT_NE(j.out.find("\"unit\":\"mm\""), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"unit_guessed\":false"), std::string::npos) << j.out;
}

TEST(Cli, InfoGoesOnAfterABadFile) {
  const fs::path d = temp_dir("partial");
  std::ofstream(d / "empty.ply") << "";
  const RunResult r = run("info " + (d / "empty.ply").string() + " " + kSample);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("empty.ply"), std::string::npos);
  EXPECT_NE(r.out.find("vertices    26719"), std::string::npos) << r.out;
}

TEST(Cli, ConvertKeepsTheInputUnitUnlessAsked) {
  const fs::path d = temp_dir("convert");
  const fs::path ply = d / "face.ply", obj = d / "face.obj", mm = d / "face_mm.ply";
  ASSERT_EQ(run("convert " + kSample + " " + ply.string()).exit_code, 0);
  ASSERT_EQ(run("convert " + ply.string() + " " + obj.string()).exit_code, 0);
  ASSERT_EQ(run("convert " + kSample + " " + mm.string() + " --out-units mm").exit_code, 0);

  meshreel::ReadMeshParams as_cm;
  as_cm.units = meshreel::Unit::Centimetre;
  auto original = meshreel::read_mesh(kSample, as_cm);
  auto via_ply = meshreel::read_mesh(ply.string(), as_cm);
  auto via_obj = meshreel::read_mesh(obj.string(), as_cm);
  meshreel::ReadMeshParams as_mm;
  as_mm.units = meshreel::Unit::Millimetre;
  auto in_mm = meshreel::read_mesh(mm.string(), as_mm);
  ASSERT_TRUE(original && via_ply && via_obj && in_mm);
  ASSERT_EQ(via_ply->mesh.V.rows(), original->mesh.V.rows());
  ASSERT_EQ(via_obj->mesh.V.rows(), original->mesh.V.rows());
  EXPECT_EQ(via_ply->mesh.F, original->mesh.F);
  // A round trip in the file's own unit must not rescale: same numbers to float precision.
  EXPECT_LT((via_ply->mesh.V - original->mesh.V).cwiseAbs().maxCoeff(), 1e-3f);
  EXPECT_LT((via_obj->mesh.V - original->mesh.V).cwiseAbs().maxCoeff(), 1e-3f);
  // --out-units mm writes ten times the centimetre numbers.
  EXPECT_LT((in_mm->mesh.V - original->mesh.V).cwiseAbs().maxCoeff(), 1e-3f);
  auto raw_mm = meshreel::read_mesh(mm.string(), as_cm);
  ASSERT_TRUE(raw_mm);
  EXPECT_NEAR(raw_mm->mesh.V(0, 0), 10.0f * original->mesh.V(0, 0), 1e-2f);
}

TEST(Cli, ConvertNeverDestroysAnExistingFileOnFailure) {
  const fs::path d = temp_dir("keep");
  const fs::path target = d / "precious.ply";
  std::ofstream(target) << "precious";
  std::ofstream(d / "bad.obj") << "f 1 2 3\n";
  EXPECT_EQ(run("convert " + (d / "bad.obj").string() + " " + target.string()).exit_code, 1);
  std::ifstream in(target);
  std::string content((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(content, "precious");
}

TEST(Cli, DemoRunsOnTheBundledSample) {
  const fs::path d = temp_dir("demo");
  const RunResult r = run("demo --out " + d.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("read back identical"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d / "ict_neutral.ply"));
  // Not a terminal here: no progress bar control characters in the output.
  EXPECT_EQ(r.out.find('\r'), std::string::npos);
}

namespace {

// A 120 x 40 mm bumpy strip (2 mm grid) bent about the y axis by z += c (x - 60)^2.
meshreel::Mesh bent_strip(double c) {
  meshreel::Mesh m;
  const int nx = 61, ny = 21;
  m.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = 2.0 * i, y = 2.0 * j;
      const double z = 4.0 * std::sin(x / 11.0) * std::cos(y / 9.0) + 3.0 * std::exp(-((x - 30) * (x - 30) + (y - 15) * (y - 15)) / 80.0);
      m.V.row(j * nx + i) << float(x), float(y), float(z + c * (x - 60) * (x - 60));
    }
  m.F.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i;
      m.F.row(f++) << a, a + 1, a + nx + 1;
      m.F.row(f++) << a, a + nx + 1, a + nx;
    }
  return m;
}

}  // namespace

TEST(Cli, TrackFollowsABendingStripAndResumes) {
  const fs::path d = temp_dir("track");
  fs::create_directories(d / "frames");
  ASSERT_TRUE(meshreel::write_mesh((d / "base.obj").string(), bent_strip(0.0)).ok());
  const double curv[4] = {0.0006, 0.0012, 0.0018, 0.0024};
  for (int k = 0; k < 4; ++k)
    ASSERT_TRUE(meshreel::write_mesh((d / "frames" / ("f" + std::to_string(k) + ".obj")).string(), bent_strip(curv[k])).ok());
  {
    std::ofstream t(d / "identity.txt");
    t << "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  }
  const std::string common = "track --source " + (d / "base.obj").string() + " --targets " + (d / "frames").string() +
                             " --out-dir " + (d / "out").string() + " --units mm --init " + (d / "identity.txt").string() +
                             " --report " + (d / "report.json").string();
  const RunResult r = run(common);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  for (int k = 0; k < 4; ++k) {
    meshreel::ReadMeshParams rp;
    rp.units = meshreel::Unit::Millimetre;
    auto m = meshreel::read_mesh((d / "out" / ("f" + std::to_string(k) + ".obj")).string(), rp);
    ASSERT_TRUE(m.ok());
    const meshreel::Mesh truth = bent_strip(curv[k]);
    ASSERT_EQ(m->mesh.V.rows(), truth.V.rows());
    const double rms = std::sqrt((m->mesh.V - truth.V).rowwise().squaredNorm().mean());
    EXPECT_LT(rms, 1.5) << "frame " << k;
  }
  // An interrupted run: frame 2's outputs are gone; --resume redoes only that one.
  fs::remove(d / "out" / "f2.obj");
  fs::remove(d / "out" / "f2.status");
  const RunResult again = run(common + " --resume");
  ASSERT_EQ(again.exit_code, 0) << again.out;
  EXPECT_TRUE(fs::exists(d / "out" / "f2.obj"));
  std::ifstream rep(d / "report.json");
  const nlohmann::json report = nlohmann::json::parse(rep, nullptr, false);
  ASSERT_FALSE(report.is_discarded()) << "report.json is not JSON";
  ASSERT_EQ(report["frames"].size(), 4u) << report.dump(2);
  const nlohmann::json& f1 = report["frames"][1];
  const nlohmann::json& f2 = report["frames"][2];
  EXPECT_EQ(f1["name"], "f1");
  EXPECT_EQ(f1["status"], "ok");
  EXPECT_EQ(f1["resumed"], true);
  EXPECT_EQ(f2["name"], "f2");
  EXPECT_EQ(f2["status"], "ok");
  EXPECT_EQ(f2["resumed"], false);
  EXPECT_EQ(report["frames_ok"], 4);
  EXPECT_NE(run("track --source " + (d / "base.obj").string() + " --targets " + (d / "none").string() + " --out-dir " +
                (d / "o2").string()).exit_code, 0);
}
