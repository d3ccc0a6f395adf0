#include "meshreel/io/ply.h"

#include <gtest/gtest.h>

#include <atomic>
#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <random>
#include <sstream>
#include <string>

#include "meshreel/io/mesh_io.h"
#include "meshreel/mesh.h"
#include "test_support.h"

namespace meshreel {
namespace {

using ::meshreel::test_support::TempDir;
using ::meshreel::test_support::read_text;
using ::meshreel::test_support::write_bytes;
using ::meshreel::test_support::write_text;

namespace fs = std::filesystem;

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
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

// Appends values byte by byte in a chosen byte order, independent of the host's.
class Bytes {
 public:
  explicit Bytes(bool big_endian) : big_(big_endian) {}
  Bytes& text(const std::string& s) {
    out_ += s;
    return *this;
  }
  template <class T>
  Bytes& put(T value) {
    unsigned char raw[sizeof(T)];
    std::memcpy(raw, &value, sizeof(T));
    const bool host_big = std::endian::native == std::endian::big;
    if (host_big != big_)
      for (size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(raw[i], raw[sizeof(T) - 1 - i]);
    out_.append(reinterpret_cast<const char*>(raw), sizeof(T));
    return *this;
  }
  const std::string& str() const { return out_; }

 private:
  bool big_;
  std::string out_;
};

Mesh full_mesh() {
  Mesh m;
  std::mt19937 rng(99);
  std::uniform_real_distribution<float> pos(-500.0f, 500.0f);
  m.V.resize(5, 3);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 3; ++j) m.V(i, j) = pos(rng);
  m.V(0, 0) = 1.0f / 3.0f;
  m.V(0, 1) = -1e-30f;
  m.F.resize(3, 3);
  m.F << 0, 1, 2,  //
      2, 1, 3,     //
      4, 3, 1;
  m.N.resize(5, 3);
  for (int i = 0; i < 5; ++i)
    m.N.row(i) = Eigen::Vector3f(pos(rng), pos(rng), pos(rng)).normalized().transpose();
  m.C.resize(5, 3);
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 3; ++j) m.C(i, j) = static_cast<float>((37 * i + 91 * j) % 256) / 255.0f;
  m.C.row(0) << 0.0f, 1.0f, 128.0f / 255.0f;
  m.Q.resize(5);
  m.Q << 0.0f, 0.5f, 1.0f / 7.0f, 1234.5f, -2.0f;
  m.source_polygon_count = 3;
  return m;
}

class PlyRoundTrip : public testing::TestWithParam<PlyFormat> {};

TEST_P(PlyRoundTrip, PreservesEverythingExactly) {
  TempDir dir;
  const Mesh m = full_mesh();
  const std::string path = dir.file("full.ply");
  PlyWriteParams params;
  params.format = GetParam();
  ASSERT_TRUE(write_ply(path, m, params).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_exact(r->V, m.V, "V");
  expect_exact(r->F, m.F, "F");
  expect_exact(r->N, m.N, "N");
  expect_exact(r->Q, m.Q, "Q");
  ASSERT_TRUE(r->has_colors());
  // Colours travel as uchar: exact to 1/255 steps.
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(r->C(i, j), m.C(i, j), 1e-6f) << i << "," << j;
  EXPECT_EQ(r->source_polygon_count, 3);
  EXPECT_EQ(validate_mesh(*r), "");
}

TEST_P(PlyRoundTrip, PointCloudWithoutFaces) {
  TempDir dir;
  Mesh m;
  m.V = MatrixX3f::Random(100, 3) * 1000.0f;
  const std::string path = dir.file("cloud.ply");
  PlyWriteParams params;
  params.format = GetParam();
  ASSERT_TRUE(write_ply(path, m, params).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_exact(r->V, m.V, "V");
  EXPECT_EQ(r->num_faces(), 0);
  EXPECT_FALSE(r->has_normals());
  EXPECT_FALSE(r->has_colors());
  EXPECT_FALSE(r->has_scalar());
}

TEST_P(PlyRoundTrip, HeaderNamesTheFormat) {
  TempDir dir;
  const std::string path = dir.file("fmt.ply");
  PlyWriteParams params;
  params.format = GetParam();
  ASSERT_TRUE(write_ply(path, full_mesh(), params).ok());
  const std::string bytes = read_bytes(path);
  ASSERT_EQ(bytes.rfind("ply\n", 0), 0u);
  const char* expected = GetParam() == PlyFormat::Ascii                ? "format ascii 1.0"
                         : GetParam() == PlyFormat::BinaryLittleEndian ? "format binary_little_endian 1.0"
                                                                       : "format binary_big_endian 1.0";
  EXPECT_NE(bytes.find(expected), std::string::npos);
  EXPECT_NE(bytes.find("element vertex 5"), std::string::npos);
  EXPECT_NE(bytes.find("element face 3"), std::string::npos);
  EXPECT_NE(bytes.find("property float quality"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(AllFormats, PlyRoundTrip,
                         testing::Values(PlyFormat::Ascii, PlyFormat::BinaryLittleEndian,
                                         PlyFormat::BinaryBigEndian),
                         [](const testing::TestParamInfo<PlyFormat>& info) {
                           switch (info.param) {
                             case PlyFormat::Ascii:
                               return std::string("Ascii");
                             case PlyFormat::BinaryLittleEndian:
                               return std::string("BinaryLittleEndian");
                             case PlyFormat::BinaryBigEndian:
                               return std::string("BinaryBigEndian");
                           }
                           return std::string("Unknown");
                         });

TEST(PlyWrite, BigAndLittleEndianBodiesAreByteSwapped) {
  TempDir dir;
  Mesh m;
  m.V.resize(1, 3);
  m.V << 1.0f, 2.0f, 3.0f;
  PlyWriteParams le, be;
  le.format = PlyFormat::BinaryLittleEndian;
  be.format = PlyFormat::BinaryBigEndian;
  ASSERT_TRUE(write_ply(dir.file("le.ply"), m, le).ok());
  ASSERT_TRUE(write_ply(dir.file("be.ply"), m, be).ok());
  const std::string a = read_bytes(dir.file("le.ply"));
  const std::string b = read_bytes(dir.file("be.ply"));
  ASSERT_GE(a.size(), 12u);
  ASSERT_GE(b.size(), 12u);
  const std::string body_le = a.substr(a.size() - 12), body_be = b.substr(b.size() - 12);
  // 1.0f is 0x3f800000.
  EXPECT_EQ(body_le.substr(0, 4), std::string("\x00\x00\x80\x3f", 4));
  EXPECT_EQ(body_be.substr(0, 4), std::string("\x3f\x80\x00\x00", 4));
}

TEST(PlyRead, HandWrittenBigEndianFile) {
  TempDir dir;
  Bytes b(/*big_endian=*/true);
  b.text(
      "ply\n"
      "format binary_big_endian 1.0\n"
      "comment made byte by byte\n"
      "element vertex 4\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property uchar red\n"
      "property uchar green\n"
      "property uchar blue\n"
      "element face 1\n"
      "property list uchar int vertex_indices\n"
      "end_header\n");
  const float xyz[4][3] = {{0, 0, 0}, {1.5f, 0, 0}, {1.5f, 2.25f, 0}, {0, 2.25f, -3.0f}};
  const unsigned char rgb[4][3] = {{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {51, 102, 204}};
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 3; ++j) b.put<float>(xyz[i][j]);
    for (int j = 0; j < 3; ++j) b.put<uint8_t>(rgb[i][j]);
  }
  b.put<uint8_t>(4).put<int32_t>(0).put<int32_t>(1).put<int32_t>(2).put<int32_t>(3);
  const std::string path = dir.file("hand_be.ply");
  write_bytes(path, b.str());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_vertices(), 4);
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(r->V(i, j), xyz[i][j]) << i << "," << j;
  ASSERT_EQ(r->num_faces(), 2);
  EXPECT_EQ(r->source_polygon_count, 1);
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(0, 1, 2));
  EXPECT_EQ(Eigen::Vector3i(r->F.row(1)), Eigen::Vector3i(0, 2, 3));
  ASSERT_TRUE(r->has_colors());
  EXPECT_FLOAT_EQ(r->C(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(r->C(0, 1), 0.0f);
  EXPECT_NEAR(r->C(3, 0), 0.2f, 1e-6f);
  EXPECT_NEAR(r->C(3, 1), 0.4f, 1e-6f);
  EXPECT_NEAR(r->C(3, 2), 0.8f, 1e-6f);
}

TEST(PlyRead, HandWrittenLittleEndianWithOtherTypesAndSkippedProperties) {
  TempDir dir;
  Bytes b(/*big_endian=*/false);
  b.text(
      "ply\n"
      "format binary_little_endian 1.0\n"
      "obj_info something\n"
      "element vertex 3\n"
      "property double x\n"
      "property double y\n"
      "property double z\n"
      "property short extra_short\n"
      "property list uchar float extra_list\n"
      "property float confidence\n"
      "element face 1\n"
      "property uchar flags\n"
      "property list uint uint vertex_index\n"
      "element camera 1\n"
      "property float view_px\n"
      "end_header\n");
  const double xyz[3][3] = {{0.125, -2, 3}, {4, 5.5, 6}, {7, 8, -9.75}};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) b.put<double>(xyz[i][j]);
    b.put<int16_t>(-7);
    b.put<uint8_t>(static_cast<uint8_t>(i));
    for (int k = 0; k < i; ++k) b.put<float>(42.0f);
    b.put<float>(0.25f * static_cast<float>(i + 1));
  }
  b.put<uint8_t>(9).put<uint32_t>(3).put<uint32_t>(2).put<uint32_t>(1).put<uint32_t>(0);
  b.put<float>(1.0f);
  const std::string path = dir.file("hand_le.ply");
  write_bytes(path, b.str());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_vertices(), 3);
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) EXPECT_EQ(r->V(i, j), static_cast<float>(xyz[i][j]));
  ASSERT_EQ(r->num_faces(), 1);
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(2, 1, 0));
  ASSERT_TRUE(r->has_scalar());
  EXPECT_FLOAT_EQ(r->Q(0), 0.25f);
  EXPECT_FLOAT_EQ(r->Q(2), 0.75f);
  EXPECT_FALSE(r->has_colors());
}

