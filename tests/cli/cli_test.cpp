// Runs the real `meshreel` executable: exit codes, messages and outputs as a user sees them.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <array>
#include <cmath>
#include <iterator>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_support.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/three_ba.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/registration_io.h"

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

// The whole pipeline on the bundled recording: static scan, graph tracking, .3ba, glTF, report. Where the ICT
// expressions are in ../shared/data the demo measures the tracked shapes against the true ones. Under the
// sanitizers (4-5x slower) it tracks the first 12 frames: the memory checks cover every stage all the same.
TEST(Cli, DemoRunsOnTheBundledSample) {
  const fs::path d = temp_dir("demo");
#ifdef MESHREEL_SANITIZED
  // A tracked frame costs ~8 s under the sanitizers: four frames take every stage through the same code.
  constexpr int64_t kMinFrames = 4;
  const RunResult r = run("demo --frames 4 --out " + d.string());
#else
  constexpr int64_t kMinFrames = 11;
  const RunResult r = run("demo --out " + d.string());
#endif
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("read back identical"), std::string::npos) << r.out;
  for (const char* name : {"ict_face_scan.ply", "demo.3ba", "demo.glb", "report.json"})
    EXPECT_TRUE(fs::exists(d / name)) << name;
  // Not a terminal here: no progress bar control characters in the output.
  EXPECT_EQ(r.out.find('\r'), std::string::npos);

  std::ifstream in(d / "report.json");
  const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(report.is_discarded()) << "report.json does not parse";
  const int64_t recorded = report["tracking"]["frames"].get<int64_t>();  // all of them, or --frames
  EXPECT_GE(recorded, kMinFrames);
  EXPECT_GE(report["recording"]["frames"].get<int64_t>(), recorded);
  const nlohmann::json& frames = report["frames"];
  ASSERT_TRUE(frames.is_array());
  ASSERT_EQ(int64_t(frames.size()), recorded);
  for (const auto& f : frames) {
    ASSERT_TRUE(f["rms_mm"].is_number()) << f.dump();
    EXPECT_TRUE(std::isfinite(f["rms_mm"].get<double>())) << f.dump();
    EXPECT_EQ(f["status"], "ok") << f.dump();
  }

  auto base = meshreel::read_mesh(kSample);
  ASSERT_TRUE(base.ok());
  auto anim = meshreel::read_3ba((d / "demo.3ba").string());
  ASSERT_TRUE(anim.ok()) << anim.error().message;
  EXPECT_EQ(anim->pca.num_vertices(), base->mesh.V.rows());
  EXPECT_EQ(anim->pca.num_frames(), recorded);

  const std::string shapes = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/ict_expressions_f32.bin";
  if (fs::exists(shapes)) {
    ASSERT_TRUE(report["ground_truth"]["available"].get<bool>()) << report["ground_truth"].dump();
    double tracked = 0, rigid = 0, played = 0;
    for (const auto& f : frames) {
      ASSERT_TRUE(f["truth_rms_mm"].is_number() && f["best_rigid_rms_mm"].is_number()) << f.dump();
      EXPECT_TRUE(std::isfinite(f["truth_rms_mm"].get<double>())) << f.dump();
      ASSERT_TRUE(f["played_truth_rms_mm"].is_number()) << f.dump();
      tracked += f["truth_rms_mm"].get<double>();
      rigid += f["best_rigid_rms_mm"].get<double>();
      played += f["played_truth_rms_mm"].get<double>();
    }
    // As played (stabilised, the head track and the expression smoothed, re-posed: what track and the
    // Register tab make by default), the frames stay as near the truth (measured 0.92 against 0.90 mm mean;
    // the smoothing spreads the jaw's 3-frame onset over the frames beside it).
    EXPECT_LT(played, 1.15 * tracked) << r.out;
    // The base model is where the face is: the rigid stage lands within a millimetre of the truth on the
    // static scan (0.39 mm measured), and no tracked frame strays off the face.
    EXPECT_LT(report["ground_truth"]["rigid_stage_rms_mm"].get<double>(), 1.0) << r.out;
    for (const auto& f : frames) EXPECT_LT(f["truth_rms_mm"].get<double>(), 15.0) << f.dump();
    std::printf("demo: graph truth error %.2f mm mean, best rigid %.2f mm\n", tracked / double(frames.size()),
                rigid / double(frames.size()));
#ifndef MESHREEL_SANITIZED
    // The graph does better than tracking the undeformed model rigidly through the same frames (measured
    // 2026-12-24: 1.24 against 1.91 mm mean; 3.57 against 2.23 before the evidence test weighed the source's
    // own rigid pose against the chained one, the warm schedule started softer and depth frames were denoised
    // over 7.5 mm instead of 5 px, docs/registration.md). Both runs see the same recording and truth.
    const fs::path dr = temp_dir("demo_rigid");
    const RunResult rr = run("demo --method rigid --out " + dr.string());
    ASSERT_EQ(rr.exit_code, 0) << rr.out;
    std::ifstream rin(dr / "report.json");
    const nlohmann::json rreport = nlohmann::json::parse(rin, nullptr, false);
    ASSERT_FALSE(rreport.is_discarded());
    ASSERT_EQ(rreport["frames"].size(), frames.size());
    double rigid_tracked = 0;
    for (const auto& f : rreport["frames"]) rigid_tracked += f["truth_rms_mm"].get<double>();
    EXPECT_LT(tracked, rigid_tracked) << "graph " << tracked / double(frames.size()) << " mm mean, rigid tracking "
                                      << rigid_tracked / double(frames.size()) << " mm";
#endif
  } else {
    EXPECT_FALSE(report["ground_truth"]["available"].get<bool>());
  EXPECT_EQ(report["tracking"]["method"], "rigid");
    EXPECT_NE(r.out.find("truth    skipped"), std::string::npos) << r.out;
  }

  std::string why_not;
  if (!meshreel::cli_test::expect_valid_gltf((d / "demo.glb").string(), why_not)) GTEST_SKIP() << why_not;
}

