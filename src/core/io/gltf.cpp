// glTF 2.0 static mesh reader on Debian's libtinygltf (the implementation is not compiled here).
#include "meshreel/io/gltf.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "io/gltf_internal.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace fs = std::filesystem;

namespace gltf {

namespace {

int num_components(int type) {
  switch (type) {
    case TINYGLTF_TYPE_SCALAR: return 1;
    case TINYGLTF_TYPE_VEC2: return 2;
    case TINYGLTF_TYPE_VEC3: return 3;
    case TINYGLTF_TYPE_VEC4: return 4;
    case TINYGLTF_TYPE_MAT4: return 16;
    default: return 0;
  }
}

int component_size(int ct) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
    case TINYGLTF_COMPONENT_TYPE_INT: case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
    default: return 0;
  }
}

// Returns a pointer to the first element and the stride, after checking that every element lies inside
// the buffer.
Expected<std::pair<const unsigned char*, size_t>> locate(const tinygltf::Model& model, int index,
                                                         const std::string& path) {
  const std::string where = path + ": accessor " + std::to_string(index) + ": ";
  if (index < 0 || size_t(index) >= model.accessors.size()) return Error{where + "does not exist"};
  const tinygltf::Accessor& acc = model.accessors[size_t(index)];
  if (acc.sparse.isSparse) return Error{where + "sparse accessors are not supported"};
  const int nc = num_components(acc.type), cs = component_size(acc.componentType);
  if (nc == 0 || cs == 0) return Error{where + "unsupported type or component type"};
  if (acc.bufferView < 0 || size_t(acc.bufferView) >= model.bufferViews.size()) {
    return Error{where + "has no valid buffer view"};
  }
  const tinygltf::BufferView& view = model.bufferViews[size_t(acc.bufferView)];
  if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size()) return Error{where + "buffer view has no buffer"};
  const tinygltf::Buffer& buf = model.buffers[size_t(view.buffer)];
  const size_t elem = size_t(nc) * size_t(cs);
  const size_t stride = view.byteStride ? view.byteStride : elem;
  if (stride < elem) return Error{where + "byte stride is smaller than an element"};
  if (view.byteOffset > buf.data.size() || view.byteLength > buf.data.size() - view.byteOffset) {
    return Error{where + "buffer view reaches past the end of its buffer (" + std::to_string(buf.data.size()) + " bytes)"};
  }
  if (acc.count == 0) return std::make_pair(buf.data.data() + view.byteOffset, stride);
  const long double need = (long double)acc.byteOffset + (long double)stride * (long double)(acc.count - 1) + elem;
  if (need > (long double)view.byteLength) {
    return Error{where + std::to_string(acc.count) + " elements reach past the end of buffer view " +
                 std::to_string(acc.bufferView) + " (" + std::to_string(view.byteLength) + " bytes)"};
  }
  return std::make_pair(buf.data.data() + view.byteOffset + acc.byteOffset, stride);
}

float component_as_float(const unsigned char* p, int ct, bool normalized) {
  switch (ct) {
    case TINYGLTF_COMPONENT_TYPE_FLOAT: { float f; std::memcpy(&f, p, 4); return f; }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? float(*p) / 255.0f : float(*p);
    case TINYGLTF_COMPONENT_TYPE_BYTE: { int8_t x; std::memcpy(&x, p, 1); return normalized ? std::max(float(x) / 127.0f, -1.0f) : float(x); }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: { uint16_t x; std::memcpy(&x, p, 2); return normalized ? float(x) / 65535.0f : float(x); }
    case TINYGLTF_COMPONENT_TYPE_SHORT: { int16_t x; std::memcpy(&x, p, 2); return normalized ? std::max(float(x) / 32767.0f, -1.0f) : float(x); }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: { uint32_t x; std::memcpy(&x, p, 4); return float(x); }
    case TINYGLTF_COMPONENT_TYPE_INT: { int32_t x; std::memcpy(&x, p, 4); return float(x); }
    default: return 0.0f;
  }
}

bool keep_encoded_image(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                        const unsigned char* bytes, int size, void*) {
  // Decoding happens where the texture is used (the renderer), so import stays fast and the original
  // bytes can be embedded again on export without re-encoding.
  image->image.assign(bytes, bytes + size);
  image->as_is = true;
  return true;
}

}  // namespace

