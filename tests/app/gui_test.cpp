// Runs the real meshreel-studio and inspects its screenshots. Needs a display: scripts/test runs ctest under
// xvfb-run (Mesa llvmpipe gives OpenGL 4.5 core); without DISPLAY the screenshot tests skip.
#include <gtest/gtest.h>
#include <signal.h>
#include <stb_image.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>

#include "meshreel/capture/depth_source.h"
#include "meshreel/compressed_animation.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/project.h"
#include "meshreel/io/three_ba.h"
#include "synthetic.h"
#include "../core/prepare/photo_set_synthetic.h"
#include "meshreel/legacy_3ba.h"
#include "meshreel/pca_codec.h"

namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 1280, kHeight = 800;

struct RunResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

RunResult run_studio(const std::string& args, const std::string& env_prefix = "") {
  const std::string cmd = env_prefix + "'" + MESHREEL_STUDIO_EXE + "' " + args + " 2>&1";
  RunResult r;
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) return r;
  char buffer[4096];
  size_t n;
  while ((n = fread(buffer, 1, sizeof buffer, pipe)) > 0) r.output.append(buffer, n);
  const int status = pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A test's own state and config folders: the recovery copy of an untitled session and the recent-projects
// list go there, not into the user's home.
std::string project_env(const fs::path& dir) {
  return "XDG_STATE_HOME='" + (dir / "state").string() + "' XDG_CONFIG_HOME='" + (dir / "config").string() + "' ";
}

bool have_display() {
  const char* d = std::getenv("DISPLAY");
  return d && *d;
}

struct Image {
  int w = 0, h = 0;
  std::vector<unsigned char> rgb;
  const unsigned char* at(int x, int y) const { return &rgb[(static_cast<size_t>(y) * w + x) * 3]; }
};

Image load_png(const std::string& path) {
  Image img;
  int n = 0;
  unsigned char* p = stbi_load(path.c_str(), &img.w, &img.h, &n, 3);
  if (p) {
    img.rgb.assign(p, p + static_cast<size_t>(img.w) * img.h * 3);
    stbi_image_free(p);
  }
  return img;
}

// Inside the 3D view at the default 1280x800 layout (left column ~384 px, log ~160 px at the bottom), clear of
// the toolbar and the axes.
struct Region {
  int x0 = 450, y0 = 60, x1 = 1230, y1 = 600;
};

std::string out_path(const std::string& name) {
  fs::create_directories(MESHREEL_GUI_TEST_OUT_DIR);
  const std::string p = std::string(MESHREEL_GUI_TEST_OUT_DIR) + "/" + name;
  fs::remove(p);
  return p;
}

std::string shot(const std::string& name, const std::string& args, RunResult* result = nullptr) {
  const std::string png = out_path(name);
  RunResult r = run_studio(args + " --screenshot '" + png + "' --frames 5");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  if (result) *result = r;
  return png;
}

size_t distinct_colours(const Image& img, Region r) {
  std::set<uint32_t> colours;
  for (int y = r.y0; y < r.y1; ++y) {
    for (int x = r.x0; x < r.x1; ++x) {
      const unsigned char* p = img.at(x, y);
      colours.insert((uint32_t(p[0]) << 16) | (uint32_t(p[1]) << 8) | p[2]);
    }
  }
  return colours.size();
}

#define REQUIRE_DISPLAY()                                                                        \
  if (!have_display()) GTEST_SKIP() << "no DISPLAY: run under xvfb-run -a -s \"-screen 0 1600x1000x24\""

TEST(StudioCli, HelpExitsZero) {
  const RunResult r = run_studio("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("--screenshot"), std::string::npos) << r.output;
}

TEST(StudioCli, UnknownTabIsAUsageError) {
  const RunResult r = run_studio("--tab nonsense");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("unknown tab"), std::string::npos) << r.output;
}

TEST(StudioCli, NoDisplayExitsOneWithAClearMessage) {
  const RunResult r = run_studio("--screenshot /dev/null --frames 1", "env -u DISPLAY -u WAYLAND_DISPLAY ");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("meshreel-studio: cannot open a window (no display?)"), std::string::npos) << r.output;
}

TEST(StudioGui, FaceScreenshotDiffersFromEmptyOne) {
  REQUIRE_DISPLAY();
  const std::string face = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/generic_neutral_mesh.obj";
  if (!fs::exists(face)) GTEST_SKIP() << "real data absent: " << face;

  const Image with = load_png(shot("face.png", "--open '" + face + "'"));
  const Image without = load_png(shot("empty.png", ""));
  ASSERT_EQ(with.w, kWidth);
  ASSERT_EQ(with.h, kHeight);
  ASSERT_EQ(without.w, kWidth);
  ASSERT_EQ(without.h, kHeight);

  // A lit, smooth-shaded face has many shades; the empty view is a vertical gradient (few hundred at most).
  const Region view;
  const size_t face_colours = distinct_colours(with, view);
  const size_t empty_colours = distinct_colours(without, view);
  EXPECT_GT(face_colours, 1000u);
  EXPECT_GT(face_colours, 2 * empty_colours);

  // The face covers a good part of the view once framed: measured 15.6% of the whole window at 1280x800
  // (llvmpipe); half of that still rules out an empty or unframed view.
  size_t differing = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const unsigned char *a = with.at(x, y), *b = without.at(x, y);
      if (std::abs(a[0] - b[0]) + std::abs(a[1] - b[1]) + std::abs(a[2] - b[2]) > 24) ++differing;
    }
  }
  const double share = static_cast<double>(differing) / (kWidth * kHeight);
  std::printf("pixels differing between face and empty screenshots: %.1f%%; distinct colours in view: %zu vs %zu\n",
              100.0 * share, face_colours, empty_colours);
  EXPECT_GT(share, 0.08);
}

