// The web player (web/) in a real headless Chromium, on files the tests make with the CLI: its decode of a
// legacy and a v1 file against `meshreel decompress`, its pictures (the moving part moves, the texture shows)
// and its readable error on truncated, corrupt and hostile files. Skipped with a message where Chromium
// cannot start.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

#include "../cli/cli_support.h"
#include "headless_chromium.h"
#include "meshreel/io/obj.h"

namespace {

namespace fs = std::filesystem;
using meshreel::cli_test::CliRun;
using meshreel::web_test::ChromiumOptions;
using meshreel::web_test::HeadlessChromium;

constexpr int kGrid = 21;  // vertices per side, 10 mm apart
constexpr int kFrames = 12;
constexpr int kMovingFrame = 3;  // the right half is 40 * sin(1.5) = 39.9 mm up here, at rest in frame 0

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

void write_bytes(const fs::path& p, const std::string& b) {
  std::ofstream(p, std::ios::binary).write(b.data(), std::streamsize(b.size()));
}

std::string cli(const std::string& args) {
  const CliRun r = meshreel::cli_test::run_cli(args);
  EXPECT_EQ(r.exit_code, 0) << args << "\n" << r.out;
  return r.out;
}

// A 200 x 200 mm grid facing +z with a texture red on its left half and blue on its right. The left half
// never moves; the right half slides up and down, more the further right, so frame 0 and kMovingFrame differ
// on the right only. Compressed by the CLI to v1 (texture embedded) and to the legacy layout, both decoded
// back by `meshreel decompress`: the reference the player must match.
struct Take {
  fs::path dir, texture, v1, legacy, v1_frames, legacy_frames;
};

Take make_take(const std::string& name) {
  Take t;
  t.dir = meshreel::cli_test::fresh_temp_dir("meshreel_web_", name);
  const fs::path frames = t.dir / "frames";
  fs::create_directories(frames);
  cv::Mat tex(64, 64, CV_8UC3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      tex.at<cv::Vec3b>(y, x) = x < 32 ? cv::Vec3b(30, 30, 220) : cv::Vec3b(220, 60, 30);  // BGR
  t.texture = frames / "skin.png";
  EXPECT_TRUE(cv::imwrite(t.texture.string(), tex));
  std::ofstream(frames / "skin.mtl") << "newmtl skin\nKd 1 1 1\nmap_Kd skin.png\n";
  const int half = kGrid / 2;
  for (int f = 0; f < kFrames; ++f) {
    char file[32];
    std::snprintf(file, sizeof file, "frame_%02d.obj", f);
    std::ofstream o(frames / file);
    o << "mtllib skin.mtl\nusemtl skin\n";
    for (int y = 0; y < kGrid; ++y)
      for (int x = 0; x < kGrid; ++x) {
        const double lift = x > half ? 40.0 * std::sin(0.5 * f) * (x - half) / half : 0.0;
        o << "v " << 10 * x << " " << 10 * y + lift << " 0\n";
      }
    for (int y = 0; y < kGrid; ++y)
      for (int x = 0; x < kGrid; ++x)
        o << "vt " << x / double(kGrid - 1) << " " << y / double(kGrid - 1) << "\n";
    for (int y = 0; y + 1 < kGrid; ++y)
      for (int x = 0; x + 1 < kGrid; ++x) {
        const int a = y * kGrid + x + 1, b = a + 1, c = a + kGrid + 1, d = a + kGrid;
        o << "f " << a << "/" << a << " " << b << "/" << b << " " << c << "/" << c << "\n";
        o << "f " << a << "/" << a << " " << c << "/" << c << " " << d << "/" << d << "\n";
      }
  }
  t.v1 = t.dir / "take.3ba";
  t.legacy = t.dir / "take_legacy.3ba";
  t.v1_frames = t.dir / "v1_frames";
  t.legacy_frames = t.dir / "legacy_frames";
  cli("compress --in " + frames.string() + " --units mm --out " + t.v1.string() + " --max-error-mm 0.05");
  cli("compress --in " + frames.string() + " --units mm --out " + t.legacy.string() +
      " --format legacy --components 6");
  cli("decompress " + t.v1.string() + " --out-dir " + t.v1_frames.string());
  cli("decompress " + t.legacy.string() + " --out-dir " + t.legacy_frames.string());
  return t;
}

// Waits until the player has settled (drawn frame `want`, or any frame when want < 0; or shown an error; or
// asks for a file) and two more animation frames have been composited, then returns what the page shows.
std::string settled_expression(int want, int limit_ms) {
  return R"JS(new Promise((resolve) => {
  const t0 = performance.now();
  const want = )JS" +
         std::to_string(want) + R"JS(, limit = )JS" + std::to_string(limit_ms) + R"JS(;
  const report = (timedOut) => {
    const d = document.documentElement.dataset, pre = document.getElementById('meshreel-dump');
    const err = document.getElementById('meshreel-error');
    return { timedOut, state: d.meshreelState || null, drawn: d.meshreelDrawnFrame ?? null,
      error: err.hidden ? '' : err.textContent, status: document.getElementById('meshreel-status').textContent,
      dump: pre.textContent, dumpFrame: pre.dataset.frame ?? null, dumpSource: pre.dataset.source ?? null,
      cpuMaxDiff: pre.dataset.cpuMaxDiff ?? null, timings: window.meshreel ? window.meshreel.timings : null };
  };
  const poll = () => {
    const d = document.documentElement.dataset;
    const ready = d.meshreelState === 'ready' && d.meshreelDrawnFrame !== undefined && (want < 0 || d.meshreelDrawnFrame === String(want));
    if (ready || d.meshreelState === 'error' || d.meshreelState === 'idle') requestAnimationFrame(() => requestAnimationFrame(() => resolve(report(false))));
    else if (performance.now() - t0 > limit) resolve(report(true));
    else setTimeout(poll, 10);
  };
  poll();
}))JS";
}

