// Wavefront OBJ reader and writer. The reader keeps texture coordinates on their own indices (photogrammetry
// models split UVs along seams that the geometry does not have) and fan-triangulates polygons.
#include "meshreel/io/obj.h"

#include <cstdio>
#include <filesystem>
#include <sstream>
#include <vector>

#include "io/text_parse.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace fs = std::filesystem;

namespace {

struct Corner {
  int64_t v = -1, vt = -1, vn = -1;
};

std::string where(const std::string& path, size_t line) { return path + ":" + std::to_string(line) + ": "; }

// Resolves a 1-based (or negative, relative) OBJ index against the `count` elements read so far.
bool resolve_index(int64_t raw, int64_t count, int64_t& out) {
  if (raw > 0) {
    out = raw - 1;
    return true;
  }
  if (raw < 0 && -raw <= count) {
    out = count + raw;
    return true;
  }
  return false;
}

// Parses "v", "v/vt", "v//vn" or "v/vt/vn".
bool parse_corner(std::string_view tok, int64_t nv, int64_t nvt, int64_t nvn, Corner& c, std::string& why) {
  std::string_view parts[3];
  int n = 0;
  size_t start = 0;
  for (size_t i = 0; i <= tok.size(); ++i) {
    if (i == tok.size() || tok[i] == '/') {
      if (n == 3) {
        why = "has more than three '/'-separated indices";
        return false;
      }
      parts[n++] = tok.substr(start, i - start);
      start = i + 1;
    }
  }
  const int64_t counts[3] = {nv, nvt, nvn};
  int64_t* outs[3] = {&c.v, &c.vt, &c.vn};
  static const char* kNames[3] = {"vertex", "texture coordinate", "normal"};
  for (int k = 0; k < n; ++k) {
    if (parts[k].empty()) {
      if (k == 0) {
        why = "has no vertex index";
        return false;
      }
      continue;
    }
    int64_t raw = 0;
    const auto e = text::parse_int64(parts[k], raw);
    if (e != text::NumberError::None) {
      why = std::string(kNames[k]) + " index '" + std::string(parts[k]) + "' " + text::describe(e);
      return false;
    }
    if (raw == 0) {
      why = std::string(kNames[k]) + " index 0 is invalid (OBJ indices start at 1)";
      return false;
    }
    if (raw < 0 && !resolve_index(raw, counts[k], *outs[k])) {
      why = std::string(kNames[k]) + " index " + std::to_string(raw) + " reaches before the first " +
            kNames[k];
      return false;
    }
    if (raw > 0) *outs[k] = raw - 1;
  }
  return true;
}

struct MtlInfo {
  std::string texture;
  Eigen::Vector3f kd = Eigen::Vector3f(0.8f, 0.8f, 0.8f);
  bool has_kd = false;
};

// Reads newmtl/Kd/map_Kd; missing or broken MTL files are not fatal (the geometry is still good).
std::vector<std::pair<std::string, MtlInfo>> read_mtl(const std::string& mtl_path) {
  std::vector<std::pair<std::string, MtlInfo>> out;
  auto bytes = read_file_bytes(mtl_path, size_t(64) << 20);
  if (!bytes) return out;
  std::string_view all = *bytes;
  while (!all.empty()) {
    const size_t nl = all.find('\n');
    std::string_view line = all.substr(0, nl);
    all.remove_prefix(nl == std::string_view::npos ? all.size() : nl + 1);
    std::string_view rest = line;
    const std::string_view key = text::next_token(rest);
    if (key == "newmtl") {
      out.emplace_back(std::string(text::trim(rest)), MtlInfo{});
    } else if (out.empty()) {
      continue;
    } else if (key == "Kd") {
      double c[3];
      bool good = true;
      for (double& x : c) good = good && text::parse_double(text::next_token(rest), x) == text::NumberError::None;
      if (good) {
        out.back().second.kd = Eigen::Vector3f(float(c[0]), float(c[1]), float(c[2]));
        out.back().second.has_kd = true;
      }
    } else if (key == "map_Kd") {
      // Options (-s 1 1 1, -o ...) may precede the file name; names with spaces are common in exports,
      // so take the text after the last option argument.
      std::string_view r = text::trim(rest);
      while (!r.empty() && r.front() == '-') {
        std::string_view opt = text::next_token(r);
        const int args = (opt == "-s" || opt == "-o" || opt == "-t") ? 3 : 1;
        for (int i = 0; i < args; ++i) text::next_token(r);
        r = text::trim(r);
      }
      out.back().second.texture = std::string(r);
    }
  }
  return out;
}

}  // namespace