// Files in a depth camera's frame (y down, z away: scans, unstabilised tracked frames) are drawn upright in
// the same view frame as the Capture tab's clouds. The ICT face turned into a camera's frame and marked as
// such must look exactly like the face in its own frame; the same file without the mark is the control (it
// is drawn as its numbers say: upside down and from behind).
TEST(StudioGui, CameraFrameFilesAreDrawnUpright) {
  REQUIRE_DISPLAY();
  const std::string face = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/generic_neutral_mesh.obj";
  if (!fs::exists(face)) GTEST_SKIP() << "real data absent: " << face;
  meshreel::ReadMeshParams rp;
  rp.units = meshreel::Unit::Centimetre;
  auto m = meshreel::read_mesh(face, rp);
  ASSERT_TRUE(m.ok()) << m.error().message;
  meshreel::Mesh model = m->mesh, camera = m->mesh;
  model.UV.resize(0, 2), model.FUV.resize(0, 3), model.material = {};
  camera = model;
  camera.V.col(1) = -camera.V.col(1);
  camera.V.col(2) = -camera.V.col(2);
  camera.N.resize(0, 3), model.N.resize(0, 3);
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "upright";
  fs::create_directories(dir);
  meshreel::WriteMeshParams wp;
  ASSERT_TRUE(meshreel::write_mesh((dir / "model.obj").string(), model, wp).ok());
  ASSERT_TRUE(meshreel::write_mesh((dir / "unmarked.obj").string(), camera, wp).ok());
  wp.depth_camera_frame = true;
  ASSERT_TRUE(meshreel::write_mesh((dir / "camera.obj").string(), camera, wp).ok());
  auto open = [&](const char* name) {
    return load_png(shot(std::string("upright_") + name + ".png", "--open '" + (dir / (std::string(name) + ".obj")).string() + "'"));
  };
  const Image a = open("model"), b = open("camera"), c = open("unmarked");
  ASSERT_EQ(a.w, kWidth);
  ASSERT_EQ(b.w, kWidth);
  ASSERT_EQ(c.w, kWidth);
  auto differing = [](const Image& x, const Image& y) {
    const Region r;
    size_t n = 0;
    for (int v = r.y0; v < r.y1; ++v)
      for (int u = r.x0; u < r.x1; ++u) {
        const unsigned char *p = x.at(u, v), *q = y.at(u, v);
        n += std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 24;
      }
    return double(n) / double((r.x1 - r.x0) * (r.y1 - r.y0));
  };
  const double marked = differing(a, b), unmarked = differing(a, c);
  std::printf("view pixels differing from the model-frame face: marked camera-frame file %.2f%%, unmarked %.1f%%\n",
              100 * marked, 100 * unmarked);
  EXPECT_LT(marked, 0.005) << "the marked file is drawn as the model is";
  EXPECT_GT(unmarked, 0.05) << "the control: an unmarked camera-frame file is upside down";
}

TEST(StudioGui, EveryTabRenders) {
  REQUIRE_DISPLAY();
  for (const char* tab : {"capture", "import", "register", "compress", "play"}) {
    const Image img = load_png(shot(std::string("tab_") + tab + ".png", std::string("--tab ") + tab));
    EXPECT_EQ(img.w, kWidth) << tab;
    EXPECT_EQ(img.h, kHeight) << tab;
  }
}

TEST(StudioGui, FailedOpenIsLoggedAndStillExitsZero) {
  REQUIRE_DISPLAY();
  RunResult r;
  const Image img = load_png(shot("failed.png", "--open /nonexistent/missing.obj", &r));
  EXPECT_EQ(img.w, kWidth);
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("missing.obj"), std::string::npos) << r.output;
}

TEST(StudioGui, TexturedMeshShowsItsTexture) {
  REQUIRE_DISPLAY();
  const Image img =
      load_png(shot("textured.png", "--open '" + std::string(MESHREEL_APP_TEST_DATA_DIR) + "/checker_quad.obj'"));
  ASSERT_EQ(img.w, kWidth);
  size_t red = 0, blue = 0;
  const Region view;
  for (int y = view.y0; y < view.y1; ++y) {
    for (int x = view.x0; x < view.x1; ++x) {
      const unsigned char* p = img.at(x, y);
      if (p[0] > 2 * p[2] + 40 && p[0] > 2 * p[1]) ++red;
      if (p[2] > 2 * p[0] + 40 && p[2] > p[1] + 40) ++blue;
    }
  }
  EXPECT_GT(red, 10000u) << "red checker cells";
  EXPECT_GT(blue, 10000u) << "blue checker cells";
}

// The Import tab's crop step draws its region in the view with drag handles (yellow), and only while the
// Import tab shows it: a box set through the tab's field, then the default sphere; none on the Play tab.
TEST(StudioGui, ImportTabDrawsTheCropRegionWithHandles) {
  REQUIRE_DISPLAY();
  const std::string quad = "--open '" + std::string(MESHREEL_APP_TEST_DATA_DIR) + "/checker_quad.obj'";
  auto yellow = [](const Image& img) {
    size_t n = 0;
    const Region view;
    for (int y = view.y0; y < view.y1; ++y)
      for (int x = view.x0; x < view.x1; ++x) {
        const unsigned char* p = img.at(x, y);
        n += p[0] > 200 && p[1] > 150 && p[1] < 235 && p[2] < 120;
      }
    return n;
  };
  const Image box = load_png(shot("crop_box.png", quad + " --tab import --set import.crop_box=-40,-40,-40:40,40,40"));
  const Image sphere = load_png(shot("crop_sphere.png", quad + " --tab import"));
  const Image play = load_png(shot("crop_play.png", quad + " --tab play"));
  ASSERT_EQ(box.w, kWidth);
  std::printf("crop outline pixels: box %zu, sphere %zu, play tab %zu\n", yellow(box), yellow(sphere), yellow(play));
  EXPECT_GT(yellow(box), 400u);
  EXPECT_GT(yellow(sphere), 400u);
  EXPECT_LT(yellow(play), 20u);
}

TEST(StudioGui, ScalarMeshShowsTheColormapAndLegend) {
  REQUIRE_DISPLAY();
  const Image img =
      load_png(shot("scalar.png", "--open '" + std::string(MESHREEL_APP_TEST_DATA_DIR) + "/scalar_grid.ply'"));
  ASSERT_EQ(img.w, kWidth);
  // Viridis runs from purple to yellow: both ends must show.
  size_t yellow = 0, purple = 0;
  for (int y = 0; y < kHeight; ++y) {
    for (int x = 0; x < kWidth; ++x) {
      const unsigned char* p = img.at(x, y);
      if (p[0] > 150 && p[1] > 150 && p[2] < 90) ++yellow;
      if (p[2] > p[1] + 30 && p[0] > p[1] + 10) ++purple;
    }
  }
  EXPECT_GT(yellow, 500u);
  EXPECT_GT(purple, 500u);
}

}  // namespace

// ---- Playback of a .3ba ------------------------------------------------------------------------------

