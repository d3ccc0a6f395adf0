// Compressed glTF as photogrammetry and web tools write it: KHR_mesh_quantization, EXT_meshopt_compression,
// KHR_draco_mesh_compression and KHR_texture_transform. Every file is made here with the real encoders
// (meshoptimizer's, Draco's) from a known mesh, read back through read_gltf and compared with the original
// within the quantisation error.
#include <draco/compression/encode.h>
#include <draco/mesh/mesh.h>
#include <gtest/gtest.h>
#include <meshoptimizer.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "meshreel/io/gltf.h"
#include "meshreel/mesh.h"
#include "test_support.h"

namespace meshreel {
namespace {

using ::meshreel::test_support::TempDir;
using ::meshreel::test_support::write_bytes;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

constexpr int kByte = 5120, kUnsignedByte = 5121, kShort = 5122, kUnsignedShort = 5123, kUnsignedInt = 5125,
              kFloat = 5126;

template <class T>
void append(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));  // glTF is little-endian, as is every host we build on
  out.append(raw, sizeof(T));
}

template <class T>
std::string bytes_of(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

std::string make_glb(const json& doc, std::string bin) {
  std::string text = doc.dump();
  while (text.size() % 4) text += ' ';
  while (bin.size() % 4) bin += '\0';
  std::string glb;
  append<uint32_t>(glb, 0x46546C67u);
  append<uint32_t>(glb, 2u);
  append<uint32_t>(glb, static_cast<uint32_t>(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
  append<uint32_t>(glb, static_cast<uint32_t>(text.size()));
  append<uint32_t>(glb, 0x4E4F534Au);
  glb += text;
  if (!bin.empty()) {
    append<uint32_t>(glb, static_cast<uint32_t>(bin.size()));
    append<uint32_t>(glb, 0x004E4942u);
    glb += bin;
  }
  return glb;
}

// The known mesh: a gently curved n x n grid (a photogrammetry patch, 100 units across) with analytic
// normals and UVs spanning [0, 1].
struct SourceMesh {
  std::vector<float> V, N, UV;  // 3, 3 and 2 per vertex
  std::vector<uint32_t> F;      // 3 per triangle
  size_t num_vertices() const { return V.size() / 3; }
};

SourceMesh grid(int n) {
  SourceMesh m;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) {
      const double x = 100.0 * i / (n - 1) - 30.0, y = 100.0 * j / (n - 1) + 12.5;
      const double z = 8.0 * std::sin(x / 25.0) * std::cos(y / 30.0);
      const double dzdx = 8.0 / 25.0 * std::cos(x / 25.0) * std::cos(y / 30.0);
      const double dzdy = -8.0 / 30.0 * std::sin(x / 25.0) * std::sin(y / 30.0);
      const double len = std::sqrt(dzdx * dzdx + dzdy * dzdy + 1.0);
      for (double c : {x, y, z}) m.V.push_back(float(c));
      for (double c : {-dzdx / len, -dzdy / len, 1.0 / len}) m.N.push_back(float(c));
      m.UV.push_back(float(i) / float(n - 1));
      m.UV.push_back(float(j) / float(n - 1));
    }
  }
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const uint32_t a = uint32_t(j * n + i), b = a + 1, c = a + uint32_t(n), d = c + 1;
      for (uint32_t k : {a, b, d, a, d, c}) m.F.push_back(k);
    }
  }
  return m;
}

// The real head, as the existing (uncompressed) reader gives it; null when the shared data is absent.
std::optional<SourceMesh> head() {
  const fs::path path = fs::path(MESHREEL_SHARED_DATA_DIR) / "photogrammetry" / "LeePerrySmith.glb";
  if (!fs::exists(path)) return std::nullopt;
  auto r = read_gltf(path.string());
  if (!r.ok() || !r->has_uvs() || r->N.rows() != r->V.rows()) return std::nullopt;
  SourceMesh m;
  for (int i = 0; i < r->V.rows(); ++i) {
    for (int c = 0; c < 3; ++c) m.V.push_back(r->V(i, c));
    for (int c = 0; c < 3; ++c) m.N.push_back(r->N(i, c));
    m.UV.push_back(r->UV(i, 0));
    m.UV.push_back(1.0f - r->UV(i, 1));  // back to glTF's v-down
  }
  for (int f = 0; f < r->F.rows(); ++f)
    for (int c = 0; c < 3; ++c) m.F.push_back(uint32_t(r->F(f, c)));
  return m;
}

struct Tolerance {
  float position = 1e-5f, normal = 1e-5f, uv = 1e-6f;
};

// A triangle rotated to start at its smallest index, keeping the winding.
std::tuple<uint32_t, uint32_t, uint32_t> canonical(uint32_t a, uint32_t b, uint32_t c) {
  while (a > b || a > c) std::tie(a, b, c) = std::make_tuple(b, c, a);
  return std::make_tuple(a, b, c);
}

// Same vertex order and triangles as `src` (the meshopt and quantisation paths keep both).
void expect_same_mesh(const Mesh& m, const SourceMesh& src, const Tolerance& tol) {
  ASSERT_EQ(size_t(m.num_vertices()), src.num_vertices());
  ASSERT_EQ(size_t(m.num_faces()) * 3, src.F.size());
  EXPECT_EQ(validate_mesh(m), "");
  float worst_p = 0, worst_n = 0, worst_uv = 0;
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c)
      worst_p = std::max(worst_p, std::abs(m.V(Eigen::Index(i), c) - src.V[3 * i + size_t(c)]));
  }
  EXPECT_LE(worst_p, tol.position);
  ASSERT_EQ(m.N.rows(), m.V.rows());
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c)
      worst_n = std::max(worst_n, std::abs(m.N(Eigen::Index(i), c) - src.N[3 * i + size_t(c)]));
  }
  EXPECT_LE(worst_n, tol.normal);
  ASSERT_TRUE(m.has_uvs());
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    worst_uv = std::max(worst_uv, std::abs(m.UV(Eigen::Index(i), 0) - src.UV[2 * i]));
    worst_uv = std::max(worst_uv, std::abs(m.UV(Eigen::Index(i), 1) - (1.0f - src.UV[2 * i + 1])));
  }
  EXPECT_LE(worst_uv, tol.uv);
  // meshoptimizer's triangle codec may rotate a triangle's corners (never its winding).
  for (size_t f = 0; f < src.F.size() / 3; ++f) {
    ASSERT_EQ(canonical(uint32_t(m.F(Eigen::Index(f), 0)), uint32_t(m.F(Eigen::Index(f), 1)),
                        uint32_t(m.F(Eigen::Index(f), 2))),
              canonical(src.F[3 * f], src.F[3 * f + 1], src.F[3 * f + 2]))
        << "face " << f;
  }
}

