// glTF 2.0 morph-target export (Khronos glTF 2.0 specification, sections 3.7.2.2 "Morph Targets" and 3.11
// "Animations"; the GLB container of section 4). Written directly as JSON + one binary chunk so every
// byte offset and alignment is ours to check.
#include "meshreel/gltf_export.h"

#include <Eigen/Geometry>
#include <cstring>
#include <nlohmann/json.hpp>

#include "meshreel/io/atomic_file.h"

namespace meshreel {

namespace {

using json = nlohmann::json;

struct Bin {
  std::string data;
  json views = json::array();
  json accessors = json::array();

  int view(const void* p, size_t n, int target = 0) {
    while (data.size() % 4) data.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", data.size()}, {"byteLength", n}};
    if (target) v["target"] = target;
    data.append(static_cast<const char*>(p), n);
    views.push_back(v);
    return int(views.size()) - 1;
  }
  int floats(const std::vector<float>& x, int comps, const char* type, bool minmax, int target = 34962) {
    const int v = view(x.data(), x.size() * 4, target);
    json a = {{"bufferView", v}, {"componentType", 5126}, {"count", x.size() / size_t(comps)}, {"type", type}};
    if (minmax) {
      std::vector<float> lo(size_t(comps), std::numeric_limits<float>::max()), hi(size_t(comps), -std::numeric_limits<float>::max());
      for (size_t i = 0; i < x.size(); ++i) {
        lo[i % size_t(comps)] = std::min(lo[i % size_t(comps)], x[i]);
        hi[i % size_t(comps)] = std::max(hi[i % size_t(comps)], x[i]);
      }
      a["min"] = lo;
      a["max"] = hi;
    }
    accessors.push_back(a);
    return int(accessors.size()) - 1;
  }
};

std::string mime_of(const std::vector<unsigned char>& b) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  return {};
}

// TEXCOORD_0 (when the split has UVs) and the index accessor, whose number is returned.
int add_uvs_and_indices(Bin& bin, const SeamSplit& split, json& attributes) {
  const size_t S = split.source_vertex.size();
  if (split.UV.rows() == Eigen::Index(S) && S > 0) {
    std::vector<float> uv(2 * S);
    for (size_t i = 0; i < S; ++i) {
      uv[2 * i] = split.UV(Eigen::Index(i), 0);
      uv[2 * i + 1] = 1.0f - split.UV(Eigen::Index(i), 1);  // glTF's image origin is top-left
    }
    attributes["TEXCOORD_0"] = bin.floats(uv, 2, "VEC2", false);
  }
  std::vector<uint32_t> idx(size_t(split.F.size()));
  for (Eigen::Index i = 0; i < split.F.size(); ++i) idx[size_t(i)] = uint32_t(split.F.data()[i]);
  const int iv = bin.view(idx.data(), idx.size() * 4, 34963);
  bin.accessors.push_back({{"bufferView", iv}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}});
  return int(bin.accessors.size()) - 1;
}

// The GLB container (glTF 2.0 section 4): header, the JSON chunk padded with spaces, the binary chunk.
Expected<std::string> glb_container(const json& gltf, std::string bin) {
  while (bin.size() % 4) bin.push_back('\0');
  std::string js = gltf.dump();
  while (js.size() % 4) js.push_back(' ');
  const uint64_t total = 12 + 8 + js.size() + 8 + bin.size();
  if (total > UINT32_MAX) return Error{"glTF export: the file would exceed the 4 GiB GLB limit"};
  std::string bytes;
  auto put32 = [&](uint32_t v) { bytes.append(reinterpret_cast<const char*>(&v), 4); };
  bytes.reserve(size_t(total));
  bytes.append("glTF", 4);
  put32(2);
  put32(uint32_t(total));
  put32(uint32_t(js.size()));
  bytes.append("JSON", 4);
  bytes += js;
  put32(uint32_t(bin.size()));
  bytes.append("BIN\0", 4);
  bytes += bin;
  return bytes;
}

