// MeshReel project folders. Content addressing after git's object store (a blob is named by the hash of
// its content, so "unchanged" is a name lookup, not a comparison); the hash is Collet's XXH64
// (github.com/Cyan4973/xxHash, doc/xxhash_spec.md), chosen for its speed over FNV-1a on arrays of hundreds
// of megabytes. The save order (blobs, fsync, manifest by rename, then clean-up) is the usual
// write-ahead-then-commit: the manifest's rename is the commit point.
#include "meshreel/io/project.h"

#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <unordered_map>
#include <unordered_set>

#include "meshreel/codec_v1.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

// Arrays are copied to and from the files as they lie in memory.
static_assert(std::endian::native == std::endian::little, "blobs are little-endian");

constexpr const char* kFormatName = "meshreel-project";
constexpr uint64_t kMaxRawBytes = uint64_t(2) << 30;  // one blob's arrays, inflated
constexpr uint64_t kMaxInflation = 1024;              // raw bytes per stored byte (bounds the work)
constexpr uint64_t kMaxBlobFileBytes = kMaxRawBytes + (uint64_t(64) << 20);
constexpr uint64_t kMaxManifestBytes = uint64_t(64) << 20;
constexpr uint64_t kMaxCount = uint64_t(1) << 40;  // any count in the manifest or a blob table
constexpr size_t kMaxArrays = 64;
constexpr size_t kMaxArrayName = 32;
constexpr int kMaxJsonDepth = 256;
// A blob may back at most this many copied values (meshes, textures, frames): a manifest naming one large
// blob a million times would otherwise make reading quadratic in effect.
constexpr int kMaxCopiesPerBlob = 256;
constexpr char kBlobMagic[8] = {'\x89', 'M', 'R', 'B', '\r', '\n', '\x1a', '\n'};
constexpr uint32_t kBlobVersion = 1;
constexpr size_t kBlobHeaderBytes = 48;

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// ---------------------------------------------------------------------------------------------- XXH64

constexpr uint64_t kP1 = 11400714785074694791ull, kP2 = 14029467366897019727ull, kP3 = 1609587929392839161ull,
                   kP4 = 9650029242287828579ull, kP5 = 2870177450012600261ull;

uint64_t load64(const unsigned char* p) {
  uint64_t v;
  std::memcpy(&v, p, 8);
  return v;
}
uint32_t load32(const unsigned char* p) {
  uint32_t v;
  std::memcpy(&v, p, 4);
  return v;
}
uint64_t xxh_round(uint64_t acc, uint64_t input) { return std::rotl(acc + input * kP2, 31) * kP1; }
uint64_t xxh_merge(uint64_t acc, uint64_t v) { return (acc ^ xxh_round(0, v)) * kP1 + kP4; }

uint64_t xxh64(const void* data, size_t len) {
  const auto* p = static_cast<const unsigned char*>(data);
  const unsigned char* const end = p + len;
  uint64_t h;
  if (len >= 32) {
    uint64_t v1 = kP1 + kP2, v2 = kP2, v3 = 0, v4 = 0 - kP1;
    const unsigned char* const limit = end - 32;
    do {
      v1 = xxh_round(v1, load64(p));
      v2 = xxh_round(v2, load64(p + 8));
      v3 = xxh_round(v3, load64(p + 16));
      v4 = xxh_round(v4, load64(p + 24));
      p += 32;
    } while (p <= limit);
    h = std::rotl(v1, 1) + std::rotl(v2, 7) + std::rotl(v3, 12) + std::rotl(v4, 18);
    h = xxh_merge(h, v1);
    h = xxh_merge(h, v2);
    h = xxh_merge(h, v3);
    h = xxh_merge(h, v4);
  } else {
    h = kP5;
  }
  h += uint64_t(len);
  for (; p + 8 <= end; p += 8) h = std::rotl(h ^ xxh_round(0, load64(p)), 27) * kP1 + kP4;
  if (p + 4 <= end) {
    h = std::rotl(h ^ (uint64_t(load32(p)) * kP1), 23) * kP2 + kP3;
    p += 4;
  }
  for (; p < end; ++p) h = std::rotl(h ^ (uint64_t(*p) * kP5), 11) * kP1;
  h ^= h >> 33;
  h *= kP2;
  h ^= h >> 29;
  h *= kP3;
  h ^= h >> 32;
  return h;
}

std::string hex64(uint64_t h) {
  char b[17];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(h));
  return b;
}

// The hash a content-addressed name starts with ("0123456789abcdef.mrb").
std::optional<uint64_t> name_hash(const std::string& name) {
  if (name.size() < 16 || (name.size() > 16 && name[16] != '.')) return std::nullopt;
  uint64_t h = 0;
  for (size_t i = 0; i < 16; ++i) {
    const char c = name[i];
    const int d = c >= '0' && c <= '9' ? c - '0' : c >= 'a' && c <= 'f' ? c - 'a' + 10 : -1;
    if (d < 0) return std::nullopt;
    h = (h << 4) | uint64_t(d);
  }
  return h;
}

// Names save_project writes into data/ (and their temporary files): the only ones its clean-up deletes.
bool is_blob_file_name(const std::string& name) {
  if (!name_hash(name)) return false;
  std::string rest = name.substr(16);
  const size_t tmp = rest.find(".tmp-");
  if (tmp != std::string::npos) rest.resize(tmp);
  return rest == ".mrb" || rest == ".3ba" || rest == ".png" || rest == ".jpg" || rest == ".bin";
}

bool checked_mul(uint64_t a, uint64_t b, uint64_t& out) { return !__builtin_mul_overflow(a, b, &out); }
bool checked_add(uint64_t a, uint64_t b, uint64_t& out) { return !__builtin_add_overflow(a, b, &out); }

// ---------------------------------------------------------------------------------------------- blobs

enum class Elem : uint8_t { U8 = 0, I32 = 1, F32 = 2, F64 = 3 };
constexpr uint8_t kElemCount = 4;
uint64_t elem_size(Elem e) { return e == Elem::U8 ? 1 : e == Elem::F64 ? 8 : 4; }
const char* elem_name(Elem e) {
  switch (e) {
    case Elem::U8:
      return "u8";
    case Elem::I32:
      return "i32";
    case Elem::F32:
      return "f32";
    case Elem::F64:
      return "f64";
  }
  return "?";
}

struct Chunk {
  const void* data;
  size_t bytes;
};

// One named array to write; several chunks when its rows are not contiguous in memory (animation frames).
struct ArrayOut {
  std::string name;
  Elem type;
  uint64_t rows, cols;
  std::vector<Chunk> chunks;
};

template <class M>
ArrayOut array_of(const char* name, Elem type, const M& m) {
  const uint64_t bytes = uint64_t(m.size()) * elem_size(type);
  return {name, type, uint64_t(m.rows()), uint64_t(m.cols()), {Chunk{m.data(), size_t(bytes)}}};
}

void put_u32(std::string& s, uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); }
void put_u64(std::string& s, uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }
uint32_t get_u32(const std::string& s, size_t at) {
  return load32(reinterpret_cast<const unsigned char*>(s.data()) + at);
}
uint64_t get_u64(const std::string& s, size_t at) {
  return load64(reinterpret_cast<const unsigned char*>(s.data()) + at);
}

// A blob's content: its array table and the raw arrays after it. The name hashes this, not the file, so an
// unchanged array group is recognised before it is compressed.
struct BlobContent {
  std::string bytes;  // table, then raw arrays
  size_t table_bytes = 0;
  uint32_t count = 0;
  uint64_t hash = 0;
  uint64_t raw_bytes() const { return bytes.size() - table_bytes; }
};

BlobContent make_content(const std::vector<ArrayOut>& arrays) {
  BlobContent c;
  size_t raw = 0;
  for (const ArrayOut& a : arrays) {
    assert(!a.name.empty() && a.name.size() <= kMaxArrayName);
    c.bytes.push_back(char(a.name.size()));
    c.bytes += a.name;
    c.bytes.push_back(char(a.type));
    put_u64(c.bytes, a.rows);
    put_u64(c.bytes, a.cols);
    for (const Chunk& ch : a.chunks) raw += ch.bytes;
  }
  c.table_bytes = c.bytes.size();
  c.count = uint32_t(arrays.size());
  c.bytes.reserve(c.table_bytes + raw);
  for (const ArrayOut& a : arrays) {
    for (const Chunk& ch : a.chunks) c.bytes.append(static_cast<const char*>(ch.data), ch.bytes);
  }
  c.hash = xxh64(c.bytes.data(), c.bytes.size());
  return c;
}

std::string header_bytes(const BlobContent& c, uint64_t stored, uint64_t padding) {
  std::string h(kBlobMagic, 8);
  put_u32(h, kBlobVersion);
  put_u32(h, c.count);
  put_u64(h, c.hash);
  put_u64(h, c.raw_bytes());
  put_u64(h, stored);
  put_u64(h, padding);
  return h;
}

Expected<std::string> make_blob_file(const BlobContent& c, int level) {
  const uint64_t raw = c.raw_bytes();
  std::string frame;
  if (raw > 0) {
    frame.resize(ZSTD_compressBound(raw));
    const size_t n = ZSTD_compress(frame.data(), frame.size(), c.bytes.data() + c.table_bytes, raw, level);
    if (ZSTD_isError(n)) return Error{std::string("zstd failed: ") + ZSTD_getErrorName(n)};
    frame.resize(n);
  }
  // Zeros after the frame keep raw <= kMaxInflation x (frame + padding), the reader's bound, for arrays
  // that compress better than that (a take of identical frames).
  const uint64_t need = (raw + kMaxInflation - 1) / kMaxInflation;
  const uint64_t padding = frame.size() < need ? need - frame.size() : 0;
  std::string file = header_bytes(c, frame.size(), padding);
  file.append(c.bytes.data(), c.table_bytes);
  file += frame;
  file.append(size_t(padding), '\0');
  put_u64(file, xxh64(file.data(), file.size()));
  return file;
}

