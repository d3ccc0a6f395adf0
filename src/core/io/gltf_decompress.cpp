// Compressed glTF geometry, undone at load time so that the accessor readers only ever see plain data:
//  - EXT_meshopt_compression (Khronos glTF repository, extensions/2.0/Vendor/EXT_meshopt_compression):
//    buffer views coded with meshoptimizer's attribute, triangle and index codecs (Appendix A) and the
//    octahedral, quaternion and exponential filters (Appendix B); decoded by meshoptimizer itself.
//  - KHR_draco_mesh_compression (extensions/2.0/Khronos/KHR_draco_mesh_compression): a whole primitive as
//    one Draco bitstream; decoded by Google's Draco library.
// Debian's tinygltf 2.7 is built without Draco and knows nothing of meshopt, and it rejects both kinds of
// file before any of our code runs (a fallback buffer without data fails its size check; an index accessor
// without a bufferView fails its target check). So the JSON is read and patched first
// (prepare_compressed_json), and the model is decoded after tinygltf has parsed it (decompress).
#include <draco/compression/decode.h>
#include <meshoptimizer.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>

#include "io/gltf_internal.h"

namespace meshreel::gltf {

namespace {

using json = nlohmann::json;

// Upper bounds on decoded bytes per compressed byte, from the bitstreams of EXT_meshopt_compression's
// Appendix A: an attribute byte lane spends at least 2 header bits on each group of 16 bytes (64:1), a
// triangle costs at least one code byte (12 bytes of 32-bit indices), an index at least one byte (4 bytes).
// Twice those: a count that no real stream could produce is refused before its output is allocated.
constexpr uint64_t kMaxRatioAttributes = 128, kMaxRatioTriangles = 24, kMaxRatioIndices = 8;

const json* member(const json& o, const char* key) {
  if (!o.is_object()) return nullptr;
  auto it = o.find(key);
  return it == o.end() ? nullptr : &*it;
}

const json* extension(const json& o, const char* name) {
  const json* ext = member(o, "extensions");
  return ext ? member(*ext, name) : nullptr;
}

// A JSON non-negative integer (writers sometimes print 3 as 3.0).
bool as_uint(const json& v, uint64_t* out) {
  if (v.is_number_unsigned()) {
    *out = v.get<uint64_t>();
    return true;
  }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d >= 0 && d <= 9007199254740992.0 && std::floor(d) == d) {
      *out = uint64_t(d);
      return true;
    }
  }
  return false;
}

// Member `key` of `o` as a non-negative integer. Returns false and says why in *err when it is missing (and
// required) or not such a number.
bool get_uint(const json& o, const char* key, bool required, uint64_t* out, std::string* err) {
  const json* v = member(o, key);
  if (!v) {
    if (required) *err = std::string("has no ") + key;
    return !required;
  }
  if (as_uint(*v, out)) return true;
  *err = std::string(key) + " is not a non-negative integer";
  return false;
}

std::optional<MeshoptMode> parse_mode(const std::string& m) {
  if (m == "ATTRIBUTES") return MeshoptMode::Attributes;
  if (m == "TRIANGLES") return MeshoptMode::Triangles;
  if (m == "INDICES") return MeshoptMode::Indices;
  return std::nullopt;
}

std::optional<MeshoptFilter> parse_filter(const std::string& f) {
  if (f == "NONE") return MeshoptFilter::None;
  if (f == "OCTAHEDRAL") return MeshoptFilter::Octahedral;
  if (f == "QUATERNION") return MeshoptFilter::Quaternion;
  if (f == "EXPONENTIAL") return MeshoptFilter::Exponential;
  return std::nullopt;
}

