// The 3D viewport's drawing: everything the app shows in 3D goes through here, and this layer is the
// only one calling OpenGL. The app owns the window and context; it hands over, every frame, a flat list of
// what to draw (SceneItem: a pointer to the asset's data plus its change counter). The renderer keeps one
// GpuMesh per item key and re-uploads only when the counter moved, so an unchanged scene costs no uploads.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "meshreel/mesh.h"
#include "meshreel/point_cloud.h"
#include "meshreel/render/camera.h"
#include "meshreel/render/colormap.h"
#include "meshreel/render/gpu_animation.h"
#include "meshreel/render/gpu_mesh.h"
#include "meshreel/render/shader_program.h"
#include "meshreel/render/texture.h"
#include "meshreel/status.h"

namespace meshreel::render {

// What colours a surface. Auto picks the first available of texture, scalar, vertex colour, plain.
enum class ColorMode { Auto, Plain, Texture, Scalar, VertexColor };
const char* color_mode_name(ColorMode mode);

struct SceneItem {
  uint64_t key = 0;                 // stable per asset
  uint64_t revision = 0;            // the asset's change counter
  const Mesh* mesh = nullptr;       // exactly one of mesh and cloud is set
  const PointCloud* cloud = nullptr;
  bool visible = true;
  ColorMode color = ColorMode::Auto;
  // Where the item's coordinates go in the scene (a rigid motion: a stabilised animation's head pose).
  Eigen::Matrix4f model = Eigen::Matrix4f::Identity();

  // Playback. GPU path: `pca` set (uploaded once per revision), the vertex shader reconstructs `frame`.
  // CPU path: `positions` (#V x 3) replace the positions whenever `positions_key` changes (0: none).
  const PcaBasis* pca = nullptr;
  int64_t frame = 0;
  const MatrixX3f* positions = nullptr;
  uint64_t positions_key = 0;
  // Per-vertex scalar shown instead of the mesh's (e.g. an error heatmap), re-uploaded when the key changes.
  const VectorXf* scalar = nullptr;
  float scalar_min = 0.0f, scalar_max = 1.0f;
  uint64_t scalar_key = 0;
};

struct ViewOptions {
  bool wireframe = false;            // edges over the shaded surface
  float point_size_px = 3.0f;
  Colormap colormap = Colormap::Viridis;
  glm::vec3 background_top{0.30f, 0.32f, 0.36f};
  glm::vec3 background_bottom{0.10f, 0.10f, 0.11f};
};

// Pixels of the default framebuffer, origin at the top-left like window coordinates.
struct PixelRect {
  int x = 0, y = 0, w = 0, h = 0;
};

class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  // Loads the shaders from `shader_dir`; needs a current GL 3.3 core context.
  Status init(const std::string& shader_dir);

  // Clears the whole framebuffer (the area outside the viewport shows behind the UI panels).
  void clear(int framebuffer_w, int framebuffer_h);
  // Uploads what changed, frees GPU copies of items no longer listed, draws the visible items.
  void draw(std::span<const SceneItem> items, const OrbitCamera& camera, const PixelRect& viewport,
            int framebuffer_h, const ViewOptions& options);

  // The GPU copy for an item key (after a draw that listed it), for playback's update_positions.
  GpuMesh* find(uint64_t key);
  // Which colouring an item gets on screen, after Auto and missing data are resolved.
  ColorMode resolved_color(uint64_t key, ColorMode wanted) const;

  // Problems met while drawing (an unreadable texture); the app moves them into its log.
  std::vector<std::string> take_messages();
  std::string gl_description() const;  // renderer and version strings, for the log

 private:
  const Texture2D* texture_for(const std::string& path, const std::vector<unsigned char>* encoded = nullptr);

  ShaderProgram surface_;
  ShaderProgram background_;
  unsigned empty_vao_ = 0;  // core profile draws need a bound VAO even without attributes
  Texture2D colormap_texture_;
  Colormap colormap_in_texture_ = Colormap::Viridis;
  std::map<uint64_t, std::unique_ptr<GpuMesh>> meshes_;
  std::map<uint64_t, std::unique_ptr<GpuAnimation>> animations_;
  std::map<std::string, std::unique_ptr<Texture2D>> textures_;  // null entry: failed once, do not retry
  std::vector<std::string> messages_;
};

// Candidate shader folders in search order: next to the executable (../shaders, ../share/meshreel/shaders),
// then the source tree's shaders/ compiled in as MESHREEL_SHADER_DIR. Returns the first holding
// surface.vert, or an error listing where it looked.
Expected<std::string> locate_shader_dir();

// Reads the whole default framebuffer's back buffer as tightly packed RGB, top row first.
std::vector<uint8_t> read_framebuffer_rgb(int width, int height);
// Writes RGB pixels (top row first) as a PNG.
Status write_png_rgb(const std::string& path, int width, int height, const std::vector<uint8_t>& rgb);

}  // namespace meshreel::render
