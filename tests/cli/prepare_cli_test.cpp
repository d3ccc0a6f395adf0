// `meshreel prepare` as a user runs it: the real head scans end to end (skipped when ../shared/data lacks
// them), the texture travelling with the mesh, and bad input.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli_support.h"
#include "meshreel/io/mesh_io.h"

namespace fs = std::filesystem;
using namespace meshreel;
using meshreel::cli_test::CliRun;
using meshreel::cli_test::expect_cli;

namespace {

fs::path temp_dir(const std::string& name) { return meshreel::cli_test::fresh_temp_dir("meshreel_prepare_cli_", name); }
const std::string kData = std::string(MESHREEL_SHARED_DATA_DIR) + "/photogrammetry";

void write_text(const fs::path& p, const std::string& s) { std::ofstream(p) << s; }

// A unit quad in the xy plane with UVs and a material naming `texture`.
void write_quad_obj(const fs::path& dir, const std::string& texture) {
  write_text(dir / "quad.mtl", "newmtl skin\nKd 1 1 1\nmap_Kd " + texture + "\n");
  write_text(dir / "quad.obj",
             "mtllib quad.mtl\nusemtl skin\nv 0 0 0\nv 100 0 0\nv 100 100 0\nv 0 100 0\nv 300 300 0\nv 301 300 0\n"
             "v 300 301 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\nf 5/1 6/2 7/3\n");
}

}  // namespace

TEST(CliPrepare, LeePerrySmithHeadEndToEnd) {
  const std::string head = kData + "/LeePerrySmith.glb";
  if (!fs::exists(head)) GTEST_SKIP() << head << " is absent (../shared/data)";
  const fs::path d = temp_dir("lps");
  // The scan's ears are 8.55 file units apart (x = -4.276 and 4.276): call that 160 mm.
  const std::string out = (d / "head.glb").string(), report = (d / "r.json").string();
  expect_cli("prepare " + head + " " + out +
                 " --scale-points -4.276,-2.9,-0.6:4.276,-2.9,-0.6 --scale-mm 160 --orient auto --keep-largest"
                 " --decimate 3000 --out-units mm --report " + report,
             0, "decimate:");
  std::ifstream in(report);
  const nlohmann::json r = nlohmann::json::parse(in);
  ASSERT_EQ(r["steps"].size(), 4u) << r.dump(2);
  EXPECT_EQ(r["steps"][0]["step"], "scale");
  EXPECT_NEAR(r["steps"][0]["factor"].get<double>(), 160.0 / 85.53, 0.01);
  EXPECT_EQ(r["steps"][1]["step"], "orient");
  EXPECT_LT(r["steps"][1]["rotation_deg"].get<double>(), 20.0);  // it already faces +z, up +y
  EXPECT_EQ(r["steps"][2]["duplicate_vertices_merged"], 435);     // glTF's split seams, welded
  EXPECT_EQ(r["steps"][3]["step"], "decimate");
  const double err = r["steps"][3]["error_mm"].get<double>();
  EXPECT_GT(err, 0.0);
  EXPECT_LT(err, 2.0);
  auto back = read_mesh(out, {Unit::Millimetre, {}});
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_TRUE(back->mesh.has_uvs());
  const AlignedBox3 box = bounding_box(back->mesh.V);
  EXPECT_NEAR(box.size().x(), 160.0, 2.0);
  // The weld is undone by glTF's one UV per vertex; welded again, the vertex count is the budget's.
  EXPECT_LE(int64_t(r["output"]["vertices"]), 3060);
}

