#include "meshreel/io/mesh_report.h"

#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>

namespace meshreel {

namespace {

std::string fmt3(const Eigen::Vector3f& v, double scale) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.4g %.4g %.4g", v.x() * scale, v.y() * scale, v.z() * scale);
  return buf;
}

}  // namespace

std::string describe_import(const ImportedMesh& im, int indent) {
  const Mesh& m = im.mesh;
  const std::string pad(size_t(indent), ' ');
  const AlignedBox3 box = bounding_box(m.V);
  const double to_file = 1.0 / mm_per_unit(im.file_unit);
  const char* u = unit_name(im.file_unit);
  std::ostringstream s;
  s << pad << "kind        " << format_name(im.format) << (m.num_faces() ? " triangle mesh" : " point set") << "\n";
  s << pad << "vertices    " << m.num_vertices() << "\n";
  s << pad << "faces       " << m.num_faces() << " triangles";
  if (m.source_polygon_count != m.num_faces()) s << " (from " << m.source_polygon_count << " polygons)";
  s << "\n";
  s << pad << "UVs         " << (m.has_uvs() ? std::to_string(m.UV.rows()) : std::string("none")) << "\n";
  s << pad << "normals     " << (m.has_normals() ? "yes" : "no") << "\n";
  s << pad << "colours     " << (m.has_colors() ? "yes" : "no") << "\n";
  if (m.has_scalar()) s << pad << "confidence  yes (per-vertex scalar)\n";
  if (!m.material.texture_path.empty() || !m.material.texture_data.empty()) {
    s << pad << "texture     "
      << (m.material.texture_path.empty() ? "embedded (" + std::to_string(m.material.texture_data.size()) + " bytes)"
                                          : m.material.texture_path)
      << "\n";
  }
  s << pad << "unit        " << u
    << (im.unit_was_guessed ? " (guessed from the bounding box; override with --units)" : " (given)") << "\n";
  s << pad << "bbox min    " << fmt3(box.min, to_file) << " " << u << "\n";
  s << pad << "bbox max    " << fmt3(box.max, to_file) << " " << u << "\n";
  s << pad << "size        " << fmt3(box.size(), to_file) << " " << u << "  (" << fmt3(box.size(), 1.0) << " mm)\n";
  return s.str();
}

std::string describe_import_json(const std::string& path, const ImportedMesh& im) {
  const Mesh& m = im.mesh;
  const AlignedBox3 box = bounding_box(m.V);
  const double to_file = 1.0 / mm_per_unit(im.file_unit);
  auto arr = [](const Eigen::Vector3f& v, double s) { return nlohmann::json::array({v.x() * s, v.y() * s, v.z() * s}); };
  nlohmann::json j = {
      {"file", path},
      {"kind", format_name(im.format)},
      {"vertices", m.num_vertices()},
      {"triangles", m.num_faces()},
      {"polygons", m.source_polygon_count},
      {"uvs", m.has_uvs() ? m.UV.rows() : 0},
      {"normals", m.has_normals()},
      {"colours", m.has_colors()},
      {"unit", unit_name(im.file_unit)},
      {"unit_guessed", im.unit_was_guessed},
      {"bbox_min", arr(box.min, to_file)},
      {"bbox_max", arr(box.max, to_file)},
      {"size", arr(box.size(), to_file)},
      {"size_mm", arr(box.size(), 1.0)},
  };
  return j.dump();
}

}  // namespace meshreel