// True when `path` is already this blob: header (content hash, sizes) and file size agree. The rest is not
// re-read: content addressing makes a same-named, same-sized file the same blob short of disk damage.
bool blob_on_disk(const fs::path& path, const BlobContent& c, uint64_t& file_bytes) {
  std::error_code ec;
  const uint64_t size = fs::file_size(path, ec);
  if (ec || size < kBlobHeaderBytes + 8) return false;
  std::ifstream in(path, std::ios::binary);
  std::string h(kBlobHeaderBytes, '\0');
  if (!in.read(h.data(), std::streamsize(h.size()))) return false;
  if (std::memcmp(h.data(), kBlobMagic, 8) != 0 || get_u32(h, 8) != kBlobVersion ||
      get_u32(h, 12) != c.count || get_u64(h, 16) != c.hash || get_u64(h, 24) != c.raw_bytes()) {
    return false;
  }
  uint64_t want = kBlobHeaderBytes + c.table_bytes + 8;
  if (!checked_add(want, get_u64(h, 32), want) || !checked_add(want, get_u64(h, 40), want)) return false;
  file_bytes = size;
  return want == size;
}

struct ArrayIn {
  std::string name;
  Elem type;
  uint64_t rows, cols;
  uint64_t offset;  // into BlobIn::bytes
};

struct BlobIn {
  std::string bytes;  // table, then raw arrays (as hashed)
  std::vector<ArrayIn> arrays;
  const ArrayIn* find(std::string_view name) const {
    for (const ArrayIn& a : arrays)
      if (a.name == name) return &a;
    return nullptr;
  }
};

// `where` names the file (and the asset) in errors.
Expected<BlobIn> parse_blob(const std::string& file, const std::string& where, bool verify,
                            std::optional<uint64_t> expected_hash) {
  const auto fail = [&](const std::string& problem) { return Error{where + ": " + problem}; };
  const uint64_t size = file.size();
  if (size < kBlobHeaderBytes + 8)
    return fail("is " + std::to_string(size) + " bytes, too short for a blob (torn file?)");
  if (std::memcmp(file.data(), kBlobMagic, 8) != 0) return fail("is not a MeshReel blob (bad magic bytes)");
  const uint32_t version = get_u32(file, 8);
  if (version != kBlobVersion)
    return fail("blob version " + std::to_string(version) + " is not supported (1 is)");
  if (verify && xxh64(file.data(), size - 8) != get_u64(file, size - 8)) {
    return fail("checksum does not match (torn or corrupt file)");
  }
  const uint32_t count = get_u32(file, 12);
  const uint64_t hash = get_u64(file, 16), raw = get_u64(file, 24), stored = get_u64(file, 32),
                 padding = get_u64(file, 40);
  if (count > kMaxArrays)
    return fail("declares " + std::to_string(count) + " arrays, more than " + std::to_string(kMaxArrays));
  if (raw > kMaxRawBytes)
    return fail("declares " + std::to_string(raw) + " raw bytes, more than the 2 GiB accepted");
  // Each table entry takes at least 19 bytes (a one-character name).
  size_t pos = kBlobHeaderBytes;
  if (uint64_t(count) * 19 > size - 8 - pos) return fail("its array table does not fit in the file");
  BlobIn b;
  uint64_t offset = 0;
  for (uint32_t i = 0; i < count; ++i) {
    const std::string at = "array " + std::to_string(i) + ": ";
    const size_t len = uint8_t(file[pos]);
    if (len == 0 || len > kMaxArrayName)
      return fail(at + "name length " + std::to_string(len) + " is not 1 to 32");
    if (pos + 1 + len + 17 > size - 8) return fail(at + "the table entry runs past the end of the file");
    ArrayIn a;
    a.name = file.substr(pos + 1, len);
    for (char ch : a.name) {
      if (!std::isalnum(static_cast<unsigned char>(ch)) && ch != '_')
        return fail(at + "its name has a character other than A-Z, a-z, 0-9, _");
    }
    if (b.find(a.name)) return fail("array '" + a.name + "' appears twice");
    pos += 1 + len;
    const uint8_t type = uint8_t(file[pos]);
    if (type >= kElemCount)
      return fail("array '" + a.name + "': unknown element type " + std::to_string(type));
    a.type = Elem(type);
    a.rows = get_u64(file, pos + 1);
    a.cols = get_u64(file, pos + 9);
    pos += 17;
    uint64_t bytes = 0;
    if (a.rows > kMaxCount || a.cols > kMaxCount || !checked_mul(a.rows, a.cols, bytes) ||
        !checked_mul(bytes, elem_size(a.type), bytes) || !checked_add(offset, bytes, a.offset) ||
        a.offset > raw) {
      return fail("array '" + a.name + "': " + std::to_string(a.rows) + " x " + std::to_string(a.cols) +
                  " does not fit in the " + std::to_string(raw) + " raw bytes declared");
    }
    a.offset = offset;
    offset += bytes;
    b.arrays.push_back(std::move(a));
  }
  if (offset != raw) {
    return fail("the arrays need " + std::to_string(offset) + " bytes but the blob declares " +
                std::to_string(raw));
  }
  const size_t table_bytes = pos - kBlobHeaderBytes;
  uint64_t end = pos;
  if (!checked_add(end, stored, end) || !checked_add(end, padding, end) || !checked_add(end, 8, end) ||
      end != size) {
    return fail("its sizes (" + std::to_string(stored) + " stored + " + std::to_string(padding) +
                " padding bytes) do not match the file's " + std::to_string(size) + " bytes (torn file?)");
  }
  if (raw / kMaxInflation > stored + padding) {
    return fail("declares " + std::to_string(raw) + " raw bytes from " + std::to_string(stored + padding) +
                ", more than 1024 x inflation");
  }
  for (uint64_t i = 0; i < padding; ++i) {
    if (file[size_t(pos + stored + i)] != '\0') return fail("its padding is not zero (corrupt file)");
  }
  if ((raw == 0) != (stored == 0)) return fail("stored bytes without raw bytes or the reverse");
  b.bytes.resize(size_t(table_bytes + raw));
  std::memcpy(b.bytes.data(), file.data() + kBlobHeaderBytes, table_bytes);
  if (raw > 0) {
    const char* frame = file.data() + pos;
    const size_t frame_bytes = ZSTD_findFrameCompressedSize(frame, size_t(stored));
    if (ZSTD_isError(frame_bytes) || frame_bytes != stored) return fail("its payload is not one zstd frame");
    if (ZSTD_getFrameContentSize(frame, size_t(stored)) != raw)
      return fail("its zstd frame does not declare the raw size");
    const size_t n = ZSTD_decompress(b.bytes.data() + table_bytes, size_t(raw), frame, size_t(stored));
    if (ZSTD_isError(n) || n != raw) return fail("its payload does not decompress (corrupt file)");
  }
  if (verify) {
    if (xxh64(b.bytes.data(), b.bytes.size()) != hash)
      return fail("its content does not match its content hash");
    if (expected_hash && *expected_hash != hash) return fail("its content hash differs from its file name");
  }
  for (ArrayIn& a : b.arrays) a.offset += table_bytes;
  return b;
}

// Copies array `name` into `out` (absent: `out` is left empty). Shape and type must be as expected.
template <class M>
Status take_array(const BlobIn& b, const char* name, Elem type, uint64_t cols, M& out,
                  const std::string& where) {
  const ArrayIn* a = b.find(name);
  if (!a) {
    out.resize(0, Eigen::Index(cols));
    return Status::Ok();
  }
  if (a->type != type || a->cols != cols) {
    return Error{where + ": array '" + a->name + "' is " + elem_name(a->type) + " " +
                 std::to_string(a->rows) + " x " + std::to_string(a->cols) + ", expected " + elem_name(type) +
                 " N x " + std::to_string(cols)};
  }
  out.resize(Eigen::Index(a->rows), Eigen::Index(cols));
  if (a->rows > 0)
    std::memcpy(out.data(), b.bytes.data() + a->offset, size_t(a->rows * cols * elem_size(type)));
  return Status::Ok();
}

Status only_arrays(const BlobIn& b, std::initializer_list<std::string_view> allowed, const std::string& kind,
                   const std::string& where) {
  for (const ArrayIn& a : b.arrays) {
    if (std::find(allowed.begin(), allowed.end(), a.name) == allowed.end()) {
      return Error{where + ": unknown array '" + a.name + "' in a " + kind + " blob"};
    }
  }
  return Status::Ok();
}

#define MESHREEL_TRY(expr)             \
  do {                                 \
    Status st_ = (expr);               \
    if (!st_.ok()) return st_.error(); \
  } while (0)

Status rows_match(int64_t rows, int64_t want, const char* what, const std::string& where) {
  if (rows != 0 && rows != want) {
    return Error{where + ": " + what + " has " + std::to_string(rows) + " rows, expected " +
                 std::to_string(want) + " or none"};
  }
  return Status::Ok();
}