TEST(CliPrepare, ObjTextureTravelsToObjAndGlb) {
  const std::string head = kData + "/lpshead/head.obj";
  if (!fs::exists(head)) GTEST_SKIP() << head << " is absent (../shared/data)";
  const fs::path d = temp_dir("lpshead");
  expect_cli("prepare " + head + " " + (d / "out.obj").string() + " --decimate 2000", 0, "lambertian.jpg");
  EXPECT_TRUE(fs::exists(d / "lambertian.jpg"));
  EXPECT_EQ(fs::file_size(d / "lambertian.jpg"), fs::file_size(kData + "/lpshead/lambertian.jpg"));
  auto obj = read_mesh((d / "out.obj").string(), {});
  ASSERT_TRUE(obj.ok()) << obj.error().message;
  EXPECT_EQ(fs::path(obj->mesh.material.texture_path).filename(), "lambertian.jpg");
  EXPECT_LE(obj->mesh.V.rows(), 2040);

  expect_cli("prepare " + (d / "out.obj").string() + " " + (d / "out.glb").string(), 0, "texture embedded");
  auto glb = read_mesh((d / "out.glb").string(), {});
  ASSERT_TRUE(glb.ok()) << glb.error().message;
  EXPECT_EQ(glb->mesh.material.texture_data.size(), fs::file_size(d / "lambertian.jpg"));

  // And back: the embedded image is written beside the OBJ.
  const fs::path d2 = temp_dir("lpshead_back");
  expect_cli("prepare " + (d / "out.glb").string() + " " + (d2 / "again.obj").string(), 0);
  EXPECT_TRUE(fs::exists(d2 / "again_texture.jpg"));
  EXPECT_NE(cli_test::run_shell("cat " + (d2 / "again.mtl").string()).out.find("map_Kd again_texture.jpg"),
            std::string::npos);
}

TEST(CliPrepare, SmallMeshStepsAndAMissingTexture) {
  const fs::path d = temp_dir("quad");
  write_quad_obj(d, "missing.png");
  const std::string in = (d / "quad.obj").string();
  // A missing texture is a warning naming it; the floater (the small triangle far away) goes.
  const CliRun run = expect_cli("prepare " + in + " " + (d / "out.obj").string() + " --units mm --keep-largest", 0,
                                "missing.png");
  EXPECT_NE(run.out.find("warning"), std::string::npos) << run.out;
  auto out = read_mesh((d / "out.obj").string(), {Unit::Millimetre, {}});
  ASSERT_TRUE(out.ok()) << out.error().message;
  EXPECT_EQ(out->mesh.F.rows(), 2);
  // Points in the input's unit: the same quad read as cm, scaled so its side (1 m) is 50 mm.
  expect_cli("prepare " + in + " " + (d / "half.ply").string() +
                 " --units m --scale-points 0,0,0:100,0,0 --scale-mm 50 --out-units mm --crop-sphere 50,50,0,80",
             0, "crop: 1 of 3 triangles");
  auto half = read_mesh((d / "half.ply").string(), {Unit::Millimetre, {}});
  ASSERT_TRUE(half.ok()) << half.error().message;
  EXPECT_NEAR(bounding_box(half->mesh.V).size().x(), 50.0, 1e-3);
}

TEST(CliPrepare, BadInputSaysWhatIsWrong) {
  const fs::path d = temp_dir("bad");
  write_quad_obj(d, "missing.png");
  const std::string in = (d / "quad.obj").string(), out = (d / "out.obj").string();
  expect_cli("prepare --help", 0, "usage: meshreel prepare");
  expect_cli("prepare " + in + " " + out + " --scale-points 1,2,3:1,2,3 --scale-mm 60", 1, "coincide");
  expect_cli("prepare " + in + " " + out + " --scale-points 1,2,3 --scale-mm 60", 1, "expected 2 points");
  expect_cli("prepare " + in + " " + out + " --scale-points 1,2,3:4,5,6", 1, "go together");
  expect_cli("prepare " + in + " " + out + " --crop-sphere 1000,0,0,1", 1, "removes all");
  expect_cli("prepare " + in + " " + out + " --crop-sphere 1,x,0,1", 1, "not a number: 'x'");
  expect_cli("prepare " + in + " " + out + " --crop-box 0,0,0:0,1,1", 1, "below its second");
  expect_cli("prepare " + in + " " + out + " --decimate 500", 1, "not below");
  expect_cli("prepare " + in + " " + out + " --decimate 1e3", 1, "whole number");
  expect_cli("prepare " + in + " " + out + " --orient sideways", 1, "--orient expects auto");
  expect_cli("prepare " + in + " " + out + " --orient 0,0,0:0,0,0:0,-1,0", 1, "coincide");
  expect_cli("prepare " + in + " " + (d / "out.gltf").string(), 1, ".glb");
  expect_cli("prepare " + (d / "nope.obj").string() + " " + out, 1, "nope.obj");
  EXPECT_FALSE(fs::exists(out));
}