std::string file_url(const fs::path& p, const std::string& rest = {}) {
  return "file://" + fs::absolute(p).string() + rest;
}

// Opens `url` and waits for the player; `want` as in settled_expression. The limits are hang guards only (a
// page takes a few seconds): CI shares this machine with other work.
nlohmann::json open_player(HeadlessChromium& b, const std::string& url, int want) {
  std::string err;
  EXPECT_TRUE(b.navigate(url, 240, err)) << err;
  auto v = b.evaluate(settled_expression(want, 240000), 300, err);
  EXPECT_TRUE(v.has_value()) << err << "\n" << b.page_log();
  if (!v) return nlohmann::json::object();
  EXPECT_FALSE(v->value("timedOut", true)) << url << " did not settle: " << v->dump().substr(0, 2000) << "\n"
                                           << b.page_log();
  return *v;
}

#define START_CHROMIUM(var, options)                    \
  std::string why_not;                                  \
  auto var = HeadlessChromium::start(options, why_not); \
  if (!var) GTEST_SKIP() << "headless Chromium: " << why_not;

// The page's #dump of frame `frame` against `meshreel decompress`'s OBJ of the same frame (9 significant
// digits: exact floats). Both sum n float products, in different orders (and the GPU may fuse them), so
// they agree to a few float ulps of the largest term, not bit for bit.
void expect_dump_matches(const nlohmann::json& page, const fs::path& frames_dir, int frame, int components) {
  ASSERT_EQ(page.value("state", ""), "ready") << page.dump().substr(0, 2000);
  EXPECT_EQ(page.value("dumpSource", ""), "gpu")
      << "the dump should come from the vertex shader (transform feedback)";
  ASSERT_EQ(page.value("dumpFrame", ""), std::to_string(frame));
  const nlohmann::json dump = nlohmann::json::parse(page.value("dump", ""), nullptr, false);
  ASSERT_TRUE(dump.is_array()) << page.value("dump", "").substr(0, 500);
  char name[32];
  std::snprintf(name, sizeof name, "frame_%05d.obj", frame);
  auto ref = meshreel::read_obj((frames_dir / name).string());
  ASSERT_TRUE(ref.ok()) << ref.error().message;
  ASSERT_EQ(dump.size(), size_t(3 * ref->V.rows()));
  const double scale = ref->V.cwiseAbs().maxCoeff();
  const double tol = 4.0 * (components + 1) * scale * 0x1p-24;
  double worst = 0.0;
  for (Eigen::Index v = 0; v < ref->V.rows(); ++v)
    for (int c = 0; c < 3; ++c)
      worst = std::max(worst, std::abs(dump[size_t(3 * v + c)].get<double>() - double(ref->V(v, c))));
  std::printf("frame %d: largest difference to meshreel decompress %.3g mm (allowed %.3g)\n", frame, worst,
              tol);
  EXPECT_LE(worst, tol) << "largest difference to meshreel decompress, mm (scale " << scale << " mm)";
  // And the decoder's own CPU reconstruction beside the shader's.
  EXPECT_LE(std::stod(page.value("cpuMaxDiff", "1e9")), tol);
}

