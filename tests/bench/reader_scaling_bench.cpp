// Reader scaling: every file reader timed on valid inputs at five sizes, each twice the last, and the
// exponent k of time ~ size^k fitted, so that "no reader slower than linear in the file's size" is measured
// rather than assumed. Besides the ordinary shape of each format, the classic super-linear traps: one huge
// polygon, a material switch per face, a very long PLY face list, a header of thousands of elements, a glTF
// of thousands of nodes and accessors, very long lines, and a take of thousands of tiny frames. Inputs are
// written with MeshReel's own writers where it has one, by hand where it has none. Prints a markdown table
// (docs/benchmarks.md, readers section); `--quick` runs three smaller sizes, `--only TEXT` the series whose
// reader or input contains TEXT.
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "meshreel/animation_io.h"
#include "meshreel/arkit_performance.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/codec_v1.h"
#include "meshreel/depth_frame.h"
#include "meshreel/gltf_export.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/ply.h"
#include "meshreel/io/point_file.h"
#include "meshreel/io/project.h"
#include "meshreel/io/three_ba.h"
#include "meshreel/legacy_3ba.h"
#include "meshreel/photo_set.h"
#include "meshreel/registration_io.h"
#include "virtual_driver/virtual_sensor.h"

using namespace meshreel;
namespace fs = std::filesystem;

namespace {

// Best of at least kReps reads; fast reads repeat until kMinTotalMs of reading, up to kMaxReps, because a
// few-millisecond read on a shared machine is otherwise as much scheduler noise as reader.
constexpr int kReps = 3, kMaxReps = 30;
constexpr double kMinTotalMs = 200.0;
constexpr double kFindingExponent = 1.3;
constexpr double kPi = 3.14159265358979323846;

// ---- writing inputs ------------------------------------------------------------------------------------

// Appends x with `decimals` digits after the point; to_chars keeps writing 50 MB of text in seconds.
void put(std::string& s, double x, int decimals) {
  char b[64];
  const auto r = std::to_chars(b, b + sizeof b, x, std::chars_format::fixed, decimals);
  s.append(b, r.ptr);
}
void put(std::string& s, int64_t x) {
  char b[24];
  const auto r = std::to_chars(b, b + sizeof b, x);
  s.append(b, r.ptr);
}

Status write_text(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out.write(text.data(), std::streamsize(text.size()));
  if (!out) return Error{path.string() + ": cannot write"};
  return Status::Ok();
}

std::string base64(const std::string& bytes) {
  static const char* const kAlphabet = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const uint32_t v = uint32_t(uint8_t(bytes[i])) << 16 | uint32_t(uint8_t(bytes[i + 1])) << 8 | uint8_t(bytes[i + 2]);
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i < bytes.size()) {
    uint32_t v = uint32_t(uint8_t(bytes[i])) << 16;
    if (i + 1 < bytes.size()) v |= uint32_t(uint8_t(bytes[i + 1])) << 8;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

template <class T>
void append_raw(std::string& bin, const T* data, size_t count) {
  bin.append(reinterpret_cast<const char*>(data), count * sizeof(T));
}

// A grid of about n vertices, 0.5 mm apart with a gentle bump: shared vertices and two triangles per cell,
// the kind of surface a scan or a base model is. `mixed_diagonals` splits cells along either diagonal at
// random, as a remeshed scan would: the triangles of a perfectly regular grid of ~1M triangles compress more
// than 1024:1 in .3ba v1, past the ratio decode_v1 accepts, so encode_v1 refuses its own output.
Mesh grid_mesh(int64_t n, bool uvs, bool normals, bool mixed_diagonals = false) {
  const int side = std::max(2, int(std::lround(std::sqrt(double(n)))));
  Mesh m;
  m.V.resize(Eigen::Index(side) * side, 3);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x)
      m.V.row(Eigen::Index(y) * side + x) << 0.5f * float(x), 0.5f * float(y),
          5.0f * std::sin(0.05f * float(x)) * std::cos(0.05f * float(y));
  m.F.resize(2 * Eigen::Index(side - 1) * (side - 1), 3);
  Eigen::Index f = 0;
  uint32_t state = 99;
  for (int y = 0; y + 1 < side; ++y)
    for (int x = 0; x + 1 < side; ++x) {
      const int32_t a = y * side + x, b = a + 1, c = a + side, d = c + 1;
      state = state * 1664525u + 1013904223u;
      if (mixed_diagonals && (state >> 31)) {
        m.F.row(f++) << a, b, c;
        m.F.row(f++) << b, d, c;
      } else {
        m.F.row(f++) << a, b, d;
        m.F.row(f++) << a, d, c;
      }
    }
  if (uvs) {
    m.UV.resize(m.V.rows(), 2);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i)
      m.UV.row(i) << float(i % side) / float(side - 1), float(i / side) / float(side - 1);
    m.FUV = m.F;
  }
  if (normals) m.N = vertex_normals(m.V, m.F);
  m.source_polygon_count = m.F.rows();
  return m;
}

// A PCA-compressed animation made directly, without running a PCA: components 0-2 carry the grid's rest
// positions (one axis each), the others smooth motions. The readers check layout, not where it came from.
CompressedAnimation pca_grid_animation(int64_t n, int frames, int components, bool mixed_diagonals = false) {
  CompressedAnimation c;
  c.topology = grid_mesh(n, true, false, mixed_diagonals);
  c.fps = 30.0;
  const Eigen::Index V = c.topology.V.rows(), L = 3 * Eigen::Index(frames);
  c.pca.mean = VectorXf::Zero(L);
  c.pca.basis = MatrixXfR::Zero(L, components);
  c.pca.coeffs = MatrixXfR::Zero(components, V);
  const float rest = 1.0f / std::sqrt(float(frames));
  for (Eigen::Index f = 0; f < frames; ++f) {
    for (int a = 0; a < 3; ++a) {
      c.pca.mean(3 * f + a) = 0.1f * float(f) * float(a == 2);
      c.pca.basis(3 * f + a, a) = rest;
    }
    for (int k = 3; k < components; ++k)
      for (int a = 0; a < 3; ++a) c.pca.basis(3 * f + a, k) = rest * std::sin(0.2f * float(f * (k - 2) + a));
  }
  for (Eigen::Index v = 0; v < V; ++v) {
    for (int a = 0; a < 3; ++a) c.pca.coeffs(a, v) = c.topology.V(v, a) / rest;
    for (int k = 3; k < components; ++k)
      c.pca.coeffs(k, v) = 2.0f * std::sin(0.01f * float(k) * c.topology.V(v, 0)) * std::cos(0.02f * c.topology.V(v, 1));
  }
  return c;
}

// ---- one series ----------------------------------------------------------------------------------------

// One written input: what the reader is given and the element count it must come back with (vertices,
// points, rows ...), so a reader that silently stopped early cannot pass for a fast one.
struct Input {
  std::string path;    // file or folder
  std::string text;    // for readers of strings (parse_intrinsics): the file's content, read before timing
  int64_t expect = -1;
};
using MakeFn = std::function<Expected<Input>(int64_t n, const fs::path& dir)>;
using ReadFn = std::function<Expected<int64_t>(const Input&)>;

