// `meshreel repair` as a user runs it.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "../core/repair/test_shapes.h"
#include "meshreel/boundary_loops.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/point_file.h"
#include "cli_support.h"

namespace fs = std::filesystem;
using namespace meshreel;

namespace {

using meshreel::cli_test::CliRun;
using meshreel::cli_test::run_cli;
fs::path temp_dir(const std::string& name) { return meshreel::cli_test::fresh_temp_dir("meshreel_repair_cli_", name); }

}  // namespace

TEST(CliRepair, HelpAndUsageErrors) {
  const CliRun help = run_cli("repair --help");
  EXPECT_EQ(help.exit_code, 0);
  EXPECT_NE(help.out.find("usage: meshreel repair"), std::string::npos);
  const CliRun nothing = run_cli("repair a.obj b.obj");
  EXPECT_EQ(nothing.exit_code, 1);
  EXPECT_NE(nothing.out.find("nothing to do"), std::string::npos);
}

TEST(CliRepair, FillsHolesOfAMesh) {
  const fs::path d = temp_dir("fill");
  Mesh open = test::cut_cap(test::cut_cap(test::icosphere(60.0, 4), {0, 0, 1}, 0.4), {0, 1, 0}, 0.3);
  ASSERT_TRUE(write_mesh((d / "open.obj").string(), open).ok());
  const CliRun r = run_cli("repair " + (d / "open.obj").string() + " " + (d / "closed.ply").string() +
                        " --units mm --fill-holes 200 --smooth 2");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("2 found, 2 filled"), std::string::npos) << r.out;
  ReadMeshParams rp;
  rp.units = Unit::Millimetre;
  auto back = read_mesh((d / "closed.ply").string(), rp);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(count_boundary_edges(back->mesh.F), 0);
  EXPECT_GT(back->mesh.F.rows(), open.F.rows());
}

TEST(CliRepair, PoissonFromAPointFileWithConfidence) {
  const fs::path d = temp_dir("poisson");
  PointCloud c;
  test::sphere_points(4000, 50.0, {{0, 0, 1}}, 0.3, c.P, c.N);
  c.N.resize(0, 3);  // a raw dump: positions and confidence only
  c.confidence = VectorXf::Ones(c.P.rows());
  ASSERT_TRUE(write_point_file((d / "scan.xyzcb").string(), c).ok());
  const CliRun r = run_cli("repair " + (d / "scan.xyzcb").string() + " " + (d / "surface.obj").string() +
                        " --units mm --poisson-depth 6 --trim 0 --orient consistent --viewpoint 0,0,400 --threads 1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("normals: estimated"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("0 boundary edges"), std::string::npos) << r.out;
}

TEST(CliRepair, MalformedPointFileNamesFileAndLine) {
  const fs::path d = temp_dir("bad");
  std::ofstream(d / "bad.xyzc") << "1 2 3 1\n4 5 six 1\n";
  const CliRun r = run_cli("repair " + (d / "bad.xyzc").string() + " " + (d / "o.ply").string() + " --poisson-depth 6");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("bad.xyzc:2"), std::string::npos) << r.out;
  EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  EXPECT_FALSE(fs::exists(d / "o.ply"));
}