Expected<std::vector<float>> read_floats(const tinygltf::Model& model, int index, int components,
                                         const std::string& path) {
  auto loc = locate(model, index, path);
  if (!loc) return loc.error();
  const tinygltf::Accessor& acc = model.accessors[size_t(index)];
  if (num_components(acc.type) != components) {
    return Error{path + ": accessor " + std::to_string(index) + " has " + std::to_string(num_components(acc.type)) +
                 " components, expected " + std::to_string(components)};
  }
  const int cs = component_size(acc.componentType);
  std::vector<float> out(acc.count * size_t(components));
  const auto [base, stride] = *loc;
  for (size_t i = 0; i < acc.count; ++i) {
    for (int c = 0; c < components; ++c) {
      const float x = component_as_float(base + i * stride + size_t(c * cs), acc.componentType, acc.normalized);
      if (!std::isfinite(x)) {
        return Error{path + ": accessor " + std::to_string(index) + " element " + std::to_string(i) + " is NaN or infinite"};
      }
      out[i * size_t(components) + size_t(c)] = x;
    }
  }
  return out;
}

Expected<std::vector<uint32_t>> read_indices(const tinygltf::Model& model, int index, const std::string& path) {
  auto loc = locate(model, index, path);
  if (!loc) return loc.error();
  const tinygltf::Accessor& acc = model.accessors[size_t(index)];
  if (acc.type != TINYGLTF_TYPE_SCALAR) return Error{path + ": index accessor " + std::to_string(index) + " is not scalar"};
  const int ct = acc.componentType;
  if (ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
      ct != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT) {
    return Error{path + ": index accessor " + std::to_string(index) + " has a non-unsigned component type"};
  }
  std::vector<uint32_t> out(acc.count);
  const auto [base, stride] = *loc;
  for (size_t i = 0; i < acc.count; ++i) {
    const unsigned char* p = base + i * stride;
    if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) out[i] = *p;
    else if (ct == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) { uint16_t x; std::memcpy(&x, p, 2); out[i] = x; }
    else { uint32_t x; std::memcpy(&x, p, 4); out[i] = x; }
  }
  return out;
}

Expected<tinygltf::Model> load_model(const std::string& path) {
  // tinygltf is given the bytes, not the path, so that compressed files can be patched on the way in
  // (gltf_decompress.cpp); check existence and size here so the message is ours.
  std::error_code ec;
  if (!fs::exists(path, ec)) return Error{path + ": no such file"};
  if (fs::is_directory(path, ec)) return Error{path + ": is a directory, not a file"};
  const auto size = fs::file_size(path, ec);
  if (ec || size < 12) return Error{path + ": file is too small to be glTF"};
  const std::string too_big = path + ": larger than 4 GiB, which tinygltf cannot load";
  if (size > std::numeric_limits<unsigned int>::max()) return Error{too_big};
  std::string bytes(size_t(size), '\0');
  {
    std::ifstream in(path, std::ios::binary);
    if (!in.read(bytes.data(), std::streamsize(bytes.size()))) return Error{path + ": cannot be read"};
  }
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  const bool glb = ext == ".glb";

  // GLB layout (glTF 2.0 specification, 4.4 "Binary glTF Layout"): a 12-byte header (magic, version, total
  // length), a JSON chunk (length, type, text), then chunks such as BIN. A file that does not look like that
  // goes to tinygltf unchanged, to be refused in its words.
  std::string_view json = bytes;
  uint32_t glb_length = 0, json_length = 0;
  if (glb) {
    json = {};
    uint32_t magic = 0, type = 0;
    std::memcpy(&magic, bytes.data(), 4);
    std::memcpy(&glb_length, bytes.data() + 8, 4);
    if (bytes.size() >= 20) {
      std::memcpy(&json_length, bytes.data() + 12, 4);
      std::memcpy(&type, bytes.data() + 16, 4);
    }
    if (magic == 0x46546C67u && type == 0x4E4F534Au && glb_length <= bytes.size() &&
        uint64_t(json_length) + 20 <= glb_length) {
      json = std::string_view(bytes).substr(20, json_length);
    }
  }
  CompressionPlan plan;
  auto patched = prepare_compressed_json(json, glb, &plan, path);
  if (!patched) return patched.error();
  if (!patched->empty()) {
    if (glb) {
      std::string chunk = std::move(*patched);
      while (chunk.size() % 4) chunk += ' ';
      const size_t rest_at = 20 + size_t(json_length), rest = glb_length - rest_at;  // BIN and any others
      const uint64_t total = 20 + uint64_t(chunk.size()) + rest;
      if (total > std::numeric_limits<unsigned int>::max()) return Error{too_big};
      const uint32_t total32 = uint32_t(total), chunk32 = uint32_t(chunk.size());
      std::string rebuilt = bytes.substr(0, 8);
      rebuilt.append(reinterpret_cast<const char*>(&total32), 4);
      rebuilt.append(reinterpret_cast<const char*>(&chunk32), 4);
      rebuilt.append(bytes, 16, 4);  // the JSON chunk type
      rebuilt += chunk;
      rebuilt.append(bytes, rest_at, rest);
      bytes = std::move(rebuilt);
    } else {
      bytes = std::move(*patched);
    }
  }

  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&keep_encoded_image, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  const std::string base_dir = fs::path(path).parent_path().string();
  bool ok = false;
  try {
    if (glb) {
      ok = loader.LoadBinaryFromMemory(&model, &err, &warn,
                                       reinterpret_cast<const unsigned char*>(bytes.data()),
                                       static_cast<unsigned int>(bytes.size()), base_dir);
    } else {
      ok = loader.LoadASCIIFromString(&model, &err, &warn, bytes.data(),
                                      static_cast<unsigned int>(bytes.size()), base_dir);
    }
  } catch (const std::exception& e) {  // e.g. std::out_of_range from a GLB buffer of byteLength 0
    ok = false;
    err = std::string("tinygltf failed: ") + e.what();
  }
  if (!ok) {
    while (!err.empty() && (err.back() == '\n' || err.back() == ' ')) err.pop_back();
    return Error{path + ": not a valid glTF file: " + (err.empty() ? std::string("unknown error") : err)};
  }
  bytes = std::string();
  if (Status st = check_required_extensions(model.extensionsRequired, path); !st) return st.error();
  if (Status st = decompress(model, plan, path); !st) return st.error();
  return model;
}

}  // namespace gltf