namespace {

// A 30 x 30 grid, 200 mm wide, with a travelling wave and a sideways drift: frames look clearly different.
std::string write_wave_3ba(const std::string& name) {
  meshreel::Animation anim;
  const int n = 30, frames = 12;
  meshreel::Mesh& t = anim.topology;
  t.V.resize(n * n, 3);
  t.F.resize(2 * (n - 1) * (n - 1), 3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) t.V.row(y * n + x) << x * 200.0f / (n - 1) - 100.0f, y * 200.0f / (n - 1) - 100.0f, 0.0f;
  }
  int k = 0;
  for (int y = 0; y + 1 < n; ++y) {
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x;
      t.F.row(k++) << a, a + 1, a + n;
      t.F.row(k++) << a + 1, a + n + 1, a + n;
    }
  }
  for (int f = 0; f < frames; ++f) {
    meshreel::MatrixX3f V = t.V;
    for (int i = 0; i < V.rows(); ++i) {
      V(i, 2) = 40.0f * std::sin(0.04f * V(i, 0) + 0.5f * f);
      V(i, 0) += 6.0f * f;
    }
    anim.frames.push_back(V);
  }
  meshreel::PcaParams p;
  p.components = 6;
  auto pca = meshreel::pca_compress(anim, p);
  EXPECT_TRUE(pca.ok());
  const meshreel::CompressedAnimation c = meshreel::make_compressed(anim, pca->pca);
  const std::string path = out_path(name);
  EXPECT_TRUE(meshreel::write_legacy_3ba(path, c).ok());
  return path;
}

double share_differing(const Image& a, const Image& b, Region r) {
  if (a.w != b.w || a.h != b.h || a.rgb.empty()) return 0.0;
  size_t differing = 0, total = 0;
  for (int y = r.y0; y < r.y1; ++y) {
    for (int x = r.x0; x < r.x1; ++x) {
      const unsigned char* p = a.at(x, y);
      const unsigned char* q = b.at(x, y);
      ++total;
      if (std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 24) ++differing;
    }
  }
  return static_cast<double>(differing) / static_cast<double>(total);
}

}  // namespace

TEST(StudioGui, PlayTabDrawsTheGpuAnimationAndFramesDiffer) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const std::string ba = write_wave_3ba("wave.3ba");
  RunResult r0;
  const Image empty = load_png(shot("play_empty.png", "--tab Play"));
  const Image f0 = load_png(shot("play_frame0.png", "--open '" + ba + "' --tab Play --play-frame 0", &r0));
  const Image f7 = load_png(shot("play_frame7.png", "--open '" + ba + "' --tab Play --play-frame 7"));
  ASSERT_FALSE(f0.rgb.empty()) << r0.output;
  EXPECT_NE(r0.output.find("legacy .3ba"), std::string::npos) << r0.output;
  const double drawn = share_differing(empty, f0, Region{});
  const double moved = share_differing(f0, f7, Region{});
  std::printf("animated mesh covers %.1f%% of the view; frames 0 and 7 differ in %.1f%%\n", 100 * drawn, 100 * moved);
  EXPECT_GT(drawn, 0.05);
  EXPECT_GT(moved, 0.02);
}

TEST(StudioGui, CompressAndRegisterTabsRenderWithAnAnimation) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const std::string ba = write_wave_3ba("wave_tabs.3ba");
  for (const char* tab : {"Compress", "Register"}) {
    RunResult r;
    const Image img = load_png(shot(std::string("tab_anim_") + tab + ".png", "--open '" + ba + "' --tab " + tab, &r));
    EXPECT_FALSE(img.rgb.empty()) << tab << ": " << r.output;
    EXPECT_EQ(r.output.find("error"), std::string::npos) << tab << ": " << r.output;
  }
}

TEST(StudioGui, ObjFrameFolderPlaysOnTheCpuPath) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  // A folder of OBJ frames: a square whose far corner lifts frame by frame.
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "obj_frames";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const int n = 20;
  for (int f = 0; f < 8; ++f) {
    FILE* file = std::fopen((dir / ("frame_" + std::to_string(f) + ".obj")).c_str(), "w");
    ASSERT_NE(file, nullptr);
    for (int y = 0; y < n; ++y) {
      for (int x = 0; x < n; ++x) {
        const float px = x * 10.0f - 95.0f, py = y * 10.0f - 95.0f;
        std::fprintf(file, "v %g %g %g\n", px, py + 15.0f * f * (x * y) / (n * n), 12.0f * f * x / n);
      }
    }
    for (int y = 0; y + 1 < n; ++y) {
      for (int x = 0; x + 1 < n; ++x) {
        const int a = y * n + x + 1;
        std::fprintf(file, "f %d %d %d\nf %d %d %d\n", a, a + 1, a + n, a + 1, a + n + 1, a + n);
      }
    }
    std::fclose(file);
  }
  RunResult r;
  const Image f0 = load_png(shot("objframes_0.png", "--open '" + dir.string() + "' --tab Play --play-frame 0", &r));
  const Image f7 = load_png(shot("objframes_7.png", "--open '" + dir.string() + "' --tab Play --play-frame 7"));
  ASSERT_FALSE(f0.rgb.empty()) << r.output;
  EXPECT_NE(r.output.find("8 frames"), std::string::npos) << r.output;
  const double moved = share_differing(f0, f7, Region{});
  std::printf("OBJ frames 0 and 7 differ in %.1f%% of the view\n", 100 * moved);
  EXPECT_GT(moved, 0.02);
}

// ---- Capture tab ----------------------------------------------------------------------------------------

TEST(StudioGui, CaptureSourceShowsTheLiveDepthView) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const std::string oni = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_face_expressions.oni";
  if (!fs::exists(oni)) GTEST_SKIP() << "bundled recording absent: " << oni;
  const Image without = load_png(shot("capture_none.png", "--tab Capture"));
  const std::string png = out_path("capture_oni.png");
  const RunResult r =
      run_studio("--tab Capture --capture-source 'oni:" + oni + "' --frames 30 --screenshot '" + png + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("capture: opened"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("error"), std::string::npos) << r.output;
  const Image with = load_png(png);
  ASSERT_EQ(with.w, kWidth) << r.output;
  // The Capture tab's column (left, above the asset list): the colour-mapped depth image sits there.
  const Region tab{8, 40, 370, 360};
  const double image = share_differing(without, with, tab);
  // The live point cloud lands in the shared viewport too.
  const double cloud = share_differing(without, with, Region{});
  std::printf("capture tab differs in %.1f%% of its column and %.1f%% of the view\n", 100 * image, 100 * cloud);
  EXPECT_GT(image, 0.15);
  EXPECT_GT(cloud, 0.02);
  // The recording has colour (the bundled sensor renders the face's albedo): the colour image beside the
  // depth image (the right half of the column's image row) shows skin, red above green above blue.
  auto skin = [](const Image& img) {
    size_t n = 0;
    for (int y = 175; y < 300; ++y)
      for (int x = 190; x < 360; ++x) {
        const unsigned char* p = img.at(x, y);
        n += p[0] > 120 && p[0] > p[1] + 15 && p[1] > p[2] + 5;
      }
    return n;
  };
  EXPECT_GT(skin(with), 1500u) << "no skin-coloured pixels where the colour image shows";
  EXPECT_LT(skin(without), 50u);
}

