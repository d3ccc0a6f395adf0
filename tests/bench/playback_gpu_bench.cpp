// Playback frame time, GPU path against CPU path, on the ICT 240-frame sequence (the compression bench's).
//  - GPU path: the PCA coefficients and basis uploaded once (GpuAnimation); per frame one uniform and a
//    draw, the vertex shader rebuilds the positions; derivative normals in the fragment shader.
//  - CPU path: PlaybackDecoder::decode_positions, then Renderer's update_positions (per-vertex normals in
//    O(#F), seam gather, glBufferSubData of positions and normals) and the same draw.
// Both draw through meshreel::render::Renderer into a hidden GLFW window (run under xvfb-run), glFinish
// after every frame; GL_TIME_ELAPSED queries time the GL work of the draw where the driver has them.
// Prints markdown for scripts/bench compression.
//   playback_gpu_bench [--data DIR] [--frames N] [--width W --height H]
// Core-profile entry points by prototype, as src/render/gl.h does (Mesa's libGL exports them).
#define GL_GLEXT_PROTOTYPES 1
#define GLFW_INCLUDE_GLEXT
#include <GLFW/glfw3.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <span>
#include <string>
#include <vector>

#include "meshreel/codec_v1.h"
#include "meshreel/ict_sequence.h"
#include "meshreel/playback.h"
#include "meshreel/render/renderer.h"

using namespace meshreel;
using namespace meshreel::render;

namespace {

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double median(std::vector<double> x) {
  if (x.empty()) return 0.0;
  std::sort(x.begin(), x.end());
  return x[x.size() / 2];
}

struct Timing {
  double wall_ms = 0, cpu_ms = 0, gl_ms = -1, decode_ms = -1;
};

struct Bench {
  Renderer& renderer;
  OrbitCamera camera;
  int width, height;
  bool timer_query;
  unsigned query = 0;

  // Draws `frames` frames of `c` (warm-up frames first, not timed); `gpu` picks the path.
  Timing run(const CompressedAnimation& c, bool gpu, int frames) {
    PlaybackDecoder decoder(c);
    MatrixX3f P;
    SceneItem item;
    item.key = gpu ? 1 : 2;
    item.revision = 1;
    item.mesh = &c.topology;
    item.color = ColorMode::Plain;
    if (gpu) item.pca = &c.pca;
    const PixelRect viewport{0, 0, width, height};
    std::vector<double> wall, cpu, gl, decode;
    const int64_t F = c.pca.num_frames();
    const int warmup = 5;
    for (int i = 0; i < warmup + frames; ++i) {
      const int64_t f = i % F;
      const double w0 = wall_now(), c0 = cpu_now();
      if (gpu) {
        item.frame = f;
      } else {
        decoder.decode_positions(f, P);
        decode.push_back(1000.0 * (cpu_now() - c0));
        item.positions = &P;
        item.positions_key = uint64_t(i + 1);  // every frame is new, as in playback
      }
      if (timer_query) glBeginQuery(GL_TIME_ELAPSED, query);
      renderer.clear(width, height);
      renderer.draw(std::span<const SceneItem>(&item, 1), camera, viewport, height, ViewOptions{});
      if (timer_query) glEndQuery(GL_TIME_ELAPSED);
      glFinish();
      const double w1 = wall_now(), c1 = cpu_now();
      if (i < warmup) {
        decode.clear();
        continue;
      }
      wall.push_back(1000.0 * (w1 - w0));
      cpu.push_back(1000.0 * (c1 - c0));
      if (timer_query) {
        GLuint64 ns = 0;
        glGetQueryObjectui64v(query, GL_QUERY_RESULT, &ns);
        gl.push_back(double(ns) * 1e-6);
      }
    }
    // Drop this path's GPU copies so the next run starts from an upload.
    renderer.draw(std::span<const SceneItem>(), camera, viewport, height, ViewOptions{});
    Timing t;
    t.wall_ms = median(wall);
    t.cpu_ms = median(cpu);
    if (timer_query) t.gl_ms = median(gl);
    if (!gpu) t.decode_ms = median(decode);
    return t;
  }
};

}  // namespace