struct Reader {
  std::string name;
  ReadFn read;
};

struct Series {
  std::string input;  // the shape, with "%" where the size range goes
  std::string unit;   // what n counts
  int64_t n0 = 0;     // the smallest n of the full run
  MakeFn make;
  std::vector<Reader> readers;
};

struct Point {
  uint64_t bytes = 0;
  double ms = 0;
};

struct Row {
  std::string reader, input;
  std::vector<Point> points;
  std::string error;
  double exponent = 0;
};

// Least squares slope of log(ms) on log(bytes).
double fit_exponent(const std::vector<Point>& p) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (const Point& q : p) {
    const double x = std::log(double(q.bytes)), y = std::log(std::max(q.ms, 1e-6));
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double n = double(p.size()), d = n * sxx - sx * sx;
  return d > 0 ? (n * sxy - sx * sy) / d : 0.0;
}

uint64_t bytes_under(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_directory(p, ec)) return fs::file_size(p, ec);
  uint64_t total = 0;
  for (const auto& e : fs::recursive_directory_iterator(p, ec))
    if (e.is_regular_file(ec)) total += e.file_size(ec);
  return total;
}

std::string short_count(int64_t n) {
  char b[32];
  if (n >= 1000000) std::snprintf(b, sizeof b, "%gM", double(n) / 1e6);
  else if (n >= 1000) std::snprintf(b, sizeof b, "%gk", double(n) / 1e3);
  else std::snprintf(b, sizeof b, "%lld", static_cast<long long>(n));
  return b;
}

std::vector<Row> run(const Series& s, const fs::path& root, int series_index, bool quick) {
  const int sizes = quick ? 3 : 5;
  const int64_t first = quick ? std::max<int64_t>(1, s.n0 / 4) : s.n0;
  std::string input = s.input;
  const std::string range = short_count(first) + "-" + short_count(first << (sizes - 1)) + " " + s.unit;
  if (const size_t at = input.find('%'); at != std::string::npos) input.replace(at, 1, range);
  std::vector<Row> rows;
  for (const Reader& r : s.readers) rows.push_back(Row{r.name, input, {}, {}, 0});
  for (int i = 0; i < sizes; ++i) {
    const int64_t n = first << i;
    const fs::path dir = root / ("s" + std::to_string(series_index) + "-" + std::to_string(i));
    fs::create_directories(dir);
    std::fprintf(stderr, "  %s: n = %lld\n", input.c_str(), static_cast<long long>(n));
    Expected<Input> in = s.make(n, dir);
    const uint64_t bytes = bytes_under(dir);
    for (size_t r = 0; r < rows.size(); ++r) {
      Row& row = rows[r];
      if (!row.error.empty()) continue;
      if (!in) {
        row.error = "could not write the input at n = " + std::to_string(n) + ": " + in.error().message;
        continue;
      }
      const ReadFn& read = s.readers[r].read;
      double best = 1e300, total = 0;
      for (int rep = 0; row.error.empty() && rep < kMaxReps && (rep < kReps || total < kMinTotalMs); ++rep) {
        const auto t0 = std::chrono::steady_clock::now();
        Expected<int64_t> count = read(*in);
        const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        if (!count) row.error = "read failed at n = " + std::to_string(n) + ": " + count.error().message.substr(0, 200);
        else if (in->expect >= 0 && *count != in->expect)
          row.error = "read " + std::to_string(*count) + " elements at n = " + std::to_string(n) + ", wrote " +
                      std::to_string(in->expect);
        best = std::min(best, ms);
        total += ms;
      }
      row.points.push_back(Point{bytes, best});
    }
    fs::remove_all(dir);
  }
  for (Row& row : rows)
    if (row.error.empty()) row.exponent = fit_exponent(row.points);
  return rows;
}

// ---- the series ----------------------------------------------------------------------------------------

Expected<int64_t> mesh_vertices(const Input& in) {
  auto m = read_mesh(in.path);
  if (!m) return m.error();
  return int64_t(m->mesh.V.rows());
}

Expected<int64_t> mesh_triangles(const Input& in) {
  auto m = read_mesh(in.path);
  if (!m) return m.error();
  return int64_t(m->mesh.F.rows());
}

Expected<int64_t> point_count(const Input& in) {
  auto p = read_point_file(in.path);
  if (!p) return p.error();
  return p->cloud.size();
}

Expected<int64_t> animation_vertices(const Input& in) {
  auto a = load_animation(in.path);
  if (!a) return a.error();
  return a->animation.frames.empty() ? 0 : int64_t(a->animation.frames[0].rows());
}

Expected<int64_t> animation_frames(const Input& in) {
  auto a = load_animation(in.path);
  if (!a) return a.error();
  return a->animation.num_frames();
}

Expected<int64_t> three_ba_vertices(const Input& in) {
  auto a = read_3ba(in.path);
  if (!a) return a.error();
  return a->pca.num_vertices();
}

Expected<int64_t> inspect_vertices(const Input& in) {
  auto i = inspect_3ba(in.path);
  if (!i) return i.error();
  return i->vertices;
}

Expected<int64_t> decoded_vertices(const Input& in) {
  auto a = read_3ba(in.path);
  if (!a) return a.error();
  const Animation anim = decode_animation(*a);
  return anim.frames.empty() ? 0 : int64_t(anim.frames[0].rows());
}

Expected<int64_t> pc2_points(const Input& in) {
  auto f = read_pc2_frames(in.path);
  if (!f) return f.error();
  int64_t total = 0;
  for (const MatrixX3f& m : *f) total += m.rows();
  return total;
}

Expected<int64_t> depth_pixels(const Input& in) {
  auto f = read_depth_image(in.path, CameraIntrinsics{}, 1000.0);
  if (!f) return f.error();
  return int64_t(f->depth.size());
}

// Status to Expected<Input>, for the makers.
Expected<Input> made(const Status& st, Input in) {
  if (!st) return st.error();
  return in;
}

Series obj_grid() {
  return {"OBJ grid, v/vt/vn corners, .mtl with map_Kd; %", "vertices", 8000,
          [](int64_t n, const fs::path& dir) {
            Mesh m = grid_mesh(n, true, true);
            m.material.name = "skin";
            m.material.texture_path = (dir / "skin.png").string();
            const std::string path = (dir / "grid.obj").string();
            return made(write_mesh(path, m), Input{path, {}, m.V.rows()});
          },
          {{"read_mesh (OBJ)", mesh_vertices}}};
}

Series obj_one_polygon() {
  return {"OBJ, one polygon face of k corners (fan triangulation); %", "corners", 64000,
          [](int64_t k, const fs::path& dir) {
            std::string s = "# one convex polygon\n";
            for (int64_t i = 0; i < k; ++i) {
              const double a = 2 * kPi * double(i) / double(k);
              s += "v ";
              put(s, 100 * std::cos(a), 5);
              s += ' ';
              put(s, 100 * std::sin(a), 5);
              s += " 0\n";
            }
            s += "f";
            for (int64_t i = 1; i <= k; ++i) {
              s += ' ';
              put(s, i);
            }
            s += '\n';
            const fs::path path = dir / "polygon.obj";
            return made(write_text(path, s), Input{path.string(), {}, k - 2});
          },
          {{"read_mesh (OBJ)", mesh_triangles}}};
}

