// `meshreel photos` as a user runs it: a generated good shoot (COLMAP text model and Meshroom cameras.sfm)
// with its report, a failing shoot (exit 0, printed clearly; 2 with --strict), unreadable input (exit 1).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <random>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../core/prepare/photo_set_synthetic.h"
#include "meshreel/depth_frame.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/virtual_color_camera.h"
#include "cli_support.h"

namespace fs = std::filesystem;
using meshreel::cli_test::CliRun;
using meshreel::cli_test::expect_cli;
using namespace meshreel::photo_test;

namespace {

fs::path temp_dir(const std::string& name) {
  return meshreel::cli_test::fresh_temp_dir("meshreel_photos_cli_", name);
}

nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

}  // namespace

TEST(CliPhotos, GoodShootPassesWithReport) {
  const fs::path d = temp_dir("good");
  write_colmap(d / "model", make_shoot({}));
  const std::string report = (d / "r.json").string();
  const CliRun r = expect_cli("photos " + (d / "model").string() + " --report " + report, 0, "verdict: PASS");
  EXPECT_NE(r.out.find("COLMAP text model"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("108 posed photos"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("SKIP  lens"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(report);
  EXPECT_EQ(j["verdict"], "pass");
  EXPECT_EQ(j["photos"], 108);
  EXPECT_EQ(j["input"]["format"], "COLMAP text model");
  EXPECT_EQ(j["sparse_points"], 2000);
  ASSERT_EQ(j["rings"].size(), 3u) << j.dump(2);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(j["rings"][k]["photos"], 36);
    EXPECT_EQ(j["rings"][k]["expected_polar_deg"], 45.0 * double(k + 1));
    EXPECT_LT(j["rings"][k]["largest_gap_deg"].get<double>(), 15.0);
  }
  EXPECT_TRUE(j["missing_rings_deg"].empty());
  EXPECT_EQ(j["coverage"]["seen_fraction"], 1.0);
  EXPECT_EQ(j["cameras"].size(), 108u);
  EXPECT_EQ(j["cameras"][0]["name"], "IMG_0001.jpg");
  std::vector<std::string> names;
  for (const auto& c : j["checks"]) names.push_back(c["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"photos", "rings", "gaps", "focal", "lens", "exposure", "aim",
                                             "coverage"}));
  EXPECT_EQ(j["checks"][4]["verdict"], "skip");
  // The subject's up axis is the shoot's.
  const Eigen::Vector3d up(j["subject"]["up"][0].get<double>(), j["subject"]["up"][1].get<double>(),
                           j["subject"]["up"][2].get<double>());
  EXPECT_GT(up.dot(make_shoot({}).up), std::cos(M_PI / 180.0));
}

TEST(CliPhotos, MeshroomFileChecksTheLensToo) {
  const fs::path d = temp_dir("meshroom");
  write_meshroom(d / "cameras.sfm", make_shoot({}));
  const std::string report = (d / "r.json").string();
  const CliRun r =
      expect_cli("photos " + (d / "cameras.sfm").string() + " --report " + report, 0, "verdict: PASS");
  EXPECT_NE(r.out.find("PASS  lens"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("PASS  exposure"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(report);
  EXPECT_EQ(j["input"]["format"], "Meshroom cameras.sfm");
  EXPECT_NEAR(j["focal"]["min_mm"].get<double>(), 50.0, 1e-6);
}

TEST(CliPhotos, FailingShootIsPrintedClearly) {
  const fs::path d = temp_dir("gap");
  ShootParams sp;
  sp.ring_polar_deg = {90.0, 45.0};
  sp.skip_azimuths_deg = {130.0, 140.0, 150.0};
  write_colmap(d, make_shoot(sp));
  const std::string report = (d / "r.json").string();
  const CliRun r =
      expect_cli("photos " + d.string() + " --report " + report, 0, "verdict: FAIL (rings, gaps)");
  EXPECT_NE(r.out.find("FAIL  rings"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("under the chin"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(report);
  EXPECT_EQ(j["verdict"], "fail");
  EXPECT_EQ(j["missing_rings_deg"], nlohmann::json::array({135.0}));
  EXPECT_EQ(j["coverage"]["unseen_regions"][0]["name"], "under the chin");
  expect_cli("photos " + d.string() + " --strict", 2, "verdict: FAIL");
  // Relaxed rules: only the two rings asked for, wider gaps allowed.
  expect_cli("photos " + d.string() + " --rings 45,90 --max-gap-deg 45", 0, "PASS  rings");
}

TEST(CliPhotos, BadInputIsOneLineAndExitOne) {
  const fs::path d = temp_dir("bad");
  expect_cli("photos " + (d / "absent").string(), 1, "no such file or folder");
  expect_cli("photos " + d.string(), 1, "no COLMAP text model");
  write_colmap(d, make_shoot({}));
  { std::ofstream(d / "images.txt", std::ios::app) << "999 1 0 0 0 0 0 1 1\n"; }
  const CliRun r = expect_cli("photos " + d.string(), 1, "images.txt:");
  EXPECT_NE(r.out.find("missing NAME"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  expect_cli("photos", 1, "needs one MODEL");
  expect_cli("photos " + d.string() + " --center middle", 1, "--center expects rays or points");
  expect_cli("photos " + d.string() + " --up 0,0,0", 1, "--up expects a non-zero X,Y,Z");
  expect_cli("photos --help", 0, "usage: meshreel photos");
}

TEST(CliPhotos, RunSaysWhenColmapIsMissing) {
  const fs::path d = temp_dir("run");
  // An empty PATH: whatever this machine has, no colmap is found.
  const CliRun r = meshreel::cli_test::run_shell("PATH= " + std::string(MESHREEL_CLI_EXE) + " photos --run " +
                                                 d.string() + " --out " + (d / "model").string());
  EXPECT_EQ(r.exit_code, 1) << r.out;
  EXPECT_NE(r.out.find("colmap is not installed"), std::string::npos) << r.out;
  expect_cli("photos --run " + d.string(), 1, "needs --out");
}

// `photos --run` end to end where Debian's colmap is installed: 12 photos of the real scanned head
// (LeePerrySmith with its photographic colour map) rendered by the virtual colour camera on the level ring,
// 15 deg apart round the front, in a room with a patterned backdrop (bare skin alone gave SIFT 100-300
// features a photo and COLMAP no initial pair; scanning studios put up such backdrops for the same reason).
// COLMAP's CPU pipeline poses them, and the check reads its model back: the level ring found, the rest of the
// circle a gap (a FAIL of the gaps check and of the missing rings).
TEST(CliPhotos, RunPosesRenderedPhotosOfTheHeadWithColmap) {
  if (meshreel::cli_test::run_shell("command -v colmap").exit_code != 0)
    GTEST_SKIP() << "colmap is not installed (Debian: apt install colmap); photos --run is not exercised";
  const fs::path glb = fs::path(MESHREEL_SHARED_DATA_DIR) / "photogrammetry" / "LeePerrySmith.glb";
  if (!fs::exists(glb)) GTEST_SKIP() << glb << " is not there";
  auto read = meshreel::read_mesh(glb.string());
  ASSERT_TRUE(read.ok()) << read.error().message;
  meshreel::Mesh& scene = read->mesh;
  // The scan's colour map ships beside the .glb (the file references no image), stored for a loader that
  // flips images (three.js's default, where the model comes from): flipped here for glTF's top-left origin.
  scene.material.texture_path = (glb.parent_path() / "Map-COL.jpg").string();
  auto albedo = meshreel::load_albedo(scene);
  ASSERT_TRUE(albedo.ok() && !albedo->texture.empty()) << "Map-COL.jpg did not load";
  meshreel::ColorImage& t = albedo->texture;
  const int W = t.width, H = t.height;
  const size_t row = size_t(W) * 3;
  for (int y = 0; y < H / 2; ++y)
    std::swap_ranges(t.rgb.begin() + ptrdiff_t(size_t(y) * row), t.rgb.begin() + ptrdiff_t(size_t(y + 1) * row),
                     t.rgb.begin() + ptrdiff_t(size_t(H - 1 - y) * row));
  const meshreel::AlignedBox3 box = meshreel::bounding_box(scene.V);
  const Eigen::Vector3d c = box.center().cast<double>();
  const double size = (box.max - box.min).cast<double>().norm();
  // One texture for head and backdrop: the head's map on top of an atlas, random discs below; the backdrop a
  // sphere 6 sizes across around the head, seen from inside.
  t.rgb.resize(size_t(W) * size_t(2 * H) * 3);
  uint8_t* pattern = t.rgb.data() + size_t(W) * size_t(H) * 3;
  std::fill(pattern, pattern + size_t(W) * size_t(H) * 3, uint8_t(128));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  for (int k = 0; k < 6000; ++k) {
    const int cx = int(U(rng) * W), cy = int(U(rng) * H), r = 2 + int(U(rng) * U(rng) * 40);
    const uint8_t col[3] = {uint8_t(U(rng) * 255), uint8_t(U(rng) * 255), uint8_t(U(rng) * 255)};
    for (int y = std::max(0, cy - r); y < std::min(H, cy + r + 1); ++y)
      for (int x = std::max(0, cx - r); x < std::min(W, cx + r + 1); ++x)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) std::copy(col, col + 3, pattern + (size_t(y) * size_t(W) + size_t(x)) * 3);
  }
  t.height = 2 * H;
  for (Eigen::Index i = 0; i < scene.UV.rows(); ++i) scene.UV(i, 1) = 0.5f + 0.5f * scene.UV(i, 1);
  const int nu = 48, nv = 24;
  const Eigen::Index v0 = scene.V.rows(), t0 = scene.UV.rows(), f0 = scene.F.rows();
  scene.V.conservativeResize(v0 + (nu + 1) * (nv + 1), 3);
  scene.UV.conservativeResize(t0 + (nu + 1) * (nv + 1), 2);
  for (int i = 0; i <= nv; ++i)
    for (int j = 0; j <= nu; ++j) {
      const double th = M_PI * (0.02 + 0.96 * i / nv), ph = 2 * M_PI * j / nu;
      const Eigen::Index k = Eigen::Index(i * (nu + 1) + j);
      scene.V.row(v0 + k) = (c + 3.0 * size * Eigen::Vector3d(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)))
                                .cast<float>().transpose();
      scene.UV.row(t0 + k) << float(j) / nu, 0.5f * float(nv - i) / nv;
    }
  scene.F.conservativeResize(f0 + 2 * nu * nv, 3);
  scene.FUV.conservativeResize(f0 + 2 * nu * nv, 3);
  Eigen::Index f = f0;
  for (int i = 0; i < nv; ++i)
    for (int j = 0; j < nu; ++j) {
      const int a = i * (nu + 1) + j, b = a + 1, e = a + nu + 1, g = e + 1;
      scene.F.row(f) << int32_t(v0 + a), int32_t(v0 + e), int32_t(v0 + b);
      scene.FUV.row(f++) << int32_t(t0 + a), int32_t(t0 + e), int32_t(t0 + b);
      scene.F.row(f) << int32_t(v0 + b), int32_t(v0 + e), int32_t(v0 + g);
      scene.FUV.row(f++) << int32_t(t0 + b), int32_t(t0 + e), int32_t(t0 + g);
    }

  const fs::path d = temp_dir("colmap_run");
  const fs::path images = d / "images";
  fs::create_directories(images);
  meshreel::VirtualColorCameraParams cp;
  cp.intrinsics = meshreel::CameraIntrinsics{640, 480, 640.0, 640.0, 319.5, 239.5};
  cp.light_direction_camera = Eigen::Vector3d(0.2, -0.4, -1.0).normalized();  // a flash beside the lens
  cp.ambient = 0.45;
  const double distance = 0.95 * size;  // the head fills most of the frame
  constexpr int kPhotos = 12;
  for (int k = 0; k < kPhotos; ++k) {
    const double ph = (-82.5 + 15.0 * k) * M_PI / 180;  // the level ring, round the front
    const Eigen::Vector3d eye = c + distance * Eigen::Vector3d(std::sin(ph), 0.0, std::cos(ph));
    const Eigen::Vector3d forward = (c - eye).normalized();
    const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitY()).normalized(), down = forward.cross(right);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear().row(0) = right.transpose();
    T.linear().row(1) = down.transpose();
    T.linear().row(2) = forward.transpose();
    T.translation() = -(T.linear() * eye);
    cp.seed = uint64_t(k + 1);
    char name[32];
    std::snprintf(name, sizeof name, "photo_%02d.png", k + 1);
    ASSERT_TRUE(meshreel::write_color_image((images / name).string(), meshreel::render_color(scene, *albedo, {}, T, cp).image).ok());
  }
  const fs::path model = d / "model", report = d / "report.json";
  const CliRun r = meshreel::cli_test::run_shell(std::string(MESHREEL_CLI_EXE) + " photos --run " + images.string() +
                                                 " --out " + model.string() + " --report " + report.string() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out.substr(r.out.size() > 4000 ? r.out.size() - 4000 : 0);
  const nlohmann::json j = read_json(report);
  std::printf("COLMAP posed %d of %d photos\n", j["photos"].get<int>(), kPhotos);
  EXPECT_GE(j["photos"].get<int>(), kPhotos - 2) << "COLMAP posed too few of the photos";
  EXPECT_NE(r.out.find("FAIL  gaps"), std::string::npos) << r.out.substr(r.out.size() > 3000 ? r.out.size() - 3000 : 0);
  // The ring found is the level one, the circle's back its gap (195 deg: 165 deg covered of 360). COLMAP is not
  // deterministic (threaded RANSAC): in 1 of 4 runs it posed 11 photos with one of them off the ring, and the
  // largest gap came out 118 deg; so the gap is only required to be far beyond the rule's 10 deg steps.
  ASSERT_EQ(j["rings"].size(), 1u) << j.dump(2);
  EXPECT_EQ(j["rings"][0]["expected_polar_deg"], 90.0);
  EXPECT_GE(j["rings"][0]["photos"].get<int>(), kPhotos - 3);
  EXPECT_GT(j["rings"][0]["largest_gap_deg"].get<double>(), 90.0);
  EXPECT_EQ(j["missing_rings_deg"], nlohmann::json::array({45.0, 135.0})) << j.dump(2);
  EXPECT_NE(r.out.find("FAIL  rings"), std::string::npos) << r.out.substr(r.out.size() > 3000 ? r.out.size() - 3000 : 0);
}