// A glTF document with one buffer (a GLB's BIN chunk, or an external .bin) that tests add views to.
struct Doc {
  json j;
  std::string bin;

  Doc() {
    j["asset"] = {{"version", "2.0"}, {"generator", "meshreel compressed test"}};
    j["scene"] = 0;
    j["scenes"] = json::array({{{"nodes", {0}}}});
    j["nodes"] = json::array({{{"mesh", 0}}});
    j["meshes"] =
        json::array({{{"primitives", json::array({{{"attributes", json::object()}, {"mode", 4}}})}}});
    j["buffers"] = json::array({json::object()});
    j["bufferViews"] = json::array();
    j["accessors"] = json::array();
  }
  json& prim() { return j["meshes"][0]["primitives"][0]; }
  void require(const std::string& ext) {
    for (const char* key : {"extensionsUsed", "extensionsRequired"}) {
      if (!j.contains(key)) j[key] = json::array();
      j[key].push_back(ext);
    }
  }
  // Appends bytes to buffer 0 (4-byte aligned, as glTF requires of vertex data); returns their offset.
  size_t put(const std::string& bytes) {
    while (bin.size() % 4) bin += '\0';
    const size_t at = bin.size();
    bin += bytes;
    return at;
  }
  int view(const std::string& bytes, size_t stride = 0) {
    json v = {{"buffer", 0}, {"byteOffset", put(bytes)}, {"byteLength", bytes.size()}};
    if (stride) v["byteStride"] = stride;
    j["bufferViews"].push_back(v);
    return int(j["bufferViews"].size() - 1);
  }
  int accessor(int view, int component, size_t count, const char* type, bool normalized = false) {
    json a = {{"componentType", component}, {"count", count}, {"type", type}};
    if (view >= 0) a["bufferView"] = view;
    if (normalized) a["normalized"] = true;
    j["accessors"].push_back(a);
    return int(j["accessors"].size() - 1);
  }
  std::string glb() {
    j["buffers"][0]["byteLength"] = bin.size();
    return make_glb(j, bin);
  }
};

// ---- KHR_mesh_quantization ----

struct QuantCase {
  const char* name;
  int position_type;  // component type of POSITION
  bool normalized;
  int bits;         // of the quantised grid
  int normal_type;  // BYTE or SHORT, normalised
};

class GltfQuantized : public ::testing::TestWithParam<QuantCase> {};

// Positions on a uniform integer grid of `bits` bits over the bounding box, with the node's scale and
// translation undoing it, as gltfpack writes them; normals and UVs as normalised integers.
TEST_P(GltfQuantized, NodeTransformDequantisesPositions) {
  const QuantCase& qc = GetParam();
  const SourceMesh src = grid(17);
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], double(src.V[3 * i + size_t(c)]));
      hi[c] = std::max(hi[c], double(src.V[3 * i + size_t(c)]));
    }
  }
  const double extent = (hi - lo).maxCoeff(), qmax = double((1 << qc.bits) - 1);
  // A normalised accessor reads q / max(type), so the node scale absorbs that too.
  const double type_max = qc.position_type == kUnsignedShort ? 65535.0
                          : qc.position_type == kShort       ? 32767.0
                                                             : 255.0;
  const double step = extent / qmax, node_scale = qc.normalized ? step * type_max : step;

  Doc d;
  d.require("KHR_mesh_quantization");
  std::string pos, nrm, uv;
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) {
      const long q = std::lround((src.V[3 * i + size_t(c)] - lo[c]) / step);
      if (qc.position_type == kUnsignedShort)
        append<uint16_t>(pos, uint16_t(q));
      else if (qc.position_type == kShort)
        append<int16_t>(pos, int16_t(q));
      else
        append<uint8_t>(pos, uint8_t(q));
    }
    // Vertex attributes are 4-byte aligned: pad each element.
    pos.append(qc.position_type == kUnsignedByte ? 1 : 2, '\0');
    for (int c = 0; c < 3; ++c) {
      const float x = src.N[3 * i + size_t(c)];
      if (qc.normal_type == kByte)
        append<int8_t>(nrm, int8_t(std::lround(x * 127.0f)));
      else
        append<int16_t>(nrm, int16_t(std::lround(x * 32767.0f)));
    }
    nrm.append(qc.normal_type == kByte ? 1 : 2, '\0');
    for (int c = 0; c < 2; ++c)
      append<uint16_t>(uv, uint16_t(std::lround(src.UV[2 * i + size_t(c)] * 65535.0f)));
  }
  const size_t n = src.num_vertices();
  const size_t pos_stride = qc.position_type == kUnsignedByte ? 4 : 8,
               nrm_stride = qc.normal_type == kByte ? 4 : 8;
  d.prim()["attributes"]["POSITION"] =
      d.accessor(d.view(pos, pos_stride), qc.position_type, n, "VEC3", qc.normalized);
  d.prim()["attributes"]["NORMAL"] = d.accessor(d.view(nrm, nrm_stride), qc.normal_type, n, "VEC3", true);
  d.prim()["attributes"]["TEXCOORD_0"] = d.accessor(d.view(uv, 4), kUnsignedShort, n, "VEC2", true);
  std::string idx;
  for (uint32_t i : src.F) append<uint16_t>(idx, uint16_t(i));
  d.prim()["indices"] = d.accessor(d.view(idx), kUnsignedShort, src.F.size(), "SCALAR");
  d.j["nodes"][0]["translation"] = {lo.x(), lo.y(), lo.z()};
  d.j["nodes"][0]["scale"] = {node_scale, node_scale, node_scale};

  TempDir dir;
  const std::string path = dir.file(std::string(qc.name) + ".glb");
  write_bytes(path, d.glb());
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  Tolerance tol;
  tol.position = float(step * 0.5 + 1e-4 * extent / 100.0);  // half a grid step, plus float rounding
  tol.normal = qc.normal_type == kByte ? 0.02f : 2e-4f;      // rounding to 7 or 15 bits, renormalised
  tol.uv = 1.0f / 65535.0f;
  expect_same_mesh(*r, src, tol);
  // The tolerance is meaningful: coarser grids really are coarser.
  float worst = 0;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(r->V(Eigen::Index(i), c) - src.V[3 * i + size_t(c)]));
  }
  EXPECT_GT(worst, float(step * 0.05)) << "positions came back unquantised?";
}

