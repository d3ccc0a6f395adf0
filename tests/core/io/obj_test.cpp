#include "meshreel/io/obj.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>

#include "meshreel/mesh.h"
#include "test_support.h"

namespace meshreel {
namespace {

using ::meshreel::test_support::TempDir;
using ::meshreel::test_support::read_text;
using ::meshreel::test_support::write_bytes;
using ::meshreel::test_support::write_text;

namespace fs = std::filesystem;

Expected<Mesh> read_obj_text(const TempDir& dir, const std::string& name, const std::string& text,
                             const ObjReadParams& params = {}) {
  const std::string path = dir.file(name);
  write_text(path, text);
  return read_obj(path, params);
}

template <class A, class B>
void expect_exact(const A& a, const B& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      ASSERT_EQ(a(i, j), b(i, j)) << what << " differs at (" << i << ", " << j
                                  << "): " << std::setprecision(9) << a(i, j) << " vs " << b(i, j);
}

// A mesh whose values need all 9 significant digits, with UVs indexed apart from the vertices.
Mesh awkward_mesh() {
  Mesh m;
  std::mt19937 rng(1234);
  std::uniform_real_distribution<float> pos(-300.0f, 300.0f);
  m.V.resize(6, 3);
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j) m.V(i, j) = pos(rng);
  m.V(0, 0) = 1.0f / 3.0f;
  m.V(0, 1) = 0.1f;
  m.V(0, 2) = 1e-7f;
  m.V(1, 0) = 16777215.0f;
  m.V(1, 1) = -123456.789f;
  m.V(1, 2) = 3.4e-20f;
  m.F.resize(4, 3);
  m.F << 0, 1, 2,  //
      0, 2, 3,     //
      3, 2, 4,     //
      4, 5, 3;
  m.UV.resize(7, 2);
  std::uniform_real_distribution<float> uv(0.0f, 1.0f);
  for (int i = 0; i < 7; ++i) m.UV.row(i) << uv(rng), uv(rng);
  m.FUV.resize(4, 3);
  m.FUV << 6, 5, 4,  //
      3, 2, 1,       //
      0, 1, 2,       //
      3, 4, 6;
  m.N.resize(6, 3);
  for (int i = 0; i < 6; ++i) {
    Eigen::Vector3f n(pos(rng), pos(rng), pos(rng));
    m.N.row(i) = n.normalized().transpose();
  }
  m.source_polygon_count = 4;
  return m;
}

TEST(ObjRoundTrip, PreservesOrderCountsAndValuesExactly) {
  TempDir dir;
  const Mesh m = awkward_mesh();
  const std::string path = dir.file("awkward.obj");
  ASSERT_TRUE(write_obj(path, m).ok());
  auto r = read_obj(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_exact(r->V, m.V, "V");
  expect_exact(r->F, m.F, "F");
  expect_exact(r->UV, m.UV, "UV");
  expect_exact(r->FUV, m.FUV, "FUV");
  ASSERT_EQ(r->N.rows(), m.N.rows());
  EXPECT_TRUE(r->N.isApprox(m.N, 1e-6f));
  EXPECT_EQ(r->source_polygon_count, 4);
  EXPECT_TRUE(r->has_uvs());
  EXPECT_TRUE(r->has_normals());
  EXPECT_EQ(validate_mesh(*r), "");
}

// Unit normals written with 9 digits read back as the same floats: a reader that renormalises a vertex's
// only normal moves it by an ulp.
TEST(ObjRoundTrip, NormalsSurviveExactly) {
  TempDir dir;
  const Mesh m = awkward_mesh();
  const std::string path = dir.file("normals.obj");
  ASSERT_TRUE(write_obj(path, m).ok());
  auto r = read_obj(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_exact(r->N, m.N, "N");
}

TEST(ObjWrite, UsesNineSignificantDigits) {
  TempDir dir;
  Mesh m;
  m.V.resize(3, 3);
  m.V << 1.0f / 3.0f, 0.1f, 2.0f,  //
      0, 1, 0,                     //
      0, 0, 1;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  const std::string path = dir.file("digits.obj");
  ASSERT_TRUE(write_obj(path, m).ok());
  const std::string text = read_text(path);
  EXPECT_NE(text.find("0.333333343"), std::string::npos) << text;
  EXPECT_NE(text.find("0.100000001"), std::string::npos) << text;
}

TEST(ObjWrite, FewerDigitsWhenAsked) {
  TempDir dir;
  Mesh m;
  m.V.resize(3, 3);
  m.V << 1.0f / 3.0f, 0, 0, 0, 1, 0, 0, 0, 1;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  ObjWriteParams params;
  params.significant_digits = 4;
  const std::string path = dir.file("digits4.obj");
  ASSERT_TRUE(write_obj(path, m, params).ok());
  const std::string text = read_text(path);
  EXPECT_NE(text.find("0.3333"), std::string::npos) << text;
  EXPECT_EQ(text.find("0.33333"), std::string::npos) << text;
}

TEST(ObjRoundTrip, PointSetWithoutFaces) {
  TempDir dir;
  Mesh m;
  m.V = MatrixX3f::Random(5, 3);
  const std::string path = dir.file("points.obj");
  ASSERT_TRUE(write_obj(path, m).ok());
  auto r = read_obj(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_exact(r->V, m.V, "V");
  EXPECT_EQ(r->num_faces(), 0);
}

TEST(ObjRead, TrianglesOnlyV) {
  TempDir dir;
  auto r = read_obj_text(dir, "tri.obj",
                         "# comment\n"
                         "o thing\n"
                         "v 1 2 3\n"
                         "v 4 5 6\n"
                         "v 7 8 9.5\n"
                         "g group\n"
                         "s off\n"
                         "f 1 2 3\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_vertices(), 3);
  ASSERT_EQ(r->num_faces(), 1);
  EXPECT_EQ(Eigen::Vector3f(r->V.row(2)), Eigen::Vector3f(7, 8, 9.5f));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(r->source_polygon_count, 1);
  EXPECT_FALSE(r->has_uvs());
  EXPECT_FALSE(r->has_normals());
}

TEST(ObjRead, QuadBecomesTwoTriangles) {
  TempDir dir;
  auto r = read_obj_text(dir, "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 2);
  EXPECT_EQ(r->source_polygon_count, 1);
  // Fan from the first corner keeps the winding.
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(1)), Eigen::Vector3i(0, 2, 3));
}

TEST(ObjRead, PentagonBecomesThreeTriangles) {
  TempDir dir;
  auto r =
      read_obj_text(dir, "penta.obj", "v 0 0 0\nv 2 0 0\nv 3 1 0\nv 1 2 0\nv -1 1 0\nf 1 2 3 4 5\nf 1 2 3\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 4);
  EXPECT_EQ(r->source_polygon_count, 2);
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(1)), Eigen::Vector3i(0, 2, 3));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(2)), Eigen::Vector3i(0, 3, 4));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(3)), Eigen::Vector3i(0, 1, 2));
}

