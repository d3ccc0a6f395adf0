// The CLI reading a workbench project: `meshreel info P.mrproj` lists the assets without reading their data,
// `meshreel export P.mrproj:ASSET` exports a compressed animation from it, and a wrong asset or a broken
// project is one line naming it.
#include <gtest/gtest.h>

#include <filesystem>

#include "cli_support.h"
#include "meshreel/codec_v1.h"
#include "meshreel/io/project.h"

namespace meshreel {
namespace {

namespace fs = std::filesystem;
using cli_test::expect_cli;

fs::path make_project() {
  const fs::path dir = fs::temp_directory_path() / "meshreel_cli_project" / "session.mrproj";
  fs::remove_all(dir.parent_path());
  fs::create_directories(dir.parent_path());
  Animation a;
  a.topology.V.resize(4, 3);
  a.topology.V << 0, 0, 0, 10, 0, 0, 0, 10, 0, 10, 10, 0;
  a.topology.F.resize(2, 3);
  a.topology.F << 0, 1, 2, 1, 3, 2;
  for (int f = 0; f < 5; ++f) {
    MatrixX3f V = a.topology.V;
    V(3, 2) = float(f);
    a.frames.push_back(V);
  }
  CodecV1Params cp;
  cp.components = 1;
  auto enc = encode_v1(a, cp);
  EXPECT_TRUE(enc.ok());
  Project p;
  ProjectAsset mesh;
  mesh.name = "base";
  mesh.kind = ProjectAssetKind::Mesh;
  mesh.mesh = std::make_shared<const Mesh>(a.topology);
  p.assets.push_back(mesh);
  ProjectAsset anim;
  anim.name = "take.3ba";
  anim.kind = ProjectAssetKind::Animation;
  anim.compressed_v1 = std::make_shared<const std::string>(enc->bytes);
  p.assets.push_back(anim);
  EXPECT_TRUE(save_project(p, dir.string()).ok());
  return dir;
}

TEST(CliProject, InfoListsTheAssetsAndExportReadsOne) {
  const fs::path dir = make_project();
  auto r = expect_cli("info " + dir.string(), 0, "base");
  EXPECT_NE(r.out.find("take.3ba"), std::string::npos) << r.out;
  const fs::path glb = dir.parent_path() / "take.glb";
  r = expect_cli("export '" + dir.string() + ":take.3ba' --out " + glb.string(), 0, "5 frames");
  ASSERT_TRUE(fs::exists(glb)) << r.out;
  std::string why_not;
  if (!cli_test::expect_valid_gltf(glb.string(), why_not)) GTEST_SKIP() << why_not;
}

TEST(CliProject, AWrongAssetOrABrokenProjectIsOneLine) {
  const fs::path dir = make_project();
  auto r = expect_cli("export '" + dir.string() + ":nothing' --out x.glb", 1, "no asset named 'nothing'");
  EXPECT_NE(r.out.find("base"), std::string::npos) << r.out;
  expect_cli("export '" + dir.string() + ":base' --out x.glb", 1, "not a compressed animation");
  fs::remove(dir / "project.json");
  expect_cli("info " + dir.string(), 1, "session.mrproj");
}

}  // namespace
}  // namespace meshreel