// The Capture tab's *colour camera offset* reaches the source: a virtual sensor whose colour camera sits 25 mm
// beside its depth camera (and so offers no registration) is reprojected with the given pose; without the
// field the log says the colour camera is assumed at the depth camera. (The colour itself against the
// registered truth: CaptureCli.ColourCameraOffsetReprojectsAnUnregisteredSensorsColour.)
TEST(StudioGui, CaptureColourOffsetFieldReachesTheSource) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "colour_offset";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string spec = (dir / "beside.vsensor").string();
  {
    std::ofstream f(spec);
    f << "mesh = " << MESHREEL_REPO_DIR << "/data/ict-face/ict_neutral.obj\nmesh_unit = cm\ndistance_mm = 650\n"
      << "width = 160\nheight = 120\nfx = 131.25\nfy = 131.25\ncolor = on\ncolor_offset_mm = 25,0,0\n";
  }
  for (const bool given : {true, false}) {
    const RunResult r = run_studio(std::string("--tab Capture ") + (given ? "--set capture.color_offset_mm=25,0,0 " : "") +
                                   "--set 'capture.source=virtual:" + spec + "' --frames 20");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_NE(r.output.find(given ? "capture: colour reprojected through the colour stream's field of view and the given depth-to-colour pose"
                                  : "the colour camera assumed at the depth camera"),
              std::string::npos)
        << r.output;
  }
  const RunResult bad = run_studio("--tab Capture --set capture.color_offset_mm=25,0 --frames 2");
  EXPECT_NE(bad.output.find("capture.color_offset_mm: colour camera offset: expected X,Y,Z"), std::string::npos) << bad.output;
}

// ---- Capture tab actions (--capture-action) ---------------------------------------------------------------

namespace {

// One `--list-assets` line: "asset: NAME | KIND | N points | F faces | K frames | normals yes|no | box mm ...".
struct ListedAsset {
  std::string name, kind;
  long long points = -1, faces = -1, frames = -1, scans = -1;
  bool normals = false;
  float box[6] = {0, 0, 0, 0, 0, 0};  // min xyz, max xyz
};

std::vector<ListedAsset> listed_assets(const std::string& output) {
  std::vector<ListedAsset> out;
  size_t at = 0;
  while ((at = output.find("asset: ", at)) != std::string::npos) {
    const size_t end = output.find('\n', at);
    const std::string line = output.substr(at + 7, end - at - 7);
    at = end;
    ListedAsset a;
    const size_t bar = line.find(" | ");
    if (bar == std::string::npos) continue;
    a.name = line.substr(0, bar);
    char kind[64] = {0}, normals[8] = {0};
    if (std::sscanf(line.c_str() + bar + 3, "%63[^|]| %lld points | %lld faces | %lld frames | normals %7s | box mm %f %f %f .. %f %f %f",
                    kind, &a.points, &a.faces, &a.frames, normals, &a.box[0], &a.box[1], &a.box[2], &a.box[3], &a.box[4],
                    &a.box[5]) != 11) {
      continue;
    }
    a.kind = kind;
    while (!a.kind.empty() && a.kind.back() == ' ') a.kind.pop_back();
    if (const size_t sc = line.find(" | scans "); sc != std::string::npos) a.scans = std::atoll(line.c_str() + sc + 9);
    a.normals = std::string(normals) == "yes";
    out.push_back(a);
  }
  return out;
}

const std::string kBundledOni = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_face_expressions.oni";
const std::string kBundledSensor = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_face_sensor.vsensor";

}  // namespace

TEST(StudioGui, CaptureScanOfTheBundledRecordingLandsInTheAssetStore) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  if (!fs::exists(kBundledOni)) GTEST_SKIP() << "bundled recording absent: " << kBundledOni;
  const RunResult r = run_studio("--tab Capture --capture-source 'oni:" + kBundledOni +
                                 "' --capture-action scan --capture-frames 10 --list-assets --frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("points from 10 frames"), std::string::npos) << r.output;
  const ListedAsset* scan = nullptr;
  const std::vector<ListedAsset> assets = listed_assets(r.output);
  for (const ListedAsset& a : assets) {
    if (a.name.rfind("scan of oni:", 0) == 0) scan = &a;
  }
  ASSERT_NE(scan, nullptr) << r.output;
  EXPECT_EQ(scan->kind, "point cloud") << r.output;
  // 320 x 240 frames of a head 650 mm away in front of a wall 250 mm behind it, cut at 300..1500 mm: most
  // pixels, never more than the image holds.
  EXPECT_GT(scan->points, 30000) << r.output;
  EXPECT_LE(scan->points, 320 * 240) << r.output;
  EXPECT_TRUE(scan->normals) << r.output;
  // The view frame (docs/capture.md): the subject in front of the camera at negative z (the camera frame has
  // it at +538..+902 mm: nose to wall).
  EXPECT_LT(scan->box[5], -400.0f) << "nearest point: " << scan->box[5];
  EXPECT_GT(scan->box[2], -1000.0f) << "farthest point: " << scan->box[2];
}

