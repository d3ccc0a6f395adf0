#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "meshreel/capture/depth_source.h"
#include "test_env.h"

namespace meshreel::capture::test {

namespace fs = std::filesystem;

namespace {
std::string g_dir, g_spec;

// A UV sphere of radius 100 mm (model frame, y up) to render: the virtual sensor centres its bounding box.
void write_sphere(const std::string& path) {
  std::ofstream f(path);
  const int nu = 48, nv = 24;
  f << "v 0 100 0\n";
  for (int i = 1; i < nv; ++i)
    for (int j = 0; j < nu; ++j) {
      const double th = M_PI * i / nv, ph = 2 * M_PI * j / nu;
      f << "v " << 100 * std::sin(th) * std::cos(ph) << " " << 100 * std::cos(th) << " " << 100 * std::sin(th) * std::sin(ph) << "\n";
    }
  f << "v 0 -100 0\n";
  const int last = 1 + (nv - 1) * nu + 1;
  auto id = [&](int i, int j) { return 2 + (i - 1) * nu + (j % nu); };
  for (int j = 0; j < nu; ++j) f << "f 1 " << id(1, j + 1) << " " << id(1, j) << "\n";
  for (int i = 1; i + 1 < nv; ++i)
    for (int j = 0; j < nu; ++j)
      f << "f " << id(i, j) << " " << id(i, j + 1) << " " << id(i + 1, j + 1) << " " << id(i + 1, j) << "\n";
  for (int j = 0; j < nu; ++j) f << "f " << last << " " << id(nv - 1, j) << " " << id(nv - 1, j + 1) << "\n";
}
}  // namespace

const std::string& temp_dir() { return g_dir; }
const std::string& sensor_spec_path() { return g_spec; }

}  // namespace meshreel::capture::test

int main(int argc, char** argv) {
  using namespace meshreel::capture;
  namespace fs = std::filesystem;
  // The folder survives the re-exec (same pid) and is removed at the end.
  const fs::path dir = fs::temp_directory_path() / ("meshreel-capture-tests-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  test::g_dir = dir.string();
  test::g_spec = (dir / "sphere.vsensor").string();
  test::write_sphere((dir / "sphere.obj").string());
  {
    std::ofstream f(test::g_spec);
    f << "mesh = sphere.obj\nmesh_unit = mm\nwidth = 160\nheight = 120\nfx = 131.25\nfy = 131.25\n"
         "distance_mm = 600\nbackground_mm = 300\nfps = 60\nseed = 7\n";
  }
  ::setenv(kVirtualSensorEnv, test::g_spec.c_str(), 1);
  if (meshreel::Status st = reexec_with_private_openni(argc, argv); !st)
    std::fprintf(stderr, "capture tests: %s\n", st.error().message.c_str());
  ::testing::InitGoogleTest(&argc, argv);
  const int rc = RUN_ALL_TESTS();
  std::error_code ec;
  fs::remove_all(dir, ec);
  return rc;
}