INSTANTIATE_TEST_SUITE_P(Encodings, GltfQuantized,
                         ::testing::Values(QuantCase{"UnsignedShort14", kUnsignedShort, false, 14, kByte},
                                           QuantCase{"ShortNormalized15", kShort, true, 15, kShort},
                                           QuantCase{"UnsignedByte8", kUnsignedByte, false, 8, kByte}),
                         [](const auto& info) { return std::string(info.param.name); });

// ---- KHR_texture_transform ----

// One quad, TEXCOORD_1 holding the unit square's corners; the base-colour texture samples set 1 through
// the transform. `transform` is the KHR_texture_transform object.
std::string textured_quad(const json& transform, int texcoord_of_info) {
  Doc d;
  std::string pos, uv0, uv1, idx;
  const float corners[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  for (const auto& c : corners) {
    for (float x : {c[0] * 10.0f, c[1] * 10.0f, 0.0f}) append<float>(pos, x);
    for (float x : {0.9f, 0.9f}) append<float>(uv0, x);  // a decoy: the texture does not use set 0
    for (float x : c) append<float>(uv1, x);
  }
  for (uint16_t i : {0, 1, 3, 0, 3, 2}) append<uint16_t>(idx, i);
  d.prim()["attributes"]["POSITION"] = d.accessor(d.view(pos), kFloat, 4, "VEC3");
  d.prim()["attributes"]["TEXCOORD_0"] = d.accessor(d.view(uv0), kFloat, 4, "VEC2");
  d.prim()["attributes"]["TEXCOORD_1"] = d.accessor(d.view(uv1), kFloat, 4, "VEC2");
  d.prim()["indices"] = d.accessor(d.view(idx), kUnsignedShort, 6, "SCALAR");
  d.prim()["material"] = 0;
  d.j["images"] = json::array({{{"uri", "albedo.png"}}});
  d.j["textures"] = json::array({{{"source", 0}}});
  json info = {
      {"index", 0}, {"texCoord", texcoord_of_info}, {"extensions", {{"KHR_texture_transform", transform}}}};
  d.j["materials"] = json::array({{{"pbrMetallicRoughness", {{"baseColorTexture", info}}}}});
  d.require("KHR_texture_transform");
  return d.glb();
}

// The README's own example: offset [0, 1], rotation pi/2, scale 0.5 "utilizes only the lower left quadrant
// of the source image". Worked by hand in glTF's v-down space: (u, v) -> (v / 2, 1 - u / 2).
TEST(GltfTextureTransform, SpecExampleMapsToTheLowerLeftQuadrant) {
  TempDir dir;
  const std::string path = dir.file("quadrant.glb");
  const json t = {{"offset", {0, 1}}, {"rotation", 1.57079632679}, {"scale", {0.5, 0.5}}, {"texCoord", 1}};
  write_bytes(path, textured_quad(t, 0));  // the extension's texCoord overrides the textureInfo's 0
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_TRUE(r->has_uvs());
  ASSERT_EQ(r->UV.rows(), 4);
  // glTF (u, v) corners (0,0) (1,0) (0,1) (1,1) -> glTF (0, 1) (0, 0.5) (0.5, 1) (0.5, 0.5); MeshReel flips
  // v.
  const float want[4][2] = {{0.0f, 0.0f}, {0.0f, 0.5f}, {0.5f, 0.0f}, {0.5f, 0.5f}};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(r->UV(i, 0), want[i][0], 1e-6f) << i;
    EXPECT_NEAR(r->UV(i, 1), want[i][1], 1e-6f) << i;
  }
  // All four land in the image's lower-left quadrant (MeshReel's v up: u <= 0.5, v <= 0.5).
  EXPECT_LE(r->UV.col(0).maxCoeff(), 0.5f + 1e-6f);
  EXPECT_LE(r->UV.col(1).maxCoeff(), 0.5f + 1e-6f);
}