namespace {

Eigen::Matrix4d node_matrix(const tinygltf::Node& node) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[size_t(c * 4 + r)];  // column-major in glTF
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3) t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    t.rotate(Eigen::Quaterniond(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]).normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

// Which TEXCOORD set the base-colour texture of `material` samples, and the KHR_texture_transform it applies
// to that set, as the affine map uv -> A uv + b in glTF's UV space (origin top-left, v down).
struct UvMapping {
  int tex_coord = 0;
  Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
};

// An optional array of two finite numbers.
bool read_pair(const tinygltf::Value& ext, const char* key, Eigen::Vector2d* out) {
  if (!ext.Has(key)) return true;
  const tinygltf::Value& v = ext.Get(key);
  if (!v.IsArray() || v.ArrayLen() != 2 || !v.Get(0).IsNumber() || !v.Get(1).IsNumber()) return false;
  *out = Eigen::Vector2d(v.Get(0).GetNumberAsDouble(), v.Get(1).GetNumberAsDouble());
  return out->allFinite();
}

Expected<UvMapping> base_colour_uv(const tinygltf::Model& model, int material, const std::string& path) {
  UvMapping map;
  if (material < 0 || size_t(material) >= model.materials.size()) return map;
  const tinygltf::TextureInfo& info = model.materials[size_t(material)].pbrMetallicRoughness.baseColorTexture;
  if (info.index < 0) return map;
  map.tex_coord = info.texCoord;
  auto it = info.extensions.find("KHR_texture_transform");
  if (it == info.extensions.end() || !it->second.IsObject()) return map;
  const tinygltf::Value& ext = it->second;
  const std::string where = path + ": material " + std::to_string(material) + ": KHR_texture_transform: ";
  Eigen::Vector2d offset = Eigen::Vector2d::Zero(), scale = Eigen::Vector2d::Ones();
  if (!read_pair(ext, "offset", &offset)) return Error{where + "offset is not two numbers"};
  if (!read_pair(ext, "scale", &scale)) return Error{where + "scale is not two numbers"};
  double rotation = 0;
  if (ext.Has("rotation")) {
    if (!ext.Get("rotation").IsNumber() || !std::isfinite(ext.Get("rotation").GetNumberAsDouble())) {
      return Error{where + "rotation is not a number"};
    }
    rotation = ext.Get("rotation").GetNumberAsDouble();
  }
  if (ext.Has("texCoord")) {
    const tinygltf::Value& t = ext.Get("texCoord");
    const double k = t.IsNumber() ? t.GetNumberAsDouble() : -1.0;
    if (!(k >= 0 && k <= 1024 && std::floor(k) == k)) return Error{where + "texCoord is not a set number"};
    map.tex_coord = int(k);  // the extension's texCoord overrides the textureInfo's
  }
  // KHR_texture_transform (Khronos glTF repository, extensions/2.0/Khronos/KHR_texture_transform/README.md):
  // uv' = T(offset) R(rotation) S(scale) uv in glTF's UV space, with rotation "counter-clockwise" as seen in
  // that v-down space. The README's GLSL listing spells R the other way round (KhronosGroup/glTF issue
  // #1563); the README's own example ("lower left quadrant, rotated clockwise 90 degrees": offset [0, 1],
  // rotation pi/2, scale 0.5) and, per that issue, Babylon.js, Blender and the sample model agree on
  //   u' = sx cos(r) u + sy sin(r) v + ox,   v' = -sx sin(r) u + sy cos(r) v + oy,
  // which is what is baked here.
  const double c = std::cos(rotation), sn = std::sin(rotation);
  Eigen::Matrix2d R;
  R << c, sn, -sn, c;
  map.A = R * scale.asDiagonal();
  map.b = offset;
  return map;
}