Status indices_in_range(const MatrixX3i& F, int64_t n, const char* what, const char* of,
                        const std::string& where) {
  for (Eigen::Index i = 0; i < F.size(); ++i) {
    const int32_t k = F.data()[i];
    if (k < 0 || k >= n) {
      return Error{where + ": " + what + " " + std::to_string(i / 3) + " refers to " + of + " " +
                   std::to_string(k) + " but there are " + std::to_string(n)};
    }
  }
  return Status::Ok();
}

Expected<Mesh> mesh_from_blob(const BlobIn& b, const std::string& where) {
  MESHREEL_TRY(only_arrays(b, {"V", "F", "UV", "FUV", "N", "C", "Q"}, "mesh", where));
  if (!b.find("V")) return Error{where + ": a mesh blob without the array 'V'"};
  Mesh m;
  MESHREEL_TRY(take_array(b, "V", Elem::F32, 3, m.V, where));
  MESHREEL_TRY(take_array(b, "F", Elem::I32, 3, m.F, where));
  MESHREEL_TRY(take_array(b, "UV", Elem::F32, 2, m.UV, where));
  MESHREEL_TRY(take_array(b, "FUV", Elem::I32, 3, m.FUV, where));
  MESHREEL_TRY(take_array(b, "N", Elem::F32, 3, m.N, where));
  MESHREEL_TRY(take_array(b, "C", Elem::F32, 3, m.C, where));
  MESHREEL_TRY(take_array(b, "Q", Elem::F32, 1, m.Q, where));
  const int64_t nv = m.V.rows();
  MESHREEL_TRY(rows_match(m.N.rows(), nv, "N (normals)", where));
  MESHREEL_TRY(rows_match(m.C.rows(), nv, "C (colours)", where));
  MESHREEL_TRY(rows_match(m.Q.rows(), nv, "Q (scalar)", where));
  MESHREEL_TRY(rows_match(m.FUV.rows(), m.F.rows(), "FUV (per-corner UV indices)", where));
  MESHREEL_TRY(indices_in_range(m.F, nv, "face", "vertex", where));
  MESHREEL_TRY(indices_in_range(m.FUV, m.UV.rows(), "face", "texture coordinate", where));
  return m;
}

Expected<PointCloud> cloud_from_blob(const BlobIn& b, const std::string& where) {
  MESHREEL_TRY(only_arrays(b, {"P", "N", "C", "confidence"}, "point cloud", where));
  if (!b.find("P")) return Error{where + ": a point cloud blob without the array 'P'"};
  PointCloud c;
  MESHREEL_TRY(take_array(b, "P", Elem::F32, 3, c.P, where));
  MESHREEL_TRY(take_array(b, "N", Elem::F32, 3, c.N, where));
  MESHREEL_TRY(take_array(b, "C", Elem::F32, 3, c.C, where));
  MESHREEL_TRY(take_array(b, "confidence", Elem::F32, 1, c.confidence, where));
  MESHREEL_TRY(rows_match(c.N.rows(), c.P.rows(), "N (normals)", where));
  MESHREEL_TRY(rows_match(c.C.rows(), c.P.rows(), "C (colours)", where));
  MESHREEL_TRY(rows_match(c.confidence.rows(), c.P.rows(), "confidence", where));
  return c;
}

// ---------------------------------------------------------------------------------------------- names

const char* format_key(MeshFormat f) {
  switch (f) {
    case MeshFormat::Obj:
      return "obj";
    case MeshFormat::Ply:
      return "ply";
    case MeshFormat::Gltf:
      return "gltf";
    case MeshFormat::Unknown:
      break;
  }
  return "unknown";
}
std::optional<MeshFormat> parse_format_key(const std::string& s) {
  if (s == "obj") return MeshFormat::Obj;
  if (s == "ply") return MeshFormat::Ply;
  if (s == "gltf") return MeshFormat::Gltf;
  if (s == "unknown") return MeshFormat::Unknown;
  return std::nullopt;
}
std::optional<ProjectAssetKind> parse_kind(const std::string& s) {
  for (ProjectAssetKind k : {ProjectAssetKind::Mesh, ProjectAssetKind::PointCloud, ProjectAssetKind::Take,
                             ProjectAssetKind::Animation}) {
    if (s == project_asset_kind_name(k)) return k;
  }
  return std::nullopt;
}
bool valid_coloring(const std::string& s) {
  return s == "auto" || s == "plain" || s == "texture" || s == "scalar" || s == "vertex-color";
}

const char* texture_extension(const std::vector<unsigned char>& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return ".png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return ".jpg";
  return ".bin";
}

// The folder without trailing separators, so that "P.mrproj/" and "P.mrproj" name the same thing.
fs::path clean_dir(const std::string& dir) {
  std::string d = dir;
  while (d.size() > 1 && d.back() == '/') d.pop_back();
  return fs::path(d.empty() ? "." : d);
}

struct Located {
  fs::path dir;
  std::string manifest;
};
Located locate(const std::string& dir_or_manifest) {
  std::error_code ec;
  const fs::path p = clean_dir(dir_or_manifest);
  if (fs::is_directory(p, ec)) return {p, (p / kProjectManifestName).string()};
  const fs::path parent = p.parent_path();
  return {parent.empty() ? fs::path(".") : parent, p.string()};
}

// ---------------------------------------------------------------------------------------------- manifest

// The longest run of nested arrays and objects, outside strings: nlohmann's values copy and print
// recursively, so a hostile manifest must not nest a hundred thousand levels deep.
int json_depth(const std::string& text) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
    } else if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

// Field lookups that remember the first problem (file, field path, what is wrong); later lookups return
// defaults, so a parse reads straight through and checks failed() where it matters.
class Fields {
 public:
  explicit Fields(std::string file) : file_(std::move(file)) {}
  bool failed() const { return err_.has_value(); }
  const Error& error() const { return *err_; }
  void fail(const std::string& where, const std::string& problem) {
    if (!err_) err_ = Error{file_ + ": " + where + ": " + problem};
  }

  const json* get(const json& obj, const char* key, const std::string& where, bool required) {
    if (failed()) return nullptr;
    if (!obj.is_object()) {
      fail(where, "is not a JSON object");
      return nullptr;
    }
    const auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) {
      if (required) fail(join(where, key), "missing");
      return nullptr;
    }
    return &*it;
  }
  const json* object(const json& obj, const char* key, const std::string& where, bool required) {
    const json* j = get(obj, key, where, required);
    if (j && !j->is_object()) {
      fail(join(where, key), "is not a JSON object");
      return nullptr;
    }
    return j;
  }
  std::string str(const json& obj, const char* key, const std::string& where, bool required,
                  const std::string& dflt = {}) {
    const json* j = get(obj, key, where, required);
    if (!j) return dflt;
    if (!j->is_string()) {
      fail(join(where, key), "is not a string");
      return dflt;
    }
    return j->get<std::string>();
  }
  bool boolean(const json& obj, const char* key, const std::string& where, bool dflt) {
    const json* j = get(obj, key, where, false);
    if (!j) return dflt;
    if (!j->is_boolean()) {
      fail(join(where, key), "is not true or false");
      return dflt;
    }
    return j->get<bool>();
  }
  int64_t count(const json& obj, const char* key, const std::string& where, bool required = true) {
    const json* j = get(obj, key, where, required);
    if (!j) return 0;
    if (!j->is_number_integer() ||
        (j->is_number_integer() && !j->is_number_unsigned() && j->get<int64_t>() < 0)) {
      fail(join(where, key), "is not a count (a non-negative integer)");
      return 0;
    }
    const uint64_t v = j->get<uint64_t>();
    if (v > kMaxCount) {
      fail(join(where, key), std::to_string(v) + " is larger than accepted");
      return 0;
    }
    return int64_t(v);
  }
  double number(const json& obj, const char* key, const std::string& where, bool required,
                double dflt = 0.0) {
    const json* j = get(obj, key, where, required);
    if (!j) return dflt;
    if (!j->is_number() || !std::isfinite(j->get<double>())) {
      fail(join(where, key), "is not a finite number");
      return dflt;
    }
    return j->get<double>();
  }

  static std::string join(const std::string& where, const char* key) {
    return where.empty() ? std::string(key) : where + "." + key;
  }

 private:
  std::string file_;
  std::optional<Error> err_;
};

struct BlobRef {
  std::string name;  // inside data/
  uint64_t bytes = 0;
};

struct MeshRec {
  BlobRef blob;
  int64_t vertices = 0, faces = 0, uvs = 0, source_polygon_count = 0;
  std::string material_name, texture_path;
  Eigen::Vector3f diffuse = Material().diffuse;
  std::optional<BlobRef> texture;
};
struct CloudRec {
  BlobRef blob;
  int64_t points = 0;
};
struct TakeRec {
  double fps = 30.0;
  std::string source, reference;  // reference: absolute once parsed
  int64_t frame_count = 0;
  bool embedded = false;
  std::vector<CloudRec> frames;
};
struct AnimRec {
  MeshRec topology;
  BlobRef frames;
  int64_t frame_count = 0, frame_vertices = 0, head_poses = 0;
  double fps = 30.0;
};
struct AssetRec {
  ProjectAsset meta;  // everything but the data pointers
  std::optional<MeshRec> mesh;
  std::optional<CloudRec> cloud;
  std::optional<TakeRec> take, tracked_take;
  std::optional<AnimRec> animation, original;
  std::optional<BlobRef> compressed_v1;
};
struct Manifest {
  std::string path;
  uint64_t bytes = 0;
  int version = 0;
  std::string selected;
  json settings;
  std::vector<AssetRec> assets;
};

class ManifestParser {
 public:
  ManifestParser(std::string path, fs::path dir) : f_(path), dir_(std::move(dir)) {}
  Fields& fields() { return f_; }

