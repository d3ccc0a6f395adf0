// `meshreel export --format html|web` without a browser (tests/web plays the results in Chromium): what the
// page and the folder hold, and the errors for bad input. Runs in the sanitizer build too.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "cli_support.h"

namespace {

namespace fs = std::filesystem;
using meshreel::cli_test::expect_cli;

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// A small legacy and v1 take (an 8 x 8 grid whose top rows wave), from OBJ frames through the CLI.
struct Files {
  fs::path dir, v1, legacy;
};

Files make_files(const std::string& name) {
  Files f;
  f.dir = meshreel::cli_test::fresh_temp_dir("meshreel_webcli_", name);
  const fs::path frames = f.dir / "frames";
  fs::create_directories(frames);
  for (int i = 0; i < 6; ++i) {
    std::ofstream o(frames / ("frame_" + std::to_string(i) + ".obj"));
    for (int y = 0; y < 8; ++y)
      for (int x = 0; x < 8; ++x)
        o << "v " << 10 * x << " " << 10 * y << " " << (y > 4 ? 3 * std::sin(0.7 * i + x) : 0.0) << "\n";
    for (int y = 0; y < 7; ++y)
      for (int x = 0; x < 7; ++x) {
        const int a = y * 8 + x + 1;
        o << "f " << a << " " << a + 1 << " " << a + 9 << "\nf " << a << " " << a + 9 << " " << a + 8 << "\n";
      }
  }
  f.v1 = f.dir / "take.3ba";
  f.legacy = f.dir / "take_legacy.3ba";
  expect_cli("compress --in " + frames.string() + " --units mm --out " + f.v1.string() + " --components 3",
             0);
  expect_cli("compress --in " + frames.string() + " --units mm --out " + f.legacy.string() +
                 " --format legacy --components 3",
             0);
  return f;
}

TEST(WebExportCli, HtmlIsOnePageWithEverythingInlined) {
  const Files f = make_files("html");
  const fs::path html = f.dir / "take.html";
  expect_cli("export " + f.v1.string() + " --out " + html.string(), 0, "one self-contained page");
  const std::string page = read_bytes(html);
  for (const char* id :
       {"id=\"meshreel-file\"", "id=\"meshreel-worker-src\"", "id=\"meshreel-canvas\"",
        "id=\"meshreel-dump\"", "<title>take.3ba - MeshReel player</title>", "MIT License"}) {
    EXPECT_NE(page.find(id), std::string::npos) << id;
  }
  // Nothing to fetch: no script or link element points at another file.
  EXPECT_EQ(page.find(" src=\""), std::string::npos);
  EXPECT_EQ(page.find("<link"), std::string::npos);
  EXPECT_EQ(page.find("meshreel:inline"), std::string::npos);
  // The player module is inlined whole, so "</script" occurs only where elements end.
  const size_t module = page.find("<script type=\"module\">");
  ASSERT_NE(module, std::string::npos);
  EXPECT_GT(page.find("</script>", module), page.find("new Player().start();", module));
}

TEST(WebExportCli, WebFolderHoldsThePlayerAndTheUnchangedFile) {
  const Files f = make_files("web");
  const fs::path dir = f.dir / "player";
  expect_cli("export " + f.legacy.string() + " --format web --out " + dir.string(), 0, "player folder");
  for (const char* p : {"index.html", "player.js", "decode-worker.js", "take_legacy.3ba",
                        "vendor/meshoptimizer/meshopt_decoder.js", "vendor/meshoptimizer/LICENSE.md",
                        "vendor/fzstd/fzstd.js", "vendor/fzstd/LICENSE"}) {
    EXPECT_TRUE(fs::exists(dir / p)) << p;
  }
  EXPECT_EQ(read_bytes(dir / "take_legacy.3ba"), read_bytes(f.legacy));
  EXPECT_NE(read_bytes(dir / "index.html").find("<meta name=\"meshreel-src\" content=\"take_legacy.3ba\">"),
            std::string::npos);
  // The folder's player files are the source tree's, byte for byte.
  EXPECT_EQ(read_bytes(dir / "player.js"), read_bytes(fs::path(MESHREEL_SOURCE_DIR) / "web/player.js"));
  // Exporting again over it is fine (each file is replaced atomically).
  expect_cli("export " + f.legacy.string() + " --format web --out " + dir.string(), 0);
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp-"), std::string::npos) << e.path();
  }
}

TEST(WebExportCli, BadInputIsAClearErrorNamingTheFile) {
  const Files f = make_files("errors");
  const fs::path bad = f.dir / "garbage.3ba";
  std::ofstream(bad) << "not an animation";
  expect_cli("export " + bad.string() + " --format html --out " + (f.dir / "x.html").string(), 1,
             "garbage.3ba");
  EXPECT_FALSE(fs::exists(f.dir / "x.html"));
  const std::string v1 = read_bytes(f.v1);
  const fs::path cut = f.dir / "cut.3ba";
  std::ofstream(cut, std::ios::binary) << v1.substr(0, v1.size() / 2);
  expect_cli("export " + cut.string() + " --format web --out " + (f.dir / "cutdir").string(), 1, "cut.3ba");
  EXPECT_FALSE(fs::exists(f.dir / "cutdir"));
  expect_cli("export " + (f.dir / "missing.3ba").string() + " --out x.html", 1, "missing.3ba");
  const fs::path not_image = f.dir / "notes.txt";
  std::ofstream(not_image) << "hello";
  expect_cli("export " + f.v1.string() + " --out " + (f.dir / "t.html").string() + " --texture " +
                 not_image.string(),
             1, "notes.txt: not a PNG or JPEG image");
  expect_cli("export " + f.v1.string() + " --out " + (f.dir / "t.html").string() + " --format gif", 1,
             "--format must be");
  expect_cli("export " + f.v1.string() + " --out " + (f.dir / "t.html").string() + " --no-texture", 1,
             "--format glb");
  // An existing page survives a failed export over it.
  const fs::path keep = f.dir / "keep.html";
  expect_cli("export " + f.v1.string() + " --out " + keep.string(), 0);
  const std::string before = read_bytes(keep);
  expect_cli("export " + bad.string() + " --out " + keep.string(), 1);
  EXPECT_EQ(read_bytes(keep), before);
  // --out naming a folder that cannot hold a file.
  expect_cli("export " + f.v1.string() + " --out " + f.dir.string() + " --format html", 1, f.dir.string());
}

}  // namespace
