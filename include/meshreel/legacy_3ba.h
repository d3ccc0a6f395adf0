// The thesis's .3ba layout, byte for byte (little-endian int32 and float32, matrices row-major):
//   int L, float[L] m                        mean trajectory, L = 3F
//   int rows, int cols, float[rows*cols]     EVn (rows = L, cols = n)
//   int rows, int cols, float[rows*cols]     C (rows = n, cols = V)
//   int T, then T x 3 corners of {int vertex index, int texture-coordinate index}
//   int U, then U x {float u, float v}
// Positions are in millimetres. A mesh without UVs is written with texture index -1 and U = 0.
// See docs/formats.md.
#pragma once

#include <string>

#include "meshreel/compressed_animation.h"
#include "meshreel/status.h"

namespace meshreel {

Status write_legacy_3ba(const std::string& path, const CompressedAnimation& compressed);

// The exact byte size write_legacy_3ba produces.
uint64_t legacy_3ba_size(int64_t frames, int64_t vertices, int64_t components, int64_t triangles, int64_t uvs);

// Validates every count against the bytes that remain before allocating; rejects trailing bytes.
Expected<CompressedAnimation> read_legacy_3ba(const std::string& path);
Expected<CompressedAnimation> parse_legacy_3ba(const std::string& bytes, const std::string& path);

}  // namespace meshreel