// Without the ICT expressions (../shared/data) the sensor cannot render the truth: the demo still runs and says
// why the truth columns are skipped. A sample folder that is not there is one line naming the file.
TEST(Cli, DemoWithoutTheExpressionsSkipsTheTruth) {
  const fs::path d = temp_dir("demo_no_truth");
  const fs::path sample = d / "data" / "ict-face";
  fs::create_directories(sample);
  const fs::path bundled = fs::path(MESHREEL_SOURCE_DIR) / "data" / "ict-face";
  for (const char* name : {"ict_neutral.obj", "ICTFaceModelMaterial.mtl", "ict_albedo.png", "ict_face_expressions.oni"})
    fs::create_symlink(bundled / name, sample / name);
  {
    std::ifstream in(bundled / "ict_face_sensor.vsensor");
    std::ofstream spec(sample / "ict_face_sensor.vsensor");
    std::string line;
    while (std::getline(in, line))
      spec << (line.rfind("blendshapes", 0) == 0 ? "blendshapes = missing_expressions_f32.bin" : line) << "\n";
  }
  // Tracked rigidly (--method: any method runs the same demo, to compare them against the same truth).
  const RunResult r = run("demo --data " + (d / "data").string() + " --out " + (d / "out").string() +
                          " --frames 2 --method rigid");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("3. track    rigid, the static scan and then 2 recorded frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("truth    skipped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("missing_expressions_f32.bin"), std::string::npos) << r.out;
  std::ifstream in(d / "out" / "report.json");
  const nlohmann::json report = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(report.is_discarded());
  EXPECT_FALSE(report["ground_truth"]["available"].get<bool>());
  ASSERT_EQ(report["frames"].size(), 2u);
  EXPECT_TRUE(report["frames"][0]["truth_rms_mm"].is_null());
  auto anim = meshreel::read_3ba((d / "out" / "demo.3ba").string());
  ASSERT_TRUE(anim.ok()) << anim.error().message;
  EXPECT_EQ(anim->pca.num_frames(), 2);

  const RunResult bad_method = run("demo --method nonsense --out " + (d / "out3").string());
  EXPECT_EQ(bad_method.exit_code, 1);
  EXPECT_NE(bad_method.out.find("nonsense"), std::string::npos) << bad_method.out;
  const RunResult bad = run("demo --data " + (d / "nowhere").string() + " --out " + (d / "out2").string());
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.out.find("ict_neutral.obj"), std::string::npos) << bad.out;
  EXPECT_EQ(count_lines(bad.out), 1) << bad.out;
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