TEST(StudioGui, CaptureRecordWritesAnOniAndGenerateMakesPerFrameMeshes) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  if (!fs::exists(kBundledSensor)) GTEST_SKIP() << "bundled sensor spec absent: " << kBundledSensor;
  // The bundled spec takes its expressions from ../shared/data (not bundled).
  const std::string blend = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/ict_expressions_f32.bin";
  if (!fs::exists(blend)) GTEST_SKIP() << "the ICT expressions the bundled sensor plays are absent: " << blend;
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "capture_record";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string oni = (dir / "take.oni").string();
  const int frames = 6;
  const RunResult r = run_studio("--tab Capture --capture-source 'virtual:" + kBundledSensor +
                                 "' --capture-action record --capture-action generate --capture-frames " +
                                 std::to_string(frames) + " --capture-record-to '" + oni + "' --list-assets --frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.find("error"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(oni)) << r.output;

  // The file plays back through OpenNI2 with about the frames asked for (the recorder is asynchronous and may
  // keep one fewer or one more, docs/capture.md), every one 320 x 240 with the face in it.
  auto src = meshreel::capture::open_oni_file(oni);
  ASSERT_TRUE(src.ok()) << src.error().message;
  int in_file = 0;
  while (true) {
    auto f = (*src)->next_frame(2000);
    ASSERT_TRUE(f.ok()) << f.error().message;
    if (!f->has_value()) break;
    EXPECT_EQ((*f)->width(), 320);
    EXPECT_EQ((*f)->height(), 240);
    EXPECT_GT(std::count_if((*f)->depth.begin(), (*f)->depth.end(), [](uint16_t d) { return d > 0; }), 20000);
    ++in_file;
  }
  (*src)->close();
  EXPECT_GE(in_file, frames - 1);
  EXPECT_LE(in_file, frames + 1);
  EXPECT_NE(r.output.find("Record: " + std::to_string(in_file) + " frames to " + oni), std::string::npos) << r.output;

  // Generate meshes read that file back into one take: a point cloud per frame (at most --capture-frames),
  // each a face.
  int takes = 0;
  for (const ListedAsset& a : listed_assets(r.output)) {
    if (a.kind != "take") continue;
    ++takes;
    EXPECT_EQ(a.name, "take take");
    EXPECT_EQ(a.frames, std::min(in_file, frames)) << r.output;
    EXPECT_GT(a.points, 20000) << a.name;
    EXPECT_TRUE(a.normals) << a.name;
    EXPECT_LT(a.box[5], -400.0f) << a.name << ": the view frame puts the subject at negative z";
  }
  EXPECT_EQ(takes, 1) << r.output;
  EXPECT_NE(r.output.find("Generate meshes: " + std::to_string(std::min(in_file, frames)) + " frames in a take"),
            std::string::npos)
      << r.output;
}

// ---- The artist's whole path (issue: capture -> register -> compress -> play) ---------------------------

// Record a take from the bundled virtual sensor, generate its frames, track the base model through it with
// the deformation graph, compress, save, and play the saved file: every step a button press, as an artist
// clicks. The sensor here is the bundled one's subject with the jaw opening at once (so a few frames move).
TEST(StudioGui, RecordGenerateTrackCompressSaveAndPlay) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const std::string blend = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/ict_expressions_f32.bin";
  if (!fs::exists(blend)) GTEST_SKIP() << "the ICT expressions are absent: " << blend;
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "click_through";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string base = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_neutral.obj";
  const std::string spec = (dir / "jaw.vsensor").string();
  {
    std::ofstream f(spec);
    f << "mesh = " << base << "\nmesh_unit = cm\nblendshapes = " << fs::absolute(blend).string()
      << "\nshapes = 30\nhold_frames = 1\nframes_per_key = 2\ndistance_mm = 650\nbackground_mm = 250\n"
         "width = 320\nheight = 240\nfx = 262.5\nfy = 262.5\nfps = 30\nseed = 3\n";
  }
  const std::string oni = (dir / "take.oni").string(), saved = (dir / "face.3ba").string();
  const RunResult r = run_studio(
      "--open '" + base + "' --capture-source 'virtual:" + spec + "' --set capture.frames=4 --set capture.max_depth_mm=800 --set capture.record_to='" + oni +
      "' --press capture.record --press capture.generate --set register.source='" + base +
      "' --set register.take='take take' --set register.method=graph --set register.node_spacing_mm=30"
      " --press register.track --set compress.max_error_mm=0.5 --set compress.save_to='" + saved +
      "' --press compress.run --press compress.save --list-assets --save-project '" + (dir / "session.mrproj").string() +
      "' --frames 2", project_env(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("frames tracked (0 failed)"), std::string::npos) << r.output;
  // The take asset is tracked from the recording it was generated from (denoised depth frames with the
  // sensor's noise model), not from its point clouds.
  EXPECT_NE(r.output.find("frames read from the recording " + oni), std::string::npos) << r.output;
  // The whole session as a project: opened again, the same assets come back (the take made again from the
  // recording it refers to, the compressed animation from its .3ba bytes).
  {
    const RunResult again = run_studio("--open-project '" + (dir / "session.mrproj").string() + "' --list-assets --frames 2",
                                       project_env(dir));
    ASSERT_EQ(again.exit_code, 0) << again.output;
    const auto before = listed_assets(r.output), after = listed_assets(again.output);
    ASSERT_EQ(before.size(), after.size()) << again.output;
    for (size_t i = 0; i < before.size(); ++i) {
      EXPECT_EQ(before[i].name, after[i].name);
      EXPECT_EQ(before[i].kind, after[i].kind) << before[i].name;
      EXPECT_EQ(before[i].points, after[i].points) << before[i].name;
      EXPECT_EQ(before[i].faces, after[i].faces) << before[i].name;
      EXPECT_EQ(before[i].frames, after[i].frames) << before[i].name;
      // The scans Play shows beside a tracked animation (and its compressed form) come back with it.
      EXPECT_EQ(before[i].scans, after[i].scans) << before[i].name;
      if (before[i].kind == "animation") {
        EXPECT_EQ(before[i].scans, before[i].frames) << before[i].name;
      }
      // A take comes back read again from its recording: its frames, counts and near its box (the .oni
      // playback gave a box 1-14 mm different in one run under load: a frame other than the first may lead).
      const double tolerance = before[i].kind == "take" ? 25.0 : 0.01;
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(before[i].box[k], after[i].box[k], tolerance) << before[i].name;
    }
    auto info = meshreel::inspect_project((dir / "session.mrproj").string());
    ASSERT_TRUE(info.ok()) << info.error().message;
    for (const auto& a : info->assets) {
      if (a.kind == meshreel::ProjectAssetKind::Take) {
        EXPECT_FALSE(a.take_reference.empty()) << "a take of a recording is kept by reference";
      }
      if (a.kind == meshreel::ProjectAssetKind::Animation) {
        EXPECT_FALSE(a.take_reference.empty()) << a.name << ": the scans it was tracked from are kept by reference";
      }
    }
  }
  ASSERT_TRUE(fs::exists(saved)) << r.output;
  // The saved file: the base model's vertices, one frame per recorded frame.
  int take_frames = -1;
  for (const ListedAsset& a : listed_assets(r.output)) {
    if (a.kind == "take") take_frames = static_cast<int>(a.frames);
  }
  ASSERT_GE(take_frames, 3) << r.output;
  auto file = meshreel::inspect_3ba(saved);
  ASSERT_TRUE(file.ok()) << file.error().message;
  EXPECT_EQ(file->vertices, 26719);
  EXPECT_EQ(file->frames, take_frames);
  // It plays: the frame with the jaw open differs from the first.
  RunResult p0;
  const Image f0 = load_png(shot("click_frame0.png", "--open '" + saved + "' --tab Play --play-frame 0", &p0));
  const Image fk = load_png(shot("click_frame_last.png", "--open '" + saved + "' --tab Play --play-frame " + std::to_string(take_frames - 1)));
  ASSERT_FALSE(f0.rgb.empty()) << p0.output;
  const Image empty = load_png(shot("click_empty.png", "--tab Play"));
  const double drawn = share_differing(empty, f0, Region{});
  const double moved = share_differing(f0, fk, Region{});
  std::printf("tracked face covers %.1f%% of the view; first and last frames differ in %.2f%%\n", 100 * drawn, 100 * moved);
  EXPECT_GT(drawn, 0.03);
  EXPECT_GT(moved, 0.001);
}