Expected<MeshoptView> parse_meshopt_view(const json& ext, size_t view_index, const std::string& path) {
  const std::string where =
      path + ": bufferView " + std::to_string(view_index) + ": EXT_meshopt_compression: ";
  MeshoptView mv;
  mv.view = view_index;
  std::string err;
  uint64_t buffer = 0;
  if (!ext.is_object()) return Error{where + "is not an object"};
  if (!get_uint(ext, "buffer", true, &buffer, &err) ||
      !get_uint(ext, "byteOffset", false, &mv.byte_offset, &err) ||
      !get_uint(ext, "byteLength", true, &mv.byte_length, &err) ||
      !get_uint(ext, "byteStride", true, &mv.byte_stride, &err) ||
      !get_uint(ext, "count", true, &mv.count, &err)) {
    return Error{where + err};
  }
  mv.source_buffer = size_t(buffer);
  const json* mode = member(ext, "mode");
  if (!mode || !mode->is_string()) return Error{where + "has no mode"};
  const std::string m = mode->get<std::string>();
  const auto parsed_mode = parse_mode(m);
  if (!parsed_mode) return Error{where + "unknown mode '" + m + "'"};
  mv.mode = *parsed_mode;
  std::string f = "NONE";
  if (const json* filter = member(ext, "filter")) {
    if (!filter->is_string()) return Error{where + "filter is not a string"};
    f = filter->get<std::string>();
  }
  const auto parsed_filter = parse_filter(f);
  if (!parsed_filter) return Error{where + "unknown filter '" + f + "'"};
  mv.filter = *parsed_filter;

  // The extension's validity rules. meshoptimizer asserts the same preconditions, so a file breaking them
  // must be stopped here rather than abort the process.
  const uint64_t s = mv.byte_stride;
  if (mv.mode == MeshoptMode::Attributes) {
    if (s == 0 || s > 256 || s % 4 != 0) {
      return Error{where + "ATTRIBUTES byteStride " + std::to_string(s) + " is not a multiple of 4 in [4, 256]"};
    }
  } else {
    if (s != 2 && s != 4) return Error{where + m + " byteStride " + std::to_string(s) + " is not 2 or 4"};
    if (mv.filter != MeshoptFilter::None) return Error{where + "filter " + f + " is only allowed with ATTRIBUTES"};
    if (mv.mode == MeshoptMode::Triangles && mv.count % 3 != 0) {
      return Error{where + "TRIANGLES count " + std::to_string(mv.count) + " is not a multiple of 3"};
    }
  }
  if (mv.filter == MeshoptFilter::Octahedral && s != 4 && s != 8) {
    return Error{where + "OCTAHEDRAL needs byteStride 4 or 8"};
  }
  if (mv.filter == MeshoptFilter::Quaternion && s != 8) return Error{where + "QUATERNION needs byteStride 8"};

  const uint64_t ratio = mv.mode == MeshoptMode::Attributes  ? kMaxRatioAttributes
                         : mv.mode == MeshoptMode::Triangles ? kMaxRatioTriangles
                                                             : kMaxRatioIndices;
  if (mv.count > std::numeric_limits<uint64_t>::max() / s || mv.count * s / ratio > mv.byte_length) {
    return Error{where + std::to_string(mv.count) + " elements of " + std::to_string(s) +
                 " bytes cannot come from " + std::to_string(mv.byte_length) + " compressed bytes"};
  }
  return mv;
}

Expected<DracoPrimitive> parse_draco_primitive(const json& ext, size_t mesh, size_t prim,
                                               const std::string& path) {
  const std::string where = path + ": mesh " + std::to_string(mesh) + " primitive " + std::to_string(prim) +
                            ": KHR_draco_mesh_compression: ";
  DracoPrimitive dp;
  dp.mesh = mesh;
  dp.primitive = prim;
  std::string err;
  uint64_t view = 0;
  if (!get_uint(ext, "bufferView", true, &view, &err)) return Error{where + err};
  dp.buffer_view = size_t(view);
  const json* attributes = member(ext, "attributes");
  if (!attributes || !attributes->is_object()) return Error{where + "has no attributes object"};
  for (auto it = attributes->begin(); it != attributes->end(); ++it) {
    uint64_t id = 0;
    if (!as_uint(it.value(), &id) || id > std::numeric_limits<uint32_t>::max()) {
      return Error{where + "attribute " + it.key() + " has no valid Draco id"};
    }
    dp.attributes.emplace_back(it.key(), uint32_t(id));
  }
  return dp;
}

