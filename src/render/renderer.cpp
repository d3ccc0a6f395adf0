#include "meshreel/render/renderer.h"

#include <stb_image_write.h>

#include <algorithm>
#include <filesystem>
#include <glm/gtc/matrix_inverse.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <set>
#include <system_error>

#include "gl.h"

namespace meshreel::render {

namespace {

// Shader modes, matching shaders/surface.frag.
constexpr int kModePlain = 0, kModeTexture = 1, kModeScalar = 2, kModeVertexColor = 3, kModeFlat = 4;

// Texture units.
constexpr int kUnitTexture = 0, kUnitColormap = 1, kUnitCoefficients = 2, kUnitBasis = 3;

Texture2D make_colormap_texture(Colormap map) {
  constexpr int kSize = 256;
  std::vector<uint8_t> rgba(kSize * 4);
  for (int i = 0; i < kSize; ++i) {
    const glm::vec3 c = sample_colormap(map, static_cast<float>(i) / (kSize - 1));
    for (int k = 0; k < 3; ++k) rgba[i * 4 + k] = static_cast<uint8_t>(c[k] * 255.0f + 0.5f);
    rgba[i * 4 + 3] = 255;
  }
  return Texture2D::from_rgba(kSize, 1, rgba, false);
}

}  // namespace

const char* color_mode_name(ColorMode mode) {
  switch (mode) {
    case ColorMode::Auto: return "auto";
    case ColorMode::Plain: return "plain";
    case ColorMode::Texture: return "texture";
    case ColorMode::Scalar: return "scalar (colormap)";
    case ColorMode::VertexColor: return "vertex colour";
  }
  return "?";
}

Renderer::Renderer() = default;

Renderer::~Renderer() {
  if (empty_vao_ != 0) glDeleteVertexArrays(1, &empty_vao_);
}

Status Renderer::init(const std::string& shader_dir) {
  const std::filesystem::path dir(shader_dir);
  auto surface = ShaderProgram::from_files((dir / "surface.vert").string(), (dir / "surface.frag").string());
  if (!surface) return surface.error();
  auto background =
      ShaderProgram::from_files((dir / "background.vert").string(), (dir / "background.frag").string());
  if (!background) return background.error();
  surface_ = std::move(*surface);
  background_ = std::move(*background);
  glGenVertexArrays(1, &empty_vao_);
  colormap_texture_ = make_colormap_texture(colormap_in_texture_);
  return Status::Ok();
}

std::string Renderer::gl_description() const {
  auto str = [](GLenum name) {
    const auto* s = reinterpret_cast<const char*>(glGetString(name));
    return std::string(s ? s : "?");
  };
  return str(GL_RENDERER) + ", OpenGL " + str(GL_VERSION) + ", GLSL " + str(GL_SHADING_LANGUAGE_VERSION);
}

void Renderer::clear(int framebuffer_w, int framebuffer_h) {
  glDisable(GL_SCISSOR_TEST);
  glViewport(0, 0, framebuffer_w, framebuffer_h);
  glClearColor(0.16f, 0.16f, 0.17f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
}

GpuMesh* Renderer::find(uint64_t key) {
  auto it = meshes_.find(key);
  return it == meshes_.end() ? nullptr : it->second.get();
}

const Texture2D* Renderer::texture_for(const std::string& path, const std::vector<unsigned char>* encoded) {
  if (path.empty()) return nullptr;
  auto it = textures_.find(path);
  if (it == textures_.end()) {
    auto loaded = encoded && !encoded->empty() ? Texture2D::from_encoded(*encoded, "embedded texture")
                                               : Texture2D::from_file(path);
    std::unique_ptr<Texture2D> entry;
    if (loaded) {
      entry = std::make_unique<Texture2D>(std::move(*loaded));
    } else {
      messages_.push_back(loaded.error().message);
    }
    it = textures_.emplace(path, std::move(entry)).first;
  }
  return it->second.get();
}

ColorMode Renderer::resolved_color(uint64_t key, ColorMode wanted) const {
  auto it = meshes_.find(key);
  if (it == meshes_.end()) return ColorMode::Plain;
  const GpuMesh& m = *it->second;
  auto texture_ok = [&] {
    auto t = textures_.find(m.texture_path());
    return m.has_uvs() && t != textures_.end() && t->second != nullptr;
  };
  switch (wanted) {
    case ColorMode::Texture: return texture_ok() ? ColorMode::Texture : ColorMode::Plain;
    case ColorMode::Scalar: return m.has_scalar() ? ColorMode::Scalar : ColorMode::Plain;
    case ColorMode::VertexColor: return m.has_colors() ? ColorMode::VertexColor : ColorMode::Plain;
    case ColorMode::Plain: return ColorMode::Plain;
    case ColorMode::Auto: break;
  }
  if (texture_ok()) return ColorMode::Texture;
  if (m.has_scalar()) return ColorMode::Scalar;
  if (m.has_colors()) return ColorMode::VertexColor;
  return ColorMode::Plain;
}

void Renderer::draw(std::span<const SceneItem> items, const OrbitCamera& camera, const PixelRect& viewport,
                    int framebuffer_h, const ViewOptions& options) {
  // Sync GPU copies with the items: upload on a moved change counter, drop what is gone.
  std::set<uint64_t> listed;
  for (const SceneItem& item : items) {
    listed.insert(item.key);
    auto& slot = meshes_[item.key];
    if (!slot) slot = std::make_unique<GpuMesh>();
    if (slot->revision != item.revision || slot->empty()) {
      if (item.mesh != nullptr) slot->upload(*item.mesh);
      if (item.cloud != nullptr) slot->upload(*item.cloud);
      slot->revision = item.revision;
      slot->positions_key = 0;
      slot->scalar_key = 0;
      texture_for(slot->texture_path(), &slot->texture_data());  // load once now so resolved_color() knows
    }
    if (item.positions != nullptr && item.positions_key != 0 && item.positions_key != slot->positions_key) {
      slot->update_positions(*item.positions);
      slot->positions_key = item.positions_key;
    }
    if (item.scalar_key != slot->scalar_key) {
      if (item.scalar != nullptr) {
        slot->update_scalar(*item.scalar, item.scalar_min, item.scalar_max);
      } else {
        slot->clear_scalar();
      }
      slot->scalar_key = item.scalar_key;
    }
    if (item.pca != nullptr) {
      auto& anim = animations_[item.key];
      if (!anim) anim = std::make_unique<GpuAnimation>();
      if (anim->revision != item.revision || anim->empty()) {
        anim->upload(*item.pca);
        anim->revision = item.revision;
      }
    }
  }
  for (auto it = meshes_.begin(); it != meshes_.end();) {
    it = listed.count(it->first) ? std::next(it) : meshes_.erase(it);
  }
  for (auto it = animations_.begin(); it != animations_.end();) {
    it = listed.count(it->first) ? std::next(it) : animations_.erase(it);
  }
  if (viewport.w <= 0 || viewport.h <= 0 || !surface_.valid()) return;

  // GL's window origin is the bottom-left corner.
  const int gl_y = framebuffer_h - viewport.y - viewport.h;
  glViewport(viewport.x, gl_y, viewport.w, viewport.h);
  glEnable(GL_SCISSOR_TEST);
  glScissor(viewport.x, gl_y, viewport.w, viewport.h);
  glClear(GL_DEPTH_BUFFER_BIT);

  // Background gradient: a full-viewport triangle, no depth.
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
  background_.use();
  background_.set("u_top", options.background_top);
  background_.set("u_bottom", options.background_bottom);
  glBindVertexArray(empty_vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glBindVertexArray(0);

  if (options.colormap != colormap_in_texture_) {
    colormap_in_texture_ = options.colormap;
    colormap_texture_ = make_colormap_texture(options.colormap);
  }

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glEnable(GL_PROGRAM_POINT_SIZE);
  const float aspect = static_cast<float>(viewport.w) / static_cast<float>(viewport.h);
  const glm::mat4 view = camera.view();
  const glm::mat3 normal_matrix = glm::inverseTranspose(glm::mat3(view));
  surface_.use();
  surface_.set("u_model_view", view);
  surface_.set("u_projection", camera.projection(aspect));
  surface_.set("u_normal_matrix", normal_matrix);
  surface_.set("u_texture", kUnitTexture);
  surface_.set("u_colormap", kUnitColormap);
  surface_.set("u_point_size", options.point_size_px);
  surface_.set("u_coefficients", kUnitCoefficients);
  surface_.set("u_basis", kUnitBasis);
  colormap_texture_.bind(kUnitColormap);

  for (const SceneItem& item : items) {
    if (!item.visible) continue;
    const GpuMesh& m = *meshes_[item.key];
    if (m.empty()) continue;
    const ColorMode mode = resolved_color(item.key, item.color);
    int shader_mode = kModePlain;
    if (mode == ColorMode::Texture) {
      shader_mode = kModeTexture;
      textures_[m.texture_path()]->bind(kUnitTexture);
    } else if (mode == ColorMode::Scalar) {
      shader_mode = kModeScalar;
    } else if (mode == ColorMode::VertexColor) {
      shader_mode = kModeVertexColor;
    }
    // Attributes a mesh lacks read the generic value; give them harmless ones.
    if (!m.has_normals()) glVertexAttrib3f(1, 0.0f, 0.0f, 1.0f);
    if (!m.has_scalar()) glVertexAttrib1f(3, 0.0f);
    if (!m.has_colors()) glVertexAttrib3f(4, 1.0f, 1.0f, 1.0f);
    {
      const glm::mat4 M = glm::make_mat4(item.model.data());  // both column-major
      const glm::mat4 MV = view * M;
      surface_.set("u_model_view", MV);
      surface_.set("u_normal_matrix", glm::inverseTranspose(glm::mat3(MV)));
    }
    surface_.set("u_mode", shader_mode);
    surface_.set("u_base_color", glm::vec3(m.base_color().x(), m.base_color().y(), m.base_color().z()));
    const float range = m.scalar_max() - m.scalar_min();
    surface_.set("u_scalar_range", glm::vec2(m.scalar_min(), range > 0.0f ? range : 1.0f));
    surface_.set("u_lit", m.has_normals() ? 1 : 0);
    const GpuAnimation* anim = nullptr;
    if (item.pca != nullptr) {
      auto a = animations_.find(item.key);
      if (a != animations_.end() && a->second->vertices() > 0) anim = a->second.get();
    }
    surface_.set("u_animated", anim ? 1 : 0);
    surface_.set("u_derivative_normals", anim && m.has_triangles() ? 1 : 0);
    if (anim) {
      const int64_t f = std::clamp<int64_t>(item.frame, 0, std::max<int64_t>(anim->frames() - 1, 0));
      const Eigen::Vector3f mean = anim->mean(f);
      surface_.set("u_components", anim->components());
      surface_.set("u_frame", static_cast<int>(f));
      surface_.set("u_mean", glm::vec3(mean.x(), mean.y(), mean.z()));
      anim->bind(kUnitCoefficients, kUnitBasis);
    }

    if (m.has_triangles()) {
      surface_.set("u_points", 0);
      // Pushes the filled surface back a little so the wireframe pass wins the depth test.
      glEnable(GL_POLYGON_OFFSET_FILL);
      glPolygonOffset(1.0f, 1.0f);
      m.draw_triangles();
      glDisable(GL_POLYGON_OFFSET_FILL);
      if (options.wireframe) {
        surface_.set("u_mode", kModeFlat);
        surface_.set("u_flat_color", glm::vec4(0.05f, 0.05f, 0.08f, 0.55f));
        glEnable(GL_BLEND);
        glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
        glDepthMask(GL_FALSE);
        glDepthFunc(GL_LEQUAL);
        glPolygonMode(GL_FRONT_AND_BACK, GL_LINE);
        m.draw_triangles();
        glPolygonMode(GL_FRONT_AND_BACK, GL_FILL);
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
        glDisable(GL_BLEND);
      }
    } else {
      surface_.set("u_points", 1);
      m.draw_points();
    }
  }
  glUseProgram(0);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_SCISSOR_TEST);
}

std::vector<std::string> Renderer::take_messages() { return std::exchange(messages_, {}); }

Expected<std::string> locate_shader_dir() {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    candidates.push_back(exe.parent_path() / ".." / "shaders");
    candidates.push_back(exe.parent_path() / ".." / "share" / "meshreel" / "shaders");
  }
#ifdef MESHREEL_SHADER_DIR
  candidates.emplace_back(MESHREEL_SHADER_DIR);
#endif
  std::string looked;
  for (const fs::path& dir : candidates) {
    if (fs::exists(dir / "surface.vert", ec)) return fs::weakly_canonical(dir, ec).string();
    looked += (looked.empty() ? "" : ", ") + dir.string();
  }
  return Error{"cannot find the shaders folder (looked in " + looked + ")"};
}

std::vector<uint8_t> read_framebuffer_rgb(int width, int height) {
  std::vector<uint8_t> bottom_up(static_cast<size_t>(width) * static_cast<size_t>(height) * 3);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_BACK);
  glReadPixels(0, 0, width, height, GL_RGB, GL_UNSIGNED_BYTE, bottom_up.data());
  // GL returns the bottom row first; images want the top row first.
  std::vector<uint8_t> top_down(bottom_up.size());
  const size_t row = static_cast<size_t>(width) * 3;
  for (int y = 0; y < height; ++y) {
    std::copy_n(bottom_up.data() + static_cast<size_t>(height - 1 - y) * row, row,
                top_down.data() + static_cast<size_t>(y) * row);
  }
  return top_down;
}

Status write_png_rgb(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb) {
  if (rgb.size() != static_cast<size_t>(width) * static_cast<size_t>(height) * 3) {
    return Error{path + ": pixel buffer does not match " + std::to_string(width) + "x" + std::to_string(height)};
  }
  // stb writes in place; write beside the target and rename so a reader never sees half a PNG.
  const std::string tmp = path + ".tmp";
  if (stbi_write_png(tmp.c_str(), width, height, 3, rgb.data(), width * 3) == 0) {
    return Error{path + ": cannot write PNG"};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{path + ": cannot rename " + tmp + ": " + ec.message()};
  return Status::Ok();
}

}  // namespace meshreel::render