// The example, as it stands: a base model and a glob of PLY scans in mm, tracked with the graph,
// compressed and saved from the command line. The .3ba has the base model's vertex count, one frame per
// scan, in the scans' frame and unit (each frame lands on its scan).
// The Import tab's preparation steps end to end on the real textured head scan (lpshead: 8,844 vertices,
// quads, a 4096x4096 texture), through the buttons' --press names: orient, clean, decimate, undo, redo, save.
// The saved OBJ has the decimated vertex count, its texture copied beside it and the MTL naming it.
TEST(StudioGui, ImportTabPreparesTheRealHeadScanWithUndo) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const std::string head = std::string(MESHREEL_SHARED_DATA_DIR) + "/photogrammetry/lpshead/head.obj";
  if (!fs::exists(head)) GTEST_SKIP() << "real data absent: " << head;
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "prepare";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string out = (dir / "base.obj").string();
  // The box: the upper 80 % of the scan as the workbench reads it (the same unit guess), cutting the neck.
  auto in = meshreel::read_mesh(head);
  ASSERT_TRUE(in.ok()) << in.error().message;
  const meshreel::AlignedBox3 b = meshreel::bounding_box(in->mesh.V);
  char box[160];
  std::snprintf(box, sizeof box, "%.3f,%.3f,%.3f:%.3f,%.3f,%.3f", b.min.x() - 1, b.min.y() + 0.2 * b.size().y(),
                b.min.z() - 1, b.max.x() + 1, b.max.y() + 1, b.max.z() + 1);
  const RunResult r = run_studio("--open '" + head + "' --set import.crop_box=" + box + " --press import.crop"
                                 " --press import.orient --set import.keep_largest=on"
                                 " --press import.clean --set import.decimate=3000 --press import.decimate"
                                 " --press import.undo --press import.redo --set import.save_to='" + out +
                                 "' --press import.save --frames 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("orient: turned"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("crop: "), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("crop: 0 of"), std::string::npos) << "the box cuts the neck\n" << r.output;
  EXPECT_NE(r.output.find("undone: decimate"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("redone: decimate"), std::string::npos) << r.output;
  meshreel::ReadMeshParams rp;
  rp.units = meshreel::Unit::Millimetre;
  auto saved = meshreel::read_mesh(out, rp);
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  // The budget is met within the simplifier's tolerance (2%), the texture mapping kept.
  EXPECT_NEAR(double(saved->mesh.V.rows()), 3000.0, 60.0);
  EXPECT_TRUE(saved->mesh.has_uvs());
  ASSERT_FALSE(saved->mesh.material.texture_path.empty()) << "the MTL names the texture";
  EXPECT_TRUE(fs::exists(saved->mesh.material.texture_path)) << saved->mesh.material.texture_path;
  EXPECT_EQ(fs::path(saved->mesh.material.texture_path).parent_path(), fs::path(out).parent_path())
      << "copied beside the OBJ";
  // A step without what it needs fails with the reason (exit 1), and nothing is undone that was not done.
  const RunResult bad = run_studio("--open '" + head + "' --press import.scale --frames 1");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("pick the first point"), std::string::npos) << bad.output;
  const RunResult none = run_studio("--open '" + head + "' --press import.undo --frames 1");
  EXPECT_EQ(none.exit_code, 1) << none.output;
  EXPECT_NE(none.output.find("nothing to undo"), std::string::npos) << none.output;
}

// The Import tab's photo-set check: a synthetic COLMAP model of a good shoot (three rings, 10 deg steps) and
// of one missing its 135 deg ring with a 30 deg gap; the verdicts land in the log, the cameras as one frustum
// (5 vertices) per photo beside the sparse points.
TEST(StudioGui, ImportTabChecksAPhotoSet) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  using namespace meshreel::photo_test;
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "photos";
  fs::remove_all(dir);
  const Shoot good = make_shoot({});
  write_colmap(dir / "good", good);
  ShootParams sp;
  sp.ring_polar_deg = {90.0, 45.0};
  sp.skip_azimuths_deg = {130.0, 140.0, 150.0};
  write_colmap(dir / "bad", make_shoot(sp));
  const RunResult g = run_studio("--set import.photos='" + (dir / "good").string() + "' --press import.photos --list-assets"
                                 " --screenshot '" + out_path("photos_good.png") + "' --frames 3");
  ASSERT_EQ(g.exit_code, 0) << g.output;
  EXPECT_NE(g.output.find(std::to_string(good.cameras.size()) + " photos (COLMAP text model): pass"), std::string::npos)
      << g.output;
  EXPECT_NE(g.output.find(std::to_string(5 * good.cameras.size())), std::string::npos) << "the frusta's vertices\n" << g.output;
  const RunResult b = run_studio("--set import.photos='" + (dir / "bad").string() + "' --press import.photos --frames 2");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_NE(b.output.find(": fail"), std::string::npos) << b.output;
  EXPECT_NE(b.output.find("rings fail"), std::string::npos) << b.output;
  const RunResult missing = run_studio("--set import.photos='" + (dir / "none").string() + "' --press import.photos --frames 1");
  EXPECT_EQ(missing.exit_code, 1) << missing.output;
  EXPECT_NE(missing.output.find((dir / "none").string()), std::string::npos) << "the error names the path\n" << missing.output;
}