TEST(PlyRead, AsciiFloatColoursNormalsQualityAndQuad) {
  TempDir dir;
  const std::string path = dir.file("ascii.ply");
  write_bytes(path,
              "ply\n"
              "format ascii 1.0\n"
              "comment hello\n"
              "element vertex 4\n"
              "property float x\n"
              "property float y\n"
              "property float z\n"
              "property float nx\n"
              "property float ny\n"
              "property float nz\n"
              "property float red\n"
              "property float green\n"
              "property float blue\n"
              "property float alpha\n"
              "property float quality\n"
              "element face 1\n"
              "property list uchar int vertex_indices\n"
              "end_header\n"
              "0 0 0 0 0 1 1 0 0 1 0.5\n"
              "1 0 0 0 0 1 0 1 0 1 1.5\n"
              "1 1 0 0 0 1 0 0 1 1 2.5\n"
              "0 1 0 0 0 1 0.25 0.5 0.75 1 3.5\n"
              "4 0 1 2 3\n");
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_vertices(), 4);
  ASSERT_EQ(r->num_faces(), 2);
  EXPECT_EQ(r->source_polygon_count, 1);
  EXPECT_EQ(Eigen::Vector3i(r->F.row(1)), Eigen::Vector3i(0, 2, 3));
  ASSERT_TRUE(r->has_normals());
  EXPECT_EQ(Eigen::Vector3f(r->N.row(3)), Eigen::Vector3f(0, 0, 1));
  ASSERT_TRUE(r->has_colors());
  EXPECT_FLOAT_EQ(r->C(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(r->C(3, 0), 0.25f);
  EXPECT_FLOAT_EQ(r->C(3, 2), 0.75f);
  ASSERT_TRUE(r->has_scalar());
  EXPECT_FLOAT_EQ(r->Q(0), 0.5f);
  EXPECT_FLOAT_EQ(r->Q(3), 3.5f);
}

TEST(PlyRead, AsciiUcharColoursAndIntensity) {
  TempDir dir;
  const std::string path = dir.file("uchar.ply");
  write_bytes(path,
              "ply\nformat ascii 1.0\n"
              "element vertex 2\n"
              "property float x\nproperty float y\nproperty float z\n"
              "property uchar red\nproperty uchar green\nproperty uchar blue\n"
              "property float intensity\n"
              "end_header\n"
              "1 2 3 255 128 0 7\n"
              "4 5 6 0 51 255 8\n");
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_faces(), 0);
  ASSERT_TRUE(r->has_colors());
  EXPECT_FLOAT_EQ(r->C(0, 0), 1.0f);
  EXPECT_NEAR(r->C(0, 1), 128.0f / 255.0f, 1e-6f);
  EXPECT_FLOAT_EQ(r->C(0, 2), 0.0f);
  EXPECT_NEAR(r->C(1, 1), 0.2f, 1e-6f);
  ASSERT_TRUE(r->has_scalar());
  EXPECT_FLOAT_EQ(r->Q(1), 8.0f);
}

