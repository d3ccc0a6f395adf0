// `meshreel photos` as a user runs it: a generated good shoot (COLMAP text model and Meshroom cameras.sfm)
// with its report, a failing shoot (exit 0, printed clearly; 2 with --strict), unreadable input (exit 1).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "../core/prepare/photo_set_synthetic.h"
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