TEST(StudioGui, TrackAGlobOfScansFromTheCommandLine) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "scan_glob";
  fs::remove_all(dir);
  fs::create_directories(dir / "scans");
  meshreel::WriteMeshParams wp;
  wp.units = meshreel::Unit::Millimetre;
  const std::string base = (dir / "base.obj").string();
  ASSERT_TRUE(meshreel::write_mesh(base, meshreel::test::bent_strip(0.0), wp).ok());
  const double bends[4] = {0.0004, 0.0008, 0.0012, 0.0016};
  for (int k = 0; k < 4; ++k) {
    meshreel::Mesh scan = meshreel::test::bent_strip(bends[k]);
    scan.F.resize(0, 3);  // point scans
    ASSERT_TRUE(meshreel::write_mesh((dir / "scans" / ("s" + std::to_string(k) + ".ply")).string(), scan, wp).ok());
  }
  const std::string out = (dir / "out.3ba").string();
  const RunResult r = run_studio("--open '" + base + "' --set register.source='" + base + "' --set register.take='" +
                                 (dir / "scans").string() + "/*.ply' --set register.units=mm --set register.method=graph"
                                 " --set register.start=given --set register.second_pass=on --set register.source_pose=on"
                                 " --set register.head_smooth_frames=1.5 --set register.smooth_expression=auto --press register.track"
                                 " --set compress.max_error_mm=0.5"
                                 " --set compress.save_to='" + out + "' --press compress.run --press compress.save"
                                 " --list-assets --frames 3");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The Register tab's second pass, head-track and expression smoothing ran (the job's summary says so).
  EXPECT_NE(r.output.find("4 of 4 frames tracked (0 failed), then a second pass; head track smoothed (sigma 1.5"),
            std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("; expression smoothed (sigma "), std::string::npos) << r.output;
  auto file = meshreel::read_3ba(out);
  ASSERT_TRUE(file.ok()) << file.error().message;
  const meshreel::Animation anim = meshreel::decode_animation(*file);
  ASSERT_EQ(anim.num_frames(), 4);
  ASSERT_EQ(anim.num_vertices(), meshreel::test::bent_strip(0.0).V.rows());
  for (int k = 0; k < 4; ++k) {
    const meshreel::MatrixX3f truth = meshreel::test::bent_strip(bends[k]).V;
    const double rms = std::sqrt((anim.frames[static_cast<size_t>(k)] - truth).rowwise().squaredNorm().mean());
    EXPECT_LT(rms, 1.0) << "frame " << k << ": not on its scan (another frame or unit?)";
  }
  // A bad value is a failed step: exit 1 with the reason; an unknown field exits 2.
  const RunResult bad = run_studio("--set register.method=wobbly --frames 1");
  EXPECT_EQ(bad.exit_code, 1) << bad.output;
  EXPECT_NE(bad.output.find("wobbly"), std::string::npos) << bad.output;
  EXPECT_EQ(run_studio("--set register.colour=red --frames 1").exit_code, 2);
  const RunResult bad_smooth = run_studio("--set register.head_smooth_frames=-2 --frames 1");
  EXPECT_EQ(bad_smooth.exit_code, 1) << bad_smooth.output;
  EXPECT_NE(bad_smooth.output.find("register.head_smooth_frames"), std::string::npos) << bad_smooth.output;
  const RunResult bad_expr = run_studio("--set register.smooth_expression=lots --frames 1");
  EXPECT_EQ(bad_expr.exit_code, 1) << bad_expr.output;
  EXPECT_NE(bad_expr.output.find("register.smooth_expression"), std::string::npos) << bad_expr.output;
  const RunResult bad_pose = run_studio("--set register.source_pose=maybe --frames 1");
  EXPECT_EQ(bad_pose.exit_code, 1) << bad_pose.output;
  EXPECT_NE(bad_pose.output.find("register.source_pose"), std::string::npos) << bad_pose.output;
  const RunResult bad_refit = run_studio("--set register.measurement_refit=perhaps --frames 1");
  EXPECT_EQ(bad_refit.exit_code, 1) << bad_refit.output;
  EXPECT_NE(bad_refit.output.find("register.measurement_refit"), std::string::npos) << bad_refit.output;
  const RunResult nothing = run_studio("--press compress.run --frames 1");
  EXPECT_EQ(nothing.exit_code, 1) << nothing.output;
}

