// Stanford PLY reader and writer (ascii and both binary byte orders). Every count in the header is checked
// against the bytes that follow before anything is allocated, so a hostile header cannot make us reserve
// memory the file does not back.
#include "meshreel/io/ply.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <optional>
#include <vector>

#include "io/text_parse.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace {

enum class Type { Int8, UInt8, Int16, UInt16, Int32, UInt32, Float32, Float64 };

std::optional<Type> parse_type(std::string_view s) {
  if (s == "char" || s == "int8") return Type::Int8;
  if (s == "uchar" || s == "uint8") return Type::UInt8;
  if (s == "short" || s == "int16") return Type::Int16;
  if (s == "ushort" || s == "uint16") return Type::UInt16;
  if (s == "int" || s == "int32") return Type::Int32;
  if (s == "uint" || s == "uint32") return Type::UInt32;
  if (s == "float" || s == "float32") return Type::Float32;
  if (s == "double" || s == "float64") return Type::Float64;
  return std::nullopt;
}

size_t type_size(Type t) {
  switch (t) {
    case Type::Int8: case Type::UInt8: return 1;
    case Type::Int16: case Type::UInt16: return 2;
    case Type::Int32: case Type::UInt32: case Type::Float32: return 4;
    case Type::Float64: return 8;
  }
  return 1;
}

bool is_integer(Type t) { return t != Type::Float32 && t != Type::Float64; }

struct Property {
  std::string name;
  Type type = Type::Float32;
  bool is_list = false;
  Type count_type = Type::UInt8;
};

struct Element {
  std::string name;
  uint64_t count = 0;
  std::vector<Property> props;
};

// Reads scalars from the body, in ascii or binary, tracking the position for error messages.
class BodyReader {
 public:
  BodyReader(std::string_view body, PlyFormat format, size_t header_bytes, size_t header_lines)
      : body_(body), format_(format), header_bytes_(header_bytes), line_(header_lines + 1) {}

  size_t remaining() const { return body_.size() - pos_; }

  // Reads one value; false on truncation or a malformed token (message in `error_`).
  bool read(Type t, double& out) {
    if (format_ == PlyFormat::Ascii) return read_ascii(t, out);
    const size_t n = type_size(t);
    if (remaining() < n) {
      error_ = "file is truncated at byte " + std::to_string(header_bytes_ + pos_);
      return false;
    }
    unsigned char b[8];
    std::memcpy(b, body_.data() + pos_, n);
    pos_ += n;
    const bool swap = (format_ == PlyFormat::BinaryBigEndian) == (std::endian::native == std::endian::little);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case Type::Int8: { int8_t x; std::memcpy(&x, b, 1); out = x; break; }
      case Type::UInt8: out = b[0]; break;
      case Type::Int16: { int16_t x; std::memcpy(&x, b, 2); out = x; break; }
      case Type::UInt16: { uint16_t x; std::memcpy(&x, b, 2); out = x; break; }
      case Type::Int32: { int32_t x; std::memcpy(&x, b, 4); out = x; break; }
      case Type::UInt32: { uint32_t x; std::memcpy(&x, b, 4); out = x; break; }
      case Type::Float32: { float x; std::memcpy(&x, b, 4); out = x; break; }
      case Type::Float64: { double x; std::memcpy(&x, b, 8); out = x; break; }
    }
    return true;
  }

  bool skip_bytes(size_t n) {
    if (remaining() < n) {
      error_ = "file is truncated at byte " + std::to_string(header_bytes_ + body_.size());
      return false;
    }
    pos_ += n;
    return true;
  }

  std::string position() const {
    if (format_ == PlyFormat::Ascii) return "line " + std::to_string(line_);
    return "byte " + std::to_string(header_bytes_ + pos_);
  }
  const std::string& error() const { return error_; }

 private:
  bool read_ascii(Type t, double& out) {
    while (pos_ < body_.size() && (text::is_space(body_[pos_]) || body_[pos_] == '\n')) {
      if (body_[pos_] == '\n') ++line_;
      ++pos_;
    }
    if (pos_ == body_.size()) {
      error_ = "file is truncated: expected more values at line " + std::to_string(line_);
      return false;
    }
    size_t end = pos_;
    while (end < body_.size() && !text::is_space(body_[end]) && body_[end] != '\n') ++end;
    const std::string_view tok = body_.substr(pos_, end - pos_);
    pos_ = end;
    const auto e = text::parse_double(tok, out);
    if (e != text::NumberError::None) {
      error_ = "line " + std::to_string(line_) + ": value '" + std::string(tok.substr(0, 40)) + "' " +
               text::describe(e);
      return false;
    }
    if (is_integer(t) && out != std::floor(out)) {
      error_ = "line " + std::to_string(line_) + ": value '" + std::string(tok) + "' should be an integer";
      return false;
    }
    return true;
  }

  std::string_view body_;
  PlyFormat format_;
  size_t header_bytes_;
  size_t pos_ = 0;
  size_t line_;
  std::string error_;
};

