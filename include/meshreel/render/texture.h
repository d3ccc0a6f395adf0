// An RGBA8 2D texture with mipmaps, decoded from an image file with stb_image.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "meshreel/status.h"

namespace meshreel::render {

class Texture2D {
 public:
  Texture2D() = default;
  ~Texture2D();
  Texture2D(Texture2D&& other) noexcept;
  Texture2D& operator=(Texture2D&& other) noexcept;
  Texture2D(const Texture2D&) = delete;
  Texture2D& operator=(const Texture2D&) = delete;

  // Rows are stored top row first, as in the file; the shader flips v (OBJ and MeshReel put v = 0 at the
  // bottom of the image).
  static Expected<Texture2D> from_file(const std::string& path);
  // Decodes PNG/JPEG bytes held in memory (textures embedded in GLB or .3ba files); `label` names the
  // source in error messages.
  static Expected<Texture2D> from_encoded(const std::vector<uint8_t>& bytes, const std::string& label);
  // `rgba` is width * height * 4 bytes; `mipmaps` false gives a nearest-free, clamped lookup table.
  static Texture2D from_rgba(int width, int height, const std::vector<uint8_t>& rgba, bool mipmaps);

  bool valid() const { return id_ != 0; }
  unsigned id() const { return id_; }
  int width() const { return width_; }
  int height() const { return height_; }
  void bind(int unit) const;

 private:
  unsigned id_ = 0;
  int width_ = 0;
  int height_ = 0;
};

}  // namespace meshreel::render
