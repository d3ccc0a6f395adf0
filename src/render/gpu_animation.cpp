#include "meshreel/render/gpu_animation.h"

#include <algorithm>
#include <vector>

#include "gl.h"

namespace meshreel::render {

Eigen::Vector3f reconstruct_vertex(const PcaBasis& pca, int64_t frame, int64_t vertex) {
  const auto f = static_cast<Eigen::Index>(frame), v = static_cast<Eigen::Index>(vertex);
  Eigen::Vector3f p(pca.mean[3 * f], pca.mean[3 * f + 1], pca.mean[3 * f + 2]);
  for (Eigen::Index k = 0; k < pca.basis.cols(); ++k) {
    const float c = pca.coeffs(k, v);
    p += c * Eigen::Vector3f(pca.basis(3 * f, k), pca.basis(3 * f + 1, k), pca.basis(3 * f + 2, k));
  }
  return p;
}

MatrixX3f reconstruct_frame(const PcaBasis& pca, int64_t frame) {
  MatrixX3f V(pca.num_vertices(), 3);
  for (int64_t v = 0; v < pca.num_vertices(); ++v) V.row(v) = reconstruct_vertex(pca, frame, v).transpose();
  return V;
}

GpuAnimation::~GpuAnimation() { release(); }

void GpuAnimation::release() {
  if (coeff_texture_ != 0) glDeleteTextures(1, &coeff_texture_);
  if (basis_texture_ != 0) glDeleteTextures(1, &basis_texture_);
  if (coeff_buffer_ != 0) glDeleteBuffers(1, &coeff_buffer_);
  if (basis_buffer_ != 0) glDeleteBuffers(1, &basis_buffer_);
  coeff_texture_ = basis_texture_ = coeff_buffer_ = basis_buffer_ = 0;
}

void GpuAnimation::upload(const PcaBasis& pca) {
  release();
  components_ = static_cast<int>(pca.num_components());
  frames_ = pca.num_frames();
  vertices_ = pca.num_vertices();
  mean_ = pca.mean;
  // Coefficients vertex-major (texel v * n + k), so one vertex reads n neighbouring texels.
  std::vector<float> coeffs(static_cast<size_t>(vertices_) * components_);
  for (int64_t v = 0; v < vertices_; ++v) {
    for (int k = 0; k < components_; ++k) coeffs[static_cast<size_t>(v * components_ + k)] = pca.coeffs(k, v);
  }
  // Basis as RGBA texels (xyz of component k at frame f at texel f * n + k); RGB32F buffer textures need GL 4.
  std::vector<float> basis(static_cast<size_t>(frames_) * components_ * 4, 0.0f);
  for (int64_t f = 0; f < frames_; ++f) {
    for (int k = 0; k < components_; ++k) {
      float* t = &basis[static_cast<size_t>((f * components_ + k) * 4)];
      for (int c = 0; c < 3; ++c) t[c] = pca.basis(3 * f + c, k);
    }
  }
  auto make = [](unsigned& buffer, unsigned& texture, const std::vector<float>& data, GLenum format) {
    glGenBuffers(1, &buffer);
    glBindBuffer(GL_TEXTURE_BUFFER, buffer);
    glBufferData(GL_TEXTURE_BUFFER, static_cast<GLsizeiptr>(std::max<size_t>(data.size(), 4) * sizeof(float)),
                 data.empty() ? nullptr : data.data(), GL_STATIC_DRAW);
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_BUFFER, texture);
    glTexBuffer(GL_TEXTURE_BUFFER, format, buffer);
    glBindTexture(GL_TEXTURE_BUFFER, 0);
    glBindBuffer(GL_TEXTURE_BUFFER, 0);
  };
  make(coeff_buffer_, coeff_texture_, coeffs, GL_R32F);
  make(basis_buffer_, basis_texture_, basis, GL_RGBA32F);
}

void GpuAnimation::bind(int coefficient_unit, int basis_unit) const {
  glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(coefficient_unit));
  glBindTexture(GL_TEXTURE_BUFFER, coeff_texture_);
  glActiveTexture(GL_TEXTURE0 + static_cast<GLenum>(basis_unit));
  glBindTexture(GL_TEXTURE_BUFFER, basis_texture_);
  glActiveTexture(GL_TEXTURE0);
}

Eigen::Vector3f GpuAnimation::mean(int64_t frame) const {
  if (frame < 0 || 3 * frame + 2 >= mean_.size()) return Eigen::Vector3f::Zero();
  const auto f = static_cast<Eigen::Index>(frame);
  return Eigen::Vector3f(mean_[3 * f], mean_[3 * f + 1], mean_[3 * f + 2]);
}

}  // namespace meshreel::render