// Appends `bytes` as a buffer of its own with one buffer view covering it; returns the view's index.
int add_view(tinygltf::Model& model, std::vector<unsigned char> bytes) {
  tinygltf::Buffer buffer;
  buffer.data = std::move(bytes);
  tinygltf::BufferView view;
  view.buffer = int(model.buffers.size());
  view.byteOffset = 0;
  view.byteLength = buffer.data.size();
  model.buffers.push_back(std::move(buffer));
  model.bufferViews.push_back(view);
  return int(model.bufferViews.size() - 1);
}

int add_accessor(tinygltf::Model& model, int view, int component_type, int type, size_t count) {
  tinygltf::Accessor acc;
  acc.bufferView = view;
  acc.byteOffset = 0;
  acc.componentType = component_type;
  acc.type = type;
  acc.count = count;
  acc.normalized = false;
  model.accessors.push_back(acc);
  return int(model.accessors.size() - 1);
}

Status decode_meshopt(tinygltf::Model& model, const MeshoptView& mv, const std::string& path) {
  const std::string where = path + ": bufferView " + std::to_string(mv.view) + ": EXT_meshopt_compression: ";
  if (mv.view >= model.bufferViews.size()) return Error{where + "no such bufferView"};
  if (mv.source_buffer >= model.buffers.size()) {
    return Error{where + "buffer " + std::to_string(mv.source_buffer) + " does not exist"};
  }
  const std::vector<unsigned char>& src = model.buffers[mv.source_buffer].data;
  if (mv.byte_offset > src.size() || mv.byte_length > src.size() - mv.byte_offset) {
    return Error{where + "compressed bytes " + std::to_string(mv.byte_offset) + " to " +
                 std::to_string(mv.byte_offset + mv.byte_length) + " reach past the end of buffer " +
                 std::to_string(mv.source_buffer) + " (" + std::to_string(src.size()) +
                 " bytes): truncated?"};
  }
  tinygltf::BufferView& view = model.bufferViews[mv.view];
  const uint64_t size = mv.count * mv.byte_stride;  // no overflow: checked with the ratio
  if (view.byteLength != size) {
    return Error{where + std::to_string(mv.count) + " elements of " + std::to_string(mv.byte_stride) +
                 " bytes do not fill the bufferView's " + std::to_string(view.byteLength) + " bytes"};
  }
  if (view.byteStride != 0 && view.byteStride != mv.byte_stride) {
    return Error{where + "byteStride " + std::to_string(mv.byte_stride) + " differs from the bufferView's " +
                 std::to_string(view.byteStride)};
  }
  std::vector<unsigned char> out(static_cast<size_t>(size));
  if (mv.count > 0) {
    const unsigned char* data = src.data() + mv.byte_offset;
    const size_t n = size_t(mv.count), stride = size_t(mv.byte_stride), len = size_t(mv.byte_length);
    int rc = 0;
    switch (mv.mode) {
      case MeshoptMode::Attributes:
        rc = meshopt_decodeVertexBuffer(out.data(), n, stride, data, len);
        break;
      case MeshoptMode::Triangles:
        rc = meshopt_decodeIndexBuffer(out.data(), n, stride, data, len);
        break;
      case MeshoptMode::Indices:
        rc = meshopt_decodeIndexSequence(out.data(), n, stride, data, len);
        break;
    }
    if (rc != 0) {
      return Error{where + "meshoptimizer cannot decode the " + std::to_string(len) +
                   " compressed bytes (error " + std::to_string(rc) + "): the data is truncated or corrupt"};
    }
    switch (mv.filter) {
      case MeshoptFilter::None:
        break;
      case MeshoptFilter::Octahedral:
        meshopt_decodeFilterOct(out.data(), n, stride);
        break;
      case MeshoptFilter::Quaternion:
        meshopt_decodeFilterQuat(out.data(), n, stride);
        break;
      case MeshoptFilter::Exponential:
        meshopt_decodeFilterExp(out.data(), n, stride);
        break;
    }
  }
  // The decoded bytes get a buffer of their own; the view keeps its layout (the extension says the parent
  // bufferView describes the decoded data), so every accessor on it reads as if it had never been compressed.
  tinygltf::Buffer decoded;
  decoded.data = std::move(out);
  view.buffer = int(model.buffers.size());
  view.byteOffset = 0;
  model.buffers.push_back(std::move(decoded));
  return Status::Ok();
}