TEST(PlyRead, AsciiExtraElementsAndPropertiesAreSkipped) {
  TempDir dir;
  const std::string path = dir.file("extra.ply");
  write_bytes(path,
              "ply\nformat ascii 1.0\n"
              "element vertex 3\n"
              "property float x\nproperty int flags\nproperty float y\nproperty float z\n"
              "property list uchar int neighbours\n"
              "element material 2\n"
              "property float shininess\n"
              "element face 1\n"
              "property list uchar int vertex_indices\n"
              "property uchar flags\n"
              "end_header\n"
              "0 9 0 0 2 1 2\n"
              "1 9 0 0 0\n"
              "0 9 1 0 3 0 0 0\n"
              "0.5\n"
              "0.7\n"
              "3 0 1 2 17\n");
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_vertices(), 3);
  EXPECT_EQ(Eigen::Vector3f(r->V.row(1)), Eigen::Vector3f(1, 0, 0));
  EXPECT_EQ(Eigen::Vector3f(r->V.row(2)), Eigen::Vector3f(0, 1, 0));
  ASSERT_EQ(r->num_faces(), 1);
  EXPECT_EQ(Eigen::Vector3i(r->F.row(0)), Eigen::Vector3i(0, 1, 2));
}

TEST(PlyRead, FaceTexcoordListsBecomeUvs) {
  TempDir dir;
  const std::string path = dir.file("texcoord.ply");
  write_bytes(path,
              "ply\nformat ascii 1.0\n"
              "element vertex 4\n"
              "property float x\nproperty float y\nproperty float z\n"
              "element face 2\n"
              "property list uchar int vertex_indices\n"
              "property list uchar float texcoord\n"
              "end_header\n"
              "0 0 0\n1 0 0\n1 1 0\n0 1 0\n"
              "3 0 1 2 6 0 0 0.5 0 0.5 0.5\n"
              "3 0 2 3 6 0.75 0.75 1 1 0.75 1\n");
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 2);
  ASSERT_TRUE(r->has_uvs());
  const float expected[2][3][2] = {{{0, 0}, {0.5f, 0}, {0.5f, 0.5f}}, {{0.75f, 0.75f}, {1, 1}, {0.75f, 1}}};
  for (int f = 0; f < 2; ++f)
    for (int c = 0; c < 3; ++c) {
      SCOPED_TRACE(testing::Message() << "face " << f << " corner " << c);
      const int t = r->FUV(f, c);
      ASSERT_GE(t, 0);
      ASSERT_LT(t, r->UV.rows());
      EXPECT_FLOAT_EQ(r->UV(t, 0), expected[f][c][0]);
      EXPECT_FLOAT_EQ(r->UV(t, 1), expected[f][c][1]);
    }
}