int main(int argc, char** argv) {
  std::string data = std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  int frames = 120, width = 1280, height = 720;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--data") && i + 1 < argc) data = argv[++i];
    else if (!std::strcmp(argv[i], "--frames") && i + 1 < argc) frames = std::max(1, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--width") && i + 1 < argc) width = std::max(16, std::atoi(argv[++i]));
    else if (!std::strcmp(argv[i], "--height") && i + 1 < argc) height = std::max(16, std::atoi(argv[++i]));
  }
  auto ict = make_ict_sequence(data + "/ict-facekit");
  if (!ict) {
    std::printf("\nICT data missing: %s\n", ict.error().message.c_str());
    return 0;
  }
  // The two files a user would play: the v1 codec at 1 mm, and 32 components (the CPU playback row above).
  struct Case {
    std::string name;
    CompressedAnimation c;
  };
  std::vector<Case> cases;
  PcaParams pp;
  pp.components = 32;
  auto pca = pca_compress(*ict, pp);
  CodecV1Params vp;
  vp.max_error_mm = 1.0;
  auto v1 = pca ? encode_v1(*ict, vp) : Expected<CodecV1Result>(pca.error());
  if (!v1) {
    std::printf("\nencode failed: %s\n", v1.error().message.c_str());
    return 1;
  }
  cases.push_back({"PCA, 32 components", make_compressed(*ict, pca->pca)});
  cases.push_back({"v1 .3ba at max 1 mm, " + std::to_string(v1->components) + " components", std::move(v1->decoded)});

  if (!glfwInit()) {
    std::printf("\nGPU playback: no display (run under xvfb-run)\n");
    return 1;
  }
  glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
  glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
  glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
  glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
  glfwWindowHint(GLFW_VISIBLE, GLFW_FALSE);
  GLFWwindow* window = glfwCreateWindow(width, height, "playback_gpu_bench", nullptr, nullptr);
  if (!window) {
    std::printf("\nGPU playback: cannot create a GL 3.3 core context\n");
    glfwTerminate();
    return 1;
  }
  glfwMakeContextCurrent(window);
  glfwSwapInterval(0);
  int rc = 0;
  {
    Renderer renderer;
    auto dir = locate_shader_dir();
    Status st = dir ? renderer.init(*dir) : Status(dir.error());
    if (!st.ok()) {
      std::printf("\nGPU playback: %s\n", st.error().message.c_str());
      rc = 1;
    } else {
      GLint bits = 0;
      glGetQueryiv(GL_TIME_ELAPSED, GL_QUERY_COUNTER_BITS, &bits);
      Bench b{renderer, OrbitCamera{}, width, height, bits > 0, 0};
      if (b.timer_query) glGenQueries(1, &b.query);
      const Mesh& m = cases.front().c.topology;
      const Eigen::Vector3f lo = m.V.colwise().minCoeff(), hi = m.V.colwise().maxCoeff();
      b.camera.frame(glm::vec3(lo.x(), lo.y(), lo.z()), glm::vec3(hi.x(), hi.y(), hi.z()), float(width) / float(height));
      std::printf("\n### Playback frame time: GPU path vs CPU path (%s)\n\n", renderer.gl_description().c_str());
      std::printf("ICT sequence (%lld frames x %lld vertices, %lld split vertices), %dx%d hidden GLFW window under "
                  "xvfb-run, plain shading, glFinish after every frame; median of %d frames after 5 warm-up frames. "
                  "GL time: GL_TIME_ELAPSED around the clear and draw (%s).\n\n",
                  (long long)ict->num_frames(), (long long)ict->num_vertices(),
                  (long long)split_seams(cases.front().c.topology).source_vertex.size(), width, height, frames,
                  b.timer_query ? "timer queries available" : "no timer queries: column empty");
      std::printf("| animation | path | per frame | wall ms/frame | CPU ms/frame (process) | GL time ms/frame | CPU decode ms |\n");
      std::printf("|---|---|---|---|---|---|---|\n");
      auto ms = [](double x) { return x < 0 ? std::string("-") : std::to_string(x).substr(0, 6); };
      for (const Case& cs : cases) {
        for (bool gpu : {true, false}) {
          const Timing t = b.run(cs.c, gpu, frames);
          std::printf("| %s | %s | %s | %s | %s | %s | %s |\n", cs.name.c_str(), gpu ? "**GPU**" : "CPU",
                      gpu ? "one uniform + draw; vertex shader sums n components" : "decode + normals + gather + glBufferSubData + draw",
                      ms(t.wall_ms).c_str(), ms(t.cpu_ms).c_str(), ms(t.gl_ms).c_str(), ms(t.decode_ms).c_str());
        }
      }
      if (b.timer_query) glDeleteQueries(1, &b.query);
    }
  }
  glfwDestroyWindow(window);
  glfwTerminate();
  return rc;
}