bool is_integral(draco::DataType t) {
  switch (t) {
    case draco::DT_INT8:
    case draco::DT_UINT8:
    case draco::DT_INT16:
    case draco::DT_UINT16:
    case draco::DT_INT32:
    case draco::DT_UINT32:
      return true;
    default:
      return false;
  }
}

// glTF 2.0's decoding of normalised integers: c / max, and at least -1 for signed types.
float normalise(float x, draco::DataType t) {
  switch (t) {
    case draco::DT_INT8:
      return std::max(x / 127.0f, -1.0f);
    case draco::DT_UINT8:
      return x / 255.0f;
    case draco::DT_INT16:
      return std::max(x / 32767.0f, -1.0f);
    case draco::DT_UINT16:
      return x / 65535.0f;
    default:
      return x;
  }
}

Status decode_draco(tinygltf::Model& model, const DracoPrimitive& dp, const std::string& path) {
  const std::string where = path + ": mesh " + std::to_string(dp.mesh) + " primitive " +
                            std::to_string(dp.primitive) + ": KHR_draco_mesh_compression: ";
  if (dp.mesh >= model.meshes.size() || dp.primitive >= model.meshes[dp.mesh].primitives.size()) {
    return Error{where + "no such primitive"};
  }
  {
    const tinygltf::Primitive& prim = model.meshes[dp.mesh].primitives[dp.primitive];
    // Draco holds triangle meshes and point clouds; the readers use triangles only.
    if (prim.mode != TINYGLTF_MODE_TRIANGLES && prim.mode != -1) return Status::Ok();
  }
  if (dp.buffer_view >= model.bufferViews.size()) {
    return Error{where + "bufferView " + std::to_string(dp.buffer_view) + " does not exist"};
  }
  const tinygltf::BufferView& view = model.bufferViews[dp.buffer_view];
  if (view.buffer < 0 || size_t(view.buffer) >= model.buffers.size())
    return Error{where + "bufferView has no buffer"};
  const std::vector<unsigned char>& buf = model.buffers[size_t(view.buffer)].data;
  if (view.byteOffset > buf.size() || view.byteLength > buf.size() - view.byteOffset) {
    return Error{where + "bufferView " + std::to_string(dp.buffer_view) +
                 " reaches past the end of its buffer (" + std::to_string(buf.size()) +
                 " bytes): truncated?"};
  }

  std::unique_ptr<draco::Mesh> mesh;
  try {
    draco::DecoderBuffer in;
    in.Init(reinterpret_cast<const char*>(buf.data() + view.byteOffset), view.byteLength);
    draco::Decoder decoder;
    auto decoded = decoder.DecodeMeshFromBuffer(&in);
    if (!decoded.ok()) {
      return Error{where + "Draco cannot decode the " + std::to_string(view.byteLength) +
                   " bytes of bufferView " + std::to_string(dp.buffer_view) + ": " +
                   decoded.status().error_msg_string()};
    }
    mesh = std::move(decoded).value();
  } catch (const std::exception& e) {  // std::bad_alloc from a hostile count inside the bitstream
    return Error{where + "Draco failed: " + e.what()};
  }
  if (!mesh) return Error{where + "Draco returned no mesh"};
  const size_t num_points = mesh->num_points();

  // Decoded attributes and indices go into new accessors; the primitive's old ones (count and type only,
  // no data) are left for anything else that refers to them.
  std::vector<std::pair<std::string, int>> replaced;
  for (const auto& [semantic, id] : dp.attributes) {
    auto it = model.meshes[dp.mesh].primitives[dp.primitive].attributes.find(semantic);
    if (it == model.meshes[dp.mesh].primitives[dp.primitive].attributes.end()) continue;
    if (it->second < 0 || size_t(it->second) >= model.accessors.size()) {
      return Error{where + semantic + " accessor " + std::to_string(it->second) + " does not exist"};
    }
    const tinygltf::Accessor acc = model.accessors[size_t(it->second)];
    const int nc = tinygltf::GetNumComponentsInType(uint32_t(acc.type));
    if (nc <= 0 || nc > 16) return Error{where + semantic + " accessor has an unsupported type"};
    const draco::PointAttribute* att = mesh->GetAttributeByUniqueId(id);
    if (!att)
      return Error{where + semantic + ": the Draco stream has no attribute with id " + std::to_string(id)};
    const bool gltf_normalises = acc.normalized && !att->normalized() && is_integral(att->data_type());
    std::vector<unsigned char> bytes(num_points * size_t(nc) * sizeof(float));
    std::array<float, 16> value{};
    for (size_t i = 0; i < num_points; ++i) {
      const draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(uint32_t(i)));
      if (avi.value() >= att->size() || !att->ConvertValue<float>(avi, int8_t(nc), value.data())) {
        return Error{where + semantic + ": point " + std::to_string(i) + " has no valid value"};
      }
      for (int c = 0; c < nc; ++c) {
        if (gltf_normalises) value[size_t(c)] = normalise(value[size_t(c)], att->data_type());
        if (!std::isfinite(value[size_t(c)])) {
          return Error{where + semantic + ": point " + std::to_string(i) + " is NaN or infinite"};
        }
      }
      std::memcpy(bytes.data() + i * size_t(nc) * sizeof(float), value.data(), size_t(nc) * sizeof(float));
    }
    const int v = add_view(model, std::move(bytes));
    replaced.emplace_back(semantic,
                          add_accessor(model, v, TINYGLTF_COMPONENT_TYPE_FLOAT, acc.type, num_points));
  }

  const size_t num_faces = mesh->num_faces();
  std::vector<unsigned char> bytes(num_faces * 3 * sizeof(uint32_t));
  for (size_t f = 0; f < num_faces; ++f) {
    const draco::Mesh::Face& face = mesh->face(draco::FaceIndex(uint32_t(f)));
    for (int k = 0; k < 3; ++k) {
      const uint32_t p = face[k].value();
      if (p >= num_points) {
        return Error{where + "face " + std::to_string(f) + " refers to point " + std::to_string(p) + " of " +
                     std::to_string(num_points)};
      }
      std::memcpy(bytes.data() + (f * 3 + size_t(k)) * sizeof(uint32_t), &p, sizeof(uint32_t));
    }
  }
  const int iv = add_view(model, std::move(bytes));
  const int indices =
      add_accessor(model, iv, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT, TINYGLTF_TYPE_SCALAR, num_faces * 3);

  tinygltf::Primitive& prim = model.meshes[dp.mesh].primitives[dp.primitive];
  for (const auto& [semantic, acc] : replaced) prim.attributes[semantic] = acc;
  prim.indices = indices;
  return Status::Ok();
}

}  // namespace

