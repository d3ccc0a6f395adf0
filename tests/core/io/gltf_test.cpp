#include "meshreel/io/gltf.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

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

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const uint32_t n = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8) | uint8_t(in[i + 2]);
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += k[(n >> 6) & 63];
    out += k[n & 63];
  }
  if (i + 1 == in.size()) {
    const uint32_t n = uint8_t(in[i]) << 16;
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += "==";
  } else if (i + 2 == in.size()) {
    const uint32_t n = (uint8_t(in[i]) << 16) | (uint8_t(in[i + 1]) << 8);
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += k[(n >> 6) & 63];
    out += '=';
  }
  return out;
}

template <class T>
void append(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));  // glTF is little-endian, as is every host we build on
  out.append(raw, sizeof(T));
}

// One triangle: positions (36 bytes) at 0, TEXCOORD_0 (24 bytes) at 36, uint16 indices (6 bytes) at 60.
constexpr float kPos[3][3] = {{0.0f, 0.0f, 0.0f}, {0.1f, 0.0f, 0.0f}, {0.0f, 0.2f, 0.05f}};
constexpr float kUv[3][2] = {{0.0f, 0.0f}, {1.0f, 0.0f}, {0.25f, 0.75f}};

std::string triangle_buffer() {
  std::string b;
  for (const auto& p : kPos)
    for (float x : p) append<float>(b, x);
  for (const auto& t : kUv)
    for (float x : t) append<float>(b, x);
  for (uint16_t i : {uint16_t(0), uint16_t(1), uint16_t(2)}) append<uint16_t>(b, i);
  b.append(2, '\0');  // pad to 68
  return b;
}

struct GltfOptions {
  std::string buffer_uri;  // empty for GLB
  size_t buffer_length = 68;
  std::string nodes = R"([{"mesh": 0}])";
  std::string scene_nodes = "[0]";
  bool indexed = true;
  std::string material;         // extra top-level members, e.g. images/textures/materials
  std::string primitive_extra;  // e.g. ,"material":0
  size_t position_count = 3;
};

std::string triangle_json(const GltfOptions& o) {
  std::string buffer = "{\"byteLength\": " + std::to_string(o.buffer_length);
  if (!o.buffer_uri.empty()) buffer += ", \"uri\": \"" + o.buffer_uri + "\"";
  buffer += "}";
  std::string prim = R"({"attributes": {"POSITION": 0, "TEXCOORD_0": 1})";
  if (o.indexed) prim += R"(, "indices": 2)";
  prim += o.primitive_extra + R"(, "mode": 4})";
  return std::string(R"({"asset": {"version": "2.0", "generator": "meshreel test"},)") +
         R"("scene": 0, "scenes": [{"nodes": )" + o.scene_nodes + "}]," + R"("nodes": )" + o.nodes + "," +
         R"("meshes": [{"primitives": [)" + prim + "]}]," + R"("buffers": [)" + buffer + "]," +
         R"("bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},)" +
         R"({"buffer": 0, "byteOffset": 36, "byteLength": 24},)" +
         R"({"buffer": 0, "byteOffset": 60, "byteLength": 6}],)" + R"("accessors": [)" +
         R"({"bufferView": 0, "componentType": 5126, "count": )" + std::to_string(o.position_count) +
         R"(, "type": "VEC3", "min": [0, 0, 0], "max": [0.1, 0.2, 0.05]},)" +
         R"({"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"},)" +
         R"({"bufferView": 2, "componentType": 5123, "count": 3, "type": "SCALAR"}])" + o.material + "}";
}

std::string data_uri(const std::string& bytes) {
  return "data:application/octet-stream;base64," + base64(bytes);
}

