// `meshreel merge` as a user runs it, on virtual Kinect views of the bundled ICT head written by the test.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>

#include "../core/test_support.h"
#include "cli_support.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/point_file.h"
#include "meshreel/registration_io.h"
#include "meshreel/virtual_depth_camera.h"

namespace fs = std::filesystem;
using namespace meshreel;

namespace {

using meshreel::cli_test::CliRun;
using meshreel::cli_test::expect_cli;
using meshreel::cli_test::run_cli;
using meshreel::test_support::read_text;
fs::path temp_dir(const std::string& name) {
  return meshreel::cli_test::fresh_temp_dir("meshreel_merge_cli_", name);
}

Eigen::Matrix4d about_y(double deg) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(deg * M_PI / 180.0, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return T;
}

// Writes the head seen from 700 mm turned by each yaw as d/view<k>.ply (mm, camera frame) and, for every view
// after the first, d/init/view<k>.txt: its pose in view 0's frame from the yaw off by 4 deg.
std::vector<std::string> write_views(const fs::path& d, const std::vector<double>& yaws) {
  ReadMeshParams rp;
  rp.units = Unit::Centimetre;
  auto head = read_mesh(std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_neutral.obj", rp);
  EXPECT_TRUE(head.ok());
  if (!head) return {};
  const Eigen::Vector3d c = head->mesh.V.topRows(11248).cast<double>().colwise().mean().transpose();
  auto pose = [&](double yaw) {
    Eigen::Matrix4d centre = Eigen::Matrix4d::Identity(), back = Eigen::Matrix4d::Identity(),
                    flip = Eigen::Matrix4d::Identity();
    centre.topRightCorner<3, 1>() = -c;
    back(2, 3) = 700;
    flip.topLeftCorner<3, 3>() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
    return Eigen::Matrix4d(back * flip * about_y(yaw) * centre);
  };
  std::vector<std::string> paths;
  fs::create_directories(d / "init");
  for (size_t k = 0; k < yaws.size(); ++k) {
    VirtualDepthCameraParams cp;
    cp.seed = 5 + k;
    const Eigen::Matrix4d T = pose(yaws[k]);
    const PointCloud cloud =
        back_project(render_depth(head->mesh.V, head->mesh.F, Eigen::Isometry3d(T), cp).frame).cloud;
    paths.push_back((d / ("view" + std::to_string(k) + ".ply")).string());
    EXPECT_TRUE(write_point_file(paths.back(), cloud).ok());
    if (k > 0) {
      const Eigen::Matrix4d start = pose(yaws[0]) * pose(yaws[k] + 4.0).inverse();
      EXPECT_TRUE(write_transform((d / "init" / ("view" + std::to_string(k) + ".txt")).string(), start).ok());
    }
  }
  return paths;
}

}  // namespace

TEST(CliMerge, HelpAndUsageErrors) {
  expect_cli("merge --help", 0, "usage: meshreel merge");
  expect_cli("merge a.ply --out m.ply", 1, "at least two scans");
  expect_cli("merge a.ply b.ply", 1, "--out");
  expect_cli("merge a.ply b.ply --out m.ply --init 3:t.txt", 1, "only 2 scans");
}

TEST(CliMerge, MissingScanNamesTheFile) {
  const fs::path d = temp_dir("missing");
  std::ofstream(d / "a.xyzc") << "1 2 3 1\n4 5 6 1\n7 8 9 1\n";
  const CliRun r = run_cli("merge " + (d / "a.xyzc").string() + " " + (d / "nope.ply").string() + " --out " +
                           (d / "m.ply").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("nope.ply"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 2) << r.out;  // a.xyzc's line, then the error
  EXPECT_FALSE(fs::exists(d / "m.ply"));
}

TEST(CliMerge, ThreeViewsEndToEndWithPoisson) {
  const fs::path d = temp_dir("views");
  const std::vector<std::string> views = write_views(d, {0, -30, 30});
  ASSERT_EQ(views.size(), 3u);
  const std::string merged = (d / "merged.ply").string(), mesh = (d / "head.ply").string();
  const CliRun r =
      run_cli("merge " + views[0] + " " + views[1] + " " + views[2] + " --units mm --init-dir " +
              (d / "init").string() + " --out " + merged + " --poisson-depth 7 --mesh-out " + mesh +
              " --threads 1 --report " + (d / "r.json").string() + " --transforms-out " + (d / "T").string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("view0.ply: reference"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("view2.ply: merged"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("from 3 of 3 scans"), std::string::npos) << r.out;

  ReadPointFileParams rp;
  rp.units = Unit::Millimetre;
  auto back = read_point_file(merged, rp);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back->cloud.has_normals());
  int64_t total = 0;
  for (const std::string& v : views) total += read_point_file(v, rp)->cloud.size();
  EXPECT_GT(back->cloud.size(), total / 3);
  EXPECT_LT(back->cloud.size(), total);
  ReadMeshParams mp;
  mp.units = Unit::Millimetre;
  auto surface = read_mesh(mesh, mp);
  ASSERT_TRUE(surface.ok()) << surface.error().message;
  EXPECT_GT(surface->mesh.F.rows(), 1000);

  const std::string report = read_text((d / "r.json").string());
  EXPECT_NE(report.find("\"T_merged_scan\""), std::string::npos);
  EXPECT_NE(report.find("\"overlap_fraction\""), std::string::npos);
  EXPECT_EQ(report.find("\"merged\": false"), std::string::npos) << report;
  // The written transforms are a start for the next run: the yaw comes back within a degree of 30.
  auto T = read_transform((d / "T" / "view2.txt").string());
  ASSERT_TRUE(T.ok()) << T.error().message;
  const double yaw = Eigen::AngleAxisd(Eigen::Matrix3d(T->topLeftCorner<3, 3>())).angle() * 180 / M_PI;
  EXPECT_NEAR(yaw, 30.0, 1.0);
}

TEST(CliMerge, ScanThatDoesNotOverlapIsLeftOut) {
  const fs::path d = temp_dir("apart");
  const std::vector<std::string> views = write_views(d, {0, -30});
  ASSERT_EQ(views.size(), 2u);
  // The second view's start put 400 mm to the side: nothing within the ICP's reach.
  auto start = read_transform((d / "init" / "view1.txt").string());
  ASSERT_TRUE(start.ok());
  Eigen::Matrix4d far = *start;
  far(0, 3) += 400;
  ASSERT_TRUE(write_transform((d / "far.txt").string(), far).ok());
  const std::string merged = (d / "merged.ply").string();
  const CliRun r =
      run_cli("merge " + views[0] + " " + views[1] + " --units mm --init 2:" + (d / "far.txt").string() +
              " --out " + merged + " --report " + (d / "r.json").string());
  EXPECT_EQ(r.exit_code, 2) << r.out;
  EXPECT_NE(r.out.find("view1.ply: LEFT OUT: not registered"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("nothing written"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(merged));
  EXPECT_NE(read_text((d / "r.json").string()).find("\"merged\": false"), std::string::npos);
}