Status check_required_extensions(const std::vector<std::string>& required, const std::string& path) {
  for (const std::string& name : required) {
    if (std::find(std::begin(kSupportedExtensions), std::end(kSupportedExtensions), name) !=
        std::end(kSupportedExtensions)) {
      continue;
    }
    std::string known;
    for (std::string_view k : kSupportedExtensions) known += (known.empty() ? "" : ", ") + std::string(k);
    return Error{path + ": requires the glTF extension '" + name +
                 "', which MeshReel cannot read (it reads " + known + ")"};
  }
  return Status::Ok();
}

Expected<std::string> prepare_compressed_json(std::string_view text, bool glb, CompressionPlan* plan,
                                              const std::string& path) {
  *plan = CompressionPlan{};
  // A cheap look first: most files mention none of these, and need no second JSON parse.
  if (text.find("EXT_meshopt_compression") == std::string_view::npos &&
      text.find("KHR_draco_mesh_compression") == std::string_view::npos &&
      text.find("extensionsRequired") == std::string_view::npos) {
    return std::string();
  }
  // GLB writers pad the JSON chunk with spaces, some (against the spec) with NULs, which nlohmann refuses.
  while (!text.empty() && (text.back() == '\0' || std::isspace(static_cast<unsigned char>(text.back())))) {
    text.remove_suffix(1);
  }
  json doc = json::parse(text.begin(), text.end(), nullptr, /*allow_exceptions=*/false);
  // Broken JSON goes to tinygltf as it is, which reports the syntax error with its position.
  if (doc.is_discarded() || !doc.is_object()) return std::string();

  if (const json* req = member(doc, "extensionsRequired"); req && req->is_array()) {
    std::vector<std::string> names;
    for (const json& n : *req) {
      if (n.is_string()) names.push_back(n.get<std::string>());
    }
    if (Status st = check_required_extensions(names, path); !st) return st.error();
  }

  bool changed = false;
  json* views = doc.contains("bufferViews") && doc["bufferViews"].is_array() ? &doc["bufferViews"] : nullptr;
  json* buffers = doc.contains("buffers") && doc["buffers"].is_array() ? &doc["buffers"] : nullptr;
  std::set<size_t> meshopt_sources;
  if (views) {
    for (size_t i = 0; i < views->size(); ++i) {
      const json* ext = extension((*views)[i], "EXT_meshopt_compression");
      if (!ext) continue;
      auto mv = parse_meshopt_view(*ext, i, path);
      if (!mv) return mv.error();
      meshopt_sources.insert(mv->source_buffer);
      plan->meshopt.push_back(*mv);
    }
  }

  // Fallback buffers: their bytes are never needed once the views are decoded, and without a uri (or with a
  // fallback file that was not shipped) tinygltf cannot load them. The extension's "fallback": true marks
  // them; unmarked, a buffer without a uri that only compressed views use is one too (except a GLB's first
  // buffer, which is its BIN chunk). tinygltf refuses an empty data: URI, hence one byte.
  if (buffers && !plan->meshopt.empty()) {
    std::vector<int> users(buffers->size(), 0), compressed_users(buffers->size(), 0);
    for (size_t i = 0; views && i < views->size(); ++i) {
      uint64_t b = 0;
      std::string err;
      if (!get_uint((*views)[i], "buffer", true, &b, &err) || b >= buffers->size()) continue;
      ++users[size_t(b)];
      if (extension((*views)[i], "EXT_meshopt_compression")) ++compressed_users[size_t(b)];
    }
    for (size_t b = 0; b < buffers->size(); ++b) {
      json& buffer = (*buffers)[b];
      if (!buffer.is_object() || meshopt_sources.count(b)) continue;
      const json* ext = extension(buffer, "EXT_meshopt_compression");
      const json* fallback = ext ? member(*ext, "fallback") : nullptr;
      const bool marked = fallback && fallback->is_boolean() && fallback->get<bool>();
      const bool unmarked =
          !member(buffer, "uri") && !(glb && b == 0) && users[b] > 0 && users[b] == compressed_users[b];
      if (!marked && !unmarked) continue;
      buffer["uri"] = "data:application/octet-stream;base64,AA==";
      buffer["byteLength"] = 1;
      plan->placeholder_buffers.push_back(b);
      changed = true;
    }
  }

  if (json* meshes = doc.contains("meshes") && doc["meshes"].is_array() ? &doc["meshes"] : nullptr) {
    json* accessors = doc.contains("accessors") && doc["accessors"].is_array() ? &doc["accessors"] : nullptr;
    for (size_t m = 0; m < meshes->size(); ++m) {
      json* prims = (*meshes)[m].is_object() && (*meshes)[m].contains("primitives")
                        ? &(*meshes)[m]["primitives"]
                        : nullptr;
      if (!prims || !prims->is_array()) continue;
      for (size_t p = 0; p < prims->size(); ++p) {
        json& prim = (*prims)[p];
        const json* ext = extension(prim, "KHR_draco_mesh_compression");
        if (!ext) continue;
        auto dp = parse_draco_primitive(*ext, m, p, path);
        if (!dp) return dp.error();
        plan->draco.push_back(std::move(*dp));
        // The index accessor of a Draco primitive usually has no bufferView (its data is in the bitstream),
        // which tinygltf rejects; decompress() gives the primitive new indices anyway.
        uint64_t idx = 0;
        std::string err;
        if (get_uint(prim, "indices", true, &idx, &err) && accessors && idx < accessors->size() &&
            !member((*accessors)[size_t(idx)], "bufferView")) {
          prim.erase("indices");
          changed = true;
        }
      }
    }
  }
  return changed ? doc.dump() : std::string();
}

