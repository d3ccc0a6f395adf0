#include "meshreel/render/gpu_mesh.h"

#include <algorithm>
#include <functional>
#include <string_view>

#include "gl.h"

namespace meshreel::render {

namespace {

// Attribute locations shared with shaders/surface.vert.
constexpr unsigned kPosition = 0, kNormal = 1, kUv = 2, kScalar = 3, kColor = 4, kSourceVertex = 5;

// Rows of `src` picked by `index` (identity when `index` is empty).
template <class Matrix>
Matrix gather_rows(const Matrix& src, const std::vector<int32_t>& index) {
  if (index.empty()) return src;
  Matrix out(static_cast<Eigen::Index>(index.size()), src.cols());
  for (size_t k = 0; k < index.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = src.row(index[k]);
  return out;
}

VectorXf gather(const VectorXf& src, const std::vector<int32_t>& index) {
  if (index.empty()) return src;
  VectorXf out(static_cast<Eigen::Index>(index.size()));
  for (size_t k = 0; k < index.size(); ++k) out[static_cast<Eigen::Index>(k)] = src[index[k]];
  return out;
}

}  // namespace

GpuMesh::~GpuMesh() { release(); }

void GpuMesh::release() {
  const unsigned buffers[] = {position_buffer_, normal_buffer_, uv_buffer_, scalar_buffer_, color_buffer_,
                              index_buffer_, source_buffer_};
  for (unsigned b : buffers) {
    if (b != 0) glDeleteBuffers(1, &b);
  }
  if (vao_ != 0) glDeleteVertexArrays(1, &vao_);
  vao_ = position_buffer_ = normal_buffer_ = uv_buffer_ = scalar_buffer_ = color_buffer_ = index_buffer_ = 0;
  source_buffer_ = 0;
}

void GpuMesh::ensure_objects() {
  if (vao_ == 0) glGenVertexArrays(1, &vao_);
}

void GpuMesh::set_attribute(unsigned location, unsigned& buffer, const float* data, int64_t count,
                            int components) {
  if (buffer == 0) glGenBuffers(1, &buffer);
  glBindBuffer(GL_ARRAY_BUFFER, buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(count * components * sizeof(float)), data,
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(location);
  glVertexAttribPointer(location, components, GL_FLOAT, GL_FALSE, 0, nullptr);
}

void GpuMesh::disable_attribute(unsigned location) { glDisableVertexAttribArray(location); }

void GpuMesh::upload(const Mesh& mesh) {
  ensure_objects();
  glBindVertexArray(vao_);

  source_vertices_ = mesh.num_vertices();
  source_faces_ = mesh.F;
  has_uvs_ = mesh.has_uvs() && mesh.num_faces() > 0;
  has_scalar_ = mesh.has_scalar();
  has_colors_ = mesh.has_colors();
  texture_path_ = mesh.material.texture_path;
  texture_data_ = mesh.material.texture_data;
  if (!texture_data_.empty()) {
    // Embedded bytes win over a path; the key only has to tell different images apart in the cache.
    const size_t h = std::hash<std::string_view>{}(
        std::string_view(reinterpret_cast<const char*>(texture_data_.data()), texture_data_.size()));
    texture_path_ = "embedded:" + std::to_string(texture_data_.size()) + ":" + std::to_string(h);
  }
  base_color_ = mesh.material.diffuse;

  MatrixX3i faces = mesh.F;
  MatrixX2f uvs;
  source_vertex_.clear();
  if (has_uvs_) {
    SeamSplit split = split_seams(mesh);
    faces = std::move(split.F);
    uvs = std::move(split.UV);
    source_vertex_ = std::move(split.source_vertex);
  }

  const MatrixX3f positions = gather_rows(mesh.V, source_vertex_);
  gpu_vertices_ = positions.rows();
  set_attribute(kPosition, position_buffer_, positions.data(), gpu_vertices_, 3);

  // Faceless meshes are point sets: they get normals only if the file had them (lighting points without
  // a normal would be made up), and the shader falls back to sphere-like sprites.
  has_normals_ = mesh.has_normals() || mesh.num_faces() > 0;
  if (has_normals_) {
    const MatrixX3f normals = gather_rows(mesh.has_normals() ? mesh.N : vertex_normals(mesh.V, mesh.F),
                                          source_vertex_);
    set_attribute(kNormal, normal_buffer_, normals.data(), gpu_vertices_, 3);
  } else {
    disable_attribute(kNormal);
  }
  if (has_uvs_) {
    set_attribute(kUv, uv_buffer_, uvs.data(), gpu_vertices_, 2);
  } else {
    disable_attribute(kUv);
  }
  if (has_scalar_) {
    const VectorXf q = gather(mesh.Q, source_vertex_);
    set_attribute(kScalar, scalar_buffer_, q.data(), gpu_vertices_, 1);
    scalar_min_ = mesh.Q.minCoeff();
    scalar_max_ = mesh.Q.maxCoeff();
  } else {
    disable_attribute(kScalar);
  }
  if (has_colors_) {
    const MatrixX3f colors = gather_rows(mesh.C, source_vertex_);
    set_attribute(kColor, color_buffer_, colors.data(), gpu_vertices_, 3);
  } else {
    disable_attribute(kColor);
  }

  // The source vertex of each GPU vertex: GPU playback reads that vertex's PCA coefficients.
  std::vector<int32_t> source(static_cast<size_t>(gpu_vertices_));
  for (int64_t k = 0; k < gpu_vertices_; ++k) {
    source[static_cast<size_t>(k)] = source_vertex_.empty() ? static_cast<int32_t>(k) : source_vertex_[k];
  }
  if (source_buffer_ == 0) glGenBuffers(1, &source_buffer_);
  glBindBuffer(GL_ARRAY_BUFFER, source_buffer_);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(source.size() * sizeof(int32_t)), source.data(),
               GL_STATIC_DRAW);
  glEnableVertexAttribArray(kSourceVertex);
  glVertexAttribIPointer(kSourceVertex, 1, GL_INT, 0, nullptr);
  own_scalar_ = has_scalar_;

  triangle_count_ = faces.rows();
  if (index_buffer_ == 0) glGenBuffers(1, &index_buffer_);
  glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, index_buffer_);  // recorded in the VAO
  glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(faces.size() * sizeof(int32_t)), faces.data(),
               GL_STATIC_DRAW);
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void GpuMesh::upload(const PointCloud& cloud) {
  Mesh points;
  points.V = cloud.P;
  if (cloud.has_normals()) points.N = cloud.N;
  if (cloud.has_colors()) points.C = cloud.C;
  if (cloud.has_confidence()) points.Q = cloud.confidence;
  upload(points);
}

void GpuMesh::update_positions(const MatrixX3f& V, const MatrixX3f* N) {
  if (vao_ == 0 || V.rows() != source_vertices_) return;  // a stale frame for another topology: ignore
  const MatrixX3f positions = gather_rows(V, source_vertex_);
  glBindBuffer(GL_ARRAY_BUFFER, position_buffer_);
  glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(positions.size() * sizeof(float)),
                  positions.data());
  if (has_normals_ && normal_buffer_ != 0) {
    const MatrixX3f normals =
        gather_rows((N != nullptr && N->rows() == V.rows()) ? *N : vertex_normals(V, source_faces_), source_vertex_);
    glBindBuffer(GL_ARRAY_BUFFER, normal_buffer_);
    glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(normals.size() * sizeof(float)), normals.data());
  }
  glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void GpuMesh::update_scalar(const VectorXf& Q, float lo, float hi) {
  if (vao_ == 0 || Q.size() != source_vertices_) return;
  const VectorXf q = gather(Q, source_vertex_);
  glBindVertexArray(vao_);
  set_attribute(kScalar, scalar_buffer_, q.data(), gpu_vertices_, 1);
  glBindVertexArray(0);
  glBindBuffer(GL_ARRAY_BUFFER, 0);
  has_scalar_ = true;
  scalar_min_ = lo;
  scalar_max_ = hi;
}

void GpuMesh::clear_scalar() {
  if (vao_ == 0 || own_scalar_ || !has_scalar_) return;
  glBindVertexArray(vao_);
  disable_attribute(kScalar);
  glBindVertexArray(0);
  has_scalar_ = false;
}

void GpuMesh::draw_triangles() const {
  if (vao_ == 0 || triangle_count_ == 0) return;
  glBindVertexArray(vao_);
  glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(triangle_count_ * 3), GL_UNSIGNED_INT, nullptr);
  glBindVertexArray(0);
}

void GpuMesh::draw_points() const {
  if (vao_ == 0 || gpu_vertices_ == 0) return;
  glBindVertexArray(vao_);
  glDrawArrays(GL_POINTS, 0, static_cast<GLsizei>(gpu_vertices_));
  glBindVertexArray(0);
}

}  // namespace meshreel::render