TEST(GltfTextureTransform, OffsetScaleRotationAndTextureInfoTexCoord) {
  TempDir dir;
  const std::string path = dir.file("general.glb");
  const double r_ = 0.3, sx = 2.0, sy = 0.5, ox = 0.25, oy = -0.125;
  write_bytes(path, textured_quad({{"offset", {ox, oy}}, {"rotation", r_}, {"scale", {sx, sy}}}, 1));
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->UV.rows(), 4);
  const float corners[4][2] = {{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  for (int i = 0; i < 4; ++i) {
    const double u = corners[i][0], v = corners[i][1];
    const double tu = sx * std::cos(r_) * u + sy * std::sin(r_) * v + ox;
    const double tv = -sx * std::sin(r_) * u + sy * std::cos(r_) * v + oy;
    EXPECT_NEAR(r->UV(i, 0), tu, 1e-6) << i;
    EXPECT_NEAR(r->UV(i, 1), 1.0 - tv, 1e-6) << i;
  }
}

// gltfpack's UVs: 16-bit normalised integers over the UV bounding box, the transform's offset and scale
// mapping them back (KHR_mesh_quantization's "use KHR_texture_transform to dequantise").
TEST(GltfTextureTransform, DequantisesTexcoordsAsGltfpackWrites) {
  SourceMesh src = grid(12);
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    src.UV[2 * i] = 0.2f + 0.5f * src.UV[2 * i];
    src.UV[2 * i + 1] = 0.1f + 0.8f * src.UV[2 * i + 1];
  }
  Doc d;
  d.require("KHR_mesh_quantization");
  d.require("KHR_texture_transform");
  std::string pos, nrm, uv, idx;
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) append<float>(pos, src.V[3 * i + size_t(c)]);
    for (int c = 0; c < 3; ++c) append<float>(nrm, src.N[3 * i + size_t(c)]);
    append<uint16_t>(uv, uint16_t(std::lround((src.UV[2 * i] - 0.2f) / 0.5f * 65535.0f)));
    append<uint16_t>(uv, uint16_t(std::lround((src.UV[2 * i + 1] - 0.1f) / 0.8f * 65535.0f)));
  }
  for (uint32_t i : src.F) append<uint32_t>(idx, i);
  const size_t n = src.num_vertices();
  d.prim()["attributes"]["POSITION"] = d.accessor(d.view(pos), kFloat, n, "VEC3");
  d.prim()["attributes"]["NORMAL"] = d.accessor(d.view(nrm), kFloat, n, "VEC3");
  d.prim()["attributes"]["TEXCOORD_0"] = d.accessor(d.view(uv, 4), kUnsignedShort, n, "VEC2", true);
  d.prim()["indices"] = d.accessor(d.view(idx), kUnsignedInt, src.F.size(), "SCALAR");
  d.prim()["material"] = 0;
  d.j["images"] = json::array({{{"uri", "albedo.png"}}});
  d.j["textures"] = json::array({{{"source", 0}}});
  const json t = {{"offset", {0.2, 0.1}}, {"scale", {0.5, 0.8}}};
  d.j["materials"] = json::array(
      {{{"pbrMetallicRoughness",
         {{"baseColorTexture", {{"index", 0}, {"extensions", {{"KHR_texture_transform", t}}}}}}}}});
  TempDir dir;
  const std::string path = dir.file("uv_quantised.glb");
  write_bytes(path, d.glb());
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  Tolerance tol;
  tol.uv = 0.8f / 65535.0f;  // half a step of the coarser axis, twice
  expect_same_mesh(*r, src, tol);
}

TEST(GltfTextureTransform, MalformedTransformIsAnError) {
  TempDir dir;
  const std::string path = dir.file("bad_transform.glb");
  write_bytes(path, textured_quad({{"offset", {1}}}, 1));
  auto r = read_gltf(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("offset"), std::string::npos) << r.error().message;
}

// ---- EXT_meshopt_compression ----

enum class IndexCodec { Triangles, Indices };

// Adds a view whose data lives compressed in buffer 0 and whose fallback is buffer 1 (no data).
int meshopt_view(Doc& d, size_t* fallback_length, const std::string& compressed, size_t count, size_t stride,
                 const char* mode, const char* filter, bool vertex_view) {
  const size_t at = d.put(compressed);
  json ext = {{"buffer", 0},          {"byteOffset", at}, {"byteLength", compressed.size()},
              {"byteStride", stride}, {"count", count},   {"mode", mode}};
  if (filter) ext["filter"] = filter;
  json v = {{"buffer", 1}, {"byteOffset", *fallback_length}, {"byteLength", count * stride}};
  if (vertex_view) v["byteStride"] = stride;
  v["extensions"] = {{"EXT_meshopt_compression", ext}};
  *fallback_length += (count * stride + 3) / 4 * 4;
  d.j["bufferViews"].push_back(v);
  return int(d.j["bufferViews"].size() - 1);
}

std::string encode_vertices(const std::string& raw, size_t count, size_t stride) {
  std::string out(meshopt_encodeVertexBufferBound(count, stride), '\0');
  out.resize(meshopt_encodeVertexBuffer(reinterpret_cast<unsigned char*>(out.data()), out.size(), raw.data(),
                                        count, stride));
  return out;
}

std::string encode_indices(const std::vector<uint32_t>& idx, size_t vertices, IndexCodec codec) {
  std::string out;
  if (codec == IndexCodec::Triangles) {
    out.resize(meshopt_encodeIndexBufferBound(idx.size(), vertices));
    out.resize(meshopt_encodeIndexBuffer(reinterpret_cast<unsigned char*>(out.data()), out.size(), idx.data(),
                                         idx.size()));
  } else {
    out.resize(meshopt_encodeIndexSequenceBound(idx.size(), vertices));
    out.resize(meshopt_encodeIndexSequence(reinterpret_cast<unsigned char*>(out.data()), out.size(),
                                           idx.data(), idx.size()));
  }
  return out;
}

// gltfpack's layout: quantised positions (14-bit unsigned shorts, stride 8), octahedral 8-bit normals,
// 16-bit normalised UVs, all ATTRIBUTES-coded; TRIANGLES-coded indices; a fallback buffer with no data.
struct MeshoptFile {
  Doc doc;
  double step = 0;  // position quantisation step
};