Expected<Mesh> read_obj(const std::string& path, const ObjReadParams& params) {
  auto bytes = read_file_bytes(path);
  if (!bytes) return bytes.error();
  std::string_view all = *bytes;

  std::vector<float> v, vt, vn;
  std::vector<int32_t> f, fuv;
  std::vector<int32_t> fvn;  // per-corner normal index, -1 if none
  std::vector<uint32_t> face_line;  // source line of each triangle, for range errors found at the end
  std::vector<Corner> poly;
  std::string mtllib, first_usemtl;
  int64_t polygons = 0;
  bool any_vt_corner = false, all_vt_corners = true;
  size_t line_no = 0;

  const size_t total_bytes = all.size();
  while (!all.empty()) {
    ++line_no;
    if ((line_no & 0xFFFF) == 0 && !report(params.progress, double(total_bytes - all.size()) / double(total_bytes), "reading OBJ")) {
      return Error{path + ": reading cancelled"};
    }
    const size_t nl = all.find('\n');
    std::string_view line = all.substr(0, nl);
    all.remove_prefix(nl == std::string_view::npos ? all.size() : nl + 1);
    std::string_view rest = line;
    const std::string_view key = text::next_token(rest);
    if (key.empty() || key[0] == '#') continue;

    if (key == "v" || key == "vn" || key == "vt") {
      const int want = key == "vt" ? 2 : 3;
      std::vector<float>& dst = key == "v" ? v : (key == "vn" ? vn : vt);
      for (int k = 0; k < want; ++k) {
        const std::string_view tok = text::next_token(rest);
        if (tok.empty()) {
          return Error{where(path, line_no) + "'" + std::string(key) + "' has " + std::to_string(k) +
                       " coordinates, needs " + std::to_string(want)};
        }
        double x = 0;
        const auto e = text::parse_double(tok, x);
        if (e != text::NumberError::None) {
          return Error{where(path, line_no) + "coordinate '" + std::string(tok) + "' " + text::describe(e)};
        }
        dst.push_back(static_cast<float>(x));
      }
      // A fourth value (w, or vertex colours r g b after x y z) is allowed and ignored.
    } else if (key == "f") {
      poly.clear();
      const int64_t nv = int64_t(v.size() / 3), nvt = int64_t(vt.size() / 2), nvn = int64_t(vn.size() / 3);
      for (std::string_view tok = text::next_token(rest); !tok.empty(); tok = text::next_token(rest)) {
        Corner c;
        std::string why;
        if (!parse_corner(tok, nv, nvt, nvn, c, why)) {
          return Error{where(path, line_no) + "face corner '" + std::string(tok) + "': " + why};
        }
        poly.push_back(c);
      }
      if (poly.size() < 3) {
        return Error{where(path, line_no) + "face has " + std::to_string(poly.size()) +
                     " vertices; a polygon needs at least 3"};
      }
      ++polygons;
      for (const Corner& c : poly) {
        any_vt_corner = any_vt_corner || c.vt >= 0;
        all_vt_corners = all_vt_corners && c.vt >= 0;
      }
      for (size_t k = 1; k + 1 < poly.size(); ++k) {
        for (const Corner* c : {&poly[0], &poly[k], &poly[k + 1]}) {
          // Index range is checked after the whole file is read: forward references are legal OBJ.
          if (c->v > INT32_MAX || c->vt > INT32_MAX || c->vn > INT32_MAX) {
            return Error{where(path, line_no) + "index too large"};
          }
          if (c == &poly[0]) face_line.push_back(uint32_t(std::min<size_t>(line_no, UINT32_MAX)));
          f.push_back(int32_t(c->v));
          fuv.push_back(int32_t(c->vt));
          fvn.push_back(int32_t(c->vn));
        }
      }
    } else if (key == "mtllib") {
      if (mtllib.empty()) mtllib = std::string(text::trim(rest));
    } else if (key == "usemtl") {
      if (first_usemtl.empty()) first_usemtl = std::string(text::trim(rest));
    }
    // o, g, s, l, p, vp and unknown statements are not geometry MeshReel keeps.
  }

  const int64_t nv = int64_t(v.size() / 3), nvt = int64_t(vt.size() / 2), nvn = int64_t(vn.size() / 3);
  if (nv == 0) return Error{path + ": no vertices ('v' lines) in the file"};
  for (size_t i = 0; i < f.size(); ++i) {
    const std::string at = path + ":" + std::to_string(face_line[i / 3]) + ":";
    if (f[i] >= nv) {
      return Error{at + " face " + std::to_string(i / 3) + " refers to vertex " + std::to_string(f[i] + 1) +
                   " but the file has " + std::to_string(nv) + " vertices"};
    }
    if (fuv[i] >= nvt) {
      return Error{at + " face " + std::to_string(i / 3) + " refers to texture coordinate " +
                   std::to_string(fuv[i] + 1) + " but the file has " + std::to_string(nvt)};
    }
    if (fvn[i] >= nvn) {
      return Error{at + " face " + std::to_string(i / 3) + " refers to normal " + std::to_string(fvn[i] + 1) +
                   " but the file has " + std::to_string(nvn)};
    }
  }

  Mesh mesh;
  mesh.V = Eigen::Map<const MatrixX3f>(v.data(), nv, 3);
  const Eigen::Index nf = Eigen::Index(f.size() / 3);
  mesh.F = Eigen::Map<const MatrixX3i>(f.data(), nf, 3);
  mesh.source_polygon_count = polygons;
  // UVs are kept only when every corner has one; a partly textured mesh cannot be drawn with one texture.
  if (nvt > 0 && any_vt_corner && all_vt_corners) {
    mesh.UV = Eigen::Map<const MatrixX2f>(vt.data(), nvt, 2);
    mesh.FUV = Eigen::Map<const MatrixX3i>(fuv.data(), nf, 3);
  }
  if (nvn > 0) {
    // OBJ normals are per corner; MeshReel's are per vertex. A vertex whose corners all name one normal
    // keeps it exactly (so a round trip is lossless); only genuinely different normals are averaged.
    MatrixX3f N = MatrixX3f::Zero(nv, 3);
    std::vector<int32_t> first(size_t(nv), -1);
    std::vector<char> mixed(size_t(nv), 0);
    bool any = false;
    for (size_t i = 0; i < f.size(); ++i) {
      if (fvn[i] < 0) continue;
      const size_t vi = size_t(f[i]);
      if (first[vi] < 0) first[vi] = fvn[i];
      else if (first[vi] != fvn[i]) mixed[vi] = 1;
      N.row(f[i]) += Eigen::Map<const Eigen::RowVector3f>(&vn[size_t(fvn[i]) * 3]);
      any = true;
    }
    if (any) {
      for (Eigen::Index i = 0; i < nv; ++i) {
        if (first[size_t(i)] >= 0 && !mixed[size_t(i)]) {
          N.row(i) = Eigen::Map<const Eigen::RowVector3f>(&vn[size_t(first[size_t(i)]) * 3]);
          continue;
        }
        const float len = N.row(i).norm();
        N.row(i) = len > 0 ? Eigen::RowVector3f(N.row(i) / len) : Eigen::RowVector3f(0, 0, 1);
      }
      mesh.N = std::move(N);
    }
  }

  if (params.read_material && !mtllib.empty()) {
    const fs::path dir = fs::path(path).parent_path();
    const auto materials = read_mtl((dir / mtllib).string());
    const MtlInfo* chosen = nullptr;
    for (const auto& [name, info] : materials) {
      if (name == first_usemtl) chosen = &info;
    }
    if (!chosen && !materials.empty()) chosen = &materials.front().second;
    if (chosen) {
      mesh.material.name = first_usemtl;
      if (chosen->has_kd) mesh.material.diffuse = chosen->kd;
      if (!chosen->texture.empty()) mesh.material.texture_path = (dir / chosen->texture).lexically_normal().string();
    }
  }
  return mesh;
}