  std::optional<BlobRef> blob(const json& obj, const char* key, const std::string& where, bool required) {
    const json* j = f_.object(obj, key, where, required);
    if (!j) return std::nullopt;
    const std::string w = Fields::join(where, key);
    BlobRef r;
    const std::string file = f_.str(*j, "file", w, true);
    r.bytes = uint64_t(f_.count(*j, "bytes", w));
    if (f_.failed()) return std::nullopt;
    const std::string fw = w + ".file";
    if (!file.empty() && file[0] == '/') {
      f_.fail(fw, "'" + file + "' is an absolute path (refused: blobs stay in the project's data/ folder)");
    } else if (file == ".." || file.rfind("../", 0) == 0 || file.find("/../") != std::string::npos ||
               (file.size() >= 3 && file.compare(file.size() - 3, 3, "/..") == 0)) {
      f_.fail(fw, "'" + file + "' leaves the project folder (refused)");
    } else if (file.rfind("data/", 0) != 0) {
      f_.fail(fw, "'" + file + "' is not in the project's data/ folder");
    } else {
      r.name = file.substr(5);
      bool ok = !r.name.empty() && r.name.size() <= 128 && r.name[0] != '.';
      for (char c : r.name)
        ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-');
      if (!ok) f_.fail(fw, "'" + file + "' is not a blob file name (letters, digits, '.', '_', '-')");
    }
    if (f_.failed()) return std::nullopt;
    return r;
  }

  std::optional<MeshRec> mesh(const json& obj, const char* key, const std::string& where, bool required) {
    const json* j = f_.object(obj, key, where, required);
    if (!j) return std::nullopt;
    const std::string w = Fields::join(where, key);
    MeshRec m;
    auto b = blob(*j, "blob", w, true);
    m.vertices = f_.count(*j, "vertices", w);
    m.faces = f_.count(*j, "faces", w);
    m.uvs = f_.count(*j, "uvs", w);
    m.source_polygon_count = f_.count(*j, "source_polygon_count", w, false);
    if (const json* mat = f_.object(*j, "material", w, false)) {
      const std::string mw = w + ".material";
      m.material_name = f_.str(*mat, "name", mw, false);
      m.texture_path = f_.str(*mat, "texture_path", mw, false);
      if (const json* d = f_.get(*mat, "diffuse", mw, false)) {
        if (!d->is_array() || d->size() != 3) {
          f_.fail(mw + ".diffuse", "is not an array of 3 numbers");
        } else {
          for (int i = 0; i < 3; ++i) {
            if (!(*d)[size_t(i)].is_number())
              f_.fail(mw + ".diffuse", "is not an array of 3 numbers");
            else
              m.diffuse[i] = (*d)[size_t(i)].get<float>();
          }
        }
      }
      m.texture = blob(*mat, "texture", mw, false);
    }
    if (f_.failed() || !b) return std::nullopt;
    m.blob = *b;
    return m;
  }

  std::optional<CloudRec> cloud(const json& j, const std::string& w) {
    CloudRec c;
    auto b = blob(j, "blob", w, true);
    c.points = f_.count(j, "points", w);
    if (f_.failed() || !b) return std::nullopt;
    c.blob = *b;
    return c;
  }

  std::optional<TakeRec> take(const json& obj, const char* key, const std::string& where, bool required) {
    const json* j = f_.object(obj, key, where, required);
    if (!j) return std::nullopt;
    const std::string w = Fields::join(where, key);
    TakeRec t;
    t.fps = f_.number(*j, "fps", w, true);
    t.source = f_.str(*j, "source", w, false);
    t.frame_count = f_.count(*j, "frame_count", w);
    const std::string ref = f_.str(*j, "reference", w, false);
    if (!ref.empty()) {
      // Takes usually sit beside the project, so "../" is allowed here: the reader never opens this path.
      if (ref[0] == '/')
        f_.fail(w + ".reference",
                "'" + ref + "' is absolute (references are relative to the project folder)");
      else
        t.reference = (fs::absolute(dir_) / ref).lexically_normal().string();
    }
    if (const json* frames = f_.get(*j, "frames", w, false)) {
      if (!frames->is_array()) {
        f_.fail(w + ".frames", "is not an array");
      } else {
        t.embedded = true;
        if (int64_t(frames->size()) != t.frame_count) {
          f_.fail(w + ".frames", "has " + std::to_string(frames->size()) + " entries but frame_count is " +
                                     std::to_string(t.frame_count));
        }
        for (size_t i = 0; i < frames->size() && !f_.failed(); ++i) {
          auto c = cloud((*frames)[i], w + ".frames[" + std::to_string(i) + "]");
          if (c) t.frames.push_back(*c);
        }
      }
    } else if (t.reference.empty() && !f_.failed()) {
      f_.fail(w, "has neither frames nor a reference");
    }
    if (f_.failed()) return std::nullopt;
    return t;
  }

  std::optional<AnimRec> animation(const json& obj, const char* key, const std::string& where) {
    const json* j = f_.object(obj, key, where, false);
    if (!j) return std::nullopt;
    const std::string w = Fields::join(where, key);
    AnimRec a;
    a.fps = f_.number(*j, "fps", w, true);
    auto topo = mesh(*j, "topology", w, true);
    const json* fr = f_.object(*j, "frames", w, true);
    std::optional<BlobRef> fb;
    if (fr) {
      const std::string fw = w + ".frames";
      fb = blob(*fr, "blob", fw, true);
      a.frame_count = f_.count(*fr, "count", fw);
      a.frame_vertices = f_.count(*fr, "vertices", fw);
      a.head_poses = f_.count(*fr, "head_poses", fw);
      if (!f_.failed() && a.frame_count > 0 && a.frame_vertices == 0) f_.fail(fw, "frames without vertices");
    }
    if (f_.failed() || !topo || !fb) return std::nullopt;
    a.topology = *topo;
    a.frames = *fb;
    return a;
  }

  std::optional<AssetRec> asset(const json& j, const std::string& w) {
    AssetRec a;
    ProjectAsset& m = a.meta;
    m.name = f_.str(j, "name", w, true);
    const std::string kind = f_.str(j, "kind", w, true);
    if (f_.failed()) return std::nullopt;
    const auto k = parse_kind(kind);
    if (!k) {
      f_.fail(w + ".kind", "unknown kind '" + kind + "' (mesh, point-cloud, take or animation)");
      return std::nullopt;
    }
    m.kind = *k;
    m.source_path = f_.str(j, "source_path", w, false);
    const std::string format = f_.str(j, "format", w, false, "unknown");
    if (auto fmt = parse_format_key(format))
      m.format = *fmt;
    else
      f_.fail(w + ".format", "unknown format '" + format + "'");
    const std::string unit = f_.str(j, "file_unit", w, false, "mm");
    if (auto u = parse_unit(unit))
      m.file_unit = *u;
    else
      f_.fail(w + ".file_unit", "unknown unit '" + unit + "'");
    m.unit_was_guessed = f_.boolean(j, "unit_was_guessed", w, false);
    m.visible = f_.boolean(j, "visible", w, true);
    m.coloring = f_.str(j, "coloring", w, false, "auto");
    if (!f_.failed() && !valid_coloring(m.coloring))
      f_.fail(w + ".coloring", "unknown colouring '" + m.coloring + "'");
    m.depth_camera_frame = f_.boolean(j, "depth_camera_frame", w, false);
    if (const json* e = f_.get(j, "extra", w, false)) m.extra = *e;

    const bool is_mesh = m.kind == ProjectAssetKind::Mesh, is_cloud = m.kind == ProjectAssetKind::PointCloud,
               is_take = m.kind == ProjectAssetKind::Take, is_anim = m.kind == ProjectAssetKind::Animation;
    a.mesh = mesh(j, "mesh", w, is_mesh);
    if (const json* c = f_.object(j, "cloud", w, is_cloud)) a.cloud = cloud(*c, w + ".cloud");
    a.take = take(j, "take", w, is_take);
    a.animation = animation(j, "animation", w);
    a.original = animation(j, "original", w);
    a.compressed_v1 = blob(j, "compressed_v1", w, false);
    a.tracked_take = take(j, "tracked_take", w, false);
    if (f_.failed()) return std::nullopt;
    const auto refuse = [&](bool present, const char* field) {
      if (present) f_.fail(w + "." + field, "not allowed in a " + kind + " asset");
    };
    refuse(!is_mesh && a.mesh.has_value(), "mesh");
    refuse(!is_cloud && a.cloud.has_value(), "cloud");
    refuse(!is_take && a.take.has_value(), "take");
    refuse(!is_anim && a.animation.has_value(), "animation");
    refuse(!is_anim && a.original.has_value(), "original");
    refuse(!is_anim && a.compressed_v1.has_value(), "compressed_v1");
    refuse(!is_anim && a.tracked_take.has_value(), "tracked_take");
    if (is_anim && !a.animation && !a.compressed_v1 && !f_.failed())
      f_.fail(w, "an animation with neither animation nor compressed_v1");
    if (f_.failed()) return std::nullopt;
    if (a.take) m.take_reference = a.take->reference;
    if (a.tracked_take) m.tracked_take_reference = a.tracked_take->reference;
    return a;
  }

 private:
  Fields f_;
  fs::path dir_;
};