MeshoptFile meshopt_grid(const SourceMesh& src, bool mark_fallback) {
  MeshoptFile f;
  Doc& d = f.doc;
  d.require("KHR_mesh_quantization");
  d.require("EXT_meshopt_compression");
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
  for (size_t i = 0; i < src.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) {
      lo[c] = std::min(lo[c], double(src.V[3 * i + size_t(c)]));
      hi[c] = std::max(hi[c], double(src.V[3 * i + size_t(c)]));
    }
  }
  f.step = (hi - lo).maxCoeff() / 16383.0;
  const size_t n = src.num_vertices();
  std::string pos, uv;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c)
      append<uint16_t>(pos, uint16_t(std::lround((src.V[3 * i + size_t(c)] - lo[c]) / f.step)));
    append<uint16_t>(pos, 0);
    for (int c = 0; c < 2; ++c)
      append<uint16_t>(uv, uint16_t(std::lround(src.UV[2 * i + size_t(c)] * 65535.0f)));
  }
  std::vector<float> n4;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) n4.push_back(src.N[3 * i + size_t(c)]);
    n4.push_back(0.0f);
  }
  std::string nrm(n * 4, '\0');
  meshopt_encodeFilterOct(nrm.data(), n, 4, 8, n4.data());

  size_t fallback = 0;
  const int pv = meshopt_view(d, &fallback, encode_vertices(pos, n, 8), n, 8, "ATTRIBUTES", nullptr, true);
  const int nv =
      meshopt_view(d, &fallback, encode_vertices(nrm, n, 4), n, 4, "ATTRIBUTES", "OCTAHEDRAL", true);
  const int uvv = meshopt_view(d, &fallback, encode_vertices(uv, n, 4), n, 4, "ATTRIBUTES", nullptr, true);
  const int iv = meshopt_view(d, &fallback, encode_indices(src.F, n, IndexCodec::Triangles), src.F.size(), 4,
                              "TRIANGLES", nullptr, false);
  d.prim()["attributes"]["POSITION"] = d.accessor(pv, kUnsignedShort, n, "VEC3");
  d.prim()["attributes"]["NORMAL"] = d.accessor(nv, kByte, n, "VEC3", true);
  d.prim()["attributes"]["TEXCOORD_0"] = d.accessor(uvv, kUnsignedShort, n, "VEC2", true);
  d.prim()["indices"] = d.accessor(iv, kUnsignedInt, src.F.size(), "SCALAR");
  json fb = {{"byteLength", fallback}};
  if (mark_fallback) fb["extensions"] = {{"EXT_meshopt_compression", {{"fallback", true}}}};
  d.j["buffers"].push_back(fb);
  d.j["nodes"][0]["translation"] = {lo.x(), lo.y(), lo.z()};
  d.j["nodes"][0]["scale"] = {f.step, f.step, f.step};
  return f;
}

Tolerance meshopt_grid_tolerance(double step) {
  Tolerance tol;
  tol.position = float(step * 0.5 + 1e-5);
  tol.normal = 0.03f;  // 8-bit octahedral
  tol.uv = 1.0f / 65535.0f;
  return tol;
}

TEST(GltfMeshopt, GltfpackStyleGlbWithMarkedFallbackBuffer) {
  const SourceMesh src = grid(24);
  MeshoptFile f = meshopt_grid(src, true);
  TempDir dir;
  const std::string path = dir.file("grid_meshopt.glb");
  write_bytes(path, f.doc.glb());
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_same_mesh(*r, src, meshopt_grid_tolerance(f.step));
}

TEST(GltfMeshopt, UnmarkedFallbackBufferWithoutUri) {
  const SourceMesh src = grid(9);
  MeshoptFile f = meshopt_grid(src, false);
  TempDir dir;
  const std::string path = dir.file("unmarked.glb");
  write_bytes(path, f.doc.glb());
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_same_mesh(*r, src, meshopt_grid_tolerance(f.step));
}

// The real head from the shared data in a text .gltf with an external .bin: float positions through the
// EXPONENTIAL filter, 16-bit octahedral normals, float UVs, indices as an INDICES (index sequence) stream.
TEST(GltfMeshopt, RealHeadAsTextGltfWithExponentialFilterAndIndexSequence) {
  auto src = head();
  if (!src) GTEST_SKIP() << "shared data not found under " << MESHREEL_SHARED_DATA_DIR << "/photogrammetry";
  const size_t n = src->num_vertices();
  Doc d;
  d.require("EXT_meshopt_compression");
  std::string pos(n * 12, '\0');
  constexpr int kMantissaBits = 20;
  meshopt_encodeFilterExp(pos.data(), n, 12, kMantissaBits, src->V.data());
  std::vector<float> n4;
  for (size_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) n4.push_back(src->N[3 * i + size_t(c)]);
    n4.push_back(0.0f);
  }
  std::string nrm(n * 8, '\0');
  meshopt_encodeFilterOct(nrm.data(), n, 8, 16, n4.data());
  size_t fallback = 0;
  const int pv =
      meshopt_view(d, &fallback, encode_vertices(pos, n, 12), n, 12, "ATTRIBUTES", "EXPONENTIAL", true);
  const int nv =
      meshopt_view(d, &fallback, encode_vertices(nrm, n, 8), n, 8, "ATTRIBUTES", "OCTAHEDRAL", true);
  const int uvv =
      meshopt_view(d, &fallback, encode_vertices(bytes_of(src->UV), n, 8), n, 8, "ATTRIBUTES", nullptr, true);
  const int iv = meshopt_view(d, &fallback, encode_indices(src->F, n, IndexCodec::Indices), src->F.size(), 4,
                              "INDICES", nullptr, false);
  d.prim()["attributes"]["POSITION"] = d.accessor(pv, kFloat, n, "VEC3");
  d.prim()["attributes"]["NORMAL"] = d.accessor(nv, kShort, n, "VEC3", true);
  d.prim()["attributes"]["TEXCOORD_0"] = d.accessor(uvv, kFloat, n, "VEC2");
  d.prim()["indices"] = d.accessor(iv, kUnsignedInt, src->F.size(), "SCALAR");
  d.j["buffers"].push_back(
      {{"byteLength", fallback}, {"extensions", {{"EXT_meshopt_compression", {{"fallback", true}}}}}});
  TempDir dir;
  write_bytes(dir.file("head.bin"), d.bin);
  d.j["buffers"][0] = {{"byteLength", d.bin.size()}, {"uri", "head.bin"}};
  const std::string path = dir.file("head.gltf");
  write_bytes(path, d.j.dump());
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  float extent = 0;
  for (float x : src->V) extent = std::max(extent, std::abs(x));
  Tolerance tol;
  tol.position = extent * std::ldexp(1.0f, -(kMantissaBits - 2));  // exponent shared by the three components
  tol.normal = 3e-4f;                                              // 16-bit octahedral
  tol.uv = 1e-6f;                                                  // floats: only the v flip rounds
  expect_same_mesh(*r, *src, tol);
}