TEST(PlyWrite, OnlyPresentAttributesAreDeclared) {
  TempDir dir;
  Mesh m = full_mesh();
  m.C.resize(0, 3);
  m.Q.resize(0);
  PlyWriteParams params;
  params.format = PlyFormat::Ascii;
  const std::string path = dir.file("normals_only.ply");
  ASSERT_TRUE(write_ply(path, m, params).ok());
  const std::string text = read_bytes(path);
  EXPECT_NE(text.find("property float nx"), std::string::npos) << text;
  EXPECT_EQ(text.find("red"), std::string::npos) << text;
  EXPECT_EQ(text.find("quality"), std::string::npos) << text;
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->has_normals());
  EXPECT_FALSE(r->has_colors());
  EXPECT_FALSE(r->has_scalar());
}

TEST(PlyWrite, ColoursAreClampedToTheUcharRange) {
  TempDir dir;
  Mesh m;
  m.V = MatrixX3f::Zero(2, 3);
  m.C.resize(2, 3);
  m.C << -0.5f, 1.5f, 0.5f,  //
      2.0f, 0.0f, 1.0f;
  const std::string path = dir.file("clamp.ply");
  ASSERT_TRUE(write_ply(path, m).ok());
  auto r = read_ply(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_colors());
  EXPECT_FLOAT_EQ(r->C(0, 0), 0.0f);
  EXPECT_FLOAT_EQ(r->C(0, 1), 1.0f);
  EXPECT_NEAR(r->C(0, 2), 0.5f, 0.5f / 255.0f + 1e-6f);
  EXPECT_FLOAT_EQ(r->C(1, 0), 1.0f);
}