Expected<Manifest> parse_manifest(const std::string& path, const fs::path& dir) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return Error{path + ": is a folder, not a project manifest"};
  if (!fs::exists(path, ec)) return Error{path + ": no such file (not a MeshReel project?)"};
  Expected<std::string> text = read_file_bytes(path, kMaxManifestBytes);
  if (!text) return text.error();
  Manifest man;
  man.path = path;
  man.bytes = text->size();
  const int depth = json_depth(*text);
  if (depth > kMaxJsonDepth) {
    return Error{path + ": nests " + std::to_string(depth) + " levels deep, more than the " +
                 std::to_string(kMaxJsonDepth) + " accepted"};
  }
  json doc;
  try {
    doc = json::parse(*text);
  } catch (const json::parse_error& e) {
    return Error{path + ": not JSON (byte " + std::to_string(e.byte) + ")"};
  } catch (const json::exception& e) {
    // 1E9000 is out_of_range, not a parse_error (the photo-set reader's fuzzing found it).
    return Error{path + ": not readable JSON (" + e.what() + ")"};
  }
  ManifestParser p(path, dir);
  Fields& f = p.fields();
  if (!doc.is_object()) return Error{path + ": not a MeshReel project manifest (not a JSON object)"};
  const std::string format = f.str(doc, "format", "", true);
  if (f.failed()) return f.error();
  if (format != kFormatName) return Error{path + ": format: '" + format + "' is not '" + kFormatName + "'"};
  const json* version = f.get(doc, "version", "", true);
  if (f.failed()) return f.error();
  if (!version->is_number_integer()) return Error{path + ": version: is not an integer"};
  if (version->get<int64_t>() != kProjectVersion) {
    return Error{path + ": version " + std::to_string(version->get<int64_t>()) +
                 " is not supported (this build reads 1)"};
  }
  man.version = kProjectVersion;
  man.selected = f.str(doc, "selected", "", false);
  if (const json* s = f.get(doc, "settings", "", false)) man.settings = *s;
  const json* assets = f.get(doc, "assets", "", true);
  if (f.failed()) return f.error();
  if (!assets->is_array()) return Error{path + ": assets: is not an array"};
  for (size_t i = 0; i < assets->size(); ++i) {
    auto a = p.asset((*assets)[i], "assets[" + std::to_string(i) + "]");
    if (!a) return f.error();
    man.assets.push_back(std::move(*a));
  }
  return man;
}

// Every blob an asset names, each once.
std::vector<BlobRef> blobs_of(const AssetRec& a) {
  std::vector<BlobRef> out;
  // A set, not a search of `out`: a take of k frames names k blobs, and the search made reading its project
  // quadratic (reader_scaling_bench: 3.1 s for 32k frames, exponent 1.37; docs/benchmarks.md).
  std::unordered_set<std::string> seen;
  const auto add = [&](const BlobRef& r) {
    if (seen.insert(r.name).second) out.push_back(r);
  };
  const auto add_mesh = [&](const MeshRec& m) {
    add(m.blob);
    if (m.texture) add(*m.texture);
  };
  const auto add_take = [&](const TakeRec& t) {
    for (const CloudRec& c : t.frames) add(c.blob);
  };
  const auto add_anim = [&](const AnimRec& an) {
    add_mesh(an.topology);
    add(an.frames);
  };
  if (a.mesh) add_mesh(*a.mesh);
  if (a.cloud) add(a.cloud->blob);
  if (a.take) add_take(*a.take);
  if (a.tracked_take) add_take(*a.tracked_take);
  if (a.animation) add_anim(*a.animation);
  if (a.original) add_anim(*a.original);
  if (a.compressed_v1) add(*a.compressed_v1);
  return out;
}

// ---------------------------------------------------------------------------------------------- reading

class Loader {
 public:
  Loader(const fs::path& dir, const ProjectReadParams& params, uint64_t total_bytes)
      : dir_(dir), params_(params), total_(std::max<uint64_t>(total_bytes, 1)) {}

  Expected<std::shared_ptr<const Mesh>> mesh(const MeshRec& r, const std::string& what) {
    auto geometry = mesh_geometry(r.blob, what);
    if (!geometry) return geometry.error();
    const std::string where = blob_where(r.blob, what);
    if ((*geometry)->V.rows() != r.vertices || (*geometry)->F.rows() != r.faces ||
        (*geometry)->UV.rows() != r.uvs) {
      return Error{where + ": holds " + std::to_string((*geometry)->V.rows()) + " vertices, " +
                   std::to_string((*geometry)->F.rows()) + " faces, " +
                   std::to_string((*geometry)->UV.rows()) + " UVs; the manifest says " +
                   std::to_string(r.vertices) + ", " + std::to_string(r.faces) + ", " +
                   std::to_string(r.uvs)};
    }
    MESHREEL_TRY(count_copy(r.blob, what));
    auto m = std::make_shared<Mesh>(**geometry);
    m->source_polygon_count = r.source_polygon_count;
    m->material.name = r.material_name;
    m->material.texture_path = r.texture_path;
    m->material.diffuse = r.diffuse;
    if (r.texture) {
      auto bytes = raw(*r.texture, what + " texture");
      if (!bytes) return bytes.error();
      MESHREEL_TRY(count_copy(*r.texture, what + " texture"));
      m->material.texture_data.assign((*bytes)->begin(), (*bytes)->end());
    }
    return std::shared_ptr<const Mesh>(std::move(m));
  }

  Expected<std::shared_ptr<const PointCloud>> cloud(const CloudRec& r, const std::string& what) {
    if (auto it = clouds_.find(r.blob.name); it != clouds_.end()) return it->second;
    auto file = load(r.blob, what);
    if (!file) return file.error();
    const std::string where = blob_where(r.blob, what);
    auto blob = parse_blob(*file, where, params_.verify_checksums, name_hash(r.blob.name));
    if (!blob) return blob.error();
    auto c = cloud_from_blob(*blob, where);
    if (!c) return c.error();
    if (c->P.rows() != r.points) {
      return Error{where + ": holds " + std::to_string(c->P.rows()) + " points; the manifest says " +
                   std::to_string(r.points)};
    }
    auto shared = std::make_shared<const PointCloud>(std::move(*c));
    clouds_[r.blob.name] = shared;
    return std::shared_ptr<const PointCloud>(shared);
  }

  Expected<std::shared_ptr<const ProjectTake>> take(const TakeRec& r, const std::string& what) {
    auto t = std::make_shared<ProjectTake>();
    t->fps = r.fps;
    t->source = r.source;
    for (size_t i = 0; i < r.frames.size(); ++i) {
      auto c = cloud(r.frames[i], what + " frame " + std::to_string(i));
      if (!c) return c.error();
      t->frames.push_back(*c);
    }
    return std::shared_ptr<const ProjectTake>(std::move(t));
  }

  Expected<std::shared_ptr<const Animation>> animation(const AnimRec& r, const std::string& what) {
    auto topology = mesh(r.topology, what + " topology");
    if (!topology) return topology.error();
    auto file = load(r.frames, what + " frames");
    if (!file) return file.error();
    const std::string where = blob_where(r.frames, what + " frames");
    MESHREEL_TRY(count_copy(r.frames, what + " frames"));
    auto blob = parse_blob(*file, where, params_.verify_checksums, name_hash(r.frames.name));
    if (!blob) return blob.error();
    MESHREEL_TRY(only_arrays(*blob, {"frames", "head_poses"}, "frames", where));
    MatrixX3f all;
    Eigen::Matrix<double, Eigen::Dynamic, 16, Eigen::RowMajor> poses;
    MESHREEL_TRY(take_array(*blob, "frames", Elem::F32, 3, all, where));
    MESHREEL_TRY(take_array(*blob, "head_poses", Elem::F64, 16, poses, where));
    uint64_t want = 0;
    if (!checked_mul(uint64_t(r.frame_count), uint64_t(r.frame_vertices), want) ||
        uint64_t(all.rows()) != want) {
      return Error{where + ": holds " + std::to_string(all.rows()) + " frame rows; the manifest says " +
                   std::to_string(r.frame_count) + " frames x " + std::to_string(r.frame_vertices) +
                   " vertices"};
    }
    if (poses.rows() != r.head_poses) {
      return Error{where + ": holds " + std::to_string(poses.rows()) + " head poses; the manifest says " +
                   std::to_string(r.head_poses)};
    }
    auto a = std::make_shared<Animation>();
    a->topology = **topology;
    a->fps = r.fps;
    a->frames.reserve(size_t(r.frame_count));
    for (int64_t f = 0; f < r.frame_count; ++f)
      a->frames.push_back(all.middleRows(f * r.frame_vertices, r.frame_vertices));
    for (Eigen::Index p = 0; p < poses.rows(); ++p) {
      Eigen::Matrix4d T;
      for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = poses(p, i);
      a->head_poses.push_back(T);
    }
    return std::shared_ptr<const Animation>(std::move(a));
  }

  Expected<std::shared_ptr<const std::string>> raw(const BlobRef& r, const std::string& what) {
    if (auto it = raws_.find(r.name); it != raws_.end()) return it->second;
    auto file = load(r, what);
    if (!file) return file.error();
    if (params_.verify_checksums) {
      const auto want = name_hash(r.name);
      if (!want) return Error{blob_where(r, what) + ": not a content-addressed name (16 hex digits first)"};
      if (xxh64(file->data(), file->size()) != *want) {
        return Error{blob_where(r, what) + ": its content does not match its name's hash (corrupt file)"};
      }
    }
    auto shared = std::make_shared<const std::string>(std::move(*file));
    raws_[r.name] = shared;
    return std::shared_ptr<const std::string>(shared);
  }

 private:
  std::string blob_where(const BlobRef& r, const std::string& what) const {
    return (dir_ / "data" / r.name).string() + " (" + what + ")";
  }