// ---- KHR_draco_mesh_compression ----

struct DracoFile {
  std::string glb;
  float position_step = 0;
};

// Encodes `src` with Draco's edgebreaker and quantisation (positions 14 bits, normals 10, UVs 12), the way
// gltf-pipeline and Blender write it: accessors with count and type only, the bitstream in one bufferView.
DracoFile draco_glb(const SourceMesh& src, std::string* bitstream = nullptr) {
  draco::Mesh mesh;
  const size_t n = src.num_vertices();
  mesh.set_num_points(uint32_t(n));
  auto add = [&](draco::GeometryAttribute::Type type, int components, const std::vector<float>& values) {
    draco::GeometryAttribute ga;
    ga.Init(type, nullptr, uint8_t(components), draco::DT_FLOAT32, false, int64_t(sizeof(float)) * components,
            0);
    const int id = mesh.AddAttribute(ga, true, uint32_t(n));
    for (size_t i = 0; i < n; ++i) {
      mesh.attribute(id)->SetAttributeValue(draco::AttributeValueIndex(uint32_t(i)),
                                            &values[i * size_t(components)]);
    }
    return mesh.attribute(id)->unique_id();
  };
  const uint32_t pos_id = add(draco::GeometryAttribute::POSITION, 3, src.V);
  const uint32_t nrm_id = add(draco::GeometryAttribute::NORMAL, 3, src.N);
  const uint32_t uv_id = add(draco::GeometryAttribute::TEX_COORD, 2, src.UV);
  for (size_t f = 0; f < src.F.size() / 3; ++f) {
    mesh.AddFace({draco::PointIndex(src.F[3 * f]), draco::PointIndex(src.F[3 * f + 1]),
                  draco::PointIndex(src.F[3 * f + 2])});
  }
  draco::Encoder encoder;
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, 14);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::NORMAL, 10);
  encoder.SetAttributeQuantization(draco::GeometryAttribute::TEX_COORD, 12);
  encoder.SetSpeedOptions(5, 5);
  draco::EncoderBuffer out;
  const draco::Status st = encoder.EncodeMeshToBuffer(mesh, &out);
  EXPECT_TRUE(st.ok()) << st.error_msg_string();
  const std::string stream(out.data(), out.size());
  if (bitstream) *bitstream = stream;

  float extent = 0;
  for (int c = 0; c < 3; ++c) {
    float lo = 1e30f, hi = -1e30f;
    for (size_t i = 0; i < n; ++i) {
      lo = std::min(lo, src.V[3 * i + size_t(c)]);
      hi = std::max(hi, src.V[3 * i + size_t(c)]);
    }
    extent = std::max(extent, hi - lo);
  }
  Doc d;
  d.require("KHR_draco_mesh_compression");
  const int view = d.view(stream);
  d.prim()["attributes"]["POSITION"] = d.accessor(-1, kFloat, n, "VEC3");
  d.prim()["attributes"]["NORMAL"] = d.accessor(-1, kFloat, n, "VEC3");
  d.prim()["attributes"]["TEXCOORD_0"] = d.accessor(-1, kFloat, n, "VEC2");
  d.prim()["indices"] = d.accessor(-1, kUnsignedShort, src.F.size(), "SCALAR");
  d.prim()["extensions"] = {
      {"KHR_draco_mesh_compression",
       {{"bufferView", view},
        {"attributes", {{"POSITION", pos_id}, {"NORMAL", nrm_id}, {"TEXCOORD_0", uv_id}}}}}};
  return {d.glb(), extent / 16383.0f};
}