Series obj_usemtl() {
  return {"OBJ grid with `usemtl` before every face, .mtl of faces/16 materials; %", "vertices", 8000,
          [](int64_t n, const fs::path& dir) {
            const Mesh m = grid_mesh(n, false, false);
            const int64_t materials = std::max<Eigen::Index>(1, m.F.rows() / 16);
            std::string mtl;
            for (int64_t i = 0; i < materials; ++i) {
              mtl += "newmtl m";
              put(mtl, i);
              mtl += "\nKd 0.8 0.6 0.5\nmap_Kd -s 1 1 1 tex_";
              put(mtl, i % 64);
              mtl += ".png\n";
            }
            std::string s = "mtllib grid.mtl\n";
            for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
              s += "v ";
              for (int c = 0; c < 3; ++c) {
                put(s, m.V(i, c), 4);
                s += c < 2 ? ' ' : '\n';
              }
            }
            for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
              s += "usemtl m";
              put(s, f % materials);
              s += "\nf";
              for (int c = 0; c < 3; ++c) {
                s += ' ';
                put(s, int64_t(m.F(f, c)) + 1);
              }
              s += '\n';
            }
            if (Status st = write_text(dir / "grid.mtl", mtl); !st) return Expected<Input>(st.error());
            const fs::path path = dir / "grid.obj";
            return made(write_text(path, s), Input{path.string(), {}, m.V.rows()});
          },
          {{"read_mesh (OBJ)", mesh_vertices}}};
}

Series ply_grid(PlyFormat format, const char* name, int64_t n0) {
  return {std::string("PLY ") + name + " grid, normals, colours, quality; %", "vertices", n0,
          [format](int64_t n, const fs::path& dir) {
            Mesh m = grid_mesh(n, false, true);
            m.C = (m.N.array() * 0.5f + 0.5f).matrix();
            m.Q = VectorXf::LinSpaced(m.V.rows(), 0.0f, 1.0f);
            const std::string path = (dir / "grid.ply").string();
            PlyWriteParams p;
            p.format = format;
            return made(write_ply(path, m, p), Input{path, {}, m.V.rows()});
          },
          {{"read_mesh (PLY)", mesh_vertices}, {"read_point_file (.ply)", point_count}}};
}

Series ply_long_face(bool ascii) {
  return {std::string("PLY ") + (ascii ? "ascii" : "binary") + ", one face whose list holds k indices; %",
          "indices", 64000,
          [ascii](int64_t k, const fs::path& dir) {
            std::string s = std::string("ply\nformat ") + (ascii ? "ascii" : "binary_little_endian") +
                            " 1.0\nelement vertex " + std::to_string(k) +
                            "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
                            "property list uint int vertex_indices\nend_header\n";
            for (int64_t i = 0; i < k; ++i) {
              const double a = 2 * kPi * double(i) / double(k);
              const float v[3] = {float(100 * std::cos(a)), float(100 * std::sin(a)), 0.0f};
              if (ascii) {
                put(s, v[0], 5);
                s += ' ';
                put(s, v[1], 5);
                s += " 0\n";
              } else {
                append_raw(s, v, 3);
              }
            }
            if (ascii) {
              put(s, k);
              for (int64_t i = 0; i < k; ++i) {
                s += ' ';
                put(s, i);
              }
              s += '\n';
            } else {
              const uint32_t count = uint32_t(k);
              append_raw(s, &count, 1);
              for (int32_t i = 0; i < int32_t(k); ++i) append_raw(s, &i, 1);
            }
            const fs::path path = dir / "long_face.ply";
            return made(write_text(path, s), Input{path.string(), {}, k - 2});
          },
          {{"read_mesh (PLY)", mesh_triangles}}};
}

Series ply_big_header() {
  return {"PLY binary, 1k-vertex grid after k comments and k extra one-value elements; %", "header elements",
          16000,
          [](int64_t k, const fs::path& dir) {
            const Mesh m = grid_mesh(1000, false, false);
            std::string s = "ply\nformat binary_little_endian 1.0\n";
            for (int64_t i = 0; i < k; ++i) s += "comment capture note " + std::to_string(i) + ": kept by the scanner\n";
            s += "element vertex " + std::to_string(m.V.rows()) + "\nproperty float x\nproperty float y\nproperty float z\n";
            s += "element face " + std::to_string(m.F.rows()) + "\nproperty list uchar int vertex_indices\n";
            for (int64_t i = 0; i < k; ++i) s += "element extra_" + std::to_string(i) + " 1\nproperty float weight\n";
            s += "end_header\n";
            append_raw(s, m.V.data(), size_t(m.V.size()));
            for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
              s += char(3);
              append_raw(s, m.F.row(f).data(), 3);
            }
            for (int64_t i = 0; i < k; ++i) {
              const float w = float(i);
              append_raw(s, &w, 1);
            }
            const fs::path path = dir / "header.ply";
            return made(write_text(path, s), Input{path.string(), {}, m.V.rows()});
          },
          {{"read_mesh (PLY)", mesh_vertices}}};
}

Series glb_grid() {
  return {"GLB grid (write_mesh), normals, TEXCOORD_0; %", "vertices", 16000,
          [](int64_t n, const fs::path& dir) {
            const Mesh m = grid_mesh(n, true, true);
            const std::string path = (dir / "grid.glb").string();
            return made(write_mesh(path, m), Input{path, {}, m.V.rows()});
          },
          {{"read_mesh (GLB)", mesh_vertices}}};
}

// The glTF JSON of accessor `index` over `view`: `count` elements of `type` (float unless `component` says).
void gltf_accessor(std::string& s, int64_t view, int64_t offset, int64_t count, const char* type, int component,
                   const std::string& min_max) {
  s += "{\"bufferView\":" + std::to_string(view) + ",\"byteOffset\":" + std::to_string(offset) +
       ",\"componentType\":" + std::to_string(component) + ",\"count\":" + std::to_string(count) + ",\"type\":\"" +
       type + "\"" + min_max + "}";
}