  Status count_copy(const BlobRef& r, const std::string& what) {
    if (++copies_[r.name] > kMaxCopiesPerBlob) {
      return Error{blob_where(r, what) + ": named more than " + std::to_string(kMaxCopiesPerBlob) + " times"};
    }
    return Status::Ok();
  }

  Expected<std::shared_ptr<const Mesh>> mesh_geometry(const BlobRef& r, const std::string& what) {
    if (auto it = meshes_.find(r.name); it != meshes_.end()) return it->second;
    auto file = load(r, what);
    if (!file) return file.error();
    const std::string where = blob_where(r, what);
    auto blob = parse_blob(*file, where, params_.verify_checksums, name_hash(r.name));
    if (!blob) return blob.error();
    auto m = mesh_from_blob(*blob, where);
    if (!m) return m.error();
    auto shared = std::make_shared<const Mesh>(std::move(*m));
    meshes_[r.name] = shared;
    return std::shared_ptr<const Mesh>(shared);
  }

  Expected<std::string> load(const BlobRef& r, const std::string& what) {
    const fs::path p = dir_ / "data" / r.name;
    const std::string where = p.string() + " (" + what + ")";
    if (params_.verify_checksums && !name_hash(r.name)) {
      return Error{where + ": not a content-addressed name (16 hex digits first)"};
    }
    std::error_code ec;
    if (!fs::is_regular_file(p, ec)) return Error{where + ": missing (the manifest names it)"};
    const uint64_t size = fs::file_size(p, ec);
    if (ec) return Error{where + ": cannot read its size (" + ec.message() + ")"};
    if (params_.verify_checksums && size != r.bytes) {
      return Error{where + ": is " + std::to_string(size) + " bytes, the manifest says " +
                   std::to_string(r.bytes) + " (torn or replaced file)"};
    }
    if (!report(params_.progress, std::min(1.0, double(done_) / double(total_)), "reading " + what)) {
      return Error{where + ": reading cancelled"};
    }
    Expected<std::string> bytes = read_file_bytes(p.string(), kMaxBlobFileBytes);
    if (!bytes) return Error{bytes.error().message + " (" + what + ")"};
    done_ += bytes->size();
    return bytes;
  }

  fs::path dir_;
  const ProjectReadParams& params_;
  uint64_t total_ = 1, done_ = 0;
  std::map<std::string, int> copies_;
  std::map<std::string, std::shared_ptr<const PointCloud>> clouds_;
  std::map<std::string, std::shared_ptr<const Mesh>> meshes_;
  std::map<std::string, std::shared_ptr<const std::string>> raws_;
};

Expected<Project> read_project_impl(const std::string& dir_or_manifest, const ProjectReadParams& params) {
  const Located loc = locate(dir_or_manifest);
  Expected<Manifest> man = parse_manifest(loc.manifest, loc.dir);
  if (!man) return man.error();
  uint64_t total = 0;
  for (const AssetRec& a : man->assets)
    for (const BlobRef& b : blobs_of(a)) total += b.bytes;
  Loader load(loc.dir, params, total);
  Project project;
  project.selected = man->selected;
  project.settings = std::move(man->settings);
  for (AssetRec& rec : man->assets) {
    ProjectAsset a = std::move(rec.meta);
    const std::string what = "asset '" + a.name + "'";
    if (rec.mesh) {
      auto m = load.mesh(*rec.mesh, what + " mesh");
      if (!m) return m.error();
      a.mesh = *m;
    }
    if (rec.cloud) {
      auto c = load.cloud(*rec.cloud, what + " point cloud");
      if (!c) return c.error();
      a.cloud = *c;
    }
    if (rec.take) {
      auto t = load.take(*rec.take, what + " take");
      if (!t) return t.error();
      a.take = *t;
    }
    if (rec.tracked_take) {
      auto t = load.take(*rec.tracked_take, what + " tracked take");
      if (!t) return t.error();
      a.tracked_take = *t;
    }
    if (rec.animation) {
      auto an = load.animation(*rec.animation, what + " animation");
      if (!an) return an.error();
      a.animation = *an;
    }
    if (rec.original) {
      auto an = load.animation(*rec.original, what + " original");
      if (!an) return an.error();
      a.original = *an;
    }
    if (rec.compressed_v1) {
      auto bytes = load.raw(*rec.compressed_v1, what + " compressed .3ba");
      if (!bytes) return bytes.error();
      if (!is_v1(**bytes)) {
        return Error{(loc.dir / "data" / rec.compressed_v1->name).string() + " (" + what +
                     " compressed .3ba): not a .3ba v1 file"};
      }
      a.compressed_v1 = *bytes;
    }
    project.assets.push_back(std::move(a));
  }
  report(params.progress, 1.0, "done");
  return project;
}

// ---------------------------------------------------------------------------------------------- saving

class Saver {
 public:
  Saver(fs::path dir, const ProjectSaveParams& params, uint64_t total_bytes)
      : dir_(std::move(dir)),
        data_(dir_ / "data"),
        params_(params),
        total_(std::max<uint64_t>(total_bytes, 1)) {}

  ProjectSaveResult result;
  std::map<std::string, uint64_t> referenced;  // file names in data/ -> bytes
  std::vector<fs::path> created;               // blobs this save added (removed again if it fails)

  bool step(const std::string& stage) {
    if (cancelled_) return false;
    cancelled_ = !report(params_.progress, 0.95 * std::min(1.0, double(done_) / double(total_)), stage);
    return !cancelled_;
  }
  bool cancelled() const { return cancelled_; }

  Expected<json> put_arrays(const std::vector<ArrayOut>& arrays, const std::string& what) {
    if (!step("saving " + what)) return cancel_error();
    const BlobContent c = make_content(arrays);
    done_ += c.raw_bytes();
    const std::string name = hex64(c.hash) + ".mrb";
    if (auto it = referenced.find(name); it != referenced.end()) return ref(name, it->second);
    const fs::path path = data_ / name;
    uint64_t on_disk = 0;
    if (blob_on_disk(path, c, on_disk)) {
      ++result.blobs_reused;
      referenced[name] = on_disk;
      return ref(name, on_disk);
    }
    Expected<std::string> file = make_blob_file(c, params_.zstd_level);
    if (!file) return Error{path.string() + " (" + what + "): " + file.error().message};
    return write_new(path, name, *file, what);
  }

  Expected<json> put_raw(const char* data, size_t size, const std::string& ext, const std::string& what) {
    if (!step("saving " + what)) return cancel_error();
    done_ += size;
    const std::string name = hex64(xxh64(data, size)) + ext;
    if (auto it = referenced.find(name); it != referenced.end()) return ref(name, it->second);
    const fs::path path = data_ / name;
    std::error_code ec;
    if (fs::is_regular_file(path, ec) && fs::file_size(path, ec) == size && !ec) {
      ++result.blobs_reused;
      referenced[name] = size;
      return ref(name, size);
    }
    return write_new(path, name, std::string_view(data, size), what);
  }

  Expected<json> put_mesh(const Mesh& m, const std::string& what) {
    std::vector<ArrayOut> arrays{array_of("V", Elem::F32, m.V)};
    if (m.F.rows()) arrays.push_back(array_of("F", Elem::I32, m.F));
    if (m.UV.rows()) arrays.push_back(array_of("UV", Elem::F32, m.UV));
    if (m.FUV.rows()) arrays.push_back(array_of("FUV", Elem::I32, m.FUV));
    if (m.N.rows()) arrays.push_back(array_of("N", Elem::F32, m.N));
    if (m.C.rows()) arrays.push_back(array_of("C", Elem::F32, m.C));
    if (m.Q.rows()) arrays.push_back(array_of("Q", Elem::F32, m.Q));
    // The reader refuses what it could not use; refusing it here keeps every saved project readable.
    if (std::string bad = check_mesh(m); !bad.empty())
      return Error{dir_.string() + ": " + what + ": " + bad + "; not saved"};
    auto blob = put_arrays(arrays, what);
    if (!blob) return blob.error();
    json material = {{"name", m.material.name},
                     {"diffuse", {m.material.diffuse[0], m.material.diffuse[1], m.material.diffuse[2]}},
                     {"texture_path", m.material.texture_path}};
    if (!m.material.texture_data.empty()) {
      auto tex = put_raw(reinterpret_cast<const char*>(m.material.texture_data.data()),
                         m.material.texture_data.size(), texture_extension(m.material.texture_data),
                         what + " texture");
      if (!tex) return tex.error();
      material["texture"] = *tex;
    }
    return json{{"blob", *blob},
                {"vertices", m.V.rows()},
                {"faces", m.F.rows()},
                {"uvs", m.UV.rows()},
                {"source_polygon_count", m.source_polygon_count},
                {"material", std::move(material)}};
  }

  Expected<json> put_cloud(const std::shared_ptr<const PointCloud>& c, const std::string& what) {
    if (!c) return Error{dir_.string() + ": " + what + ": no point cloud (null); not saved"};
    // Frames shared by a take and the animation tracked from it are hashed once.
    if (auto it = clouds_.find(c.get()); it != clouds_.end()) return it->second;
    if (c->N.rows() && c->N.rows() != c->P.rows())
      return Error{dir_.string() + ": " + what + ": normal count differs from point count; not saved"};
    if (c->C.rows() && c->C.rows() != c->P.rows())
      return Error{dir_.string() + ": " + what + ": colour count differs from point count; not saved"};
    if (c->confidence.rows() && c->confidence.rows() != c->P.rows())
      return Error{dir_.string() + ": " + what + ": confidence count differs from point count; not saved"};
    std::vector<ArrayOut> arrays{array_of("P", Elem::F32, c->P)};
    if (c->N.rows()) arrays.push_back(array_of("N", Elem::F32, c->N));
    if (c->C.rows()) arrays.push_back(array_of("C", Elem::F32, c->C));
    if (c->confidence.rows()) arrays.push_back(array_of("confidence", Elem::F32, c->confidence));
    auto blob = put_arrays(arrays, what);
    if (!blob) return blob.error();
    json rec{{"blob", *blob}, {"points", c->P.rows()}};
    clouds_[c.get()] = rec;
    return rec;
  }