// A value read from the file, for a message: as a whole number when it is one that fits, else as is.
// Casting 1e99 to an integer to print it is undefined behaviour (fuzzing found it in three messages).
std::string value_text(double v) {
  char b[40];
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9e15) std::snprintf(b, sizeof b, "%.0f", v);
  else std::snprintf(b, sizeof b, "%g", v);
  return b;
}

// Fewest bytes one element can occupy in the body: used to reject counts the file cannot hold.
size_t min_element_bytes(const Element& e, PlyFormat format) {
  size_t n = 0;
  for (const Property& p : e.props) {
    if (format == PlyFormat::Ascii) {
      n += 2;  // one digit and one separator
    } else {
      n += p.is_list ? type_size(p.count_type) : type_size(p.type);
    }
  }
  return n;
}

int find_prop(const Element& e, std::initializer_list<const char*> names) {
  for (const char* name : names) {
    for (size_t i = 0; i < e.props.size(); ++i) {
      if (!e.props[i].is_list && e.props[i].name == name) return int(i);
    }
  }
  return -1;
}

}  // namespace

Expected<Mesh> read_ply(const std::string& path, const ProgressFn& progress) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  const std::string_view all = *bytes;
  auto fail = [&](const std::string& what) { return Error{path + ": " + what}; };

  // ---- header
  if (all.substr(0, 3) != "ply") return fail("not a PLY file (it does not start with 'ply')");
  const size_t end_header = all.find("end_header");
  if (end_header == std::string_view::npos) return fail("header has no 'end_header' line");
  size_t body_start = all.find('\n', end_header);
  if (body_start == std::string_view::npos) return fail("file ends right after 'end_header'");
  ++body_start;
  std::optional<PlyFormat> format;
  std::vector<Element> elements;
  size_t header_lines = 0;
  {
    std::string_view header = all.substr(0, end_header);
    while (!header.empty()) {
      ++header_lines;
      const size_t nl = header.find('\n');
      std::string_view rest = header.substr(0, nl);
      header.remove_prefix(nl == std::string_view::npos ? header.size() : nl + 1);
      const std::string_view key = text::next_token(rest);
      const std::string where = "header line " + std::to_string(header_lines) + ": ";
      if (key.empty() || key == "ply" || key == "comment" || key == "obj_info") continue;
      if (key == "format") {
        const std::string_view f = text::next_token(rest);
        if (f == "ascii") format = PlyFormat::Ascii;
        else if (f == "binary_little_endian") format = PlyFormat::BinaryLittleEndian;
        else if (f == "binary_big_endian") format = PlyFormat::BinaryBigEndian;
        else return fail(where + "unknown format '" + std::string(f) + "'");
      } else if (key == "element") {
        Element e;
        e.name = std::string(text::next_token(rest));
        int64_t count = -1;
        const std::string_view c = text::next_token(rest);
        if (e.name.empty() || text::parse_int64(c, count) != text::NumberError::None || count < 0) {
          return fail(where + "element '" + e.name + "' has an invalid count '" + std::string(c) + "'");
        }
        e.count = uint64_t(count);
        elements.push_back(std::move(e));
      } else if (key == "property") {
        if (elements.empty()) return fail(where + "property before any element");
        Property p;
        const std::string_view t = text::next_token(rest);
        if (t == "list") {
          const auto ct = parse_type(text::next_token(rest));
          const auto it = parse_type(text::next_token(rest));
          if (!ct || !it) return fail(where + "list property has an unknown type");
          if (!is_integer(*ct)) return fail(where + "list count type must be an integer type");
          p.is_list = true;
          p.count_type = *ct;
          p.type = *it;
        } else {
          const auto pt = parse_type(t);
          if (!pt) return fail(where + "unknown property type '" + std::string(t) + "'");
          p.type = *pt;
        }
        p.name = std::string(text::next_token(rest));
        if (p.name.empty()) return fail(where + "property has no name");
        elements.back().props.push_back(p);
      } else {
        return fail(where + "unexpected keyword '" + std::string(key) + "'");
      }
    }
  }
  if (!format) return fail("header has no 'format' line");

  // ---- sizes against the body, before any allocation
  const std::string_view body = all.substr(body_start);
  {
    long double needed = 0;
    for (const Element& e : elements) needed += (long double)e.count * (long double)min_element_bytes(e, *format);
    if (needed > (long double)body.size()) {
      return fail("header declares elements needing at least " + value_text(double(needed)) +
                  " bytes but only " + std::to_string(body.size()) + " follow the header (truncated file or bad count)");
    }
  }

  Mesh mesh;
  std::vector<int32_t> tris, tri_uv_index;
  std::vector<float> corner_uvs;
  bool have_vertices = false;
  BodyReader reader(body, *format, body_start, header_lines + 1);

  for (const Element& e : elements) {
    const bool is_vertex = e.name == "vertex";
    const bool is_face = e.name == "face";
    if (is_vertex) {
      if (have_vertices) return fail("more than one 'vertex' element");
      have_vertices = true;
      const Eigen::Index n = Eigen::Index(e.count);
      const int ix = find_prop(e, {"x"}), iy = find_prop(e, {"y"}), iz = find_prop(e, {"z"});
      if (ix < 0 || iy < 0 || iz < 0) return fail("vertex element lacks x, y or z");
      const int inx = find_prop(e, {"nx"}), iny = find_prop(e, {"ny"}), inz = find_prop(e, {"nz"});
      const int ir = find_prop(e, {"red", "r", "diffuse_red"}), ig = find_prop(e, {"green", "g", "diffuse_green"}),
                ib = find_prop(e, {"blue", "b", "diffuse_blue"});
      const int iq = find_prop(e, {"quality", "confidence", "intensity", "scalar", "value"});
      const bool normals = inx >= 0 && iny >= 0 && inz >= 0;
      const bool colors = ir >= 0 && ig >= 0 && ib >= 0;
      mesh.V.resize(n, 3);
      if (normals) mesh.N.resize(n, 3);
      if (colors) mesh.C.resize(n, 3);
      if (iq >= 0) mesh.Q.resize(n);
      std::vector<double> vals(e.props.size());
      for (Eigen::Index i = 0; i < n; ++i) {
        if (i % std::max<Eigen::Index>(n / 64, 1) == 0 && !report(progress, double(i) / double(n) * 0.7, "reading PLY vertices")) {
          return fail("reading cancelled");
        }
        for (size_t k = 0; k < e.props.size(); ++k) {
          const Property& p = e.props[k];
          if (p.is_list) {
            double cnt = 0;
            if (!reader.read(p.count_type, cnt)) return fail("vertex " + std::to_string(i) + ": " + reader.error());
            if (cnt < 0) return fail("vertex " + std::to_string(i) + ": negative list length at " + reader.position());
            // An ASCII count like 1e84 is no loop bound (third fuzzing run): at most one value per byte left.
            if (cnt > double(reader.remaining())) {
              return fail("vertex " + std::to_string(i) + ": list of " + value_text(cnt) + " values runs past the end of the file");
            }
            for (int64_t j = 0; j < int64_t(cnt); ++j) {
              double dummy;
              if (!reader.read(p.type, dummy)) return fail("vertex " + std::to_string(i) + ": " + reader.error());
            }
            continue;
          }
          if (!reader.read(p.type, vals[k])) return fail("vertex " + std::to_string(i) + ": " + reader.error());
        }
        for (int c = 0; c < 3; ++c) {
          const double x = vals[size_t(c == 0 ? ix : c == 1 ? iy : iz)];
          if (!std::isfinite(x)) return fail("vertex " + std::to_string(i) + " has a NaN or infinite coordinate");
          mesh.V(i, c) = float(x);
        }
        if (normals) mesh.N.row(i) << float(vals[size_t(inx)]), float(vals[size_t(iny)]), float(vals[size_t(inz)]);
        if (colors) {
          const int idx[3] = {ir, ig, ib};
          for (int c = 0; c < 3; ++c) {
            const Property& p = e.props[size_t(idx[c])];
            const double scale = p.type == Type::UInt8 ? 1.0 / 255.0 : (p.type == Type::UInt16 ? 1.0 / 65535.0 : 1.0);
            mesh.C(i, c) = float(vals[size_t(idx[c])] * scale);
          }
        }
        if (iq >= 0) mesh.Q(i) = float(vals[size_t(iq)]);
      }
      if (normals && !mesh.N.allFinite()) mesh.N.resize(0, 3);
    } else if (is_face) {
      int list_k = -1, uv_k = -1;
      for (size_t k = 0; k < e.props.size(); ++k) {
        if (e.props[k].is_list && (e.props[k].name == "vertex_indices" || e.props[k].name == "vertex_index")) list_k = int(k);
        if (e.props[k].is_list && e.props[k].name == "texcoord") uv_k = int(k);
      }
      if (list_k < 0 && e.count > 0) return fail("face element has no vertex_indices list");
      std::vector<double> poly;
      for (uint64_t i = 0; i < e.count; ++i) {
        if (i % std::max<uint64_t>(e.count / 64, 1) == 0 && !report(progress, 0.7 + 0.3 * double(i) / double(e.count), "reading PLY faces")) {
          return fail("reading cancelled");
        }
        for (size_t k = 0; k < e.props.size(); ++k) {
          const Property& p = e.props[k];
          double cnt = 1;
          if (p.is_list && !reader.read(p.count_type, cnt)) return fail("face " + std::to_string(i) + ": " + reader.error());
          if (cnt < 0) return fail("face " + std::to_string(i) + ": negative list length at " + reader.position());
          // A list longer than the rest of the file is a corrupt count, caught before reading it.
          if (format != PlyFormat::Ascii && cnt * double(type_size(p.type)) > double(reader.remaining())) {
            return fail("face " + std::to_string(i) + ": list of " + value_text(cnt) +
                        " values runs past the end of the file (truncated)");
          }
          if (format == PlyFormat::Ascii && cnt * 2 > double(reader.remaining()) + 1) {
            return fail("face " + std::to_string(i) + ": list of " + value_text(cnt) +
                        " values runs past the end of the file (truncated)");
          }
          const bool keep = int(k) == list_k || int(k) == uv_k;
          if (keep) poly.clear();
          for (int64_t j = 0; j < int64_t(cnt); ++j) {
            double x;
            if (!reader.read(p.type, x)) return fail("face " + std::to_string(i) + ": " + reader.error());
            if (keep) poly.push_back(x);
          }
          if (int(k) == list_k) {
            if (poly.size() < 3) {
              return fail("face " + std::to_string(i) + " has " + std::to_string(poly.size()) +
                          " vertices; a polygon needs at least 3");
            }
            for (double x : poly) {
              if (!(x >= 0) || x >= double(mesh.V.rows()) || !have_vertices) {
                return fail("face " + std::to_string(i) + " refers to vertex " + value_text(x) +
                            " but there are " + std::to_string(mesh.V.rows()) + " vertices");
              }
            }
            for (size_t j = 1; j + 1 < poly.size(); ++j) {
              tris.push_back(int32_t(poly[0]));
              tris.push_back(int32_t(poly[j]));
              tris.push_back(int32_t(poly[j + 1]));
            }
            ++mesh.source_polygon_count;
          } else if (int(k) == uv_k) {
            // texcoord lists hold (u, v) per corner of a triangle; other layouts are ignored.
            if (poly.size() == 6) {
              for (double x : poly) corner_uvs.push_back(float(x));
            } else {
              uv_k = -2;  // inconsistent: drop UVs altogether
            }
          }
        }
      }
      if (uv_k >= 0 && corner_uvs.size() == tris.size() * 2 && !tris.empty()) {
        const Eigen::Index nc = Eigen::Index(corner_uvs.size() / 2);
        mesh.UV = Eigen::Map<const MatrixX2f>(corner_uvs.data(), nc, 2);
        mesh.FUV.resize(nc / 3, 3);
        for (Eigen::Index c = 0; c < nc; ++c) mesh.FUV(c / 3, c % 3) = int32_t(c);
      }
    } else {
      // Unknown elements (edges, materials, ...) are skipped value by value. One without properties holds
      // no bytes whatever its count (fuzzing found 10^9 empty iterations from a 250-byte header).
      if (e.props.empty()) continue;
      for (uint64_t i = 0; i < e.count; ++i) {
        for (const Property& p : e.props) {
          double cnt = 1, x;
          if (p.is_list && !reader.read(p.count_type, cnt)) return fail(e.name + " " + std::to_string(i) + ": " + reader.error());
          if (cnt < 0 || cnt > double(reader.remaining())) {
            return fail(e.name + " " + std::to_string(i) + ": list length runs past the end of the file");
          }
          if (format != PlyFormat::Ascii) {
            if (!reader.skip_bytes(size_t(cnt) * type_size(p.type))) return fail(reader.error());
          } else {
            for (int64_t j = 0; j < int64_t(cnt); ++j) {
              if (!reader.read(p.type, x)) return fail(e.name + " " + std::to_string(i) + ": " + reader.error());
            }
          }
        }
      }
    }
  }
  if (!have_vertices || mesh.V.rows() == 0) return fail("no vertices in the file");
  mesh.F = Eigen::Map<const MatrixX3i>(tris.data(), Eigen::Index(tris.size() / 3), 3);
  return mesh;
}