// The encoded texture of `material` (its bytes, or its file) when it is PNG or JPEG; empty otherwise.
std::vector<unsigned char> texture_bytes(const Material& material) {
  std::vector<unsigned char> tex = material.texture_data;
  if (tex.empty() && !material.texture_path.empty()) {
    auto b = read_file_bytes(material.texture_path, size_t(256) << 20);
    if (b) tex.assign(b->begin(), b->end());
  }
  return mime_of(tex).empty() ? std::vector<unsigned char>{} : tex;
}

// Adds the image, sampler and texture for `tex` and points the material's base colour at it.
void embed_base_colour(json& gltf, json& material, Bin& bin, const std::vector<unsigned char>& tex) {
  const int tv = bin.view(tex.data(), tex.size());
  gltf["images"] = json::array({{{"bufferView", tv}, {"mimeType", mime_of(tex)}}});
  gltf["samplers"] = json::array({{{"magFilter", 9729}, {"minFilter", 9987}, {"wrapS", 10497}, {"wrapT", 10497}}});
  gltf["textures"] = json::array({{{"sampler", 0}, {"source", 0}}});
  material["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
}

}  // namespace

Expected<GltfExportResult> export_glb(const CompressedAnimation& c, const GltfExportParams& params) {
  const PcaBasis& p = c.pca;
  const int64_t F = p.num_frames(), n = p.num_components();
  if (F == 0 || p.num_vertices() == 0) return Error{"glTF export: empty animation"};
  if (c.topology.F.rows() == 0) return Error{"glTF export: the animation has no triangles"};
  const SeamSplit split = split_seams(c.topology);
  const size_t S = split.source_vertex.size();
  const float s = float(params.metres_per_mm);
  Bin bin;
  // Base: frame 0.
  std::vector<float> pos(3 * S);
  for (size_t i = 0; i < S; ++i) {
    const Eigen::Index v = split.source_vertex[i];
    for (int a = 0; a < 3; ++a) {
      pos[3 * i + size_t(a)] = s * (p.mean(a) + p.basis.row(a).dot(p.coeffs.col(v)));
    }
  }
  json attributes = {{"POSITION", bin.floats(pos, 3, "VEC3", true)}};
  const int indices = add_uvs_and_indices(bin, split, attributes);

  // Morph targets: one per (component, axis) with any non-zero displacement.
  json targets = json::array();
  std::vector<std::pair<int64_t, int>> target_of;
  for (int64_t k = 0; k < n; ++k) {
    for (int a = 0; a < 3; ++a) {
      std::vector<float> d(3 * S, 0.0f);
      bool any = false;
      for (size_t i = 0; i < S; ++i) {
        d[3 * i + size_t(a)] = s * p.coeffs(k, split.source_vertex[i]);
        any = any || d[3 * i + size_t(a)] != 0.0f;
      }
      if (!any) continue;
      targets.push_back({{"POSITION", bin.floats(d, 3, "VEC3", true)}});
      target_of.emplace_back(k, a);
    }
  }
  const size_t T = target_of.size();
  std::vector<float> times(static_cast<size_t>(F)), weights(size_t(F) * T), trans(3 * size_t(F));
  for (int64_t f = 0; f < F; ++f) {
    times[size_t(f)] = float(double(f) / (c.fps > 0 ? c.fps : 30.0));
    for (size_t t = 0; t < T; ++t) {
      const auto [k, a] = target_of[t];
      weights[size_t(f) * T + t] = p.basis(3 * f + a, k) - p.basis(a, k);
    }
    for (int a = 0; a < 3; ++a) trans[3 * size_t(f) + size_t(a)] = s * (p.mean(3 * f + a) - p.mean(a));
  }
  const int time_acc = bin.floats(times, 1, "SCALAR", true, 0);
  json channels = json::array(), samplers = json::array();
  samplers.push_back({{"input", time_acc}, {"output", bin.floats(trans, 3, "VEC3", false, 0)}, {"interpolation", "LINEAR"}});
  channels.push_back({{"sampler", 0}, {"target", {{"node", 0}, {"path", "translation"}}}});
  if (T > 0) {
    samplers.push_back({{"input", time_acc}, {"output", bin.floats(weights, 1, "SCALAR", false, 0)}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", int(samplers.size()) - 1}, {"target", {{"node", 0}, {"path", "weights"}}}});
  }
  // A stabilised take's head track: the mesh (the face in the model's frame) hangs under a "head" node whose
  // rotation and translation follow the head's motion relative to the first frame, H_k = T_0^-1 T_k, so the
  // model stays upright at the origin and moves as the head moved (an animator's head and face tracks).
  const bool head = c.head_poses.size() == size_t(F) && F > 0;
  if (head) {
    std::vector<float> rot(4 * size_t(F)), pos_h(3 * size_t(F));
    const Eigen::Matrix4d T0i = c.head_poses[0].inverse();
    for (int64_t f = 0; f < F; ++f) {
      const Eigen::Matrix4d H = T0i * c.head_poses[size_t(f)];
      Eigen::Quaterniond q(Eigen::Matrix3d(H.topLeftCorner<3, 3>()));
      q.normalize();
      if (f > 0) {
        const size_t b = 4 * size_t(f - 1);  // x, y, z, w like Eigen's coeffs()
        if (q.coeffs().dot(Eigen::Vector4d(rot[b], rot[b + 1], rot[b + 2], rot[b + 3])) < 0)
          q.coeffs() = -q.coeffs();  // the shorter way round, so LINEAR interpolation does not spin
      }
      rot[4 * size_t(f) + 0] = float(q.x()), rot[4 * size_t(f) + 1] = float(q.y());
      rot[4 * size_t(f) + 2] = float(q.z()), rot[4 * size_t(f) + 3] = float(q.w());
      for (int a = 0; a < 3; ++a) pos_h[3 * size_t(f) + size_t(a)] = s * float(H(a, 3));
    }
    samplers.push_back({{"input", time_acc}, {"output", bin.floats(rot, 4, "VEC4", false, 0)}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", int(samplers.size()) - 1}, {"target", {{"node", 1}, {"path", "rotation"}}}});
    samplers.push_back({{"input", time_acc}, {"output", bin.floats(pos_h, 3, "VEC3", false, 0)}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", int(samplers.size()) - 1}, {"target", {{"node", 1}, {"path", "translation"}}}});
  }
  json prim = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}, {"material", 0}};
  if (T > 0) prim["targets"] = targets;
  json mesh = {{"name", "animation"}, {"primitives", json::array({prim})}};
  if (T > 0) mesh["weights"] = std::vector<float>(T, 0.0f);

  const Eigen::Vector3f d = c.topology.material.diffuse;
  json material = {{"name", c.topology.material.name.empty() ? "material" : c.topology.material.name},
                   {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}},
                   {"doubleSided", true}};
  json gltf = {{"asset", {{"version", "2.0"}, {"generator", "MeshReel"}}}};
  const std::vector<unsigned char> tex = params.embed_texture ? texture_bytes(c.topology.material) : std::vector<unsigned char>{};
  if (!tex.empty() && attributes.contains("TEXCOORD_0")) {
    embed_base_colour(gltf, material, bin, tex);
  } else {
    material["pbrMetallicRoughness"]["baseColorFactor"] = {d.x(), d.y(), d.z(), 1.0f};
  }
  gltf["scene"] = 0;
  gltf["scenes"] = json::array({{{"nodes", {head ? 1 : 0}}}});
  gltf["nodes"] = json::array({{{"mesh", 0}, {"name", "animation"}}});
  if (head) gltf["nodes"].push_back({{"name", "head"}, {"children", {0}}});
  gltf["meshes"] = json::array({mesh});
  gltf["materials"] = json::array({material});
  gltf["accessors"] = bin.accessors;
  gltf["bufferViews"] = bin.views;
  gltf["buffers"] = json::array({{{"byteLength", (bin.data.size() + 3) / 4 * 4}}});
  gltf["animations"] = json::array({{{"name", "animation"}, {"channels", channels}, {"samplers", samplers}}});

  auto bytes = glb_container(gltf, bin.data);
  if (!bytes) return bytes.error();
  GltfExportResult r;
  r.bytes = std::move(bytes).value();
  r.morph_targets = int(T);
  r.vertices = int64_t(S);
  return r;
}

Status write_glb(const std::string& path, const CompressedAnimation& c, const GltfExportParams& params) {
  auto r = export_glb(c, params);
  if (!r) return Error{path + ": " + r.error().message};
  return write_file_atomically(path, [&](std::ostream& out) {
    out.write(r->bytes.data(), std::streamsize(r->bytes.size()));
    return Status::Ok();
  });
}

}  // namespace meshreel

namespace meshreel {

Expected<std::string> export_glb_mesh(const Mesh& mesh, const GlbMeshParams& params) {
  if (mesh.F.rows() == 0) return Error{"glTF export: the mesh has no triangles"};
  const SeamSplit split = split_seams(mesh);
  const size_t S = split.source_vertex.size();
  const float s = float(params.file_units_per_mm);
  Bin bin;
  std::vector<float> pos(3 * S);
  for (size_t i = 0; i < S; ++i) {
    for (int a = 0; a < 3; ++a) pos[3 * i + size_t(a)] = s * mesh.V(split.source_vertex[i], a);
  }
  json attributes = {{"POSITION", bin.floats(pos, 3, "VEC3", true)}};
  if (mesh.has_normals()) {
    std::vector<float> nrm(3 * S);
    for (size_t i = 0; i < S; ++i) {
      for (int a = 0; a < 3; ++a) nrm[3 * i + size_t(a)] = mesh.N(split.source_vertex[i], a);
    }
    attributes["NORMAL"] = bin.floats(nrm, 3, "VEC3", false);
  }
  const int indices = add_uvs_and_indices(bin, split, attributes);

  json gltf = {{"asset", {{"version", "2.0"}, {"generator", "MeshReel"}}}};
  const Eigen::Vector3f d = mesh.material.diffuse;
  json material = {{"name", mesh.material.name.empty() ? "material" : mesh.material.name},
                   {"pbrMetallicRoughness", {{"metallicFactor", 0.0}, {"roughnessFactor", 1.0}}}};
  const std::vector<unsigned char> tex = params.embed_texture ? texture_bytes(mesh.material) : std::vector<unsigned char>{};
  if (!tex.empty() && attributes.contains("TEXCOORD_0")) {
    embed_base_colour(gltf, material, bin, tex);
  } else {
    material["pbrMetallicRoughness"]["baseColorFactor"] = {d.x(), d.y(), d.z(), 1.0f};
  }
  json prim = {{"attributes", attributes}, {"indices", indices}, {"mode", 4}, {"material", 0}};
  gltf["scene"] = 0;
  gltf["scenes"] = json::array({{{"nodes", {0}}}});
  gltf["nodes"] = json::array({{{"mesh", 0}, {"name", "mesh"}}});
  gltf["meshes"] = json::array({{{"name", "mesh"}, {"primitives", json::array({prim})}}});
  gltf["materials"] = json::array({material});
  gltf["accessors"] = bin.accessors;
  gltf["bufferViews"] = bin.views;
  gltf["buffers"] = json::array({{{"byteLength", (bin.data.size() + 3) / 4 * 4}}});
  return glb_container(gltf, bin.data);
}

Status write_glb_mesh(const std::string& path, const Mesh& mesh, const GlbMeshParams& params) {
  auto bytes = export_glb_mesh(mesh, params);
  if (!bytes) return Error{path + ": " + bytes.error().message};
  return write_file_atomically(path, [&](std::ostream& out) {
    out.write(bytes->data(), std::streamsize(bytes->size()));
    return Status::Ok();
  });
}

}  // namespace meshreel