  Expected<json> put_take(const ProjectTake* take, const std::string& reference, const std::string& what) {
    json t = json::object();
    t["fps"] = take ? take->fps : 30.0;
    t["source"] = take ? take->source : std::string();
    t["frame_count"] = take ? take->frames.size() : 0;
    if (!reference.empty()) {
      const fs::path abs_ref = fs::absolute(reference).lexically_normal();
      const fs::path rel = abs_ref.lexically_relative(fs::absolute(dir_).lexically_normal());
      t["reference"] = (rel.empty() ? abs_ref : rel).generic_string();
    }
    if (take && (reference.empty() || params_.embed_takes)) {
      json frames = json::array();
      for (size_t i = 0; i < take->frames.size(); ++i) {
        auto rec = put_cloud(take->frames[i], what + " frame " + std::to_string(i));
        if (!rec) return rec.error();
        frames.push_back(*rec);
      }
      t["frames"] = std::move(frames);
    }
    return t;
  }

  Expected<json> put_animation(const Animation& a, const std::string& what) {
    auto topology = put_mesh(a.topology, what + " topology");
    if (!topology) return topology.error();
    const int64_t nv = a.frames.empty() ? 0 : a.frames[0].rows();
    ArrayOut frames{"frames", Elem::F32, uint64_t(a.frames.size()) * uint64_t(nv), 3, {}};
    for (size_t f = 0; f < a.frames.size(); ++f) {
      if (a.frames[f].rows() != nv) {
        return Error{dir_.string() + ": " + what + ": frame " + std::to_string(f) + " has " +
                     std::to_string(a.frames[f].rows()) + " vertices, frame 0 " + std::to_string(nv) +
                     "; not saved"};
      }
      frames.chunks.push_back({a.frames[f].data(), size_t(a.frames[f].size()) * sizeof(float)});
    }
    if (!a.frames.empty() && nv == 0)
      return Error{dir_.string() + ": " + what + ": frames without vertices; not saved"};
    std::vector<double> poses;
    poses.reserve(a.head_poses.size() * 16);
    for (const Eigen::Matrix4d& T : a.head_poses)
      for (int i = 0; i < 16; ++i) poses.push_back(T(i / 4, i % 4));
    std::vector<ArrayOut> arrays{frames};
    if (!poses.empty()) {
      arrays.push_back({"head_poses",
                        Elem::F64,
                        uint64_t(a.head_poses.size()),
                        16,
                        {{poses.data(), poses.size() * sizeof(double)}}});
    }
    auto blob = put_arrays(arrays, what + " frames");
    if (!blob) return blob.error();
    return json{{"fps", a.fps},
                {"topology", *topology},
                {"frames",
                 {{"blob", *blob},
                  {"count", a.frames.size()},
                  {"vertices", nv},
                  {"head_poses", a.head_poses.size()}}}};
  }

  Error cancel_error() const {
    return Error{dir_.string() + ": save cancelled; the project there is unchanged"};
  }

 private:
  static json ref(const std::string& name, uint64_t bytes) {
    return json{{"file", "data/" + name}, {"bytes", bytes}};
  }

  static std::string check_mesh(const Mesh& m) {
    const int64_t nv = m.V.rows();
    if (m.N.rows() && m.N.rows() != nv) return "normal count differs from vertex count";
    if (m.C.rows() && m.C.rows() != nv) return "colour count differs from vertex count";
    if (m.Q.rows() && m.Q.rows() != nv) return "scalar count differs from vertex count";
    if (m.FUV.rows() && m.FUV.rows() != m.F.rows())
      return "per-corner UV indices do not match the face count";
    for (Eigen::Index i = 0; i < m.F.size(); ++i)
      if (m.F.data()[i] < 0 || m.F.data()[i] >= nv) return "a face refers to a vertex that is not there";
    for (Eigen::Index i = 0; i < m.FUV.size(); ++i)
      if (m.FUV.data()[i] < 0 || m.FUV.data()[i] >= m.UV.rows())
        return "a face refers to a UV that is not there";
    return {};
  }

  Expected<json> write_new(const fs::path& path, const std::string& name, std::string_view bytes,
                           const std::string& what) {
    std::error_code ec;
    const bool existed = fs::exists(path, ec);
    Status st = write_file_atomically(path.string(), [&](std::ostream& out) {
      out.write(bytes.data(), std::streamsize(bytes.size()));
      return Status::Ok();
    });
    if (!st) return Error{st.error().message + " (" + what + ")"};
    if (!existed) created.push_back(path);
    ++result.blobs_written;
    result.bytes_written += bytes.size();
    referenced[name] = bytes.size();
    return ref(name, bytes.size());
  }

  fs::path dir_, data_;
  const ProjectSaveParams& params_;
  uint64_t total_ = 1, done_ = 0;
  bool cancelled_ = false;
  std::unordered_map<const PointCloud*, json> clouds_;
};

uint64_t mesh_bytes(const Mesh& m) {
  return uint64_t(m.V.size() + m.UV.size() + m.N.size() + m.C.size() + m.Q.size() + m.F.size() +
                  m.FUV.size()) *
             4 +
         m.material.texture_data.size();
}
uint64_t cloud_bytes(const PointCloud& c) {
  return uint64_t(c.P.size() + c.N.size() + c.C.size() + c.confidence.size()) * 4;
}
uint64_t animation_bytes(const Animation& a) {
  uint64_t n = mesh_bytes(a.topology);
  for (const MatrixX3f& f : a.frames) n += uint64_t(f.size()) * 4;
  return n;
}

Status check_asset_shape(const ProjectAsset& a, const std::string& where) {
  const bool is_mesh = a.kind == ProjectAssetKind::Mesh, is_cloud = a.kind == ProjectAssetKind::PointCloud,
             is_take = a.kind == ProjectAssetKind::Take, is_anim = a.kind == ProjectAssetKind::Animation;
  const char* kind = project_asset_kind_name(a.kind);
  const auto bad = [&](const std::string& problem) { return Error{where + ": " + problem + "; not saved"}; };
  if (is_mesh && !a.mesh) return bad("a mesh asset without a mesh");
  if (is_cloud && !a.cloud) return bad("a point-cloud asset without a point cloud");
  if (is_take && !a.take && a.take_reference.empty())
    return bad("a take asset without frames or a reference");
  if (is_anim && !a.animation && !a.compressed_v1) return bad("an animation asset without an animation");
  if ((!is_mesh && a.mesh) || (!is_cloud && a.cloud) || (!is_take && (a.take || !a.take_reference.empty())) ||
      (!is_anim && (a.animation || a.original || a.compressed_v1 || a.tracked_take ||
                    !a.tracked_take_reference.empty()))) {
    return bad(std::string("a ") + kind + " asset holding data of another kind");
  }
  if (!valid_coloring(a.coloring)) return bad("unknown colouring '" + a.coloring + "'");
  if (a.compressed_v1 && !is_v1(*a.compressed_v1)) return bad("compressed_v1 is not a .3ba v1 file");
  return Status::Ok();
}

// A manifest, or nothing but what a cancelled or killed first save leaves (data/ with blobs, temporary
// manifests).
bool holds_only_a_project(const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir / kProjectManifestName, ec)) return true;
  const std::string tmp_prefix = std::string(kProjectManifestName) + ".tmp-";
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(tmp_prefix, 0) == 0) continue;
    if (name != "data" || !e.is_directory(ec)) return false;
    for (const auto& b : fs::directory_iterator(e.path(), ec))
      if (!is_blob_file_name(b.path().filename().string())) return false;
  }
  return !ec;
}