TEST(WebPlayer, V1PageDumpEqualsDecompress) {
  const Take t = make_take("v1dump");
  const fs::path html = t.dir / "take.html";
  cli("export " + t.v1.string() + " --format html --out " + html.string());
  // No --allow-file-access-from-files: the page must play from disk as a double-click opens it.
  START_CHROMIUM(browser, ChromiumOptions{});
  for (int frame : {0, 7}) {
    const auto page = open_player(*browser, file_url(html, "#dump=" + std::to_string(frame)), frame);
    expect_dump_matches(page, t.v1_frames, frame, 6);
  }
  // The controls, as a user works them: the scrub bar moves to a frame, Play advances from there.
  std::string err;
  auto controls = browser->evaluate(R"JS(new Promise((resolve) => {
    const d = document.documentElement.dataset, scrub = document.getElementById('meshreel-scrub');
    scrub.value = '4';
    scrub.dispatchEvent(new Event('input'));
    requestAnimationFrame(() => requestAnimationFrame(() => {
      const scrubbed = { drawn: d.meshreelDrawnFrame, counter: document.getElementById('meshreel-counter').textContent };
      document.getElementById('meshreel-play').click();
      const t0 = performance.now();
      const poll = () => {
        if (d.meshreelDrawnFrame !== '4' || performance.now() - t0 > 120000)
          resolve({ scrubbed, playing: d.meshreelDrawnFrame, button: document.getElementById('meshreel-play').textContent });
        else setTimeout(poll, 10);
      };
      poll();
    }));
  }))JS",
                                    240, err);
  ASSERT_TRUE(controls.has_value()) << err;
  EXPECT_EQ((*controls)["scrubbed"].value("drawn", ""), "4") << controls->dump();
  EXPECT_EQ((*controls)["scrubbed"].value("counter", ""), "4 / " + std::to_string(kFrames - 1))
      << controls->dump();
  EXPECT_NE(controls->value("playing", ""), "4") << "Play did not advance the frame: " << controls->dump();
  EXPECT_EQ(controls->value("button", ""), "Pause") << controls->dump();
}

TEST(WebPlayer, LegacyFolderDumpEqualsDecompress) {
  const Take t = make_take("legacydump");
  const fs::path dir = t.dir / "player";
  cli("export " + t.legacy.string() + " --format web --out " + dir.string() + " --texture " +
      t.texture.string());
  ASSERT_TRUE(fs::exists(dir / "index.html"));
  ChromiumOptions o;
  o.allow_file_access = true;  // the folder is meant for a web server; this lets file:// stand in for one
  START_CHROMIUM(browser, o);
  const auto page = open_player(*browser, file_url(dir / "index.html", "#dump=5"), 5);
  expect_dump_matches(page, t.legacy_frames, 5, 6);
  EXPECT_NE(page.value("status", "").find("legacy .3ba"), std::string::npos) << page.value("status", "");
}

struct Image {
  cv::Mat rgb;
  int width() const { return rgb.cols; }
  int height() const { return rgb.rows; }
};

Image screenshot(HeadlessChromium& b) {
  std::string err;
  auto png = b.screenshot_png(err);
  EXPECT_TRUE(png.has_value()) << err;
  Image im;
  if (png) {
    cv::Mat bgr = cv::imdecode(cv::Mat(1, int(png->size()), CV_8U, png->data()), cv::IMREAD_COLOR);
    if (!bgr.empty()) cv::cvtColor(bgr, im.rgb, cv::COLOR_BGR2RGB);
  }
  EXPECT_FALSE(im.rgb.empty()) << "the screenshot does not decode";
  return im;
}

// Share of pixels in columns [x0, x1) and rows [y0, y1) where the two pictures differ by more than a
// rounding (summed over the channels).
double changed_share(const Image& a, const Image& b, int x0, int x1, int y0, int y1) {
  int changed = 0, total = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const cv::Vec3b p = a.rgb.at<cv::Vec3b>(y, x), q = b.rgb.at<cv::Vec3b>(y, x);
      changed += std::abs(p[0] - q[0]) + std::abs(p[1] - q[1]) + std::abs(p[2] - q[2]) > 24;
      ++total;
    }
  return total ? double(changed) / total : 0.0;
}

// Share of pixels whose colour is clearly the texture's red (or blue): one channel well above the others.
// Rows of the canvas only: the control bar's checked boxes and slider are blue too.
double colour_share(const Image& im, int channel) {
  int n = 0;
  for (int y = 40; y < im.height() - 50; ++y)
    for (int x = 0; x < im.width(); ++x) {
      const cv::Vec3b p = im.rgb.at<cv::Vec3b>(y, x);
      const int other = std::max(p[(channel + 1) % 3], p[(channel + 2) % 3]);
      n += p[channel] > 90 && p[channel] > 2 * other;
    }
  return double(n) / (im.width() * (im.height() - 90));
}