Status decompress(tinygltf::Model& model, const CompressionPlan& plan, const std::string& path) {
  // A view or primitive with an extension that the plan missed (JSON that tinygltf read but nlohmann did not)
  // would otherwise be read as the placeholder's or the fallback's bytes.
  for (size_t i = 0; i < model.bufferViews.size(); ++i) {
    if (!model.bufferViews[i].extensions.count("EXT_meshopt_compression")) continue;
    if (std::none_of(plan.meshopt.begin(), plan.meshopt.end(),
                     [&](const MeshoptView& m) { return m.view == i; })) {
      return Error{path + ": bufferView " + std::to_string(i) +
                   ": EXT_meshopt_compression could not be read"};
    }
  }
  for (const MeshoptView& mv : plan.meshopt) {
    if (Status st = decode_meshopt(model, mv, path); !st) return st;
  }
  for (size_t i = 0; i < model.bufferViews.size(); ++i) {
    const int b = model.bufferViews[i].buffer;
    if (std::find(plan.placeholder_buffers.begin(), plan.placeholder_buffers.end(), size_t(b)) !=
        plan.placeholder_buffers.end()) {
      return Error{path + ": bufferView " + std::to_string(i) + " is not compressed but uses buffer " +
                   std::to_string(b) + ", an EXT_meshopt_compression fallback buffer that holds no data"};
    }
  }
  for (size_t m = 0; m < model.meshes.size(); ++m) {
    for (size_t p = 0; p < model.meshes[m].primitives.size(); ++p) {
      if (!model.meshes[m].primitives[p].extensions.count("KHR_draco_mesh_compression")) continue;
      if (std::none_of(plan.draco.begin(), plan.draco.end(),
                       [&](const DracoPrimitive& d) { return d.mesh == m && d.primitive == p; })) {
        return Error{path + ": mesh " + std::to_string(m) + " primitive " + std::to_string(p) +
                     ": KHR_draco_mesh_compression could not be read"};
      }
    }
  }
  for (const DracoPrimitive& dp : plan.draco) {
    if (Status st = decode_draco(model, dp, path); !st) return st;
  }
  return Status::Ok();
}

}  // namespace meshreel::gltf
