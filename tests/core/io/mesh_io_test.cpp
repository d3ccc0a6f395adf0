#include "meshreel/io/mesh_io.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "meshreel/io/obj.h"
#include "meshreel/io/ply.h"
#include "meshreel/mesh.h"
#include "test_support.h"

namespace meshreel {
namespace {

using ::meshreel::test_support::TempDir;
using ::meshreel::test_support::read_text;
using ::meshreel::test_support::write_bytes;
using ::meshreel::test_support::write_text;

namespace fs = std::filesystem;

template <class A, class B>
void expect_exact(const A& a, const B& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      ASSERT_EQ(a(i, j), b(i, j)) << what << " differs at (" << i << ", " << j
                                  << "): " << std::setprecision(9) << a(i, j) << " vs " << b(i, j);
}

// A triangle whose largest side is `extent` file units.
std::string triangle_obj(double extent) {
  std::ostringstream s;
  s.precision(9);
  s << "v 0 0 0\nv " << extent << " 0 0\nv 0 " << extent / 2 << " 0\nf 1 2 3\n";
  return s.str();
}

TEST(FormatFromPath, ByExtensionCaseInsensitive) {
  EXPECT_EQ(format_from_path("a.obj"), MeshFormat::Obj);
  EXPECT_EQ(format_from_path("/x/y/A.OBJ"), MeshFormat::Obj);
  EXPECT_EQ(format_from_path("scan.ply"), MeshFormat::Ply);
  EXPECT_EQ(format_from_path("scan.PlY"), MeshFormat::Ply);
  EXPECT_EQ(format_from_path("fox.glb"), MeshFormat::Gltf);
  EXPECT_EQ(format_from_path("fox.gltf"), MeshFormat::Gltf);
  EXPECT_EQ(format_from_path("fox.GLTF"), MeshFormat::Gltf);
  EXPECT_EQ(format_from_path("mesh.stl"), MeshFormat::Unknown);
  EXPECT_EQ(format_from_path("obj"), MeshFormat::Unknown);
  EXPECT_EQ(format_from_path("dir.obj/mesh"), MeshFormat::Unknown);
  EXPECT_EQ(format_from_path(""), MeshFormat::Unknown);
}

TEST(FormatName, NonEmptyAndDistinct) {
  const std::string obj = format_name(MeshFormat::Obj), ply = format_name(MeshFormat::Ply),
                    gltf = format_name(MeshFormat::Gltf);
  EXPECT_FALSE(obj.empty());
  EXPECT_NE(obj, ply);
  EXPECT_NE(ply, gltf);
  EXPECT_NE(obj, gltf);
}

struct GuessCase {
  double extent;
  Unit expected;
  double factor;
};

class ReadMeshGuess : public testing::TestWithParam<GuessCase> {};

TEST_P(ReadMeshGuess, ScalesToMillimetres) {
  TempDir dir;
  const std::string path = dir.file("head.obj");
  write_text(path, triangle_obj(GetParam().extent));
  auto raw = read_obj(path);
  ASSERT_TRUE(raw.ok()) << raw.error().message;
  auto r = read_mesh(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->format, MeshFormat::Obj);
  EXPECT_TRUE(r->unit_was_guessed);
  EXPECT_EQ(r->file_unit, GetParam().expected);
  EXPECT_EQ(r->guess.unit, GetParam().expected);
  EXPECT_NEAR(r->guess.extent_in_file_units, GetParam().extent, 1e-6 * GetParam().extent);
  EXPECT_NEAR(r->guess.extent_mm, 250.0, 1e-3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(r->mesh.V(i, j), raw->V(i, j) * GetParam().factor, 1e-4) << i << "," << j;
  EXPECT_NEAR(bounding_box(r->mesh.V).largest_extent(), 250.0f, 1e-3f);
}

INSTANTIATE_TEST_SUITE_P(Units, ReadMeshGuess,
                         testing::Values(GuessCase{0.25, Unit::Metre, 1000.0},
                                         GuessCase{25.0, Unit::Centimetre, 10.0},
                                         GuessCase{250.0, Unit::Millimetre, 1.0}));

TEST(ReadMesh, ExplicitUnitsOverrideTheGuess) {
  TempDir dir;
  const std::string path = dir.file("room.obj");
  write_text(path, triangle_obj(0.25));  // looks like a head in metres
  ReadMeshParams params;
  params.units = Unit::Centimetre;
  auto r = read_mesh(path, params);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->unit_was_guessed);
  EXPECT_EQ(r->file_unit, Unit::Centimetre);
  EXPECT_EQ(r->guess.unit, Unit::Metre);  // still reported
  EXPECT_NEAR(r->mesh.V(1, 0), 2.5f, 1e-6f);
  EXPECT_NEAR(r->mesh.V(2, 1), 1.25f, 1e-6f);
}

// Scans and unstabilised tracked frames say in their header that they are in a depth camera's frame, so a
// viewer can turn them upright; the coordinates are written as they are, and files without it read as not.
TEST(ReadMesh, DepthCameraFrameMarkerRoundTrips) {
  TempDir dir;
  Mesh m;
  m.V.resize(3, 3);
  m.V << 0, 0, 800, 10, 0, 800, 0, 10, 800;
  m.F.resize(1, 3);
  m.F << 0, 1, 2;
  for (const char* name : {"scan.obj", "scan.ply"}) {
    WriteMeshParams wp;
    wp.depth_camera_frame = true;
    ASSERT_TRUE(write_mesh(dir.file(name), m, wp).ok());
    EXPECT_TRUE(file_in_depth_camera_frame(dir.file(name))) << name;
    ReadMeshParams rp;
    rp.units = Unit::Millimetre;
    auto r = read_mesh(dir.file(name), rp);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_TRUE(r->depth_camera_frame) << name;
    EXPECT_EQ(r->mesh.V, m.V) << name << ": the coordinates as the sensor gave them";
    const std::string plain = std::string("plain_") + name;
    ASSERT_TRUE(write_mesh(dir.file(plain), m).ok());
    auto q = read_mesh(dir.file(plain), rp);
    ASSERT_TRUE(q.ok());
    EXPECT_FALSE(q->depth_camera_frame) << plain;
  }
  EXPECT_FALSE(file_in_depth_camera_frame(dir.file("missing.obj")));
}

TEST(ReadMesh, ExplicitMillimetresLeavesNumbersAlone) {
  TempDir dir;
  const std::string path = dir.file("mm.obj");
  write_text(path, triangle_obj(0.25));
  ReadMeshParams params;
  params.units = Unit::Millimetre;
  auto r = read_mesh(path, params);
  ASSERT_TRUE(r.ok()) << r.error().message;
  auto raw = read_obj(path);
  ASSERT_TRUE(raw.ok());
  expect_exact(r->mesh.V, raw->V, "V");
}

TEST(ReadMesh, ReadsPlyByExtension) {
  TempDir dir;
  const std::string path = dir.file("scan.ply");
  write_text(path,
             "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
             "end_header\n0 0 0\n20 0 0\n0 10 0\n");
  auto r = read_mesh(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->format, MeshFormat::Ply);
  EXPECT_EQ(r->file_unit, Unit::Centimetre);
  EXPECT_FLOAT_EQ(r->mesh.V(1, 0), 200.0f);
}

TEST(ReadMesh, UnknownExtensionIsAnError) {
  TempDir dir;
  const std::string path = dir.file("mesh.stl");
  write_text(path, "solid x\nendsolid x\n");
  auto r = read_mesh(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("mesh.stl"), std::string::npos) << r.error().message;
}

Mesh sample_mesh_mm() {
  Mesh m;
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(-150.0f, 150.0f);
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i)
    for (int j = 0; j < 3; ++j) m.V(i, j) = pos(rng);
  m.F.resize(4, 3);
  m.F << 0, 1, 2, 2, 3, 4, 4, 5, 6, 6, 7, 0;
  m.source_polygon_count = 4;
  return m;
}

TEST(WriteMesh, WritesInTheRequestedUnit) {
  TempDir dir;
  const Mesh m = sample_mesh_mm();
  for (const char* name : {"out.obj", "out.ply"}) {
    SCOPED_TRACE(name);
    const std::string path = dir.file(name);
    WriteMeshParams params;
    params.units = Unit::Metre;
    ASSERT_TRUE(write_mesh(path, m, params).ok());
    ReadMeshParams rp;
    rp.units = Unit::Millimetre;  // read the numbers as stored
    auto r = read_mesh(path, rp);
    ASSERT_TRUE(r.ok()) << r.error().message;
    ASSERT_EQ(r->mesh.num_vertices(), 8);
    for (int i = 0; i < 8; ++i)
      for (int j = 0; j < 3; ++j) EXPECT_NEAR(r->mesh.V(i, j), m.V(i, j) / 1000.0f, 1e-6f);
    expect_exact(r->mesh.F, m.F, "F");
  }
}

TEST(WriteMesh, MillimetresAreWrittenExactly) {
  TempDir dir;
  const Mesh m = sample_mesh_mm();
  for (const char* name : {"mm.obj", "mm.ply"}) {
    SCOPED_TRACE(name);
    const std::string path = dir.file(name);
    ASSERT_TRUE(write_mesh(path, m).ok());
    ReadMeshParams rp;
    rp.units = Unit::Millimetre;
    auto r = read_mesh(path, rp);
    ASSERT_TRUE(r.ok()) << r.error().message;
    expect_exact(r->mesh.V, m.V, "V");
  }
}

TEST(WriteMesh, DoesNotChangeTheCallersMesh) {
  TempDir dir;
  const Mesh m = sample_mesh_mm();
  Mesh copy = m;
  WriteMeshParams params;
  params.units = Unit::Centimetre;
  ASSERT_TRUE(write_mesh(dir.file("c.obj"), copy, params).ok());
  expect_exact(copy.V, m.V, "V");
}

TEST(WriteMesh, PlyAsciiFlag) {
  TempDir dir;
  WriteMeshParams params;
  params.ply_ascii = true;
  ASSERT_TRUE(write_mesh(dir.file("a.ply"), sample_mesh_mm(), params).ok());
  EXPECT_NE(read_text(dir.file("a.ply")).find("format ascii 1.0"), std::string::npos);
  params.ply_ascii = false;
  ASSERT_TRUE(write_mesh(dir.file("b.ply"), sample_mesh_mm(), params).ok());
  EXPECT_EQ(read_text(dir.file("b.ply")).find("format ascii 1.0"), std::string::npos);
}

// .glb is written (prepare_model_test.cpp reads one back); text glTF and unknown types are not.
TEST(WriteMesh, GltfTextAndUnknownExtensionsAreRefused) {
  TempDir dir;
  for (const char* name : {"x.gltf", "x.stl", "noext"}) {
    SCOPED_TRACE(name);
    const Status s = write_mesh(dir.file(name), sample_mesh_mm());
    EXPECT_FALSE(s.ok());
    EXPECT_FALSE(fs::exists(dir.file(name)));
  }
}

// Equal, or the neighbouring float: x -> x * 10 -> / 10 in float cannot be the identity for every x (where
// 10x has a coarser grid than x, two inputs meet), so one ulp is the best any implementation can promise.
void expect_within_one_ulp(const MatrixX3f& a, const MatrixX3f& b, const char* what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  int64_t inexact = 0;
  for (Eigen::Index i = 0; i < a.rows(); ++i)
    for (Eigen::Index j = 0; j < 3; ++j) {
      const float x = b(i, j), y = a(i, j);
      inexact += x != y;
      ASSERT_TRUE(x == y || y == std::nextafter(x, INFINITY) || y == std::nextafter(x, -INFINITY))
          << what << " (" << i << ", " << j << "): " << y << " instead of " << x << " (more than one ulp)";
    }
  testing::Test::RecordProperty("inexact_coordinates", static_cast<int>(inexact));
}

// The promise of the unit override: read a centimetre file, write it back in centimetres, and every number
// comes back as it was (to the last float bit where the maths allows it), even though the mesh went through
// millimetres in between.
void expect_unit_round_trip(const std::string& source, Unit unit, const std::string& out_path) {
  auto original = read_obj(source);
  ASSERT_TRUE(original.ok()) << original.error().message;
  ReadMeshParams rp;
  rp.units = unit;
  auto imported = read_mesh(source, rp);
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  WriteMeshParams wp;
  wp.units = unit;
  ASSERT_TRUE(write_mesh(out_path, imported->mesh, wp).ok());
  auto back = read_obj(out_path);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_within_one_ulp(back->V, original->V, "V");
  expect_exact(back->F, original->F, "F");
  if (original->has_uvs()) {
    expect_exact(back->UV, original->UV, "UV");
    expect_exact(back->FUV, original->FUV, "FUV");
  }
}

TEST(WriteMesh, CentimetreRoundTripNeverRescales) {
  TempDir dir;
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> pos(-20.0f, 20.0f);
  std::ostringstream s;
  s.precision(9);
  for (int i = 0; i < 2000; ++i) s << "v " << pos(rng) << ' ' << pos(rng) << ' ' << pos(rng) << '\n';
  s << "v 12.4162 -19.3084 9.23216\nv 0.1 0.3 0.7\n";
  for (int i = 0; i + 2 < 2002; i += 3) s << "f " << i + 1 << ' ' << i + 2 << ' ' << i + 3 << '\n';
  write_text(dir.file("cm.obj"), s.str());
  expect_unit_round_trip(dir.file("cm.obj"), Unit::Centimetre, dir.file("cm_out.obj"));
}

TEST(WriteMesh, MetreRoundTripNeverRescales) {
  TempDir dir;
  std::mt19937 rng(4);
  std::uniform_real_distribution<float> pos(-0.2f, 0.2f);
  std::ostringstream s;
  s.precision(9);
  for (int i = 0; i < 2001; ++i) s << "v " << pos(rng) << ' ' << pos(rng) << ' ' << pos(rng) << '\n';
  for (int i = 0; i + 2 < 2001; i += 3) s << "f " << i + 1 << ' ' << i + 2 << ' ' << i + 3 << '\n';
  write_text(dir.file("m.obj"), s.str());
  expect_unit_round_trip(dir.file("m.obj"), Unit::Metre, dir.file("m_out.obj"));
}

// Files big enough for a reader to report progress more than once (the PLY reader reports every 65,536
// elements).
std::string big_obj(int n) {
  std::ostringstream s;
  for (int i = 0; i < n; ++i) s << "v " << i * 0.001 << " " << (i % 97) * 0.01 << " 0.5\n";
  for (int i = 0; i + 2 < n; i += 3) s << "f " << i + 1 << " " << i + 2 << " " << i + 3 << "\n";
  return s.str();
}

std::string big_ply(int n) {
  std::ostringstream s;
  s << "ply\nformat ascii 1.0\nelement vertex " << n
    << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (int i = 0; i < n; ++i) s << i * 0.001 << " " << (i % 97) * 0.01 << " 0.5\n";
  return s.str();
}

TEST(ReadMesh, ProgressIsReportedInOrderWithinZeroToOne) {
  TempDir dir;
  write_text(dir.file("big.obj"), big_obj(60000));
  write_text(dir.file("big.ply"), big_ply(140000));
  for (const char* name : {"big.obj", "big.ply"}) {
    SCOPED_TRACE(name);
    std::vector<double> fractions;
    ReadMeshParams params;
    params.progress = [&](double f, std::string_view) {
      fractions.push_back(f);
      return true;
    };
    auto r = read_mesh(dir.file(name), params);
    ASSERT_TRUE(r.ok()) << r.error().message;
    EXPECT_EQ(r->mesh.num_vertices(), std::string(name) == "big.obj" ? 60000 : 140000);
    ASSERT_FALSE(fractions.empty());
    for (size_t i = 0; i < fractions.size(); ++i) {
      EXPECT_GE(fractions[i], 0.0);
      EXPECT_LE(fractions[i], 1.0);
      if (i > 0) {
        EXPECT_GE(fractions[i], fractions[i - 1]);
      }
    }
  }
}

TEST(ReadMesh, ProgressReturningFalseCancels) {
  TempDir dir;
  write_text(dir.file("big.obj"), big_obj(60000));
  write_text(dir.file("big.ply"), big_ply(140000));
  for (const char* name : {"big.obj", "big.ply"}) {
    SCOPED_TRACE(name);
    int calls = 0;
    ReadMeshParams params;
    params.progress = [&](double, std::string_view) {
      ++calls;
      return false;
    };
    auto r = read_mesh(dir.file(name), params);
    ASSERT_FALSE(r.ok());
    EXPECT_GE(calls, 1);
    EXPECT_NE(r.error().message.find(name), std::string::npos) << r.error().message;
  }
  // The format readers themselves honour it too.
  ObjReadParams op;
  op.progress = [](double, std::string_view) { return false; };
  EXPECT_FALSE(read_obj(dir.file("big.obj"), op).ok());
  EXPECT_FALSE(read_ply(dir.file("big.ply"), [](double, std::string_view) { return false; }).ok());
}

TEST(MeshIoRealData, IctHeadGuessedAsCentimetres) {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "ict-facekit" / "generic_neutral_mesh.obj";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found at " << path;
  auto r = read_mesh(path.string());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->format, MeshFormat::Obj);
  EXPECT_TRUE(r->unit_was_guessed);
  EXPECT_EQ(r->file_unit, Unit::Centimetre);
  EXPECT_EQ(r->mesh.num_vertices(), 26719);
  EXPECT_EQ(r->mesh.source_polygon_count, 26384);
  EXPECT_TRUE(r->mesh.has_uvs());
  EXPECT_EQ(r->mesh.UV.rows(), 28911);
  // 33.8 cm across.
  EXPECT_NEAR(r->guess.extent_in_file_units, 33.8131, 1e-3);
  EXPECT_NEAR(bounding_box(r->mesh.V).largest_extent(), 338.131f, 0.01f);
}

TEST(MeshIoRealData, IctHeadCentimetreRoundTripNeverRescales) {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "ict-facekit" / "generic_neutral_mesh.obj";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found at " << path;
  TempDir dir;
  expect_unit_round_trip(path.string(), Unit::Centimetre, dir.file("ict_cm.obj"));
}

}  // namespace
}  // namespace meshreel