// The Register tab's "refine pose on measurements" (docs/registration.md): on by default, switched off by
// --set as by its checkbox, and kept with the session's project, so a reopened session tracks as it did.
TEST(StudioGui, TrackingSettingsTravelWithTheProject) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "measurement_refit";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto setting_in = [](const fs::path& project) {
    std::ifstream f(project / meshreel::kProjectManifestName);
    std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    text.erase(std::remove_if(text.begin(), text.end(), [](char c) { return c == ' ' || c == '\n'; }), text.end());
    for (const char* v : {"on", "off"})
      if (text.find(std::string("\"register.measurement_refit\":\"") + v + "\"") != std::string::npos) return std::string(v);
    return std::string("missing");
  };
  const fs::path by_default = dir / "default.mrproj", off = dir / "off.mrproj", again = dir / "again.mrproj";
  RunResult r = run_studio("--save-project '" + by_default.string() + "' --frames 2", project_env(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(setting_in(by_default), "on");
  r = run_studio("--set register.measurement_refit=off --save-project '" + off.string() + "' --frames 2", project_env(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(setting_in(off), "off");
  // Reopened and saved again: still off.
  r = run_studio("--open-project '" + off.string() + "' --save-project '" + again.string() + "' --frames 2", project_env(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(setting_in(again), "off");
  // The background cut, the onset keeping and the rigid answer where nothing moved travel the same way: 50 mm,
  // off and on by default.
  const auto manifest = [](const fs::path& project) {
    std::ifstream f(project / meshreel::kProjectManifestName);
    std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    text.erase(std::remove_if(text.begin(), text.end(), [](char c) { return c == ' ' || c == '\n'; }), text.end());
    return text;
  };
  EXPECT_NE(manifest(by_default).find("\"register.keep_onsets\":\"off\""), std::string::npos);
  EXPECT_NE(manifest(by_default).find("\"register.rigid_when_still\":\"on\""), std::string::npos) << manifest(by_default);
  EXPECT_NE(manifest(by_default).find("\"register.background_gap_mm\":\"50"), std::string::npos) << manifest(by_default);
  const fs::path set = dir / "set.mrproj", set_again = dir / "set_again.mrproj";
  r = run_studio("--set register.keep_onsets=on --set register.background_gap_mm=80 --set register.rigid_when_still=off "
                 "--save-project '" + set.string() +
                 "' --frames 2", project_env(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_studio("--open-project '" + set.string() + "' --save-project '" + set_again.string() + "' --frames 2", project_env(dir));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(manifest(set_again).find("\"register.keep_onsets\":\"on\""), std::string::npos) << manifest(set_again);
  EXPECT_NE(manifest(set_again).find("\"register.background_gap_mm\":\"80"), std::string::npos) << manifest(set_again);
  EXPECT_NE(manifest(set_again).find("\"register.rigid_when_still\":\"off\""), std::string::npos) << manifest(set_again);
  r = run_studio("--set register.background_gap_mm=-5 --frames 1", project_env(dir));
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("register.background_gap_mm"), std::string::npos) << r.output;
}

namespace {

// Starts meshreel-studio in the background (its own pid: sh execs it) with output to `log`.
pid_t start_studio(const std::string& args, const std::string& env, const std::string& log) {
  const std::string cmd = "exec env " + env + "'" + MESHREEL_STUDIO_EXE + "' " + args + " >'" + log + "' 2>&1";
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

void kill_studio(pid_t pid) {
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
}

}  // namespace

// Nothing lost, nothing torn: a project saved and reopened; the workbench killed (SIGKILL) at many moments
// while it autosaves a bigger mesh, and once in the middle of a long job. After every kill the project reads
// back as it was saved and the recovery copy is either absent or whole; the next start with --recover yes
// brings back the last autosaved state.
TEST(StudioGui, KilledWhileAutosavingOrWorkingLosesNothingAndTearsNothing) {
  if (!have_display()) GTEST_SKIP() << "no DISPLAY";
  const fs::path dir = fs::path(MESHREEL_GUI_TEST_OUT_DIR) / "killed";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string env = project_env(dir);
  const std::string quad = std::string(MESHREEL_APP_TEST_DATA_DIR) + "/checker_quad.obj";
  const std::string face = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_neutral.obj";
  const fs::path project = dir / "session.mrproj";
  const std::string recovery = meshreel::recovery_path(project.string());

  RunResult r = run_studio("--open '" + quad + "' --save-project '" + project.string() + "' --frames 2", env);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_TRUE(meshreel::read_project(project.string()).ok());
  EXPECT_FALSE(fs::exists(recovery)) << "a saved session needs no recovery copy";
  r = run_studio("--open-project '" + project.string() + "' --list-assets --frames 2", env);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  ASSERT_EQ(listed_assets(r.output).size(), 1u) << r.output;
  EXPECT_EQ(listed_assets(r.output)[0].name, "checker_quad.obj") << r.output;

  // The face (26,719 vertices) opened into the project: each start autosaves it; kills land before, during
  // and after that autosave.
  auto check_after_kill = [&](const std::string& when) {
    auto p = meshreel::read_project(project.string());
    ASSERT_TRUE(p.ok()) << when << ": the project does not read: " << p.error().message;
    EXPECT_EQ(p->assets.size(), 1u) << when << ": the saved project changed";
    // A kill before the first autosave's manifest leaves blobs and no manifest: no copy yet (the next save
    // clears them). Once there is a manifest, it must read whole.
    if (fs::exists(fs::path(recovery) / "project.json")) {
      auto rec = meshreel::read_project(recovery);
      EXPECT_TRUE(rec.ok()) << when << ": the recovery copy is torn: " << rec.error().message;
    }
  };
  bool whole_copy_seen = false;
  auto whole_copy = [&] {
    if (!fs::exists(fs::path(recovery) / "project.json")) return false;
    auto rec = meshreel::read_project(recovery);
    return rec.ok() && rec->assets.size() == 2;
  };
  for (int k = 0; k < 8; ++k) {
    // Fixed delays spread over the start, the open and the autosave; the last run waits for a whole copy
    // (however busy the machine), so at least one kill comes after a finished autosave.
    const int delay_ms = 300 + 400 * k;
    fs::remove_all(recovery);  // each run's copy is its own (the last run's must not count for this one)
    const pid_t pid = start_studio("--open-project '" + project.string() + "' --open '" + face +
                                   "' --recover no --autosave-seconds 0.05 --frames 100000",
                                   env, (dir / ("kill" + std::to_string(k) + ".log")).string());
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    for (int i = 0; k == 7 && i < 600 && !whole_copy(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    kill_studio(pid);
    const std::string when = "killed after " + std::to_string(delay_ms) + " ms";
    check_after_kill(when);
    whole_copy_seen = whole_copy_seen || whole_copy();
  }
  EXPECT_TRUE(whole_copy_seen) << "no kill came after a finished autosave of the face";

  // Killed in the middle of a long job (tracking the bundled recording): the state autosaved before it comes
  // back.
  const std::string oni = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_face_expressions.oni";
  fs::remove_all(recovery);  // the copy waited for below must be this run's
  const pid_t pid = start_studio("--open-project '" + project.string() + "' --open '" + face + "' --recover no " +
                                 "--autosave-seconds 0.05 --set register.source='" + face + "' --set register.take='" +
                                 oni + "' --press register.track --frames 100000",
                                 env, (dir / "kill_job.log").string());
  ASSERT_GT(pid, 0);
  // The face's autosave lands when its open job has finished, which is when tracking starts (the press waits
  // for the open); 1.5 s later the track (29 frames of the graph) is well under way.
  for (int i = 0; i < 600 && !fs::exists(fs::path(recovery) / "project.json"); ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  kill_studio(pid);
  check_after_kill("killed while tracking");
  ASSERT_TRUE(fs::exists(recovery));

  r = run_studio("--open-project '" + project.string() + "' --recover yes --list-assets --frames 2", env);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto assets = listed_assets(r.output);
  ASSERT_EQ(assets.size(), 2u) << r.output;
  EXPECT_EQ(assets[1].name, "ict_neutral.obj");
  EXPECT_EQ(assets[1].points, 26719);
  // Answered no, the copy goes and the project opens as saved.
  r = run_studio("--open-project '" + project.string() + "' --recover no --list-assets --frames 2", env);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(listed_assets(r.output).size(), 1u) << r.output;
  EXPECT_FALSE(fs::exists(recovery));
}