// Draco's edgebreaker renumbers vertices and may rotate and reorder triangles, so the comparison matches
// each decoded vertex to its nearest original one and compares triangles as sets.
TEST(GltfDraco, EdgebreakerRoundTripOfAGrid) {
  const SourceMesh src = grid(20);
  const DracoFile f = draco_glb(src);
  TempDir dir;
  const std::string path = dir.file("grid_draco.glb");
  write_bytes(path, f.glb);
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(size_t(r->num_vertices()), src.num_vertices());
  ASSERT_EQ(size_t(r->num_faces()) * 3, src.F.size());
  EXPECT_EQ(validate_mesh(*r), "");
  ASSERT_TRUE(r->has_uvs());
  ASSERT_EQ(r->N.rows(), r->V.rows());

  std::vector<int> to_src(size_t(r->num_vertices()), -1);
  float worst_p = 0, worst_n = 0, worst_uv = 0;
  for (int i = 0; i < r->num_vertices(); ++i) {
    float best = 1e30f;
    for (size_t k = 0; k < src.num_vertices(); ++k) {
      const float dx = r->V(i, 0) - src.V[3 * k], dy = r->V(i, 1) - src.V[3 * k + 1],
                  dz = r->V(i, 2) - src.V[3 * k + 2];
      const float dd = dx * dx + dy * dy + dz * dz;
      if (dd < best) best = dd, to_src[size_t(i)] = int(k);
    }
    const size_t k = size_t(to_src[size_t(i)]);
    for (int c = 0; c < 3; ++c) {
      worst_p = std::max(worst_p, std::abs(r->V(i, c) - src.V[3 * k + size_t(c)]));
      worst_n = std::max(worst_n, std::abs(r->N(i, c) - src.N[3 * k + size_t(c)]));
    }
    worst_uv = std::max(worst_uv, std::abs(r->UV(i, 0) - src.UV[2 * k]));
    worst_uv = std::max(worst_uv, std::abs(r->UV(i, 1) - (1.0f - src.UV[2 * k + 1])));
  }
  EXPECT_LE(worst_p, f.position_step);  // 14-bit grid: within one step
  EXPECT_GT(worst_p, 0.0f) << "positions came back unquantised?";
  EXPECT_LE(worst_n, 0.01f);            // 10-bit octahedral
  EXPECT_LE(worst_uv, 1.0f / 4095.0f);  // 12 bits over [0, 1]
  // Every original vertex is matched once, and the triangles are the same set with the same winding.
  std::vector<int> seen(src.num_vertices(), 0);
  for (int k : to_src) ++seen[size_t(k)];
  EXPECT_TRUE(std::all_of(seen.begin(), seen.end(), [](int s) { return s == 1; }));
  std::set<std::tuple<uint32_t, uint32_t, uint32_t>> want, got;
  for (size_t t = 0; t < src.F.size() / 3; ++t)
    want.insert(canonical(src.F[3 * t], src.F[3 * t + 1], src.F[3 * t + 2]));
  for (int t = 0; t < r->num_faces(); ++t) {
    got.insert(canonical(uint32_t(to_src[size_t(r->F(t, 0))]), uint32_t(to_src[size_t(r->F(t, 1))]),
                         uint32_t(to_src[size_t(r->F(t, 2))])));
  }
  EXPECT_EQ(got, want);
}

// ---- Node transforms: a mirror flips the winding back ----

TEST(GltfNodes, MirroredNodeKeepsTrianglesFacingOutwards) {
  Doc d;
  std::string pos, idx;
  for (float x : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}) append<float>(pos, x);
  for (uint16_t i : {0, 1, 2}) append<uint16_t>(idx, i);
  d.prim()["attributes"]["POSITION"] = d.accessor(d.view(pos), kFloat, 3, "VEC3");
  d.prim()["indices"] = d.accessor(d.view(idx), kUnsignedShort, 3, "SCALAR");
  d.j["nodes"] = json::array({{{"mesh", 0}}, {{"mesh", 0}, {"scale", {-1, 1, 1}}}});
  d.j["scenes"][0]["nodes"] = {0, 1};
  TempDir dir;
  const std::string path = dir.file("mirrored.glb");
  write_bytes(path, d.glb());
  auto r = read_gltf(path);
  ASSERT_TRUE(r.ok()) << r.error().message;
  ASSERT_EQ(r->num_faces(), 2);
  for (int f = 0; f < 2; ++f) {
    const Eigen::Vector3f a = r->V.row(r->F(f, 0)), b = r->V.row(r->F(f, 1)), c = r->V.row(r->F(f, 2));
    EXPECT_GT((b - a).cross(c - a).z(), 0.0f) << "face " << f << " faces away";
  }
}

// ---- Bad input: an Error naming the file and the problem, never a crash ----

void expect_error(const std::string& path, const std::string& bytes, const std::string& says) {
  write_bytes(path, bytes);
  auto r = read_gltf(path);
  ASSERT_FALSE(r.ok()) << path << " was accepted";
  EXPECT_NE(r.error().message.find(path), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find(says), std::string::npos)
      << "expected '" << says << "' in: " << r.error().message;
}

TEST(GltfCompressedErrors, UnknownRequiredExtensionIsNamed) {
  Doc d;
  std::string pos;
  for (float x : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}) append<float>(pos, x);
  d.prim()["attributes"]["POSITION"] = d.accessor(d.view(pos), kFloat, 3, "VEC3");
  d.require("KHR_mesh_quantization");
  d.require("EXT_frobnicated_geometry");
  TempDir dir;
  expect_error(dir.file("unknown.glb"), d.glb(), "EXT_frobnicated_geometry");
  // Used but not required is fine: the geometry is still readable.
  Doc ok = d;
  ok.j["extensionsRequired"] = {"KHR_mesh_quantization"};
  write_bytes(dir.file("used_only.glb"), ok.glb());
  auto r = read_gltf(dir.file("used_only.glb"));
  EXPECT_TRUE(r.ok()) << r.error().message;
}

struct MeshoptDamage {
  const char* name;
  void (*damage)(MeshoptFile& f);
  const char* says;
};

class GltfMeshoptErrors : public ::testing::TestWithParam<MeshoptDamage> {};

TEST_P(GltfMeshoptErrors, AreReportedNotFatal) {
  MeshoptFile f = meshopt_grid(grid(8), true);
  GetParam().damage(f);
  TempDir dir;
  expect_error(dir.file(std::string(GetParam().name) + ".glb"), f.doc.glb(), GetParam().says);
}

json& ext_of(MeshoptFile& f, int view) {
  return f.doc.j["bufferViews"][size_t(view)]["extensions"]["EXT_meshopt_compression"];
}

