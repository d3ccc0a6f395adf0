// GPU copy of one Mesh or PointCloud: a VAO with one buffer per attribute. Attributes live in separate
// buffers (not interleaved) so that playback can replace positions and normals with glBufferSubData and
// leave UVs, scalars and colours alone.
//
// Meshes with UVs are drawn through meshreel::split_seams: one GPU vertex per (vertex, uv) pair, because
// GL has a single index per vertex. `source_vertex` keeps the map so update_positions() can gather.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "meshreel/mesh.h"
#include "meshreel/point_cloud.h"
#include "meshreel/types.h"

namespace meshreel::render {

class GpuMesh {
 public:
  GpuMesh() = default;
  ~GpuMesh();
  GpuMesh(const GpuMesh&) = delete;
  GpuMesh& operator=(const GpuMesh&) = delete;

  // Full upload (topology and every attribute). Normals come from the mesh or, when it has none,
  // from meshreel::vertex_normals. Needs a current GL context.
  void upload(const Mesh& mesh);
  void upload(const PointCloud& cloud);
  // Replaces positions only, for animation playback. V must have the vertex count of the last upload's
  // source; normals are recomputed from the last topology unless N is given (#V x 3).
  void update_positions(const MatrixX3f& V, const MatrixX3f* N = nullptr);

  // Replaces the per-vertex scalar (#V, source vertices) and its colour range, e.g. a per-frame error
  // heatmap; clear_scalar() drops a scalar the mesh itself did not have.
  void update_scalar(const VectorXf& Q, float lo, float hi);
  void clear_scalar();

  void draw_triangles() const;
  void draw_points() const;

  bool empty() const { return gpu_vertices_ == 0; }
  bool has_triangles() const { return triangle_count_ > 0; }
  bool has_normals() const { return has_normals_; }
  bool has_uvs() const { return has_uvs_; }
  bool has_scalar() const { return has_scalar_; }
  bool has_colors() const { return has_colors_; }
  float scalar_min() const { return scalar_min_; }
  float scalar_max() const { return scalar_max_; }
  // Identifies the texture: its file path, or "embedded:<size>:<hash>" for encoded bytes in the material.
  const std::string& texture_path() const { return texture_path_; }
  const std::vector<unsigned char>& texture_data() const { return texture_data_; }
  const Eigen::Vector3f& base_color() const { return base_color_; }
  int64_t gpu_vertex_count() const { return gpu_vertices_; }
  int64_t triangle_count() const { return triangle_count_; }

  // What update_positions last showed (an app-chosen key, e.g. frame + 1); 0 after a full upload.
  uint64_t positions_key = 0;
  uint64_t scalar_key = 0;

  // The change counter of the asset this copy was made from; the renderer compares it with the asset's.
  uint64_t revision = 0;

 private:
  void ensure_objects();
  void set_attribute(unsigned location, unsigned& buffer, const float* data, int64_t count, int components);
  void disable_attribute(unsigned location);
  void release();

  unsigned vao_ = 0;
  unsigned position_buffer_ = 0, normal_buffer_ = 0, uv_buffer_ = 0, scalar_buffer_ = 0, color_buffer_ = 0;
  unsigned index_buffer_ = 0, source_buffer_ = 0;
  int64_t gpu_vertices_ = 0;
  int64_t triangle_count_ = 0;
  int64_t source_vertices_ = 0;
  bool own_scalar_ = false;  // the uploaded mesh had Q (update_scalar replaces it until the next upload)
  bool has_normals_ = false, has_uvs_ = false, has_scalar_ = false, has_colors_ = false;
  float scalar_min_ = 0.0f, scalar_max_ = 1.0f;
  std::string texture_path_;
  std::vector<unsigned char> texture_data_;
  Eigen::Vector3f base_color_ = Eigen::Vector3f(0.8f, 0.8f, 0.8f);
  std::vector<int32_t> source_vertex_;  // empty: GPU vertex k is source vertex k
  MatrixX3i source_faces_;              // for recomputing normals in update_positions
};

}  // namespace meshreel::render