Status write_obj(const std::string& path, const Mesh& mesh, const ObjWriteParams& params) {
  const std::string problem = validate_mesh(mesh);
  if (!problem.empty()) return Error{path + ": cannot write an invalid mesh: " + problem};
  const bool write_mtl = !params.mtl_name.empty();
  if (write_mtl) {
    const fs::path mtl_path = fs::path(path).parent_path() / params.mtl_name;
    Status st = write_file_atomically(mtl_path.string(), [&](std::ostream& out) -> Status {
      out << "# MeshReel material\nnewmtl " << (mesh.material.name.empty() ? "material0" : mesh.material.name)
          << "\nKd " << mesh.material.diffuse.x() << " " << mesh.material.diffuse.y() << " "
          << mesh.material.diffuse.z() << "\n";
      if (!mesh.material.texture_path.empty()) {
        std::error_code ec;
        const fs::path rel = fs::relative(mesh.material.texture_path, mtl_path.parent_path(), ec);
        out << "map_Kd " << (ec || rel.empty() ? mesh.material.texture_path : rel.string()) << "\n";
      }
      return Status::Ok();
    });
    if (!st) return st;
  }
  return write_file_atomically(path, [&](std::ostream& out) -> Status {
    const int d = params.significant_digits;
    char buf[160];
    out << "# MeshReel OBJ: " << mesh.V.rows() << " vertices, " << mesh.F.rows() << " triangles\n";
    if (!params.header_comment.empty()) out << "# " << params.header_comment << "\n";
    if (write_mtl) {
      out << "mtllib " << params.mtl_name << "\nusemtl "
          << (mesh.material.name.empty() ? "material0" : mesh.material.name) << "\n";
    }
    for (Eigen::Index i = 0; i < mesh.V.rows(); ++i) {
      std::snprintf(buf, sizeof buf, "v %.*g %.*g %.*g\n", d, mesh.V(i, 0), d, mesh.V(i, 1), d, mesh.V(i, 2));
      out << buf;
    }
    const bool uvs = mesh.has_uvs();
    if (uvs) {
      for (Eigen::Index i = 0; i < mesh.UV.rows(); ++i) {
        std::snprintf(buf, sizeof buf, "vt %.*g %.*g\n", d, mesh.UV(i, 0), d, mesh.UV(i, 1));
        out << buf;
      }
    }
    const bool normals = mesh.has_normals();
    if (normals) {
      for (Eigen::Index i = 0; i < mesh.N.rows(); ++i) {
        std::snprintf(buf, sizeof buf, "vn %.*g %.*g %.*g\n", d, mesh.N(i, 0), d, mesh.N(i, 1), d, mesh.N(i, 2));
        out << buf;
      }
    }
    for (Eigen::Index fi = 0; fi < mesh.F.rows(); ++fi) {
      out << 'f';
      for (int c = 0; c < 3; ++c) {
        const int vi = mesh.F(fi, c) + 1;
        if (uvs && normals) {
          std::snprintf(buf, sizeof buf, " %d/%d/%d", vi, mesh.FUV(fi, c) + 1, vi);
        } else if (uvs) {
          std::snprintf(buf, sizeof buf, " %d/%d", vi, mesh.FUV(fi, c) + 1);
        } else if (normals) {
          std::snprintf(buf, sizeof buf, " %d//%d", vi, vi);
        } else {
          std::snprintf(buf, sizeof buf, " %d", vi);
        }
        out << buf;
      }
      out << '\n';
    }
    return Status::Ok();
  }, false);
}

}  // namespace meshreel