TEST(WebPlayer, ScreenshotsMoveWhereTheTakeMovesAndShowTheTexture) {
  const Take t = make_take("shots");
  const fs::path html = t.dir / "take.html";
  cli("export " + t.v1.string() + " --out " + html.string());
  START_CHROMIUM(browser, ChromiumOptions{});
  open_player(*browser, file_url(html, "#frame=0"), 0);
  const Image rest = screenshot(*browser);
  open_player(*browser, file_url(html, "#frame=" + std::to_string(kMovingFrame)), kMovingFrame);
  const Image moved = screenshot(*browser);
  open_player(*browser, file_url(html, "#frame=0&texture=0"), 0);
  const Image plain = screenshot(*browser);
  ASSERT_FALSE(rest.rgb.empty() || moved.rgb.empty() || plain.rgb.empty());
  ASSERT_EQ(rest.rgb.size, moved.rgb.size);
  // The camera frames the whole take, so it is the same in both pictures: the grid's centre (x = 100 mm) is
  // the picture's centre column. Rows: below the status line, above the control bar.
  const int w = rest.width(), h = rest.height(), y0 = 40, y1 = h - 50;
  const double left = changed_share(rest, moved, 0, w / 2 - 12, y0, y1);
  const double right = changed_share(rest, moved, w / 2 + 12, w, y0, y1);
  std::printf(
      "changed pixels: still half %.4f, moving half %.4f; texture red %.4f, blue %.4f; untextured %.4f\n",
      left, right, colour_share(rest, 0), colour_share(rest, 2),
      colour_share(plain, 0) + colour_share(plain, 2));
  EXPECT_LT(left, 0.005) << "the still half changed between frame 0 and " << kMovingFrame;
  EXPECT_GT(right, 0.02) << "the moving half did not move between frame 0 and " << kMovingFrame;
  // The texture's colours, each on its own half; gone with the texture switched off.
  EXPECT_GT(colour_share(rest, 0), 0.03) << "no texture red in the picture";
  EXPECT_GT(colour_share(rest, 2), 0.03) << "no texture blue in the picture";
  EXPECT_LT(colour_share(plain, 0) + colour_share(plain, 2), 0.001) << "#texture=0 still shows the texture";
  EXPECT_GT(colour_share(Image{rest.rgb.colRange(0, w / 2)}, 0),
            5 * colour_share(Image{rest.rgb.colRange(w / 2, w)}, 0))
      << "the red half of the texture is not on the left";
}

// A v1 HEAD section rewritten (with a valid checksum) to claim `vertices` vertices.
std::string with_vertex_count(std::string v1, uint32_t vertices) {
  const size_t head = 12 + 28;  // magic + version, then HEAD's section header
  std::memcpy(v1.data() + head + 4, &vertices, 4);
  uint32_t c = 0xFFFFFFFFu;
  for (size_t i = head; i < head + 36; ++i) {
    c ^= uint8_t(v1[i]);
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
  }
  c ^= 0xFFFFFFFFu;
  std::memcpy(v1.data() + 12 + 24, &c, 4);
  return v1;
}

TEST(WebPlayer, BadFilesShowAReadableErrorInsteadOfABlankCanvas) {
  const Take t = make_take("errors");
  const fs::path dir = t.dir / "player";
  cli("export " + t.v1.string() + " --format web --out " + dir.string());
  const std::string v1 = read_bytes(t.v1), legacy = read_bytes(t.legacy);
  std::string flipped = v1;
  flipped[v1.size() / 2] = char(flipped[v1.size() / 2] ^ 0x55);
  const struct {
    std::string file, bytes, expect;
  } cases[] = {
      {"truncated.3ba", v1.substr(0, v1.size() / 2), "truncated"},
      {"corrupt.3ba", flipped, "checksum"},
      {"hostile.3ba", with_vertex_count(v1, 1u << 24), "cannot fit"},  // 2^24 vertices in a 2 kB file
      {"legacy_truncated.3ba", legacy.substr(0, legacy.size() - 100), "bytes"},
      {"garbage.3ba", std::string("this is not an animation"), "not a positive multiple of 3"},
      {"empty.3ba", std::string(), "too short"},
  };
  for (const auto& c : cases) write_bytes(dir / c.file, c.bytes);
  ChromiumOptions o;
  o.allow_file_access = true;
  START_CHROMIUM(browser, o);
  for (const auto& c : cases) {
    SCOPED_TRACE(c.file);
    const auto page = open_player(*browser, file_url(dir / "index.html", "?src=" + c.file), -1);
    EXPECT_EQ(page.value("state", ""), "error") << page.dump().substr(0, 1000);
    const std::string error = page.value("error", "");
    EXPECT_NE(error.find(c.file), std::string::npos) << "the error does not name the file: " << error;
    EXPECT_NE(error.find(c.expect), std::string::npos) << error;
    EXPECT_TRUE(page.value("drawn", nlohmann::json()).is_null()) << "a frame was drawn from a bad file";
  }
  const auto missing = open_player(*browser, file_url(dir / "index.html", "?src=no_such.3ba"), -1);
  EXPECT_EQ(missing.value("state", ""), "error");
  EXPECT_NE(missing.value("error", "").find("no_such.3ba"), std::string::npos) << missing.value("error", "");
}

}  // namespace