Series gltf_grid() {
  return {".gltf grid, buffer as a base64 data URI; %", "vertices", 8000,
          [](int64_t n, const fs::path& dir) {
            const Mesh m = grid_mesh(n, true, false);
            std::string bin;
            append_raw(bin, m.V.data(), size_t(m.V.size()));
            const size_t uv_at = bin.size();
            append_raw(bin, m.UV.data(), size_t(m.UV.size()));
            const size_t idx_at = bin.size();
            append_raw(bin, m.F.data(), size_t(m.F.size()));
            const Eigen::RowVector3f lo = m.V.colwise().minCoeff(), hi = m.V.colwise().maxCoeff();
            std::string mm = ",\"min\":[";
            for (int c = 0; c < 3; ++c) mm += std::to_string(lo(c)) + (c < 2 ? "," : "],\"max\":[");
            for (int c = 0; c < 3; ++c) mm += std::to_string(hi(c)) + (c < 2 ? "," : "]");
            std::string s = "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
                            "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":"
                            "{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2}]}],\"accessors\":[";
            gltf_accessor(s, 0, 0, m.V.rows(), "VEC3", 5126, mm);
            s += ',';
            gltf_accessor(s, 1, 0, m.UV.rows(), "VEC2", 5126, "");
            s += ',';
            gltf_accessor(s, 2, 0, m.F.size(), "SCALAR", 5125, "");
            s += "],\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":" + std::to_string(uv_at) +
                 "},{\"buffer\":0,\"byteOffset\":" + std::to_string(uv_at) + ",\"byteLength\":" +
                 std::to_string(idx_at - uv_at) + "},{\"buffer\":0,\"byteOffset\":" + std::to_string(idx_at) +
                 ",\"byteLength\":" + std::to_string(bin.size() - idx_at) + "}],\"buffers\":[{\"byteLength\":" +
                 std::to_string(bin.size()) + ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) +
                 "\"}]}";
            const fs::path path = dir / "grid.gltf";
            return made(write_text(path, s), Input{path.string(), {}, m.V.rows()});
          },
          {{"read_mesh (.gltf)", mesh_vertices}}};
}

// n nodes under one root, each with its own one-triangle mesh, POSITION and index accessors, and its own
// translation channel (two keys, one second: 31 frames at 30 fps).
Series gltf_many_nodes() {
  return {".gltf of n nodes, each its own mesh, 3 accessors and animation channel; %", "nodes", 2000,
          [](int64_t n, const fs::path& dir) {
            std::string pos, idx, out;
            const float times[2] = {0.0f, 1.0f};
            for (int64_t i = 0; i < n; ++i) {
              const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
              const uint32_t t[3] = {0, 1, 2};
              const float o[6] = {float(i), 0, 0, float(i), 1, 0};
              append_raw(pos, p, 9);
              append_raw(idx, t, 3);
              append_raw(out, o, 6);
            }
            const std::string bin = pos + idx + out + std::string(reinterpret_cast<const char*>(times), 8);
            std::string s = "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"children\":[";
            for (int64_t i = 0; i < n; ++i) s += std::to_string(i + 1) + (i + 1 < n ? "," : "]}");
            for (int64_t i = 0; i < n; ++i)
              s += ",{\"mesh\":" + std::to_string(i) + ",\"translation\":[" + std::to_string(i) + ",0,0]}";
            s += "],\"meshes\":[";
            for (int64_t i = 0; i < n; ++i)
              s += std::string(i ? "," : "") + "{\"primitives\":[{\"attributes\":{\"POSITION\":" +
                   std::to_string(3 * i) + "},\"indices\":" + std::to_string(3 * i + 1) + "}]}";
            s += "],\"accessors\":[";
            for (int64_t i = 0; i < n; ++i) {
              if (i) s += ',';
              gltf_accessor(s, 0, 36 * i, 3, "VEC3", 5126, ",\"min\":[0,0,0],\"max\":[1,1,0]");
              s += ',';
              gltf_accessor(s, 1, 12 * i, 3, "SCALAR", 5125, "");
              s += ',';
              gltf_accessor(s, 2, 24 * i, 2, "VEC3", 5126, "");
            }
            s += ',';
            gltf_accessor(s, 3, 0, 2, "SCALAR", 5126, ",\"min\":[0],\"max\":[1]");
            s += "],\"animations\":[{\"channels\":[";
            for (int64_t i = 0; i < n; ++i)
              s += std::string(i ? "," : "") + "{\"sampler\":" + std::to_string(i) + ",\"target\":{\"node\":" +
                   std::to_string(i + 1) + ",\"path\":\"translation\"}}";
            s += "],\"samplers\":[";
            const std::string time_acc = std::to_string(3 * n);
            for (int64_t i = 0; i < n; ++i)
              s += std::string(i ? "," : "") + "{\"input\":" + time_acc + ",\"output\":" + std::to_string(3 * i + 2) +
                   ",\"interpolation\":\"LINEAR\"}";
            s += "]}],\"bufferViews\":[";
            size_t at = 0;
            for (size_t len : {pos.size(), idx.size(), out.size(), size_t(8)}) {
              s += std::string(at ? "," : "") + "{\"buffer\":0,\"byteOffset\":" + std::to_string(at) +
                   ",\"byteLength\":" + std::to_string(len) + "}";
              at += len;
            }
            s += "],\"buffers\":[{\"byteLength\":" + std::to_string(bin.size()) +
                 ",\"uri\":\"data:application/octet-stream;base64," + base64(bin) + "\"}]}";
            const fs::path path = dir / "nodes.gltf";
            return made(write_text(path, s), Input{path.string(), {}, 3 * n});
          },
          {{"read_mesh (.gltf)", mesh_vertices}, {"load_animation (glTF)", animation_vertices}}};
}

Series glb_morph_animation() {
  return {"GLB morph animation (write_glb), 30 frames, 12 morph targets; %", "vertices", 4000,
          [](int64_t n, const fs::path& dir) {
            const CompressedAnimation c = pca_grid_animation(n, 30, 4);
            const std::string path = (dir / "morph.glb").string();
            return made(write_glb(path, c), Input{path, {}, c.topology.V.rows()});
          },
          {{"load_animation (glTF)", animation_vertices}}};
}

Series glb_long_clip() {
  return {"GLB morph animation (write_glb), 64-vertex grid, 12 morph targets, long clip; %", "frames", 4000,
          [](int64_t frames, const fs::path& dir) {
            const CompressedAnimation c = pca_grid_animation(64, int(frames), 4);
            const std::string path = (dir / "clip.glb").string();
            return made(write_glb(path, c), Input{path, {}, frames});
          },
          {{"load_animation (glTF)", [](const Input& in) -> Expected<int64_t> {
              // Key times are float: the last one, (frames - 1) / 30 s, may round to a frame fewer.
              auto f = animation_frames(in);
              if (f && std::abs(*f - in.expect) <= 1) return in.expect;
              return f;
            }}}};
}

Series pc2(bool many_points) {
  const int64_t fixed = many_points ? 10 : 100;
  return {many_points ? "PC2 (write_pc2), 10 samples; %" : "PC2 (write_pc2), 100 points; %",
          many_points ? "points" : "samples", many_points ? 16000 : 2000,
          [many_points, fixed](int64_t n, const fs::path& dir) {
            const int64_t points = many_points ? n : fixed, samples = many_points ? fixed : n;
            Animation a;
            a.topology = grid_mesh(points, false, false);
            for (int64_t f = 0; f < samples; ++f) {
              MatrixX3f v = a.topology.V;
              v.col(2).array() += 0.01f * float(f % 100);
              a.frames.push_back(std::move(v));
            }
            const std::string path = (dir / "cache.pc2").string();
            return made(write_pc2(path, a), Input{path, {}, samples * a.topology.V.rows()});
          },
          {{"read_pc2_frames", pc2_points}}};
}

