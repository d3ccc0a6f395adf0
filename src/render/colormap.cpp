// Polynomial fits instead of 256-entry tables: viridis after Matt Zucker's least-squares fit
// (shadertoy.com/view/WlfXRN), turbo after Anton Mikhailov's published approximation (Google AI blog, 2019).
#include "meshreel/render/colormap.h"

#include <algorithm>

namespace meshreel::render {

const char* colormap_name(Colormap map) {
  switch (map) {
    case Colormap::Viridis: return "viridis";
    case Colormap::Turbo: return "turbo";
  }
  return "?";
}

glm::vec3 sample_colormap(Colormap map, float t) {
  t = std::clamp(t, 0.0f, 1.0f);
  glm::vec3 c(0.0f);
  if (map == Colormap::Viridis) {
    const glm::vec3 c0(0.2777273272234177f, 0.005407344544966578f, 0.3340998053353061f);
    const glm::vec3 c1(0.1050930431085774f, 1.404613529898575f, 1.384590162594685f);
    const glm::vec3 c2(-0.3308618287255563f, 0.214847559468213f, 0.09509516302823659f);
    const glm::vec3 c3(-4.634230498983486f, -5.799100973351585f, -19.33244095627987f);
    const glm::vec3 c4(6.228269936347081f, 14.17993336680509f, 56.69055260068105f);
    const glm::vec3 c5(4.776384997670288f, -13.74514537774601f, -65.35303263337234f);
    const glm::vec3 c6(-5.435455855934631f, 4.645852612178535f, 26.3124352495832f);
    c = c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6)))));
  } else {
    const glm::vec4 v4(1.0f, t, t * t, t * t * t);
    const glm::vec2 v2(v4.z * v4.z, v4.w * v4.z);
    c.r = glm::dot(v4, glm::vec4(0.13572138f, 4.61539260f, -42.66032258f, 132.13108234f)) +
          glm::dot(v2, glm::vec2(-152.94239396f, 59.28637943f));
    c.g = glm::dot(v4, glm::vec4(0.09140261f, 2.19418839f, 4.84296658f, -14.18503333f)) +
          glm::dot(v2, glm::vec2(4.27729857f, 2.82956604f));
    c.b = glm::dot(v4, glm::vec4(0.10667330f, 12.64194608f, -60.58204836f, 110.36276771f)) +
          glm::dot(v2, glm::vec2(-89.90310912f, 27.34824973f));
  }
  return glm::clamp(c, glm::vec3(0.0f), glm::vec3(1.0f));
}

}  // namespace meshreel::render