Status write_ply(const std::string& path, const Mesh& mesh, const PlyWriteParams& params) {
  const std::string problem = validate_mesh(mesh);
  if (!problem.empty()) return Error{path + ": cannot write an invalid mesh: " + problem};
  const bool normals = mesh.has_normals(), colors = mesh.has_colors(), scalar = mesh.has_scalar();
  return write_file_atomically(path, [&](std::ostream& out) -> Status {
    out << "ply\nformat "
        << (params.format == PlyFormat::Ascii ? "ascii" :
            params.format == PlyFormat::BinaryLittleEndian ? "binary_little_endian" : "binary_big_endian")
        << " 1.0\ncomment written by MeshReel\n";
    if (!params.header_comment.empty()) out << "comment " << params.header_comment << "\n";
    out << "element vertex " << mesh.V.rows() << "\nproperty float x\nproperty float y\nproperty float z\n";
    if (normals) out << "property float nx\nproperty float ny\nproperty float nz\n";
    if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    if (scalar) out << "property float quality\n";
    out << "element face " << mesh.F.rows() << "\nproperty list uchar int vertex_indices\nend_header\n";
    auto color_byte = [](float c) {
      return static_cast<unsigned char>(std::lround(std::clamp(c, 0.0f, 1.0f) * 255.0f));
    };
    if (params.format == PlyFormat::Ascii) {
      char buf[64];
      for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
        std::snprintf(buf, sizeof buf, "%.9g %.9g %.9g", mesh.V(i, 0), mesh.V(i, 1), mesh.V(i, 2));
        out << buf;
        if (normals) {
          std::snprintf(buf, sizeof buf, " %.9g %.9g %.9g", mesh.N(i, 0), mesh.N(i, 1), mesh.N(i, 2));
          out << buf;
        }
        if (colors) {
          out << ' ' << int(color_byte(mesh.C(i, 0))) << ' ' << int(color_byte(mesh.C(i, 1))) << ' '
              << int(color_byte(mesh.C(i, 2)));
        }
        if (scalar) {
          std::snprintf(buf, sizeof buf, " %.9g", mesh.Q(i));
          out << buf;
        }
        out << '\n';
      }
      for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
        out << "3 " << mesh.F(f, 0) << ' ' << mesh.F(f, 1) << ' ' << mesh.F(f, 2) << '\n';
      }
      return Status::Ok();
    }
    const bool swap = (params.format == PlyFormat::BinaryBigEndian) == (std::endian::native == std::endian::little);
    std::vector<char> buf;
    auto put = [&](const void* p, size_t n) {
      const char* c = static_cast<const char*>(p);
      const size_t at = buf.size();
      buf.insert(buf.end(), c, c + n);
      if (swap && n > 1) std::reverse(buf.begin() + long(at), buf.end());
    };
    buf.reserve(size_t(mesh.V.rows()) * 32 + size_t(mesh.F.rows()) * 13);
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
      for (int c = 0; c < 3; ++c) put(&mesh.V(i, c), 4);
      if (normals) for (int c = 0; c < 3; ++c) put(&mesh.N(i, c), 4);
      if (colors) {
        for (int c = 0; c < 3; ++c) {
          const unsigned char b = color_byte(mesh.C(i, c));
          put(&b, 1);
        }
      }
      if (scalar) put(&mesh.Q(i), 4);
    }
    for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
      const unsigned char three = 3;
      put(&three, 1);
      for (int c = 0; c < 3; ++c) put(&mesh.F(f, c), 4);
    }
    out.write(buf.data(), std::streamsize(buf.size()));
    return Status::Ok();
  });
}

}  // namespace meshreel
