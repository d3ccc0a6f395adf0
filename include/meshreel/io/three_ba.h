// .3ba files of either layout: the thesis's legacy layout (legacy_3ba.h) and MeshReel's versioned v1
// container (codec_v1.h), told apart by v1's magic bytes.
#pragma once

#include <string>
#include <vector>

#include "meshreel/compressed_animation.h"
#include "meshreel/status.h"

namespace meshreel {

enum class ThreeBaFormat { Legacy, V1 };

struct ThreeBaSection {
  std::string tag;        // four characters, e.g. "COEF"
  uint64_t stored_bytes = 0;
  uint64_t raw_bytes = 0;
  bool zstd = false;
};

struct ThreeBaInfo {
  ThreeBaFormat format = ThreeBaFormat::Legacy;
  uint64_t file_bytes = 0;
  int64_t frames = 0, vertices = 0, components = 0, triangles = 0, uvs = 0;
  double fps = 0.0;                  // v1 only (legacy files do not store it)
  std::string units = "mm";
  double coefficient_step_mm = 0.0;  // v1 quantisation
  int uv_bits = 0;
  bool has_texture = false;
  std::vector<ThreeBaSection> sections;  // v1
  double bpfv() const { return frames && vertices ? 8.0 * double(file_bytes) / double(frames * vertices) : 0.0; }
};

// Header facts (v1: also verifies every section checksum).
Expected<ThreeBaInfo> inspect_3ba(const std::string& path);
// Reads and decodes either layout.
Expected<CompressedAnimation> read_3ba(const std::string& path);
// Multi-line text for `meshreel info`.
std::string describe_3ba(const ThreeBaInfo& info, int indent = 2);

}  // namespace meshreel