TEST(PlyWrite, FailsIntoMissingFolder) {
  TempDir dir;
  const Status s = write_ply(dir.file("missing/dir/y.ply"), full_mesh());
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("y.ply"), std::string::npos) << s.error().message;
}

void check_bunny(const char* name, int64_t expected_points) {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "stanford-bunny" / name;
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found at " << path;
  auto r = read_ply(path.string());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_vertices(), expected_points);
  // The range_grid element carries a vertex_indices list too: it is not a face element.
  EXPECT_EQ(r->num_faces(), 0);
  EXPECT_EQ(validate_mesh(*r), "");
  auto imported = read_mesh(path.string());
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  EXPECT_EQ(imported->format, MeshFormat::Ply);
  EXPECT_TRUE(imported->unit_was_guessed);
  EXPECT_EQ(imported->file_unit, Unit::Metre);
  EXPECT_EQ(imported->mesh.num_vertices(), expected_points);
  // A bunny is about 15 cm across.
  const float extent_mm = bounding_box(imported->mesh.V).largest_extent();
  EXPECT_GT(extent_mm, 100.0f);
  EXPECT_LT(extent_mm, 250.0f);
  EXPECT_NEAR(imported->mesh.V(0, 0), r->V(0, 0) * 1000.0f, 1e-3f);
}

TEST(PlyRealData, Bun000) { check_bunny("bun000.ply", 40256); }
TEST(PlyRealData, Bun045) { check_bunny("bun045.ply", 40097); }

}  // namespace
}  // namespace meshreel
