#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <vector>

#include "meshreel/capture/depth_source.h"
#include "test_env.h"

namespace meshreel::capture::test {

namespace fs = std::filesystem;

namespace {
std::string g_dir, g_spec;

// A UV sphere of radius 100 mm (model frame, y up) to render, as a PLY with vertex colours (bands of colour
// by latitude and longitude, so that the colour stream has edges to compare): the virtual sensor centres its
// bounding box and serves colour because the mesh has colours.
void write_sphere(const std::string& path) {
  const int nu = 48, nv = 24;
  std::vector<std::array<double, 3>> V;
  std::vector<std::array<int, 3>> C;
  auto color = [](int i, int j) { return ((i / 3 + j / 4) % 2) ? std::array<int, 3>{200, 120, 90} : std::array<int, 3>{60, 90, 170}; };
  V.push_back({0, 100, 0});
  C.push_back(color(0, 0));
  for (int i = 1; i < nv; ++i)
    for (int j = 0; j < nu; ++j) {
      const double th = M_PI * i / nv, ph = 2 * M_PI * j / nu;
      V.push_back({100 * std::sin(th) * std::cos(ph), 100 * std::cos(th), 100 * std::sin(th) * std::sin(ph)});
      C.push_back(color(i, j));
    }
  V.push_back({0, -100, 0});
  C.push_back(color(nv, 0));
  std::vector<std::array<int, 3>> F;
  const int last = 1 + (nv - 1) * nu;
  auto id = [&](int i, int j) { return 1 + (i - 1) * nu + (j % nu); };
  for (int j = 0; j < nu; ++j) F.push_back({0, id(1, j + 1), id(1, j)});
  for (int i = 1; i + 1 < nv; ++i)
    for (int j = 0; j < nu; ++j) {
      F.push_back({id(i, j), id(i, j + 1), id(i + 1, j + 1)});
      F.push_back({id(i, j), id(i + 1, j + 1), id(i + 1, j)});
    }
  for (int j = 0; j < nu; ++j) F.push_back({last, id(nv - 1, j), id(nv - 1, j + 1)});
  std::ofstream f(path);
  f << "ply\nformat ascii 1.0\nelement vertex " << V.size()
    << "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\n"
    << "element face " << F.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (size_t k = 0; k < V.size(); ++k)
    f << V[k][0] << " " << V[k][1] << " " << V[k][2] << " " << C[k][0] << " " << C[k][1] << " " << C[k][2] << "\n";
  for (const auto& t : F) f << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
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
  test::write_sphere((dir / "sphere.ply").string());
  {
    std::ofstream f(test::g_spec);
    f << "mesh = sphere.ply\nmesh_unit = mm\nwidth = 160\nheight = 120\nfx = 131.25\nfy = 131.25\n"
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