TEST(Cli, TrackStabilizeWritesFramesInTheModelFrameAndTheHeadPose) {
  // The strip with its last third bending (a "jaw": z += c (x - 80)^2 beyond x = 80 mm, up to 5 mm) while the
  // whole is carried by a known rigid motion (the "head"): tracking (stabilised by default) must give back the bend in the
  // model's frame and the motion as each frame's pose.
  auto jaw = [](double c) {
    meshreel::Mesh m = bent_strip(0.0);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i)
      if (m.V(i, 0) > 80) m.V(i, 2) += float(c * (m.V(i, 0) - 80) * (m.V(i, 0) - 80));
    return m;
  };
  const fs::path d = temp_dir("track_stab");
  fs::create_directories(d / "frames");
  ASSERT_TRUE(meshreel::write_mesh((d / "base.obj").string(), bent_strip(0.0)).ok());
  const double curv[4] = {0.0, 0.001, 0.002, 0.003};
  std::vector<Eigen::Matrix4d> poses;
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.03 * k, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(2.0 * k, -1.0 * k, 1.5 * k);
    poses.push_back(T);
    meshreel::Mesh m = jaw(curv[k]);
    m.V = meshreel::transform_points(m.V, T);
    ASSERT_TRUE(meshreel::write_mesh((d / "frames" / ("f" + std::to_string(k) + ".obj")).string(), m).ok());
  }
  {
    std::ofstream t(d / "identity.txt");
    t << "1 0 0 0\n0 1 0 0\n0 0 1 0\n0 0 0 1\n";
  }
  const RunResult r = run("track --source " + (d / "base.obj").string() + " --targets " + (d / "frames").string() +
                          " --out-dir " + (d / "out").string() + " --units mm --init " + (d / "identity.txt").string() +
                          " --report " + (d / "report.json").string());  // stabilised by default
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Eigen::Vector3d centre(60, 30, 0);
  for (int k = 0; k < 4; ++k) {
    const std::string name = "f" + std::to_string(k);
    meshreel::ReadMeshParams rp;
    rp.units = meshreel::Unit::Millimetre;
    auto m = meshreel::read_mesh((d / "out" / (name + ".obj")).string(), rp);
    ASSERT_TRUE(m.ok());
    const meshreel::Mesh truth = jaw(curv[k]);  // the bend in the model's frame
    const double rms = std::sqrt((m->mesh.V - truth.V).rowwise().squaredNorm().mean());
    const double moved = std::sqrt((meshreel::transform_points(truth.V, poses[size_t(k)]) - truth.V).rowwise().squaredNorm().mean());
    EXPECT_LT(rms, 1.0) << name << ": the stabilised frame is not the bend (the motion moves it " << moved << " mm)";
    if (k == 3) {
      EXPECT_GT(moved, 4.0 * rms) << "the motion is large beside the error";
    }
    auto T = meshreel::read_transform((d / "out" / (name + ".head")).string());
    ASSERT_TRUE(T.ok()) << name;
    const Eigen::Matrix3d dR = T->topLeftCorner<3, 3>() * poses[size_t(k)].topLeftCorner<3, 3>().transpose();
    EXPECT_LT(Eigen::AngleAxisd(dR).angle() * 180 / M_PI, 0.5) << name;
    const Eigen::Vector3d a = T->topLeftCorner<3, 3>() * centre + T->topRightCorner<3, 1>();
    const Eigen::Vector3d b = poses[size_t(k)].topLeftCorner<3, 3>() * centre + poses[size_t(k)].topRightCorner<3, 1>();
    EXPECT_LT((a - b).norm(), 1.0) << name;
  }
  std::ifstream in(d / "report.json");
  const auto report = nlohmann::json::parse(in, nullptr, false);
  ASSERT_FALSE(report.is_discarded());
  EXPECT_TRUE(report["frames"][2]["head_pose_mm"].is_array()) << report.dump(2);
  // The head track is smoothed after the take (sigma 1 frame by default): every frame's pose, the ends too,
  // since a steady motion like this one is what the local fit keeps; each frame's own estimate beside it.
  EXPECT_EQ(report["head_track_smoothing"]["frames_smoothed"], 4) << report.dump(2);
  EXPECT_LT(report["head_track_smoothing"]["max_correction_deg"].get<double>(), 0.1) << report.dump(2);
  EXPECT_TRUE(report["frames"][2]["head_pose_own_mm"].is_array()) << report.dump(2);
  // The expression is smoothed after the take too (automatic width) and every frame rewritten, which its
  // status file records so that a resumed run does not smooth it twice.
  EXPECT_GT(report["expression_smoothing"]["sigma_frames"].get<double>(), 0) << report.dump(2);
  EXPECT_EQ(report["expression_smoothing"]["frames_rewritten"], 4) << report.dump(2);
  EXPECT_EQ(report["expression_smoothing"]["cross_validation_mm"].size(), 4u) << report.dump(2);
  {
    std::ifstream st(d / "out" / "f1.status");
    const std::string text((std::istreambuf_iterator<char>(st)), std::istreambuf_iterator<char>());
    EXPECT_NE(text.find("expression_smoothed 1"), std::string::npos) << text;
  }
  {
    // Resumed with smoothing off, every frame's .head is its own estimate again (kept in the status file).
    const RunResult again = run("track --source " + (d / "base.obj").string() + " --targets " + (d / "frames").string() +
                                " --out-dir " + (d / "out").string() + " --units mm --resume --head-smooth-frames 0" +
                                " --report " + (d / "report2.json").string());
    ASSERT_EQ(again.exit_code, 0) << again.out;
    std::ifstream in2(d / "report2.json");
    const auto report2 = nlohmann::json::parse(in2, nullptr, false);
    ASSERT_FALSE(report2.is_discarded());
    EXPECT_TRUE(report2["head_track_smoothing"].is_null()) << report2.dump(2);
    EXPECT_EQ(report2["expression_smoothing"]["frames_rewritten"], 0) << "smoothed twice: " << report2.dump(2);
    for (int k = 0; k < 4; ++k) {
      EXPECT_TRUE(report2["frames"][k]["resumed"].get<bool>()) << k;
      EXPECT_EQ(report2["frames"][k]["head_pose_mm"], report["frames"][k]["head_pose_own_mm"]) << k;
      auto T = meshreel::read_transform((d / "out" / ("f" + std::to_string(k) + ".head")).string());
      ASSERT_TRUE(T.ok());
      const auto& own = report["frames"][k]["head_pose_own_mm"];
      for (int i = 0; i < 16; ++i)
        EXPECT_NEAR((*T)(i / 4, i % 4), own[i / 4][i % 4].get<double>(), 1e-6) << "frame " << k << " entry " << i;
    }
    const RunResult bad = run("track --source " + (d / "base.obj").string() + " --targets " + (d / "frames").string() +
                              " --out-dir " + (d / "out3").string() + " --head-smooth-frames -1");
    EXPECT_EQ(bad.exit_code, 1);
    EXPECT_NE(bad.out.find("--head-smooth-frames"), std::string::npos) << bad.out;
  }
  // The head track travels: compress reads the .head files, v1 stores them, decompress --repose puts each
  // frame back where the camera saw it.
  const std::string anim = (d / "take.3ba").string();
  const RunResult c = run("compress --in " + (d / "out").string() + " --out " + anim + " --units mm --max-error-mm 0.05");
  ASSERT_EQ(c.exit_code, 0) << c.out;
  const RunResult x = run("decompress " + anim + " --out-dir " + (d / "reposed").string() + " --repose");
  ASSERT_EQ(x.exit_code, 0) << x.out;
  for (int k = 0; k < 4; ++k) {
    meshreel::ReadMeshParams rp;
    rp.units = meshreel::Unit::Millimetre;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%05d.obj", k);
    auto back = meshreel::read_mesh((d / "reposed" / name).string(), rp);
    auto seen = meshreel::read_mesh((d / "frames" / ("f" + std::to_string(k) + ".obj")).string(), rp);
    ASSERT_TRUE(back.ok() && seen.ok());
    const double rms = std::sqrt((back->mesh.V - seen->mesh.V).rowwise().squaredNorm().mean());
    EXPECT_LT(rms, 1.0) << name << ": re-posed frames lie where the camera saw them";
  }
  const RunResult plain = run("decompress " + anim + " --out-dir " + (d / "stab").string());
  EXPECT_EQ(plain.exit_code, 0) << plain.out;
  // glTF: the head track is the animated rotation and translation of a "head" node above the mesh.
  const std::string glb = (d / "take.glb").string();
  const RunResult g = run("export " + anim + " --out " + glb);
  ASSERT_EQ(g.exit_code, 0) << g.out;
  std::ifstream gin(glb, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(gin)), std::istreambuf_iterator<char>());
  ASSERT_GT(bytes.size(), 20u);
  uint32_t json_len = 0;
  std::memcpy(&json_len, bytes.data() + 12, 4);
  const auto gltf = nlohmann::json::parse(bytes.substr(20, json_len), nullptr, false);
  ASSERT_FALSE(gltf.is_discarded());
  ASSERT_EQ(gltf["nodes"].size(), 2u) << gltf["nodes"].dump();
  EXPECT_EQ(gltf["nodes"][1]["name"], "head");
  int head_channels = 0;
  for (const auto& ch : gltf["animations"][0]["channels"]) head_channels += ch["target"]["node"] == 1;
  EXPECT_EQ(head_channels, 2);
  std::string why_not;
  if (!meshreel::cli_test::expect_valid_gltf(glb, why_not)) std::printf("glTF-Validator not run: %s\n", why_not.c_str());
}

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
                             " --no-stabilize --report " + (d / "report.json").string();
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
  // The second pass: every frame again, tied to its neighbours; the frames are rewritten and still follow the
  // bend, and the report says which frames went through it.
  const RunResult two = run(common + " --second-pass");
  ASSERT_EQ(two.exit_code, 0) << two.out;
  std::ifstream rep2(d / "report.json");
  const nlohmann::json report2 = nlohmann::json::parse(rep2, nullptr, false);
  ASSERT_FALSE(report2.is_discarded());
  ASSERT_EQ(report2["frames"].size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(report2["frames"][k]["second_pass"], k == 1 || k == 2) << report2.dump(2) << ": the ends stay as tracked";
    meshreel::ReadMeshParams rp;
    rp.units = meshreel::Unit::Millimetre;
    auto m = meshreel::read_mesh((d / "out" / ("f" + std::to_string(k) + ".obj")).string(), rp);
    ASSERT_TRUE(m.ok());
    const meshreel::Mesh truth = bent_strip(curv[k]);
    EXPECT_LT(std::sqrt((m->mesh.V - truth.V).rowwise().squaredNorm().mean()), 1.5) << "frame " << k << ", second pass";
  }
  const RunResult rigid_two = run(common + " --second-pass --method rigid");
  EXPECT_EQ(rigid_two.exit_code, 1);
  EXPECT_NE(rigid_two.out.find("--second-pass needs --method graph"), std::string::npos) << rigid_two.out;
}