struct Builder {
  const tinygltf::Model& model;
  const std::string& path;
  std::vector<float> V, UV, N;
  std::vector<int32_t> F;
  bool all_have_uv = true;
  bool all_have_normals = true;
  int material = -1;

  Status add_mesh(int mesh_index, const Eigen::Matrix4d& M) {
    const tinygltf::Mesh& mesh = model.meshes[size_t(mesh_index)];
    // glTF 2.0 specification, "Meshes": the determinant of the node's global transform sets the winding
    // order; a negative one (a mirror) turns counter-clockwise triangles clockwise, so they are flipped back.
    const bool mirrored = M.topLeftCorner<3, 3>().determinant() < 0;
    for (const tinygltf::Primitive& prim : mesh.primitives) {
      if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) continue;  // points/lines are not surfaces
      auto pos_it = prim.attributes.find("POSITION");
      if (pos_it == prim.attributes.end()) continue;
      auto pos = gltf::read_floats(model, pos_it->second, 3, path);
      if (!pos) return pos.error();
      const size_t base = V.size() / 3, n = pos->size() / 3;
      if (base + n > size_t(INT32_MAX)) return Error{path + ": too many vertices"};
      for (size_t i = 0; i < n; ++i) {
        const Eigen::Vector4d p = M * Eigen::Vector4d((*pos)[3 * i], (*pos)[3 * i + 1], (*pos)[3 * i + 2], 1.0);
        V.push_back(float(p.x()));
        V.push_back(float(p.y()));
        V.push_back(float(p.z()));
      }
      auto n_it = prim.attributes.find("NORMAL");
      if (n_it != prim.attributes.end() && all_have_normals) {
        auto nrm = gltf::read_floats(model, n_it->second, 3, path);
        if (!nrm) return nrm.error();
        if (nrm->size() / 3 != n) return Error{path + ": NORMAL count differs from POSITION count"};
        // Normals transform by the inverse transpose of the node matrix.
        const Eigen::Matrix3d Nm = M.topLeftCorner<3, 3>().inverse().transpose();
        for (size_t i = 0; i < n; ++i) {
          Eigen::Vector3d q = Nm * Eigen::Vector3d((*nrm)[3 * i], (*nrm)[3 * i + 1], (*nrm)[3 * i + 2]);
          if (q.norm() > 0) q.normalize();
          N.push_back(float(q.x()));
          N.push_back(float(q.y()));
          N.push_back(float(q.z()));
        }
      } else {
        all_have_normals = false;
      }
      auto mapping = base_colour_uv(model, prim.material, path);
      if (!mapping) return mapping.error();
      const std::string uv_name = "TEXCOORD_" + std::to_string(mapping->tex_coord);
      auto uv_it = prim.attributes.find(uv_name);
      if (uv_it != prim.attributes.end() && all_have_uv) {
        auto uv = gltf::read_floats(model, uv_it->second, 2, path);
        if (!uv) return uv.error();
        if (uv->size() / 2 != n) return Error{path + ": " + uv_name + " count differs from POSITION count"};
        // The texture transform is baked in glTF's UV space; then glTF's top-left image origin becomes
        // MeshReel's (and OBJ's) bottom-left.
        for (size_t i = 0; i < n; ++i) {
          const Eigen::Vector2d t = mapping->A * Eigen::Vector2d((*uv)[2 * i], (*uv)[2 * i + 1]) + mapping->b;
          UV.push_back(float(t.x()));
          UV.push_back(float(1.0 - t.y()));
        }
      } else {
        all_have_uv = false;
      }
      const size_t first_face = F.size();
      if (prim.indices >= 0) {
        auto idx = gltf::read_indices(model, prim.indices, path);
        if (!idx) return idx.error();
        if (idx->size() % 3 != 0) return Error{path + ": index count is not a multiple of 3"};
        for (uint32_t i : *idx) {
          if (i >= n) {
            return Error{path + ": mesh '" + mesh.name + "' index " + std::to_string(i) + " is out of range (" +
                         std::to_string(n) + " vertices)"};
          }
          F.push_back(int32_t(base + i));
        }
      } else {
        for (size_t i = 0; i + 2 < n; i += 3) {
          for (size_t k = 0; k < 3; ++k) F.push_back(int32_t(base + i + k));
        }
      }
      if (mirrored) {
        for (size_t f = first_face; f + 2 < F.size(); f += 3) std::swap(F[f + 1], F[f + 2]);
      }
      if (material < 0) material = prim.material;
    }
    return Status::Ok();
  }

  Status visit(int node_index, const Eigen::Matrix4d& parent, int depth) {
    if (node_index < 0 || size_t(node_index) >= model.nodes.size()) return Error{path + ": node index out of range"};
    if (depth > 64) return Error{path + ": node hierarchy deeper than 64 (cycle?)"};
    const tinygltf::Node& node = model.nodes[size_t(node_index)];
    const Eigen::Matrix4d M = parent * node_matrix(node);
    if (node.mesh >= 0) {
      if (size_t(node.mesh) >= model.meshes.size()) return Error{path + ": node refers to a missing mesh"};
      if (Status st = add_mesh(node.mesh, M); !st) return st;
    }
    for (int child : node.children) {
      if (Status st = visit(child, M, depth + 1); !st) return st;
    }
    return Status::Ok();
  }
};

}  // namespace

