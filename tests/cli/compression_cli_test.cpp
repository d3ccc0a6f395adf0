// The compression commands end to end: compress (v1 and legacy), info, decompress, export; and the
// Khronos glTF-Validator on an export (skipped with a message when node or the validator is absent).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "meshreel/animation_io.h"
#include "meshreel/io/obj.h"
#include "cli_support.h"

namespace {

namespace fs = std::filesystem;

using Ran = meshreel::cli_test::CliRun;
Ran run(const std::string& cmd) { return meshreel::cli_test::run_shell(cmd); }

std::string exe() { return std::string("\"") + MESHREEL_CLI_EXE + "\""; }

// A waving 10 x 10 grid, 12 OBJ frames.
fs::path make_frames() {
  const fs::path d = fs::temp_directory_path() / "meshreel_cli_frames";
  fs::remove_all(d);
  fs::create_directories(d);
  meshreel::Mesh m;
  const int w = 11;
  m.V.resize(w * w, 3);
  m.UV.resize(w * w, 2);
  for (int y = 0; y < w; ++y)
    for (int x = 0; x < w; ++x) {
      m.V.row(y * w + x) << 10.0f * x, 10.0f * y, 0.0f;
      m.UV.row(y * w + x) << x / 10.0f, y / 10.0f;
    }
  m.F.resize(200, 3);
  int f = 0;
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) {
      const int a = y * w + x;
      m.F.row(f++) << a, a + 1, a + w + 1;
      m.F.row(f++) << a, a + w + 1, a + w;
    }
  m.FUV = m.F;
  for (int i = 0; i < 12; ++i) {
    meshreel::Mesh g = m;
    for (int v = 0; v < g.V.rows(); ++v) g.V(v, 2) = 5.0f * std::sin(0.3f * i + 0.05f * g.V(v, 0)) * std::cos(0.04f * g.V(v, 1));
    EXPECT_TRUE(meshreel::write_obj((d / ("frame_" + std::to_string(i) + ".obj")).string(), g).ok());
  }
  return d;
}

TEST(CompressionCli, CompressInfoDecompressRoundTrip) {
  const fs::path d = make_frames();
  const fs::path out = fs::temp_directory_path() / "meshreel_cli.3ba";
  const fs::path report = fs::temp_directory_path() / "meshreel_cli_report.json";
  Ran r = run(exe() + " compress --in " + d.string() + " --units mm --out " + out.string() + " --max-error-mm 0.05 --report " + report.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("bpfv"), std::string::npos) << r.out;
  ASSERT_TRUE(fs::exists(report));
  {
    // The report is JSON that says what the run printed.
    std::ifstream rf(report);
    const nlohmann::json j = nlohmann::json::parse(rf, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << "the report is not JSON";
    EXPECT_EQ(j.at("frames").get<int>(), 12);
    EXPECT_EQ(j.at("output").get<std::string>(), out.string());
    EXPECT_TRUE(j.at("bound_met").get<bool>());
    EXPECT_LE(j.at("max_mm").get<double>(), 0.05 + 1e-6);
    EXPECT_EQ(j.at("max_mm_per_frame").size(), 12u);
    EXPECT_EQ(double(j.at("bytes").get<uint64_t>()), double(fs::file_size(out)));
  }
  Ran info = run(exe() + " info " + out.string());
  ASSERT_EQ(info.exit_code, 0) << info.out;
  EXPECT_NE(info.out.find("version 1"), std::string::npos) << info.out;
  EXPECT_NE(info.out.find("frames      12"), std::string::npos) << info.out;
  const fs::path back = fs::temp_directory_path() / "meshreel_cli_back";
  fs::remove_all(back);
  Ran dec = run(exe() + " decompress " + out.string() + " --out-dir " + back.string());
  ASSERT_EQ(dec.exit_code, 0) << dec.out;
  meshreel::AnimationLoadParams lp;
  lp.units = meshreel::Unit::Millimetre;
  auto a = meshreel::load_animation(d.string(), lp);
  auto b = meshreel::load_animation(back.string(), lp);
  ASSERT_TRUE(a.ok() && b.ok());
  ASSERT_EQ(a->animation.num_frames(), b->animation.num_frames());
  for (size_t f = 0; f < a->animation.frames.size(); ++f) {
    const auto diff = (a->animation.frames[f] - b->animation.frames[f]).rowwise().norm().maxCoeff();
    EXPECT_LE(diff, 0.05 + 1e-5) << "frame " << f;
  }
  Ran pc2 = run(exe() + " decompress " + out.string() + " --out-dir " + back.string() + " --format pc2");
  ASSERT_EQ(pc2.exit_code, 0) << pc2.out;
  EXPECT_TRUE(fs::exists(back / "animation.pc2"));
}

TEST(CompressionCli, LegacyFormatAndErrors) {
  const fs::path d = make_frames();
  const fs::path out = fs::temp_directory_path() / "meshreel_cli_legacy.3ba";
  Ran r = run(exe() + " compress --in " + d.string() + " --units mm --out " + out.string() + " --format legacy --components 4");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  Ran info = run(exe() + " info " + out.string());
  EXPECT_NE(info.out.find("legacy"), std::string::npos) << info.out;
  EXPECT_NE(run(exe() + " compress --in " + d.string() + " --out x.3ba").exit_code, 0);  // no bound
  const fs::path bad = fs::temp_directory_path() / "meshreel_cli_bad.3ba";
  { FILE* f = std::fopen(bad.string().c_str(), "wb"); std::fputs("garbage", f); std::fclose(f); }
  Ran e = run(exe() + " decompress " + bad.string() + " --out-dir " + (fs::temp_directory_path() / "x").string());
  EXPECT_EQ(e.exit_code, 1);
  EXPECT_NE(e.out.find("meshreel_cli_bad.3ba"), std::string::npos) << e.out;
}

TEST(CompressionCli, ExportPassesTheKhronosValidator) {
  const fs::path d = make_frames();
  const fs::path a3 = fs::temp_directory_path() / "meshreel_cli_export.3ba";
  const fs::path glb = fs::temp_directory_path() / "meshreel_cli_export.glb";
  ASSERT_EQ(run(exe() + " compress --in " + d.string() + " --units mm --out " + a3.string() + " --components 4").exit_code, 0);
  Ran ex = run(exe() + " export " + a3.string() + " --out " + glb.string());
  ASSERT_EQ(ex.exit_code, 0) << ex.out;
  std::string why_not;
  if (!meshreel::cli_test::expect_valid_gltf(glb.string(), why_not)) GTEST_SKIP() << why_not;
  // The exported animation reads back through MeshReel's own glTF sampler with the right frame count.
  meshreel::AnimationLoadParams lp;
  lp.units = meshreel::Unit::Metre;
  auto back = meshreel::load_animation(glb.string(), lp);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->animation.num_frames(), 12);
}

}  // namespace
