// Broken files of every kind the readers meet: each must come back as an Error naming the file, never a
// crash, a hang, a huge allocation or a silently wrong mesh.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "meshreel/io/gltf.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/obj.h"
#include "meshreel/io/ply.h"
#include "test_support.h"

namespace meshreel {
namespace {

using ::meshreel::test_support::TempDir;
using ::meshreel::test_support::read_text;
using ::meshreel::test_support::write_bytes;
using ::meshreel::test_support::write_text;

namespace fs = std::filesystem;

template <class T>
void append(std::string& out, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));  // little-endian hosts only, like the files
  out.append(raw, sizeof(T));
}

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    uint32_t n = uint8_t(in[i]) << 16;
    if (i + 1 < in.size()) n |= uint8_t(in[i + 1]) << 8;
    if (i + 2 < in.size()) n |= uint8_t(in[i + 2]);
    out += k[(n >> 18) & 63];
    out += k[(n >> 12) & 63];
    out += i + 1 < in.size() ? k[(n >> 6) & 63] : '=';
    out += i + 2 < in.size() ? k[n & 63] : '=';
  }
  return out;
}

// A one-triangle glTF: positions at 0 (36 bytes), uint16 indices at 36 (6 bytes, padded to 8).
std::string triangle_buffer(uint16_t last_index) {
  std::string b;
  for (float x : {0.0f, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}) append<float>(b, x);
  for (uint16_t i : {uint16_t(0), uint16_t(1), last_index}) append<uint16_t>(b, i);
  b.append(2, '\0');
  return b;
}

std::string triangle_gltf_json(const std::string& buffer_member, size_t position_count) {
  return std::string(R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],)") +
         R"("nodes": [{"mesh": 0}], "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],)" +
         R"("buffers": [)" + buffer_member + "]," +
         R"("bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},)" +
         R"({"buffer": 0, "byteOffset": 36, "byteLength": 6}],)" +
         R"("accessors": [{"bufferView": 0, "componentType": 5126, "count": )" +
         std::to_string(position_count) +
         R"(, "type": "VEC3"}, {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}]})";
}

std::string embedded_gltf(size_t position_count, uint16_t last_index) {
  return triangle_gltf_json(R"({"byteLength": 44, "uri": "data:application/octet-stream;base64,)" +
                                base64(triangle_buffer(last_index)) + "\"}",
                            position_count);
}

std::string glb() {
  std::string json = triangle_gltf_json(R"({"byteLength": 44})", 3), bin = triangle_buffer(2);
  while (json.size() % 4) json += ' ';
  std::string out;
  append<uint32_t>(out, 0x46546C67u);
  append<uint32_t>(out, 2u);
  append<uint32_t>(out, static_cast<uint32_t>(12 + 8 + json.size() + 8 + bin.size()));
  append<uint32_t>(out, static_cast<uint32_t>(json.size()));
  append<uint32_t>(out, 0x4E4F534Au);
  out += json;
  append<uint32_t>(out, static_cast<uint32_t>(bin.size()));
  append<uint32_t>(out, 0x004E4942u);
  out += bin;
  return out;
}

const char* kPlyXyzHeaderLe =
    "ply\nformat binary_little_endian 1.0\nelement vertex 3\n"
    "property float x\nproperty float y\nproperty float z\n";

std::string ply_binary_triangle_body(float first_x) {
  std::string b;
  for (float x : {first_x, 0.0f, 0.0f, 1.0f, 0.0f, 0.0f, 0.0f, 1.0f, 0.0f}) append<float>(b, x);
  return b;
}

enum class Reader { Obj, Ply, Gltf, None };

struct Case {
  std::string name;     // test name
  std::string file;     // file name inside the temp dir
  std::string bytes;    // contents
  Reader reader;        // the format-specific reader to try besides read_mesh
  std::string keyword;  // must appear in the message (case-insensitive) when set; "line N" also matches
                        // the compiler-style "file:N:"
  enum Kind { File, Directory, Missing } kind = File;
};

// Names the case in gtest's output instead of dumping its bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.name << " (" << c.file << ")"; }

