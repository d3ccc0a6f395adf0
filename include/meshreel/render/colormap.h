// Scalar-to-colour maps for per-vertex values (confidence, registration error). Pure math, shared by the
// renderer (which bakes them into a lookup texture) and the app (which draws the colour bar legend).
#pragma once

#include <glm/glm.hpp>

namespace meshreel::render {

// Both are perceptually ordered; viridis is also colour-blind safe, turbo shows more levels.
enum class Colormap { Viridis, Turbo };
inline constexpr int kColormapCount = 2;

const char* colormap_name(Colormap map);
// t in [0, 1] (clamped) to linear-ish sRGB in [0, 1].
glm::vec3 sample_colormap(Colormap map, float t);

}  // namespace meshreel::render