std::string make_glb(const std::string& json_in, const std::string& bin_in) {
  std::string json = json_in, bin = bin_in;
  while (json.size() % 4) json += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string glb;
  append<uint32_t>(glb, 0x46546C67u);
  append<uint32_t>(glb, 2u);
  append<uint32_t>(glb, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  append<uint32_t>(glb, static_cast<uint32_t>(json.size()));
  append<uint32_t>(glb, 0x4E4F534Au);
  glb += json;
  append<uint32_t>(glb, static_cast<uint32_t>(bin.size()));
  append<uint32_t>(glb, 0x004E4942u);
  glb += bin;
  return glb;
}

// A valid 1x1 PNG, so that an image decoder is happy too.
std::string png_1x1() {
  static const unsigned char png[] = {0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a, 0x00, 0x00, 0x00, 0x0d,
                                      0x49, 0x48, 0x44, 0x52, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01,
                                      0x08, 0x06, 0x00, 0x00, 0x00, 0x1f, 0x15, 0xc4, 0x89, 0x00, 0x00, 0x00,
                                      0x0d, 0x49, 0x44, 0x41, 0x54, 0x78, 0xda, 0x63, 0x64, 0x60, 0xf8, 0x5f,
                                      0x0f, 0x00, 0x02, 0x87, 0x01, 0x80, 0xeb, 0x47, 0xba, 0x92, 0x00, 0x00,
                                      0x00, 0x00, 0x49, 0x45, 0x4e, 0x44, 0xae, 0x42, 0x60, 0x82};
  return std::string(reinterpret_cast<const char*>(png), sizeof(png));
}

void expect_triangle(const Mesh& m, const Eigen::Vector3f& scale, const Eigen::Vector3f& offset) {
  ASSERT_EQ(m.num_vertices(), 3);
  ASSERT_EQ(m.num_faces(), 1);
  EXPECT_EQ(Eigen::Vector3i(m.F.row(0)), Eigen::Vector3i(0, 1, 2));
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      EXPECT_NEAR(m.V(i, j), kPos[i][j] * scale[j] + offset[j], 1e-6f) << i << "," << j;
  ASSERT_TRUE(m.has_uvs());
  for (int c = 0; c < 3; ++c) {
    const int t = m.FUV(0, c);
    ASSERT_GE(t, 0);
    ASSERT_LT(t, m.UV.rows());
    // TEXCOORD_0 is stored with v down; either convention is fine as long as u survives and v is v or 1-v.
    EXPECT_FLOAT_EQ(m.UV(t, 0), kUv[c][0]);
    const float v = m.UV(t, 1);
    EXPECT_TRUE(std::abs(v - kUv[c][1]) < 1e-6f || std::abs(v - (1.0f - kUv[c][1])) < 1e-6f) << v;
  }
  EXPECT_EQ(validate_mesh(m), "");
}

TEST(GltfRead, EmbeddedBase64Triangle) {
  TempDir dir;
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  const std::string path = dir.file("tri.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_triangle(*r, Eigen::Vector3f::Ones(), Eigen::Vector3f::Zero());
  EXPECT_EQ(r->source_polygon_count, 1);
}

TEST(GltfRead, ExternalBinBufferWithNodeTransforms) {
  TempDir dir;
  write_bytes(dir.file("tri.bin"), triangle_buffer());
  GltfOptions o;
  o.buffer_uri = "tri.bin";
  // Parent moves by (10, 20, 30), child scales by 2: world = 2 p + t.
  o.nodes = R"([{"children": [1], "translation": [10, 20, 30]}, {"mesh": 0, "scale": [2, 2, 2]}])";
  const std::string path = dir.file("moved.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_triangle(*r, Eigen::Vector3f(2, 2, 2), Eigen::Vector3f(10, 20, 30));
}

TEST(GltfRead, NodeMatrixIsApplied) {
  TempDir dir;
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  // Column-major: x scaled by 3, translation (1, 2, 3).
  o.nodes = R"([{"mesh": 0, "matrix": [3,0,0,0, 0,1,0,0, 0,0,1,0, 1,2,3,1]}])";
  const std::string path = dir.file("matrix.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_triangle(*r, Eigen::Vector3f(3, 1, 1), Eigen::Vector3f(1, 2, 3));
}

TEST(GltfRead, MeshInstancedTwiceIsMerged) {
  TempDir dir;
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  o.nodes = R"([{"mesh": 0}, {"mesh": 0, "translation": [5, 0, 0]}])";
  o.scene_nodes = "[0, 1]";
  const std::string path = dir.file("twice.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_vertices(), 6);
  ASSERT_EQ(r->num_faces(), 2);
  EXPECT_EQ(validate_mesh(*r), "");
  // Which instance comes first is the reader's choice; each face must be one whole instance.
  std::vector<float> face_x;
  for (int f = 0; f < 2; ++f) {
    const float x0 = r->V(r->F(f, 0), 0);
    face_x.push_back(x0);
    EXPECT_NEAR(r->V(r->F(f, 1), 0) - x0, 0.1f, 1e-6f);
  }
  EXPECT_NEAR(std::abs(face_x[1] - face_x[0]), 5.0f, 1e-6f);
}

TEST(GltfRead, NonIndexedPrimitive) {
  TempDir dir;
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  o.indexed = false;
  const std::string path = dir.file("nonindexed.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_triangle(*r, Eigen::Vector3f::Ones(), Eigen::Vector3f::Zero());
}

TEST(GltfRead, BinaryGlbMadeByTest) {
  TempDir dir;
  GltfOptions o;  // no uri: the GLB's BIN chunk
  const std::string path = dir.file("tri.glb");
  write_bytes(path, make_glb(triangle_json(o), triangle_buffer()));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_triangle(*r, Eigen::Vector3f::Ones(), Eigen::Vector3f::Zero());
}

TEST(GltfRead, BaseColourTextureFileIsFound) {
  TempDir dir;
  fs::create_directories(dir.path() / "img");
  write_bytes(dir.file("img/albedo.png"), png_1x1());
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  o.primitive_extra = R"(, "material": 0)";
  o.material =
      R"(, "images": [{"uri": "img/albedo.png"}], "textures": [{"source": 0}],)"
      R"( "materials": [{"name": "skin", "pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])";
  const std::string path = dir.file("textured.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_triangle(*r, Eigen::Vector3f::Ones(), Eigen::Vector3f::Zero());
  ASSERT_FALSE(r->material.texture_path.empty());
  ASSERT_TRUE(fs::exists(r->material.texture_path)) << r->material.texture_path;
  EXPECT_TRUE(fs::equivalent(r->material.texture_path, dir.file("img/albedo.png")))
      << r->material.texture_path;
}

TEST(GltfRead, EmbeddedDataUriTextureComesAsBytes) {
  TempDir dir;
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  o.primitive_extra = R"(, "material": 0)";
  o.material = R"(, "images": [{"uri": "data:image/png;base64,)" + base64(png_1x1()) +
               R"("}], "textures": [{"source": 0}],)"
               R"( "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0},)"
               R"( "baseColorFactor": [0.5, 0.25, 1.0, 1.0]}}])";
  const std::string path = dir.file("embedded_tex.gltf");
  write_bytes(path, triangle_json(o));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->material.texture_path.empty()) << r->material.texture_path;
  const std::string png = png_1x1();
  EXPECT_EQ(std::string(r->material.texture_data.begin(), r->material.texture_data.end()), png);
  EXPECT_FLOAT_EQ(r->material.diffuse.x(), 0.5f);
  EXPECT_FLOAT_EQ(r->material.diffuse.y(), 0.25f);
  EXPECT_FLOAT_EQ(r->material.diffuse.z(), 1.0f);
}