std::vector<Case> cases() {
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::string ply_ascii_xyz =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  const std::string ply_face = "element face 1\nproperty list uchar int vertex_indices\n";
  std::vector<Case> c;
  // OBJ
  c.push_back(
      {"ObjFaceIndexOutOfRange", "face_out_of_range.obj", tri + "f 1 2 4\n", Reader::Obj, "vertex 4"});
  c.push_back({"ObjIndexZero", "index_zero.obj", tri + "f 0 1 2\n", Reader::Obj, "line 4"});
  c.push_back({"ObjNonNumericCoordinate", "non_numeric.obj", "v 0 0 0\nv 1 abc 0\nv 0 1 0\nf 1 2 3\n",
               Reader::Obj, "line 2"});
  c.push_back(
      {"ObjNanCoordinate", "nan_coord.obj", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", Reader::Obj, "line 2"});
  c.push_back(
      {"ObjInfCoordinate", "inf_coord.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n", Reader::Obj, "line 3"});
  c.push_back({"ObjOverflowCoordinate", "overflow_coord.obj", "v 0 0 1e400\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
               Reader::Obj, ""});
  c.push_back({"ObjTwoVertexFace", "two_vertex_face.obj", tri + "f 1 2\n", Reader::Obj, "line 4"});
  c.push_back(
      {"ObjNegativeIndexPastStart", "negative_past_start.obj", tri + "f -4 -2 -1\n", Reader::Obj, "line 4"});
  c.push_back({"ObjEmptyFile", "empty.obj", "", Reader::Obj, ""});
  c.push_back({"ObjCommentsOnly", "comments_only.obj", "# exported by nothing\n\n", Reader::Obj, ""});
  c.push_back({"ObjUvIndexOutOfRange", "uv_out_of_range.obj", tri + "vt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/5\n",
               Reader::Obj, "texture"});
  c.push_back({"ObjNormalIndexOutOfRange", "normal_out_of_range.obj", tri + "vn 0 0 1\nf 1//1 2//1 3//2\n",
               Reader::Obj, "normal"});
  c.push_back({"ObjHugeIndex", "huge_index.obj", tri + "f 1 2 99999999999\n", Reader::Obj, "line 4"});
  c.push_back({"ObjGarbageInFace", "garbage_face.obj", tri + "f 1 2 x\n", Reader::Obj, ""});
  // PLY
  {
    std::string body = ply_binary_triangle_body(0.0f).substr(0, 20);
    c.push_back({"PlyTruncatedBinaryBody", "truncated_body.ply",
                 std::string(kPlyXyzHeaderLe) + "end_header\n" + body, Reader::Ply, "truncated"});
  }
  c.push_back({"PlyHugeVertexCount", "huge_count.ply",
               "ply\nformat binary_little_endian 1.0\nelement vertex 1099511627776\n"
               "property float x\nproperty float y\nproperty float z\nend_header\n" +
                   ply_binary_triangle_body(0.0f),
               Reader::Ply, ""});
  c.push_back({"PlyHugeFaceCount", "huge_face_count.ply",
               ply_ascii_xyz + "element face 4000000000\nproperty list uchar int vertex_indices\nend_header\n"
                               "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n",
               Reader::Ply, ""});
  c.push_back({"PlyMissingEndHeader", "missing_end_header.ply", ply_ascii_xyz + "0 0 0\n1 0 0\n0 1 0\n",
               Reader::Ply, "end_header"});
  c.push_back({"PlyUnknownFormat", "unknown_format.ply",
               "ply\nformat binary_middle_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
               "property float z\nend_header\n" +
                   ply_binary_triangle_body(0.0f),
               Reader::Ply, "format"});
  c.push_back({"PlyAsciiListCountTooLarge", "list_count_255.ply",
               ply_ascii_xyz + ply_face + "end_header\n0 0 0\n1 0 0\n0 1 0\n255 0 1 2\n", Reader::Ply,
               "truncated"});
  c.push_back({"PlyAsciiListCountNegative", "list_count_negative.ply",
               ply_ascii_xyz + "element face 1\nproperty list char int vertex_indices\nend_header\n"
                               "0 0 0\n1 0 0\n0 1 0\n-3 0 1 2\n",
               Reader::Ply, ""});
  {
    std::string body = ply_binary_triangle_body(0.0f);
    append<uint8_t>(body, 255);
    for (int32_t i : {0, 1, 2}) append<int32_t>(body, i);
    c.push_back({"PlyBinaryListCountPastEnd", "binary_list_255.ply",
                 std::string(kPlyXyzHeaderLe) + ply_face + "end_header\n" + body, Reader::Ply, "truncated"});
  }
  c.push_back({"PlyFaceIndexOutOfRange", "face_index_out_of_range.ply",
               ply_ascii_xyz + ply_face + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n", Reader::Ply,
               "face 0"});
  c.push_back({"PlyNegativeFaceIndex", "face_index_negative.ply",
               ply_ascii_xyz + ply_face + "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", Reader::Ply, ""});
  c.push_back({"PlyNanInBinary", "nan_binary.ply",
               std::string(kPlyXyzHeaderLe) + "end_header\n" +
                   ply_binary_triangle_body(std::numeric_limits<float>::quiet_NaN()),
               Reader::Ply, "nan"});
  c.push_back({"PlyAsciiNonNumeric", "ascii_non_numeric.ply",
               ply_ascii_xyz + "end_header\n0 0 0\n1 zero 0\n0 1 0\n", Reader::Ply, "line 9"});
  c.push_back({"PlyAsciiTooFewRows", "ascii_too_few_rows.ply", ply_ascii_xyz + "end_header\n0 0 0\n1 0 0\n",
               Reader::Ply, ""});
  c.push_back(
      {"PlyUnknownPropertyType", "unknown_type.ply",
       "ply\nformat ascii 1.0\nelement vertex 1\nproperty float128 x\nproperty float y\nproperty float z\n"
       "end_header\n0 0 0\n",
       Reader::Ply, "float128"});
  c.push_back({"PlyOnlyMagic", "only_magic.ply", "ply", Reader::Ply, ""});
  c.push_back({"PlyWrongMagic", "wrong_magic.ply", "solid cube\nfacet normal 0 0 1\n", Reader::Ply, ""});
  c.push_back({"PlyNoVertexElement", "no_vertex_element.ply",
               "ply\nformat ascii 1.0\nelement thing 1\nproperty float a\nend_header\n1\n", Reader::Ply, ""});
  // glTF
  {
    std::mt19937 rng(42);
    std::string garbage(512, '\0');
    for (char& ch : garbage) ch = static_cast<char>(rng() & 0xff);
    c.push_back({"GltfGarbageGlb", "garbage.glb", garbage, Reader::Gltf, ""});
  }
  {
    const std::string whole = glb();
    c.push_back({"GltfTruncatedGlb", "truncated.glb", whole.substr(0, whole.size() - 24), Reader::Gltf, ""});
    c.push_back({"GltfGlbHeaderOnly", "header_only.glb", whole.substr(0, 12), Reader::Gltf, ""});
  }
  c.push_back(
      {"GltfJsonThatIsNotGltf", "not_gltf.gltf", R"({"hello": "world", "meshes": 7})", Reader::Gltf, ""});
  c.push_back({"GltfNotJson", "not_json.gltf", "this is not json at all {", Reader::Gltf, ""});
  c.push_back({"GltfNoMeshes", "no_meshes.gltf",
               R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": []}]})", Reader::Gltf, ""});
  c.push_back({"GltfAccessorPastBufferEnd", "accessor_past_end.gltf", embedded_gltf(300, 2), Reader::Gltf,
               "accessor"});
  c.push_back({"GltfIndexOutOfRange", "index_out_of_range.gltf", embedded_gltf(3, 7), Reader::Gltf, "index"});
  c.push_back({"GltfMissingBinFile", "missing_bin.gltf",
               triangle_gltf_json(R"({"byteLength": 44, "uri": "gone.bin"})", 3), Reader::Gltf, ""});
  // Any format
  c.push_back({"NonexistentObj", "ghost.obj", "", Reader::Obj, "", Case::Missing});
  c.push_back({"NonexistentPly", "ghost.ply", "", Reader::Ply, "", Case::Missing});
  c.push_back({"NonexistentGlb", "ghost.glb", "", Reader::Gltf, "", Case::Missing});
  c.push_back({"DirectoryGivenAsObj", "folder.obj", "", Reader::Obj, "", Case::Directory});
  c.push_back({"DirectoryGivenAsPly", "folder.ply", "", Reader::Ply, "", Case::Directory});
  c.push_back({"UnknownExtension", "mesh.xyz", "0 0 0\n1 0 0\n0 1 0\n", Reader::None, ""});
  c.push_back({"NoExtension", "mesh", tri + "f 1 2 3\n", Reader::None, ""});
  return c;
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return s;
}

void expect_good_error(const Case& c, const std::string& message, const char* via) {
  SCOPED_TRACE(via);
  testing::Test::RecordProperty(std::string("message_") + via, message);
  EXPECT_FALSE(message.empty());
  EXPECT_NE(message.find(c.file), std::string::npos) << "message does not name the file: " << message;
  if (!c.keyword.empty()) {
    bool found = lower(message).find(lower(c.keyword)) != std::string::npos;
    if (!found && c.keyword.rfind("line ", 0) == 0) {
      found = message.find(":" + c.keyword.substr(5) + ":") != std::string::npos;
    }
    EXPECT_TRUE(found) << "message lacks \"" << c.keyword << "\": " << message;
  }
}

class Malformed : public testing::TestWithParam<Case> {};

TEST_P(Malformed, ReturnsAnErrorNamingTheFile) {
  const Case& c = GetParam();
  SCOPED_TRACE(c.name);
  TempDir dir;
  const std::string path = dir.file(c.file);
  if (c.kind == Case::File) {
    std::ofstream out(path, std::ios::binary);
    out.write(c.bytes.data(), static_cast<std::streamsize>(c.bytes.size()));
    ASSERT_TRUE(out.good());
  } else if (c.kind == Case::Directory) {
    fs::create_directories(path);
  }

  // Every reader must give up, however large the counts in a header claim the file is: a reader that trusted
  // them would allocate without bound (ASan reports that) or loop (ctest's timeout reports that). How fast it
  // gives up is the machine's, and not asserted.
  auto via_read_mesh = read_mesh(path);
  ASSERT_FALSE(via_read_mesh.ok()) << "read_mesh accepted it: " << via_read_mesh->mesh.num_vertices()
                                   << " vertices, " << via_read_mesh->mesh.num_faces() << " faces";
  expect_good_error(c, via_read_mesh.error().message, "read_mesh");

  Expected<Mesh> direct = Error{"not run"};
  switch (c.reader) {
    case Reader::Obj:
      direct = read_obj(path);
      break;
    case Reader::Ply:
      direct = read_ply(path);
      break;
    case Reader::Gltf:
      direct = read_gltf(path);
      break;
    case Reader::None:
      break;
  }
  if (c.reader != Reader::None) {
    ASSERT_FALSE(direct.ok()) << "the format reader accepted it: " << direct->num_vertices() << " vertices";
    expect_good_error(c, direct.error().message, "format_reader");
  }
}

INSTANTIATE_TEST_SUITE_P(Files, Malformed, testing::ValuesIn(cases()),
                         [](const testing::TestParamInfo<Case>& info) { return info.param.name; });

TEST(MalformedTable, HasEnoughCasesOfEveryKind) {
  const std::vector<Case> all = cases();
  int obj = 0, ply = 0, gltf = 0;
  for (const Case& c : all) {
    obj += c.reader == Reader::Obj;
    ply += c.reader == Reader::Ply;
    gltf += c.reader == Reader::Gltf;
  }
  EXPECT_GE(all.size(), 20u);
  EXPECT_GE(obj, 10);
  EXPECT_GE(ply, 11);
  EXPECT_GE(gltf, 4);
}

// The same file, repaired, must read: the cases fail for the reason they name, not for a typo in the table.
TEST(MalformedTable, ControlFilesRead) {
  TempDir dir;
  const auto write = [&](const std::string& name, const std::string& bytes) {
    std::ofstream out(dir.file(name), std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return dir.file(name);
  };
  const std::string tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  auto obj = read_obj(write("ok.obj", tri + "f 1 2 3\n"));
  EXPECT_TRUE(obj.ok()) << obj.error().message;
  auto obj_neg = read_obj(write("ok_neg.obj", tri + "f -3 -2 -1\n"));
  EXPECT_TRUE(obj_neg.ok()) << obj_neg.error().message;
  const std::string ply_ascii_xyz =
      "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
  auto ply =
      read_ply(write("ok.ply", ply_ascii_xyz + "element face 1\nproperty list uchar int vertex_indices\n"
                                               "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_TRUE(ply.ok()) << ply.error().message;
  auto ply_bin = read_ply(
      write("ok_bin.ply", std::string(kPlyXyzHeaderLe) + "end_header\n" + ply_binary_triangle_body(0.0f)));
  EXPECT_TRUE(ply_bin.ok()) << ply_bin.error().message;
  auto gltf = read_gltf(write("ok.gltf", embedded_gltf(3, 2)));
  ASSERT_TRUE(gltf.ok()) << gltf.error().message;
  EXPECT_EQ(gltf->num_faces(), 1);
  auto glb_ok = read_gltf(write("ok.glb", glb()));
  ASSERT_TRUE(glb_ok.ok()) << glb_ok.error().message;
  EXPECT_EQ(glb_ok->num_faces(), 1);
}

}  // namespace
}  // namespace meshreel