Series three_ba_legacy() {
  return {"legacy .3ba (write_legacy_3ba), 30 frames, 6 components, UVs; %", "vertices", 16000,
          [](int64_t n, const fs::path& dir) {
            const CompressedAnimation c = pca_grid_animation(n, 30, 6);
            const std::string path = (dir / "legacy.3ba").string();
            return made(write_legacy_3ba(path, c), Input{path, {}, c.topology.V.rows()});
          },
          {{"read_3ba (legacy)", three_ba_vertices},
           {"inspect_3ba (legacy)", inspect_vertices},
           {"read_3ba + decode_animation (legacy)", decoded_vertices}}};
}

Series three_ba_v1() {
  return {".3ba v1 (encode_v1), grid with mixed diagonals, 10 frames, 4 components, UVs; %", "vertices", 32000,
          [](int64_t n, const fs::path& dir) {
            const Animation a = decode_animation(pca_grid_animation(n, 10, 4, true));
            CodecV1Params p;
            p.components = 4;
            p.coefficient_step_mm = 0.05;
            p.zstd_level = 3;  // the file's layout is the same at any level; 19 would only slow the setup
            auto enc = encode_v1(a, p);
            if (!enc) return Expected<Input>(enc.error());
            const fs::path path = dir / "v1.3ba";
            return made(write_text(path, enc->bytes), Input{path.string(), {}, a.num_vertices()});
          },
          {{"read_3ba (v1)", three_ba_vertices},
           {"inspect_3ba (v1)", inspect_vertices},
           {"read_3ba + decode_animation (v1)", decoded_vertices}}};
}

// Depth that a face at ~70 cm gives, with sensor-like noise in the low bits (so PNG cannot shrink it to
// nothing).
std::vector<uint16_t> depth_pixels_of(int w, int h) {
  std::vector<uint16_t> d(size_t(w) * size_t(h));
  uint32_t state = 12345;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      state = state * 1664525u + 1013904223u;
      d[size_t(y) * size_t(w) + size_t(x)] = uint16_t(700 + (x * 3 + y * 5) % 300 + (state >> 28));
    }
  return d;
}

Series depth_image(bool tiff) {
  return {std::string("16-bit ") + (tiff ? "TIFF (OpenCV)" : "PNG (write_depth_png)") + ", square; %", "pixels",
          500000,
          [tiff](int64_t n, const fs::path& dir) {
            const int side = int(std::lround(std::sqrt(double(n))));
            DepthFrame f;
            f.intrinsics.width = f.intrinsics.height = side;
            f.depth = depth_pixels_of(side, side);
            const int64_t pixels = int64_t(side) * side;
            if (!tiff) {
              const std::string path = (dir / "depth.png").string();
              return made(write_depth_png(path, f), Input{path, {}, pixels});
            }
            const std::string path = (dir / "depth.tiff").string();
            const cv::Mat img(side, side, CV_16UC1, f.depth.data());
            if (!cv::imwrite(path, img)) return Expected<Input>(Error{path + ": cannot write"});
            return Expected<Input>(Input{path, {}, pixels});
          },
          {{"read_depth_image", depth_pixels}}};
}

// Points on a 200 mm sphere with confidences in [0, 1].
PointCloud sphere_points(int64_t n) {
  PointCloud c;
  c.P.resize(n, 3);
  c.confidence.resize(n);
  for (int64_t i = 0; i < n; ++i) {
    const double z = 1.0 - 2.0 * (double(i) + 0.5) / double(n), r = std::sqrt(1 - z * z), a = 2.39996 * double(i);
    c.P.row(i) << float(200 * r * std::cos(a)), float(200 * r * std::sin(a)), float(200 * z);
    c.confidence(i) = float(i % 1000) / 1000.0f;
  }
  return c;
}

// Point files the writer makes (.xyzc, .bin, .xyzcb, .ply), or written here in the variants the reader takes
// but the writer does not produce: 3 columns, tabs, commas, "//" comments.
Series point_file(const std::string& ext, int64_t n0) {
  return {"point file " + ext + ", sphere; %", "points", n0,
          [ext](int64_t n, const fs::path& dir) {
            const PointCloud c = sphere_points(n);
            const std::string path = (dir / ("points" + ext)).string();
            if (ext == ".xyzc" || ext == ".bin" || ext == ".xyzcb" || ext == ".ply")
              return made(write_point_file(path, c), Input{path, {}, n});
            const bool three = ext == ".xyz" || ext == ".pts";
            const char sep = ext == ".csv" ? ',' : ext == ".txt" ? '\t' : ' ';
            std::string s = ext == ".csv" ? "// x,y,z,confidence\n" : "# scanner dump\n";
            for (int64_t i = 0; i < n; ++i) {
              for (int k = 0; k < (three ? 3 : 4); ++k) {
                if (k) s += sep;
                put(s, k < 3 ? double(c.P(i, k)) : double(c.confidence(i)), 3);
              }
              s += '\n';
            }
            return made(write_text(path, s), Input{path, {}, n});
          },
          {{"read_point_file (" + ext + ")", point_count}}};
}

Series point_file_long_lines() {
  return {"point file .xyzc, 256 points, each line padded with blanks to w bytes; %", "bytes per line", 8000,
          [](int64_t w, const fs::path& dir) {
            const PointCloud c = sphere_points(256);
            std::string s;
            for (Eigen::Index i = 0; i < c.size(); ++i) {
              const size_t start = s.size();
              for (int k = 0; k < 4; ++k) {
                put(s, k < 3 ? double(c.P(i, k)) : double(c.confidence(i)), 3);
                s.append(size_t(w / 4 - 12), k % 2 ? '\t' : ' ');
              }
              if (s.size() < start + size_t(w) - 1) s.append(start + size_t(w) - 1 - s.size(), ' ');
              s += '\n';
            }
            const fs::path path = dir / "long.xyzc";
            return made(write_text(path, s), Input{path.string(), {}, c.size()});
          },
          {{"read_point_file (.xyzc)", point_count}}};
}

Series vsensor_many_lines() {
  return {".vsensor, k lines cycling through its keys (repeats win), comments between; %", "lines", 32000,
          [](int64_t k, const fs::path& dir) {
            static const char* const kLines[] = {"distance_mm = 650.5", "yaw_deg = 12.5  # turned left", "fx = 525",
                                                 "noise = true", "# a note from the capture session",
                                                 "keyframes = poses/smile.obj", "frames_per_key = 8", "seed = 42"};
            std::string s = "mesh = head.obj\n";
            for (int64_t i = 0; i < k; ++i) s += std::string(kLines[i % 8]) + "\n";
            const fs::path path = dir / "sensor.vsensor";
            return made(write_text(path, s), Input{path.string(), {}, k / 8 + (k % 8 > 5 ? 1 : 0)});
          },
          {{"read_virtual_sensor_spec", [](const Input& in) -> Expected<int64_t> {
              auto s = capture::read_virtual_sensor_spec(in.path);
              if (!s) return s.error();
              return int64_t(s->keyframes.size());
            }}}};
}

