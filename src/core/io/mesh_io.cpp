#include "meshreel/io/mesh_io.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "meshreel/gltf_export.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/gltf.h"
#include "meshreel/io/obj.h"
#include "meshreel/io/ply.h"

namespace meshreel {

MeshFormat format_from_path(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  if (ext == ".obj") return MeshFormat::Obj;
  if (ext == ".ply") return MeshFormat::Ply;
  if (ext == ".gltf" || ext == ".glb") return MeshFormat::Gltf;
  return MeshFormat::Unknown;
}

const char* format_name(MeshFormat format) {
  switch (format) {
    case MeshFormat::Obj: return "OBJ";
    case MeshFormat::Ply: return "PLY";
    case MeshFormat::Gltf: return "glTF";
    case MeshFormat::Unknown: break;
  }
  return "unknown";
}

bool file_in_depth_camera_frame(const std::string& path) {
  // The writers put the marker within the first few lines; a bounded read keeps this cheap on big files.
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::string line;
  for (int i = 0; i < 16 && std::getline(in, line); ++i) {
    if (line.find(kDepthCameraFrameMarker) != std::string::npos) return true;
    if (line.rfind("end_header", 0) == 0) break;
  }
  return false;
}

Expected<ImportedMesh> read_mesh(const std::string& path, const ReadMeshParams& params) {
  ImportedMesh out;
  out.format = format_from_path(path);
  Expected<Mesh> mesh = Error{""};
  switch (out.format) {
    case MeshFormat::Obj: {
      ObjReadParams p;
      p.progress = params.progress;
      mesh = read_obj(path, p);
      break;
    }
    case MeshFormat::Ply: mesh = read_ply(path, params.progress); break;
    case MeshFormat::Gltf: mesh = read_gltf(path); break;
    case MeshFormat::Unknown:
      return Error{path + ": unknown file type (expected .obj, .ply, .gltf or .glb)"};
  }
  if (!mesh) return mesh.error();
  if (!report(params.progress, 1.0, "read")) return Error{path + ": reading cancelled"};
  out.mesh = std::move(mesh).value();
  out.depth_camera_frame = out.format != MeshFormat::Gltf && file_in_depth_camera_frame(path);
  const std::string problem = validate_mesh(out.mesh);
  if (!problem.empty()) return Error{path + ": " + problem};
  out.guess = guess_unit(bounding_box(out.mesh.V).largest_extent());
  out.unit_was_guessed = !params.units.has_value();
  out.file_unit = params.units.value_or(out.guess.unit);
  const double s = mm_per_unit(out.file_unit);
  if (s != 1.0) scale_mesh(out.mesh, s);
  return out;
}

Status write_mesh(const std::string& path, const Mesh& mesh, const WriteMeshParams& params) {
  const MeshFormat format = format_from_path(path);
  if (format == MeshFormat::Gltf) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext != ".glb") return Error{path + ": glTF is written as .glb only"};
    GlbMeshParams p;
    p.file_units_per_mm = 1.0 / mm_per_unit(params.units);
    return write_glb_mesh(path, mesh, p);
  }
  if (format != MeshFormat::Obj && format != MeshFormat::Ply) {
    return Error{path + ": can only write .obj, .ply or .glb here"};
  }
  const double s = 1.0 / mm_per_unit(params.units);
  const Mesh* to_write = &mesh;
  Mesh scaled;
  if (s != 1.0) {
    scaled = mesh;
    scale_mesh(scaled, s);
    to_write = &scaled;
  }
  if (format == MeshFormat::Obj) {
    ObjWriteParams p;
    if (params.depth_camera_frame) p.header_comment = kDepthCameraFrameMarker;
    if (!mesh.material.texture_path.empty()) {
      p.mtl_name = std::filesystem::path(path).stem().string() + ".mtl";
    }
    return write_obj(path, *to_write, p);
  }
  PlyWriteParams p;
  if (params.depth_camera_frame) p.header_comment = kDepthCameraFrameMarker;
  p.format = params.ply_ascii ? PlyFormat::Ascii : PlyFormat::BinaryLittleEndian;
  return write_ply(path, *to_write, p);
}

namespace {

std::string image_extension(const std::vector<unsigned char>& b) {
  if (b.size() >= 4 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return ".png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8) return ".jpg";
  return ".img";
}

}  // namespace

Expected<std::string> place_texture_beside(Mesh& mesh, const std::string& out) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::absolute(out).parent_path();
  std::vector<unsigned char> bytes = mesh.material.texture_data;
  fs::path target;
  if (!bytes.empty()) {
    target = dir / (fs::path(out).stem().string() + "_texture" + image_extension(bytes));
  } else if (!mesh.material.texture_path.empty()) {
    const fs::path src = fs::absolute(mesh.material.texture_path);
    target = dir / src.filename();
    std::error_code ec;
    if (fs::equivalent(src, target, ec)) {
      mesh.material.texture_path = target.string();
      return target.string();
    }
    auto read = read_file_bytes(src.string(), size_t(1) << 30);
    if (!read) return read.error();
    bytes.assign(read->begin(), read->end());
  } else {
    return std::string();
  }
  Status st = write_file_atomically(target.string(), [&](std::ostream& os) -> Status {
    os.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    return Status::Ok();
  });
  if (!st) return st.error();
  mesh.material.texture_path = target.string();
  mesh.material.texture_data.clear();
  return target.string();
}

}  // namespace meshreel