Expected<Mesh> read_gltf(const std::string& path) {
  auto loaded = gltf::load_model(path);
  if (!loaded) return loaded.error();
  const tinygltf::Model& model = *loaded;
  Builder b{model, path, {}, {}, {}, {}};
  const int scene = model.defaultScene >= 0 ? model.defaultScene : (model.scenes.empty() ? -1 : 0);
  if (scene >= 0 && size_t(scene) < model.scenes.size()) {
    for (int n : model.scenes[size_t(scene)].nodes) {
      if (Status st = b.visit(n, Eigen::Matrix4d::Identity(), 0); !st) return st.error();
    }
  } else {
    for (size_t m = 0; m < model.meshes.size(); ++m) {
      if (Status st = b.add_mesh(int(m), Eigen::Matrix4d::Identity()); !st) return st.error();
    }
  }
  if (b.V.empty()) return Error{path + ": no triangle meshes with positions in the file"};
  Mesh mesh;
  mesh.V = Eigen::Map<const MatrixX3f>(b.V.data(), Eigen::Index(b.V.size() / 3), 3);
  mesh.F = Eigen::Map<const MatrixX3i>(b.F.data(), Eigen::Index(b.F.size() / 3), 3);
  mesh.source_polygon_count = mesh.F.rows();
  if (b.all_have_uv && b.UV.size() / 2 == size_t(mesh.V.rows())) {
    mesh.UV = Eigen::Map<const MatrixX2f>(b.UV.data(), mesh.V.rows(), 2);
    mesh.FUV = mesh.F;
  }
  if (b.all_have_normals && b.N.size() == b.V.size()) {
    mesh.N = Eigen::Map<const MatrixX3f>(b.N.data(), mesh.V.rows(), 3);
  }
  if (b.material >= 0 && size_t(b.material) < model.materials.size()) {
    const tinygltf::Material& mat = model.materials[size_t(b.material)];
    mesh.material.name = mat.name;
    const auto& f = mat.pbrMetallicRoughness.baseColorFactor;
    if (f.size() >= 3) mesh.material.diffuse = Eigen::Vector3f(float(f[0]), float(f[1]), float(f[2]));
    const int tex = mat.pbrMetallicRoughness.baseColorTexture.index;
    if (tex >= 0 && size_t(tex) < model.textures.size()) {
      const int src = model.textures[size_t(tex)].source;
      if (src >= 0 && size_t(src) < model.images.size()) {
        const tinygltf::Image& img = model.images[size_t(src)];
        const bool external = !img.uri.empty() && img.uri.rfind("data:", 0) != 0;
        if (external) mesh.material.texture_path = (fs::path(path).parent_path() / img.uri).lexically_normal().string();
        mesh.material.texture_data = img.image;
      }
    }
  }
  return mesh;
}

}  // namespace meshreel