Series vsensor_long_list() {
  return {".vsensor, one `keyframes =` line listing k files; %", "files", 32000,
          [](int64_t k, const fs::path& dir) {
            std::string s = "mesh = head.obj\nkeyframes = ";
            for (int64_t i = 0; i < k; ++i) s += (i ? ", pose_" : "pose_") + std::to_string(i) + ".obj";
            s += '\n';
            const fs::path path = dir / "sensor.vsensor";
            return made(write_text(path, s), Input{path.string(), {}, k});
          },
          {{"read_virtual_sensor_spec", [](const Input& in) -> Expected<int64_t> {
              auto s = capture::read_virtual_sensor_spec(in.path);
              if (!s) return s.error();
              return int64_t(s->keyframes.size());
            }}}};
}

Series intrinsics() {
  return {"--intrinsics \"fx,fy,cx,cy\", each number with d digits; %", "digits", 256000,
          [](int64_t d, const fs::path& dir) {
            std::string s;
            uint32_t state = 7;
            for (const char* lead : {"525.", "524.", "319.", "239."}) {
              if (!s.empty()) s += ',';
              s += lead;
              for (int64_t i = 0; i < d; ++i) {
                state = state * 1664525u + 1013904223u;
                s += char('0' + (state >> 24) % 10);
              }
            }
            const fs::path path = dir / "intrinsics.txt";
            return made(write_text(path, s), Input{path.string(), s, 4});
          },
          {{"capture::parse_intrinsics", [](const Input& in) -> Expected<int64_t> {
              auto k = capture::parse_intrinsics(in.text);
              if (!k) return k.error();
              return int64_t(k->fx > 0) + int64_t(k->fy > 0) + int64_t(k->cx > 0) + int64_t(k->cy > 0);
            }}}};
}

Series transform_comments(bool one_line) {
  return {one_line ? "4x4 transform after one comment line of k bytes; %"
                   : "4x4 transform after k comment lines; %",
          one_line ? "bytes" : "lines", one_line ? 2000000 : 32000,
          [one_line](int64_t k, const fs::path& dir) {
            std::string s;
            if (one_line) {
              s = "# " + std::string(size_t(k), 'x') + "\n";
            } else {
              for (int64_t i = 0; i < k; ++i) s += "# registration note " + std::to_string(i) + ": rigid ICP, 40 iterations\n";
            }
            s += "0.998 -0.05 0.01 12.5\n0.05 0.998 0.002 -3.25\n-0.01 -0.002 0.9999 700\n0 0 0 1\n";
            const fs::path path = dir / "T.txt";
            return made(write_text(path, s), Input{path.string(), {}, 16});
          },
          {{"read_transform", [](const Input& in) -> Expected<int64_t> {
              auto T = read_transform(in.path);
              if (!T) return T.error();
              return int64_t(T->size());
            }}}};
}

Series landmarks() {
  return {"landmark pairs, one per line; %", "pairs", 32000,
          [](int64_t k, const fs::path& dir) {
            std::string s = "# source xyz, target xyz (mm)\n";
            for (int64_t i = 0; i < k; ++i) {
              for (int c = 0; c < 6; ++c) {
                put(s, double((i * 7 + c * 13) % 1000) * 0.123, 3);
                s += c < 5 ? ' ' : '\n';
              }
            }
            const fs::path path = dir / "landmarks.txt";
            return made(write_text(path, s), Input{path.string(), {}, k});
          },
          {{"read_landmarks", [](const Input& in) -> Expected<int64_t> {
              auto l = read_landmarks(in.path);
              if (!l) return l.error();
              return int64_t(l->source.rows());
            }}}};
}

// COLMAP's text model: one PINHOLE camera, `images` posed images with `observations` 2D points each, and
// 8 points per image in points3D.txt.
Expected<Input> colmap_model(int64_t images, int64_t observations, const fs::path& dir) {
  if (Status st = write_text(dir / "cameras.txt", "# Camera list\n1 PINHOLE 6000 4000 8333.3 8333.3 3000 2000\n"); !st)
    return st.error();
  std::string s = "# Image list with two lines of data per image:\n";
  for (int64_t i = 0; i < images; ++i) {
    const double a = 2 * kPi * double(i) / double(images);
    put(s, i + 1);
    s += ' ';
    put(s, std::cos(a / 2), 9);
    s += " 0 ";
    put(s, std::sin(a / 2), 9);
    s += " 0 0.1 -0.05 4.0 1 IMG_" + std::to_string(100000 + (i * 7919) % 900000) + ".JPG\n";
    for (int64_t j = 0; j < observations; ++j) {
      if (j) s += ' ';
      put(s, double((j * 37) % 6000) + 0.25, 2);
      s += ' ';
      put(s, double((j * 53) % 4000) + 0.75, 2);
      s += ' ';
      put(s, j % 3 ? j : -1);
    }
    s += '\n';
  }
  if (Status st = write_text(dir / "images.txt", s); !st) return st.error();
  std::string p = "# 3D point list\n";
  for (int64_t i = 0; i < 8 * images; ++i) {
    put(p, i + 1);
    for (int c = 0; c < 3; ++c) {
      p += ' ';
      put(p, double((i * (c + 3)) % 1000) * 0.001, 6);
    }
    p += " 200 180 170 0.5 1 " + std::to_string(i % 32) + " 2 " + std::to_string(i % 17) + "\n";
  }
  if (Status st = write_text(dir / "points3D.txt", p); !st) return st.error();
  return Input{dir.string(), {}, images};
}

Expected<int64_t> colmap_cameras(const Input& in) {
  auto s = read_colmap_text_model(in.path);
  if (!s) return s.error();
  return int64_t(s->cameras.size());
}

Series colmap_images() {
  return {"COLMAP text model, 32 observations per image, 8 points per image; %", "images", 1000,
          [](int64_t n, const fs::path& dir) { return colmap_model(n, 32, dir); },
          {{"read_colmap_text_model", colmap_cameras}}};
}

Series colmap_long_line() {
  return {"COLMAP text model, one image whose POINTS2D line holds k observations; %", "observations", 64000,
          [](int64_t k, const fs::path& dir) { return colmap_model(1, k, dir); },
          {{"read_colmap_text_model", colmap_cameras}}};
}