TEST(ObjRead, NegativeIndicesAreRelativeToVerticesSoFar) {
  TempDir dir;
  auto r = read_obj_text(dir, "neg.obj",
                         "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                         "f -3 -2 -1\n"
                         "v 5 5 5\n"
                         "f -1 -3 -2\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 2);
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(1)), Eigen::Vector3i(3, 1, 2));
}

TEST(ObjRead, NegativeUvAndNormalIndices) {
  TempDir dir;
  auto r = read_obj_text(dir, "negall.obj",
                         "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                         "vt 0 0\nvt 1 0\nvt 0 1\n"
                         "vn 0 0 1\n"
                         "f -3/-3/-1 -2/-2/-1 -1/-1/-1\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_uvs());
  EXPECT_EQ(Eigen::Vector3i(r->FUV.row(0)), Eigen::Vector3i(0, 1, 2));
  ASSERT_TRUE(r->has_normals());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(Eigen::Vector3f(r->N.row(i)), Eigen::Vector3f(0, 0, 1));
}

TEST(ObjRead, VertexSlashSlashNormalForm) {
  TempDir dir;
  auto r = read_obj_text(dir, "vvn.obj",
                         "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
                         "vn 1 0 0\nvn 0 1 0\nvn 0 0 1\n"
                         "f 1//3 2//2 3//1\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 1);
  EXPECT_FALSE(r->has_uvs());
  ASSERT_TRUE(r->has_normals());
  EXPECT_EQ(Eigen::Vector3f(r->N.row(0)), Eigen::Vector3f(0, 0, 1));
  EXPECT_EQ(Eigen::Vector3f(r->N.row(1)), Eigen::Vector3f(0, 1, 0));
  EXPECT_EQ(Eigen::Vector3f(r->N.row(2)), Eigen::Vector3f(1, 0, 0));
}

TEST(ObjRead, VertexSlashUvFormWithOwnIndices) {
  TempDir dir;
  // Two triangles sharing an edge in space with a UV seam: UV indices differ from vertex indices.
  auto r = read_obj_text(dir, "vvt.obj",
                         "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                         "vt 0.0 0.0\nvt 0.5 0.0\nvt 0.5 0.5\nvt 0.75 0.75\nvt 1.0 1.0\nvt 0.75 1.0\n"
                         "f 1/1 2/2 3/3\n"
                         "f 1/4 3/5 4/6\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_uvs());
  EXPECT_EQ(r->UV.rows(), 6);
  EXPECT_EQ(r->num_vertices(), 4);
  EXPECT_EQ(Eigen::Vector3i(r->FUV.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(Eigen::Vector3i(r->FUV.row(1)), Eigen::Vector3i(3, 4, 5));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(1)), Eigen::Vector3i(0, 2, 3));
  EXPECT_FLOAT_EQ(r->UV(4, 0), 1.0f);
  EXPECT_FLOAT_EQ(r->UV(3, 1), 0.75f);
}

TEST(ObjRead, QuadUvsFollowTriangulation) {
  TempDir dir;
  auto r = read_obj_text(dir, "quaduv.obj",
                         "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                         "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
                         "vn 0 0 1\n"
                         "f 1/4/1 2/3/1 3/2/1 4/1/1\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 2);
  ASSERT_TRUE(r->has_uvs());
  EXPECT_EQ(Eigen::Vector3i(r->FUV.row(0)), Eigen::Vector3i(3, 2, 1));
  EXPECT_EQ(Eigen::Vector3i(r->FUV.row(1)), Eigen::Vector3i(3, 1, 0));
  EXPECT_TRUE(r->has_normals());
}

TEST(ObjRead, ThreeComponentUvsAndFourComponentPositionsAreAccepted) {
  TempDir dir;
  auto r = read_obj_text(dir, "w.obj",
                         "v 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\n"
                         "vt 0.25 0.5 0\nvt 1 0 0\nvt 0 1 0\n"
                         "f 1/1 2/2 3/3\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_vertices(), 3);
  ASSERT_TRUE(r->has_uvs());
  EXPECT_FLOAT_EQ(r->UV(0, 0), 0.25f);
  EXPECT_FLOAT_EQ(r->UV(0, 1), 0.5f);
}

TEST(ObjRead, WindowsLineEndingsAndExtraSpaces) {
  TempDir dir;
  auto r = read_obj_text(dir, "crlf.obj", "v  0 0 0\r\nv 1  0 0\r\nv\t0 1 0\r\nf 1 2 3 \r\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_vertices(), 3);
  EXPECT_EQ(r->num_faces(), 1);
  EXPECT_FLOAT_EQ(r->V(1, 0), 1.0f);
}

TEST(ObjRead, MaterialTextureResolvedRelativeToObjFolder) {
  TempDir dir;
  const std::string sub = (dir.path() / "model").string();
  write_text(sub + "/textures/skin.png", "not really a png");
  write_text(sub + "/head.mtl",
             "newmtl skin\n"
             "Kd 0.25 0.5 0.75\n"
             "map_Kd textures/skin.png\n");
  write_text(sub + "/head.obj",
             "mtllib head.mtl\n"
             "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
             "vt 0 0\nvt 1 0\nvt 0 1\n"
             "usemtl skin\n"
             "f 1/1 2/2 3/3\n");
  auto r = read_obj(sub + "/head.obj");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->material.name, "skin");
  ASSERT_FALSE(r->material.texture_path.empty());
  ASSERT_TRUE(fs::exists(r->material.texture_path)) << r->material.texture_path;
  EXPECT_TRUE(fs::equivalent(r->material.texture_path, sub + "/textures/skin.png"))
      << r->material.texture_path;
  EXPECT_FLOAT_EQ(r->material.diffuse.x(), 0.25f);
  EXPECT_FLOAT_EQ(r->material.diffuse.y(), 0.5f);
  EXPECT_FLOAT_EQ(r->material.diffuse.z(), 0.75f);
}

TEST(ObjRead, MaterialIgnoredWhenNotAsked) {
  TempDir dir;
  write_text(dir.file("tex.png"), "x");
  write_text(dir.file("m.mtl"), "newmtl a\nmap_Kd tex.png\n");
  ObjReadParams params;
  params.read_material = false;
  auto r =
      read_obj_text(dir, "m.obj", "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n", params);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->material.texture_path.empty());
}

TEST(ObjRead, MissingMtlFileIsNotFatal) {
  TempDir dir;
  auto r = read_obj_text(dir, "nomtl.obj", "mtllib gone.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl x\nf 1 2 3\n");
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_faces(), 1);
  EXPECT_TRUE(r->material.texture_path.empty());
}

TEST(ObjRead, TinyAssetFromTestDataDir) {
  const std::string path = std::string(MESHREEL_TEST_DATA_DIR) + "/obj/textured_quad.obj";
  ASSERT_TRUE(fs::exists(path)) << path;
  auto r = read_obj(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_vertices(), 4);
  EXPECT_EQ(r->num_faces(), 2);
  EXPECT_EQ(r->source_polygon_count, 1);
  ASSERT_TRUE(r->has_uvs());
  ASSERT_FALSE(r->material.texture_path.empty());
  EXPECT_TRUE(fs::equivalent(r->material.texture_path,
                             std::string(MESHREEL_TEST_DATA_DIR) + "/obj/textures/checker.png"))
      << r->material.texture_path;
}

TEST(ObjWrite, WritesMtlWithTextureThatReadsBack) {
  TempDir dir;
  write_text(dir.file("tex/albedo.png"), "x");
  Mesh m = awkward_mesh();
  m.material.name = "albedo_mat";
  m.material.texture_path = dir.file("tex/albedo.png");
  ObjWriteParams params;
  params.mtl_name = "out.mtl";
  const std::string path = dir.file("out.obj");
  ASSERT_TRUE(write_obj(path, m, params).ok());
  EXPECT_TRUE(fs::exists(dir.file("out.mtl")));
  auto r = read_obj(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_FALSE(r->material.texture_path.empty());
  EXPECT_TRUE(fs::equivalent(r->material.texture_path, dir.file("tex/albedo.png")))
      << r->material.texture_path;
}

TEST(ObjWrite, FailsIntoMissingFolder) {
  TempDir dir;
  const Status s = write_obj(dir.file("no/such/folder/x.obj"), awkward_mesh());
  EXPECT_FALSE(s.ok());
  if (!s.ok()) {
    EXPECT_NE(s.error().message.find("x.obj"), std::string::npos) << s.error().message;
  }
}

// ICT Face Model, real data: quads and triangles, UVs with their own indices, centimetres.
TEST(ObjRealData, IctNeutralHead) {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "ict-facekit" / "generic_neutral_mesh.obj";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found at " << path;
  auto r = read_obj(path.string());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_vertices(), 26719);
  EXPECT_EQ(r->source_polygon_count, 26384);
  // 25,836 quads and 548 triangles in the file.
  EXPECT_EQ(r->num_faces(), 2 * 25836 + 548);
  ASSERT_TRUE(r->has_uvs());
  EXPECT_EQ(r->UV.rows(), 28911);
  EXPECT_EQ(validate_mesh(*r), "");
  // First line "v" of the file, read in file units (cm).
  const AlignedBox3 box = bounding_box(r->V);
  EXPECT_NEAR(box.min.x(), -12.4162f, 1e-4f);
  EXPECT_NEAR(box.max.y(), 14.5047f, 1e-4f);
}

}  // namespace
}  // namespace meshreel