TEST(GltfRead, ReadMeshKeepsFileUnitsUntilScaled) {
  TempDir dir;
  GltfOptions o;
  o.buffer_uri = data_uri(triangle_buffer());
  const std::string path = dir.file("unit.gltf");
  write_bytes(path, triangle_json(o));
  ReadMeshParams params;
  params.units = Unit::Metre;
  auto r = read_mesh(path, params);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->format, MeshFormat::Gltf);
  EXPECT_NEAR(r->mesh.V(1, 0), 100.0f, 1e-4f);
  EXPECT_NEAR(r->mesh.V(2, 1), 200.0f, 1e-4f);
}

TEST(GltfRealData, FoxGlb) {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "gltf-animations" / "Fox.glb";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found at " << path;
  auto r = read_gltf(path.string());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->num_vertices(), 1728);
  // The Fox primitive has no index accessor: 1,728 corners are 576 triangles.
  EXPECT_EQ(r->num_faces(), 576);
  EXPECT_TRUE(r->has_uvs());
  EXPECT_EQ(validate_mesh(*r), "");
  // Its texture is embedded in the GLB's binary chunk: the encoded PNG comes along in texture_data, and
  // no file beside the GLB is named.
  ASSERT_GE(r->material.texture_data.size(), 8u);
  EXPECT_EQ(std::string(r->material.texture_data.begin(), r->material.texture_data.begin() + 4), "\x89PNG");
  if (!r->material.texture_path.empty()) {
    EXPECT_TRUE(fs::exists(r->material.texture_path)) << r->material.texture_path;
  }
  // In file units the fox is ~155 units long (its accessor min/max).
  const AlignedBox3 box = bounding_box(r->V);
  EXPECT_NEAR(box.size().z(), 88.095f + 66.625f, 0.5f);
}

TEST(GltfRealData, MorphStressTestLoads) {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "gltf-animations" / "MorphStressTest.gltf";
  if (!fs::exists(path)) GTEST_SKIP() << "shared data not found at " << path;
  auto r = read_gltf(path.string());
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_GT(r->num_vertices(), 0);
  EXPECT_GT(r->num_faces(), 0);
  EXPECT_EQ(validate_mesh(*r), "");
}

}  // namespace
}  // namespace meshreel