Series meshroom() {
  return {"Meshroom cameras.sfm (numbers as strings), views, poses, 4 landmarks per view; %", "views", 2000,
          [](int64_t n, const fs::path& dir) {
            std::string s = "{\"version\":[\"1\",\"2\",\"4\"],\"featuresFolders\":[\"\"],\"views\":[";
            for (int64_t i = 0; i < n; ++i)
              s += std::string(i ? "," : "") + "{\"viewId\":\"" + std::to_string(1000 + i) + "\",\"poseId\":\"" +
                   std::to_string(1000 + i) + "\",\"intrinsicId\":\"7\",\"path\":\"/shoot/IMG_" + std::to_string(i) +
                   ".JPG\",\"width\":\"6000\",\"height\":\"4000\",\"metadata\":{\"Exif:FNumber\":\"8\","
                   "\"ExposureTime\":\"1/100\",\"Exif:PhotographicSensitivity\":\"100\",\"Make\":\"Canon\"}}";
            s += "],\"intrinsics\":[{\"intrinsicId\":\"7\",\"width\":\"6000\",\"height\":\"4000\",\"sensorWidth\":\"36\","
                 "\"sensorHeight\":\"24\",\"type\":\"radial3\",\"pxFocalLength\":\"8333.333\","
                 "\"principalPoint\":[\"3000\",\"2000\"],\"distortionParams\":[\"0\",\"0\",\"0\"]}],\"poses\":[";
            for (int64_t i = 0; i < n; ++i) {
              const double a = 2 * kPi * double(i) / double(n), c = std::cos(a), sn = std::sin(a);
              const double r[9] = {c, 0, -sn, 0, 1, 0, sn, 0, c};
              s += std::string(i ? "," : "") + "{\"poseId\":\"" + std::to_string(1000 + i) +
                   "\",\"pose\":{\"transform\":{\"rotation\":[";
              for (int k = 0; k < 9; ++k) {
                s += '"';
                put(s, r[k], 9);
                s += k < 8 ? "\"," : "\"],\"center\":[\"";
              }
              put(s, 3 * sn, 6);
              s += "\",\"0.1\",\"";
              put(s, -3 * c, 6);
              s += "\"]},\"locked\":\"0\"}}";
            }
            s += "],\"structure\":[";
            for (int64_t j = 0; j < 4 * n; ++j) {
              s += std::string(j ? "," : "") + "{\"landmarkId\":\"" + std::to_string(j) +
                   "\",\"descType\":\"sift\",\"color\":[\"200\",\"180\",\"170\"],\"X\":[\"";
              put(s, double(j % 100) * 0.01, 6);
              s += "\",\"";
              put(s, double(j % 37) * 0.02, 6);
              s += "\",\"0.5\"],\"observations\":[{\"observationId\":\"" + std::to_string(1000 + j / 4) +
                   "\",\"featureId\":\"" + std::to_string(j) + "\",\"x\":[\"1024.5\",\"768.25\"]}]}";
            }
            s += "]}";
            const fs::path path = dir / "cameras.sfm";
            return made(write_text(path, s), Input{path.string(), {}, n});
          },
          {{"read_meshroom_sfm", [](const Input& in) -> Expected<int64_t> {
              auto s = read_meshroom_sfm(in.path);
              if (!s) return s.error();
              return int64_t(s->cameras.size());
            }}}};
}

Series arkit(bool wide) {
  return {wide ? "ARKit CSV, 16 rows of k weight columns; %"
               : "ARKit CSV (Live Link Face columns: frame, 52 weights, 9 rotations); %",
          wide ? "columns" : "rows", wide ? 16000 : 4000,
          [wide](int64_t n, const fs::path& dir) {
            static const char* const kNames[] = {
                "EyeBlinkLeft", "EyeLookDownLeft", "EyeLookInLeft", "EyeLookOutLeft", "EyeLookUpLeft",
                "EyeSquintLeft", "EyeWideLeft", "EyeBlinkRight", "EyeLookDownRight", "EyeLookInRight",
                "EyeLookOutRight", "EyeLookUpRight", "EyeSquintRight", "EyeWideRight", "JawForward", "JawRight",
                "JawLeft", "JawOpen", "MouthClose", "MouthFunnel", "MouthPucker", "MouthRight", "MouthLeft",
                "MouthSmileLeft", "MouthSmileRight", "MouthFrownLeft", "MouthFrownRight", "MouthDimpleLeft",
                "MouthDimpleRight", "MouthStretchLeft", "MouthStretchRight", "MouthRollLower", "MouthRollUpper",
                "MouthShrugLower", "MouthShrugUpper", "MouthPressLeft", "MouthPressRight", "MouthLowerDownLeft",
                "MouthLowerDownRight", "MouthUpperUpLeft", "MouthUpperUpRight", "BrowDownLeft", "BrowDownRight",
                "BrowInnerUp", "BrowOuterUpLeft", "BrowOuterUpRight", "CheekPuff", "CheekSquintLeft",
                "CheekSquintRight", "NoseSneerLeft", "NoseSneerRight", "TongueOut", "HeadYaw", "HeadPitch",
                "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll", "RightEyeYaw", "RightEyePitch",
                "RightEyeRoll"};
            const int64_t rows = wide ? 16 : n, cols = wide ? n : int64_t(std::size(kNames));
            std::string s = "frame";
            for (int64_t c = 0; c < cols; ++c) s += "," + (wide ? "W" + std::to_string(c) : std::string(kNames[c]));
            s += '\n';
            for (int64_t r = 0; r < rows; ++r) {
              put(s, r);
              for (int64_t c = 0; c < cols; ++c) {
                s += ',';
                put(s, double((r * 31 + c * 17) % 1000) / 1000.0 - (c >= 52 && !wide ? 0.5 : 0.0), 4);
              }
              s += '\n';
            }
            const fs::path path = dir / "performance.csv";
            return made(write_text(path, s), Input{path.string(), {}, rows});
          },
          {{"read_arkit_csv", [](const Input& in) -> Expected<int64_t> {
              auto p = read_arkit_csv(in.path, 60.0, 100000000);
              if (!p) return p.error();
              return p->num_frames();
            }}}};
}

Expected<int64_t> project_count(const Input& in, int what) {
  auto p = read_project(in.path);
  if (!p) return p.error();
  if (what == 0) return int64_t(p->assets.size());
  int64_t total = 0;
  for (const ProjectAsset& a : p->assets) {
    if (a.mesh) total += a.mesh->V.rows();
    if (a.take)
      for (const auto& f : a.take->frames) total += f->size();
  }
  return total;
}

// inspect_project reads the manifest alone: beside read_project it tells the manifest's cost from the blobs'.
Expected<int64_t> project_info_count(const Input& in, int what) {
  auto info = inspect_project(in.path);
  if (!info) return info.error();
  if (what == 0) return int64_t(info->assets.size());
  int64_t total = 0;
  for (const ProjectAssetInfo& a : info->assets) total += a.vertices;
  return total;
}

Expected<Input> saved(const Project& project, const fs::path& dir, int64_t expect) {
  const fs::path folder = dir / "session.mrproj";
  auto r = save_project(project, folder.string());
  if (!r) return r.error();
  return Input{folder.string(), {}, expect};
}

Series project_mesh() {
  return {"project folder (save_project), one scan mesh with UVs and normals; %", "vertices", 16000,
          [](int64_t n, const fs::path& dir) {
            Project p;
            ProjectAsset a;
            a.name = "scan";
            a.mesh = std::make_shared<const Mesh>(grid_mesh(n, true, true));
            const int64_t v = a.mesh->V.rows();
            p.assets.push_back(a);
            return saved(p, dir, v);
          },
          {{"read_project", [](const Input& in) { return project_count(in, 1); }}}};
}