INSTANTIATE_TEST_SUITE_P(
    Damage, GltfMeshoptErrors,
    ::testing::Values(
        // The stream is cut short while its byteLength says so: the decoder must notice.
        MeshoptDamage{
            "TruncatedVertexStream",
            [](MeshoptFile& f) { ext_of(f, 0)["byteLength"] = ext_of(f, 0)["byteLength"].get<size_t>() / 2; },
            "truncated or corrupt"},
        MeshoptDamage{
            "TruncatedIndexStream",
            [](MeshoptFile& f) { ext_of(f, 3)["byteLength"] = ext_of(f, 3)["byteLength"].get<size_t>() - 9; },
            "truncated or corrupt"},
        // The file ends before the compressed bytes do.
        MeshoptDamage{"CompressedBytesPastBufferEnd",
                      [](MeshoptFile& f) { f.doc.bin.resize(f.doc.bin.size() - 16); },
                      "reach past the end of buffer 0"},
        // A count no stream of that size could hold: refused before anything is allocated.
        MeshoptDamage{"HugeCount",
                      [](MeshoptFile& f) {
                        ext_of(f, 0)["count"] = uint64_t(1) << 50;
                        f.doc.j["bufferViews"][0]["byteLength"] = (uint64_t(1) << 50) * 8;
                      },
                      "cannot come from"},
        MeshoptDamage{"CountDoesNotFillView",
                      [](MeshoptFile& f) { ext_of(f, 0)["count"] = ext_of(f, 0)["count"].get<size_t>() - 1; },
                      "do not fill the bufferView"},
        MeshoptDamage{"AttributeStrideNotMultipleOf4", [](MeshoptFile& f) { ext_of(f, 0)["byteStride"] = 6; },
                      "byteStride 6"},
        MeshoptDamage{"TrianglesCountNotMultipleOf3",
                      [](MeshoptFile& f) { ext_of(f, 3)["count"] = ext_of(f, 3)["count"].get<size_t>() - 1; },
                      "not a multiple of 3"},
        MeshoptDamage{"FilterOnIndices", [](MeshoptFile& f) { ext_of(f, 3)["filter"] = "OCTAHEDRAL"; },
                      "only allowed with ATTRIBUTES"},
        MeshoptDamage{"QuaternionNeedsStride8", [](MeshoptFile& f) { ext_of(f, 1)["filter"] = "QUATERNION"; },
                      "QUATERNION needs byteStride 8"},
        MeshoptDamage{"UnknownMode", [](MeshoptFile& f) { ext_of(f, 2)["mode"] = "VERTICES"; },
                      "unknown mode"},
        MeshoptDamage{"SourceBufferMissing", [](MeshoptFile& f) { ext_of(f, 2)["buffer"] = 7; }, "buffer 7"},
        // An uncompressed view on the fallback buffer would read bytes that are not there.
        MeshoptDamage{"PlainViewOnFallbackBuffer",
                      [](MeshoptFile& f) { f.doc.j["bufferViews"][2].erase("extensions"); },
                      "fallback buffer"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(GltfCompressedErrors, DracoBitstreamDamage) {
  const SourceMesh src = grid(10);
  std::string stream;
  DracoFile f = draco_glb(src, &stream);
  TempDir dir;
  // The GLB's BIN chunk starts with the bitstream (the Doc's first view): overwrite or cut it in place.
  const size_t bin_at = f.glb.size() - ((stream.size() + 3) / 4 * 4);
  ASSERT_EQ(f.glb.compare(bin_at, stream.size(), stream), 0);
  {
    std::string garbage = f.glb;
    for (size_t i = 0; i < stream.size(); ++i) garbage[bin_at + i] = char(0xA5 ^ (i * 31));
    expect_error(dir.file("garbage_draco.glb"), garbage, "Draco cannot decode");
  }
  {
    // The header survives; the connectivity and attributes are zeros.
    std::string zeroed = f.glb;
    for (size_t i = stream.size() / 4; i < stream.size(); ++i) zeroed[bin_at + i] = '\0';
    write_bytes(dir.file("zeroed_draco.glb"), zeroed);
    auto r = read_gltf(dir.file("zeroed_draco.glb"));
    // Draco may decode zeros into something; whatever comes back must be a valid mesh or a named error.
    if (r.ok()) {
      EXPECT_EQ(validate_mesh(*r), "");
    } else {
      EXPECT_NE(r.error().message.find(dir.file("zeroed_draco.glb")), std::string::npos) << r.error().message;
    }
  }
}

TEST(GltfCompressedErrors, DracoBitstreamTruncated) {
  const SourceMesh src = grid(10);
  std::string stream;
  DracoFile f = draco_glb(src, &stream);
  // Rebuild with the bufferView shortened to half the stream: a cut download.
  const size_t json_len = [&] {
    uint32_t l;
    std::memcpy(&l, f.glb.data() + 12, 4);
    return size_t(l);
  }();
  json doc = json::parse(f.glb.substr(20, json_len));
  doc["bufferViews"][0]["byteLength"] = stream.size() / 2;
  TempDir dir;
  expect_error(dir.file("truncated_draco.glb"), make_glb(doc, stream), "Draco cannot decode");
}

TEST(GltfCompressedErrors, DracoAttributeIdMissing) {
  const SourceMesh src = grid(6);
  std::string stream;
  DracoFile f = draco_glb(src, &stream);
  const size_t json_len = [&] {
    uint32_t l;
    std::memcpy(&l, f.glb.data() + 12, 4);
    return size_t(l);
  }();
  json doc = json::parse(f.glb.substr(20, json_len));
  doc["meshes"][0]["primitives"][0]["extensions"]["KHR_draco_mesh_compression"]["attributes"]["NORMAL"] = 42;
  TempDir dir;
  expect_error(dir.file("draco_id.glb"), make_glb(doc, stream), "no attribute with id 42");
}

// A GLB buffer of 0 bytes makes tinygltf 2.7 index past an empty vector (std::out_of_range): an Error.
TEST(GltfCompressedErrors, EmptyGlbBufferIsAnErrorNotACrash) {
  Doc d;
  std::string pos;
  for (int i = 0; i < 9; ++i) append<float>(pos, float(i % 2));
  d.prim()["attributes"]["POSITION"] = d.accessor(d.view(pos), kFloat, 3, "VEC3");
  d.j["buffers"][0]["byteLength"] = 0;
  TempDir dir;
  write_bytes(dir.file("empty_buffer.glb"), make_glb(d.j, d.bin));
  auto r = read_gltf(dir.file("empty_buffer.glb"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find(dir.file("empty_buffer.glb")), std::string::npos) << r.error().message;
}

}  // namespace
}  // namespace meshreel