void remove_quietly(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

Expected<ProjectSaveResult> save_project_impl(const Project& project, const std::string& dir_text,
                                              const ProjectSaveParams& params) {
  const auto start = std::chrono::steady_clock::now();
  const fs::path dir = clean_dir(dir_text);
  const fs::path manifest = dir / kProjectManifestName;
  for (const ProjectAsset& a : project.assets) {
    MESHREEL_TRY(check_asset_shape(a, dir.string() + ": asset '" + a.name + "'"));
  }
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec))
    return Error{dir.string() + ": exists and is not a folder"};
  // Clean-up deletes files in data/: never in a folder that holds something other than a project.
  if (fs::is_directory(dir, ec) && !holds_only_a_project(dir)) {
    return Error{dir.string() + ": a folder that is not empty and has no " + kProjectManifestName +
                 " (not a MeshReel project; nothing written)"};
  }
  fs::create_directories(dir / "data", ec);
  if (ec) return Error{(dir / "data").string() + ": cannot create the folder (" + ec.message() + ")"};
  uint64_t total = 0;
  for (const ProjectAsset& a : project.assets) {
    if (a.mesh) total += mesh_bytes(*a.mesh);
    if (a.cloud) total += cloud_bytes(*a.cloud);
    if (a.animation) total += animation_bytes(*a.animation);
    if (a.original) total += animation_bytes(*a.original);
    if (a.compressed_v1) total += a.compressed_v1->size();
    for (const auto* t : {a.take.get(), a.tracked_take.get()})
      if (t)
        for (const auto& f : t->frames)
          if (f) total += cloud_bytes(*f);
  }

  Saver s(dir, params, total);
  const auto fail = [&](Error e) -> Expected<ProjectSaveResult> {
    for (const fs::path& p : s.created) remove_quietly(p);
    return s.cancelled() ? s.cancel_error() : e;
  };
  json assets = json::array();
  for (const ProjectAsset& a : project.assets) {
    const std::string what = "asset '" + a.name + "'";
    json j{{"name", a.name},
           {"kind", project_asset_kind_name(a.kind)},
           {"source_path", a.source_path},
           {"format", format_key(a.format)},
           {"file_unit", unit_name(a.file_unit)},
           {"unit_was_guessed", a.unit_was_guessed},
           {"visible", a.visible},
           {"coloring", a.coloring},
           {"depth_camera_frame", a.depth_camera_frame}};
    if (!a.extra.is_null()) j["extra"] = a.extra;
    if (a.mesh) {
      auto m = s.put_mesh(*a.mesh, what + " mesh");
      if (!m) return fail(m.error());
      j["mesh"] = std::move(*m);
    }
    if (a.cloud) {
      auto c = s.put_cloud(a.cloud, what + " point cloud");
      if (!c) return fail(c.error());
      j["cloud"] = std::move(*c);
    }
    if (a.kind == ProjectAssetKind::Take) {
      auto t = s.put_take(a.take.get(), a.take_reference, what + " take");
      if (!t) return fail(t.error());
      j["take"] = std::move(*t);
    }
    if (a.tracked_take || !a.tracked_take_reference.empty()) {
      auto t = s.put_take(a.tracked_take.get(), a.tracked_take_reference, what + " tracked take");
      if (!t) return fail(t.error());
      j["tracked_take"] = std::move(*t);
    }
    if (a.animation) {
      auto an = s.put_animation(*a.animation, what + " animation");
      if (!an) return fail(an.error());
      j["animation"] = std::move(*an);
    }
    if (a.original) {
      auto an = s.put_animation(*a.original, what + " original");
      if (!an) return fail(an.error());
      j["original"] = std::move(*an);
    }
    if (a.compressed_v1) {
      auto r = s.put_raw(a.compressed_v1->data(), a.compressed_v1->size(), ".3ba", what + " compressed .3ba");
      if (!r) return fail(r.error());
      j["compressed_v1"] = std::move(*r);
    }
    assets.push_back(std::move(j));
  }
  json doc{{"format", kFormatName}, {"version", kProjectVersion}, {"selected", project.selected}};
  if (!project.settings.is_null()) doc["settings"] = project.settings;
  doc["assets"] = std::move(assets);
  // Invalid UTF-8 in a name (a file name off a foreign disk) becomes U+FFFD instead of failing the save.
  const std::string text = doc.dump(1, '\t', false, json::error_handler_t::replace) + "\n";
  if (!s.step("writing " + std::string(kProjectManifestName))) return fail(s.cancel_error());

  // The commit point: before this rename the old manifest (and every blob it names) is untouched.
  Status st = write_file_atomically(
      manifest.string(),
      [&](std::ostream& out) {
        out << text;
        return Status::Ok();
      },
      false);
  if (!st) return fail(st.error());
  s.result.bytes_written += text.size();

  report(params.progress, 0.97, "removing unused blobs");
  std::vector<fs::path> unused;  // listed first: removing while a directory is read may skip entries
  for (const auto& e : fs::directory_iterator(dir / "data", ec)) {
    const std::string name = e.path().filename().string();
    std::error_code e2;
    if (e.is_regular_file(e2) && is_blob_file_name(name) && !s.referenced.count(name))
      unused.push_back(e.path());
  }
  // Temporary manifests of saves that were killed before their rename.
  const std::string tmp_prefix = std::string(kProjectManifestName) + ".tmp-";
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().filename().string().rfind(tmp_prefix, 0) == 0) unused.push_back(e.path());
  }
  for (const fs::path& p : unused) {
    std::error_code e2;
    if (fs::remove(p, e2) && p.parent_path().filename() == "data") ++s.result.blobs_removed;
  }
  s.result.seconds = seconds_since(start);
  report(params.progress, 1.0, "saved");
  return s.result;
}

}  // namespace

const char* project_asset_kind_name(ProjectAssetKind kind) {
  switch (kind) {
    case ProjectAssetKind::Mesh:
      return "mesh";
    case ProjectAssetKind::PointCloud:
      return "point-cloud";
    case ProjectAssetKind::Take:
      return "take";
    case ProjectAssetKind::Animation:
      return "animation";
  }
  return "unknown";
}

uint64_t project_hash(const void* data, size_t size) { return xxh64(data, size); }

Expected<ProjectSaveResult> save_project(const Project& project, const std::string& dir,
                                         const ProjectSaveParams& params) {
  try {
    return save_project_impl(project, dir, params);
  } catch (const std::bad_alloc&) {
    return Error{dir + ": out of memory while saving; the project there is unchanged"};
  } catch (const std::exception& e) {
    return Error{dir + ": saving failed (" + e.what() + ")"};
  }
}

Expected<Project> read_project(const std::string& dir_or_manifest, const ProjectReadParams& params) {
  try {
    return read_project_impl(dir_or_manifest, params);
  } catch (const std::bad_alloc&) {
    return Error{dir_or_manifest + ": out of memory while reading the project"};
  } catch (const std::exception& e) {
    return Error{dir_or_manifest + ": reading failed (" + e.what() + ")"};
  }
}

Expected<ProjectInfo> inspect_project(const std::string& dir_or_manifest) {
  try {
    const Located loc = locate(dir_or_manifest);
    Expected<Manifest> man = parse_manifest(loc.manifest, loc.dir);
    if (!man) return man.error();
    ProjectInfo info;
    info.manifest_path = man->path;
    info.version = man->version;
    info.manifest_bytes = man->bytes;
    info.selected = man->selected;
    std::set<std::string> all;
    for (const AssetRec& a : man->assets) {
      ProjectAssetInfo ai;
      ai.name = a.meta.name;
      ai.kind = a.meta.kind;
      if (a.mesh) {
        ai.vertices = a.mesh->vertices;
        ai.faces = a.mesh->faces;
        ai.uvs = a.mesh->uvs;
        ai.textured = a.mesh->texture.has_value();
      }
      if (a.cloud) ai.vertices = a.cloud->points;
      if (a.take) {
        ai.frames = a.take->frame_count;
        for (const CloudRec& c : a.take->frames) ai.vertices += c.points;
        ai.take_reference = a.take->reference;
      }
      const AnimRec* an = a.animation ? &*a.animation : a.original ? &*a.original : nullptr;
      if (an) {
        ai.vertices = an->topology.vertices;
        ai.faces = an->topology.faces;
        ai.uvs = an->topology.uvs;
        ai.frames = an->frame_count;
        ai.textured = an->topology.texture.has_value();
      }
      ai.compressed_v1 = a.compressed_v1.has_value();
      ai.has_original = a.original.has_value();
      ai.has_tracked_take = a.tracked_take.has_value();
      if (a.tracked_take) ai.take_reference = a.tracked_take->reference;
      for (const BlobRef& b : blobs_of(a)) {
        ++ai.blobs;
        ai.blob_bytes += b.bytes;
        std::error_code ec;
        if (!fs::is_regular_file(loc.dir / "data" / b.name, ec)) ++ai.blobs_missing;
        if (all.insert(b.name).second) {
          ++info.blobs;
          info.blob_bytes += b.bytes;
        }
      }
      info.assets.push_back(std::move(ai));
    }
    return info;
  } catch (const std::bad_alloc&) {
    return Error{dir_or_manifest + ": out of memory while reading the manifest"};
  } catch (const std::exception& e) {
    return Error{dir_or_manifest + ": reading the manifest failed (" + e.what() + ")"};
  }
}

std::string describe_project(const ProjectInfo& info, int indent) {
  const std::string pad(size_t(std::max(indent, 0)), ' ');
  std::ostringstream s;
  s << pad << "MeshReel project, version " << info.version << ": " << info.assets.size() << " assets, "
    << info.blobs << " blobs (" << info.blob_bytes << " bytes), manifest " << info.manifest_bytes
    << " bytes\n";
  if (!info.selected.empty()) s << pad << "selected: " << info.selected << "\n";
  for (const ProjectAssetInfo& a : info.assets) {
    s << pad << "- " << a.name << " (" << project_asset_kind_name(a.kind) << "): ";
    if (a.kind == ProjectAssetKind::PointCloud)
      s << a.vertices << " points";
    else if (a.kind == ProjectAssetKind::Take)
      s << a.frames << " frames, " << a.vertices << " points";
    else
      s << a.vertices << " vertices, " << a.faces << " faces";
    if (a.kind == ProjectAssetKind::Animation) s << ", " << a.frames << " frames";
    if (a.uvs) s << ", " << a.uvs << " UVs";
    if (a.textured) s << ", textured";
    if (a.compressed_v1) s << ", .3ba v1";
    if (a.has_original) s << ", with original";
    if (a.has_tracked_take) s << ", with its take";
    if (!a.take_reference.empty()) s << ", take kept by reference: " << a.take_reference;
    s << "; " << a.blobs << " blobs, " << a.blob_bytes << " bytes";
    if (a.blobs_missing) s << ", " << a.blobs_missing << " MISSING";
    s << "\n";
  }
  return s.str();
}

std::string recovery_path(const std::string& project_dir) {
  return clean_dir(project_dir).string() + ".recovery";
}

}  // namespace meshreel