Series project_take() {
  return {"project folder (save_project), one take of k frames of 16 points; %", "frames", 2000,
          [](int64_t k, const fs::path& dir) {
            auto take = std::make_shared<ProjectTake>();
            take->source = "virtual:head.obj";
            for (int64_t i = 0; i < k; ++i) {
              PointCloud c;
              c.P = MatrixX3f::Constant(16, 3, float(i));
              for (int j = 0; j < 16; ++j) c.P(j, 0) += float(j);
              take->frames.push_back(std::make_shared<const PointCloud>(std::move(c)));
            }
            Project p;
            ProjectAsset a;
            a.name = "take";
            a.kind = ProjectAssetKind::Take;
            a.take = take;
            p.assets.push_back(a);
            return saved(p, dir, 16 * k);
          },
          {{"read_project", [](const Input& in) { return project_count(in, 1); }},
           {"inspect_project", [](const Input& in) { return project_info_count(in, 1); }}}};
}

Series project_assets() {
  return {"project folder (save_project), k small mesh assets; %", "assets", 500,
          [](int64_t k, const fs::path& dir) {
            Project p;
            for (int64_t i = 0; i < k; ++i) {
              Mesh m = grid_mesh(4, false, false);
              m.V.array() += float(i);
              ProjectAsset a;
              a.name = "mesh " + std::to_string(i);
              a.mesh = std::make_shared<const Mesh>(std::move(m));
              p.assets.push_back(a);
            }
            return saved(p, dir, k);
          },
          {{"read_project", [](const Input& in) { return project_count(in, 0); }},
           {"inspect_project", [](const Input& in) { return project_info_count(in, 0); }}}};
}

std::vector<Series> all_series() {
  std::vector<Series> s;
  s.push_back(obj_grid());
  s.push_back(obj_one_polygon());
  s.push_back(obj_usemtl());
  s.push_back(ply_grid(PlyFormat::BinaryLittleEndian, "binary little-endian", 32000));
  s.push_back(ply_grid(PlyFormat::BinaryBigEndian, "binary big-endian", 32000));
  s.push_back(ply_grid(PlyFormat::Ascii, "ascii", 16000));
  s.push_back(ply_long_face(false));
  s.push_back(ply_long_face(true));
  s.push_back(ply_big_header());
  s.push_back(glb_grid());
  s.push_back(gltf_grid());
  s.push_back(gltf_many_nodes());
  s.push_back(glb_morph_animation());
  s.push_back(glb_long_clip());
  s.push_back(pc2(true));
  s.push_back(pc2(false));
  s.push_back(three_ba_legacy());
  s.push_back(three_ba_v1());
  s.push_back(depth_image(false));
  s.push_back(depth_image(true));
  for (const char* ext : {".xyzc", ".xyz", ".txt", ".pts", ".csv"}) s.push_back(point_file(ext, 64000));
  for (const char* ext : {".bin", ".xyzcb"}) s.push_back(point_file(ext, 128000));
  s.push_back(point_file_long_lines());
  s.push_back(vsensor_many_lines());
  s.push_back(vsensor_long_list());
  s.push_back(intrinsics());
  s.push_back(transform_comments(false));
  s.push_back(transform_comments(true));
  s.push_back(landmarks());
  s.push_back(colmap_images());
  s.push_back(colmap_long_line());
  s.push_back(meshroom());
  s.push_back(arkit(false));
  s.push_back(arkit(true));
  s.push_back(project_mesh());
  s.push_back(project_take());
  s.push_back(project_assets());
  return s;
}

std::string sizes_mb(const std::vector<Point>& p) {
  std::string s;
  for (const Point& q : p) {
    char b[32];
    std::snprintf(b, sizeof b, "%s%.3g", s.empty() ? "" : ", ", double(q.bytes) / 1e6);
    s += b;
  }
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string only;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--quick") quick = true;
    else if (a == "--only" && i + 1 < argc) only = argv[++i];
    else {
      std::fprintf(stderr, "usage: %s [--quick] [--only TEXT]\n", argv[0]);
      return 2;
    }
  }
  // glibc serves blocks above a threshold, which moves with the history of frees up to 32 MiB, from fresh
  // mmaps whose pages fault in again at every read, and smaller ones from the reused heap. Left alone, the
  // size that first crosses it gets a step that reads as a super-linear exponent (read_transform on one long
  // line: 5 ms at 16 MB, 33 ms at 32 MB, then 2x per doubling); pinned, every size is served alike.
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  const fs::path root = fs::temp_directory_path() / ("meshreel-reader-scaling-" + std::to_string(::getpid()));
  fs::create_directories(root);

  std::vector<Row> rows;
  int index = 0;
  for (const Series& s : all_series()) {
    ++index;
    bool wanted = only.empty() || s.input.find(only) != std::string::npos;
    for (const Reader& r : s.readers) wanted = wanted || r.name.find(only) != std::string::npos;
    if (!wanted) continue;
    std::fprintf(stderr, "== %s\n", s.input.c_str());
    for (Row& r : run(s, root, index, quick)) rows.push_back(std::move(r));
  }
  fs::remove_all(root);

  std::printf("### Readers: time against file size\n\n");
  std::printf("Every reader on valid inputs at %d sizes, each about twice the last (%s), written to a temporary "
              "folder and read back from the page cache: the best of %d reads (steady_clock, one thread; reads under "
              "%.0f ms together repeat, up to %d times; malloc kept on its heap, see the source). The exponent "
              "k fits time ~ size^k by least squares on log-log over all sizes; 1 is linear, and a reader above %.1f "
              "is a FINDING. MB = 10^6 bytes, the whole input (a folder's files summed). Each read is checked "
              "against the element count written.\n\n",
              quick ? 3 : 5, quick ? "`--quick`" : "full run", kReps, kMinTotalMs, kMaxReps, kFindingExponent);
  std::printf("| reader | input | sizes (MB) | ms at largest | MB/s at largest | exponent | finding |\n");
  std::printf("|---|---|---|---:|---:|---:|---|\n");
  std::vector<const Row*> findings;
  for (const Row& r : rows) {
    if (!r.error.empty()) {
      std::printf("| %s | %s | %s | - | - | - | **ERROR**: %s |\n", r.reader.c_str(), r.input.c_str(),
                  sizes_mb(r.points).c_str(), r.error.c_str());
      continue;
    }
    const Point& big = r.points.back();
    const bool finding = r.exponent > kFindingExponent;
    if (finding) findings.push_back(&r);
    std::printf("| %s | %s | %s | %.1f | %.1f | %.2f | %s |\n", r.reader.c_str(), r.input.c_str(),
                sizes_mb(r.points).c_str(), big.ms, double(big.bytes) / 1e6 / (big.ms / 1000.0), r.exponent,
                finding ? "**FINDING**" : "");
  }
  if (!findings.empty()) {
    std::printf("\nFindings (exponent above %.1f), ms at each size:\n\n", kFindingExponent);
    for (const Row* r : findings) {
      std::string ms;
      for (const Point& p : r->points) {
        char b[32];
        std::snprintf(b, sizeof b, "%s%.1f", ms.empty() ? "" : ", ", p.ms);
        ms += b;
      }
      std::printf("- %s on %s: k = %.2f; %s ms\n", r->reader.c_str(), r->input.c_str(), r->exponent, ms.c_str());
    }
  } else {
    std::printf("\nNo finding: every exponent is at most %.1f.\n", kFindingExponent);
  }
  std::printf("\nMachine, load and commit notes are added by scripts/bench.\n");
  return 0;
}
