// `meshreel prepare` on a big input (issue 12: "a 2,000,000-triangle OBJ with an 8k texture prepares in under
// a minute and under 4 GB, with progress"). Builds the input from real data: the 3D-scanned head
// (shared/data/photogrammetry/LeePerrySmith.glb, 17684 triangles, scaled to 160 mm ear to ear), refined by
// midpoint splits that follow the vertex normals (Phong tessellation's midpoint, so the surface stays curved)
// with UVs interpolated, until the head alone has at least --min-triangles; scanner noise along the normals;
// a piece of floor and floaters around it, so that crop and clean have work; its base-colour texture
// (Map-COL.jpg, 1024 px) upscaled to 8192 x 8192 with a little grain, as a JPEG beside the OBJ + MTL. The
// input is cached in --work (reruns skip the build). Then runs the real CLI on it, in a child process
// (wait4: wall time, CPU time and peak RSS of the CLI alone), once on a pseudo-terminal so its progress bar
// draws (ProgressBar is silent when stderr is not a terminal) and once with stderr a pipe; and, on the same
// cleaned mesh, MeshReel's decimation beside Open3D's quadric decimation to the same triangle count.
// Prints markdown (scripts/bench prepare writes it into docs/benchmarks.md). Not part of the test suite.
//   prepare_bench [--work DIR] [--min-triangles N] [--texture PX] [--decimate VERTICES] [--skip-open3d]
#include <fcntl.h>
#include <pty.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "meshreel/boundary_loops.h"
#include "meshreel/clean_mesh.h"
#include "meshreel/decimate_mesh.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/obj.h"
#if MESHREEL_HAVE_OPEN3D
#include "open3d_decimate.h"
#endif

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using namespace meshreel;

// Bump when the generated input changes, so a cached one is rebuilt.
constexpr int kInputVersion = 1;
constexpr double kTargetSeconds = 60.0;
constexpr double kTargetBytes = 4.0 * 1024 * 1024 * 1024;  // "4 GB", read as GiB (the stricter reading is 4e9)

double wall_now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

double cpu_now() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

long status_kb(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(field, 0) == 0) return std::atol(line.c_str() + std::strlen(field));
  }
  return -1;
}

double mib(double bytes) { return bytes / (1024.0 * 1024.0); }

// ---------------------------------------------------------------------------------------------------------
// The input

using Tri = std::array<int32_t, 3>;

struct Soup {
  std::vector<Eigen::Vector3f> V, N;
  std::vector<Eigen::Vector2f> UV;
  std::vector<Tri> F, FUV;
};

// Edge number of each corner's edge (corner c: from F[f][c] to F[f][c+1]), shared by the faces on it.
std::vector<int32_t> edge_ids(const std::vector<Tri>& F, int32_t* count) {
  std::vector<std::pair<uint64_t, int32_t>> keys(3 * F.size());
  for (size_t f = 0; f < F.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const uint32_t a = uint32_t(F[f][size_t(c)]), b = uint32_t(F[f][size_t((c + 1) % 3)]);
      keys[3 * f + size_t(c)] = {(uint64_t(std::min(a, b)) << 32) | std::max(a, b), int32_t(3 * f + size_t(c))};
    }
  }
  std::sort(keys.begin(), keys.end());
  std::vector<int32_t> ids(keys.size());
  int32_t id = -1;
  uint64_t prev = ~uint64_t(0);
  for (const auto& [key, corner] : keys) {
    if (key != prev) ++id;
    prev = key;
    ids[size_t(corner)] = id;
  }
  *count = id + 1;
  return ids;
}

void area_weighted_normals(Soup& s) {
  s.N.assign(s.V.size(), Eigen::Vector3f::Zero());
  for (const Tri& t : s.F) {
    const Eigen::Vector3f n = (s.V[size_t(t[1])] - s.V[size_t(t[0])]).cross(s.V[size_t(t[2])] - s.V[size_t(t[0])]);
    for (int32_t v : t) s.N[size_t(v)] += n;
  }
  for (Eigen::Vector3f& n : s.N) n = n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f(0, 0, 1);
}

// One refinement: faces marked red split 1-to-4; so that no edge is split on one side only, a face with two
// split edges becomes red too, and a face with one is bisected (red-green refinement). With every face red,
// plain 1-to-4 midpoint subdivision. `plan_only`: returns the face count it would give and changes nothing.
int64_t refine(Soup& s, const std::vector<char>& red, bool plan_only) {
  int32_t ne = 0, nue = 0;
  const std::vector<int32_t> eid = edge_ids(s.F, &ne);
  std::vector<char> split(size_t(ne), 0);
  for (size_t f = 0; f < s.F.size(); ++f) {
    if (red[f]) for (int c = 0; c < 3; ++c) split[size_t(eid[3 * f + size_t(c)])] = 1;
  }
  std::vector<uint8_t> nsplit(s.F.size());
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t f = 0; f < s.F.size(); ++f) {
      int n = 0;
      for (int c = 0; c < 3; ++c) n += split[size_t(eid[3 * f + size_t(c)])];
      if (n == 2) {
        for (int c = 0; c < 3; ++c) split[size_t(eid[3 * f + size_t(c)])] = 1;
        n = 3;
        changed = true;
      }
      nsplit[f] = uint8_t(n);
    }
  }
  int64_t faces = 0;
  for (uint8_t n : nsplit) faces += n == 3 ? 4 : n == 1 ? 2 : 1;
  if (plan_only) return faces;

  const std::vector<int32_t> uid = edge_ids(s.FUV, &nue);
  std::vector<int32_t> vmid(size_t(ne), -1), uvmid(size_t(nue), -1);
  std::vector<Tri> F, FUV;
  F.reserve(size_t(faces));
  FUV.reserve(size_t(faces));
  for (size_t f = 0; f < s.F.size(); ++f) {
    const Tri v = s.F[f], t = s.FUV[f];
    if (nsplit[f] == 0) {
      F.push_back(v);
      FUV.push_back(t);
      continue;
    }
    std::array<int32_t, 3> m{-1, -1, -1}, mt{-1, -1, -1};
    for (int c = 0; c < 3; ++c) {
      const size_t e = size_t(eid[3 * f + size_t(c)]);
      if (!split[e]) continue;
      if (vmid[e] < 0) {
        // Phong tessellation's midpoint (Boubekeur and Alexa, "Phong Tessellation", SIGGRAPH Asia 2008):
        // the edge midpoint projected on both end vertices' tangent planes, averaged, blended by 3/4.
        const size_t a = size_t(v[size_t(c)]), b = size_t(v[size_t((c + 1) % 3)]);
        const Eigen::Vector3f mid = 0.5f * (s.V[a] + s.V[b]);
        const Eigen::Vector3f qa = mid - (mid - s.V[a]).dot(s.N[a]) * s.N[a];
        const Eigen::Vector3f qb = mid - (mid - s.V[b]).dot(s.N[b]) * s.N[b];
        const Eigen::Vector3f n = s.N[a] + s.N[b];
        vmid[e] = int32_t(s.V.size());
        s.V.push_back(0.25f * mid + 0.375f * (qa + qb));
        s.N.push_back(n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : s.N[a]);
      }
      m[size_t(c)] = vmid[e];
      const size_t ue = size_t(uid[3 * f + size_t(c)]);
      if (uvmid[ue] < 0) {
        uvmid[ue] = int32_t(s.UV.size());
        s.UV.push_back(0.5f * (s.UV[size_t(t[size_t(c)])] + s.UV[size_t(t[size_t((c + 1) % 3)])]));
      }
      mt[size_t(c)] = uvmid[ue];
    }
    if (nsplit[f] == 3) {
      F.push_back({v[0], m[0], m[2]});
      F.push_back({m[0], v[1], m[1]});
      F.push_back({m[2], m[1], v[2]});
      F.push_back({m[0], m[1], m[2]});
      FUV.push_back({t[0], mt[0], mt[2]});
      FUV.push_back({mt[0], t[1], mt[1]});
      FUV.push_back({mt[2], mt[1], t[2]});
      FUV.push_back({mt[0], mt[1], mt[2]});
    } else {
      const size_t c = m[0] >= 0 ? 0 : m[1] >= 0 ? 1 : 2, c1 = (c + 1) % 3, c2 = (c + 2) % 3;
      F.push_back({v[c], m[c], v[c2]});
      F.push_back({m[c], v[c1], v[c2]});
      FUV.push_back({t[c], mt[c], t[c2]});
      FUV.push_back({mt[c], t[c1], t[c2]});
    }
  }
  s.F = std::move(F);
  s.FUV = std::move(FUV);
  return faces;
}

// Appends a latitude-longitude sphere (a floater: a speck of background the photogrammetry kept).
void add_blob(Soup& s, const Eigen::Vector3f& c, float r, const Eigen::Vector2f& uv) {
  const int stacks = 8, slices = 12;
  const int32_t base = int32_t(s.V.size()), tb = int32_t(s.UV.size());
  s.V.push_back(c + Eigen::Vector3f(0, r, 0));
  for (int i = 1; i < stacks; ++i) {
    const float th = float(M_PI) * float(i) / float(stacks);
    for (int j = 0; j < slices; ++j) {
      const float ph = 2.0f * float(M_PI) * float(j) / float(slices);
      s.V.push_back(c + r * Eigen::Vector3f(std::sin(th) * std::cos(ph), std::cos(th), std::sin(th) * std::sin(ph)));
    }
  }
  s.V.push_back(c - Eigen::Vector3f(0, r, 0));
  s.UV.push_back(uv);
  auto ring = [&](int i, int j) { return base + 1 + (i - 1) * slices + (j % slices); };
  const int32_t bottom = int32_t(s.V.size()) - 1;
  for (int j = 0; j < slices; ++j) {
    s.F.push_back({base, ring(1, j + 1), ring(1, j)});
    s.F.push_back({bottom, ring(stacks - 1, j), ring(stacks - 1, j + 1)});
    for (int i = 1; i + 1 < stacks; ++i) {
      s.F.push_back({ring(i, j), ring(i, j + 1), ring(i + 1, j + 1)});
      s.F.push_back({ring(i, j), ring(i + 1, j + 1), ring(i + 1, j)});
    }
  }
  while (s.FUV.size() < s.F.size()) s.FUV.push_back({tb, tb, tb});
}

struct InputInfo {
  fs::path obj;
  json manifest;  // what was built (also cached as big_head.json)
};

// Builds the input in `dir` (see the top of the file); writes big_head.json last, so a half-built one is rebuilt.
json build_input(const fs::path& dir, int64_t min_triangles, int texture_px) {
  const double t0 = wall_now();
  const std::string data = MESHREEL_SHARED_DATA_DIR;
  const std::string glb = data + "/photogrammetry/LeePerrySmith.glb";
  ReadMeshParams rp;
  rp.units = Unit::Millimetre;  // rescaled below
  auto read = read_mesh(glb, rp);
  if (!read) throw std::runtime_error(read.error().message);
  Mesh head = std::move(read->mesh);
  const int64_t base_triangles = head.F.rows();
  const float scale = 160.0f / bounding_box(head.V).size().x();
  head.V *= scale;
  // glTF splits every texture seam into separate vertices: weld them so that splitting an edge splits it on
  // both sides (the UVs keep their own indices).
  CleanParams weld;
  clean_mesh(head, weld);

  Soup s;
  for (Eigen::Index i = 0; i < head.V.rows(); ++i) s.V.push_back(head.V.row(i).transpose());
  for (Eigen::Index i = 0; i < head.UV.rows(); ++i) s.UV.push_back(head.UV.row(i).transpose());
  for (Eigen::Index f = 0; f < head.F.rows(); ++f) {
    s.F.push_back({head.F(f, 0), head.F(f, 1), head.F(f, 2)});
    s.FUV.push_back({head.FUV(f, 0), head.FUV(f, 1), head.FUV(f, 2)});
  }
  area_weighted_normals(s);
  int levels = 0;
  while (int64_t(s.F.size()) * 4 <= min_triangles) {
    refine(s, std::vector<char>(s.F.size(), 1), false);
    ++levels;
  }
  // The last level only over the front of the head (largest z), grown until the count is reached: scans
  // are densest where the cameras looked most.
  int64_t red_faces = 0;
  if (int64_t(s.F.size()) < min_triangles) {
    std::vector<float> z(s.F.size());
    for (size_t f = 0; f < s.F.size(); ++f) {
      z[f] = s.V[size_t(s.F[f][0])].z() + s.V[size_t(s.F[f][1])].z() + s.V[size_t(s.F[f][2])].z();
    }
    std::vector<float> sorted = z;
    std::sort(sorted.begin(), sorted.end(), std::greater<>());
    int64_t want = (min_triangles - int64_t(s.F.size())) / 3;
    std::vector<char> red;
    for (;;) {
      want = std::min<int64_t>(want, int64_t(sorted.size()));
      const float cut = sorted[size_t(want - 1)];
      red.assign(s.F.size(), 0);
      for (size_t f = 0; f < s.F.size(); ++f) red[f] = z[f] >= cut;
      const int64_t got = refine(s, red, true);
      if (got >= min_triangles || want == int64_t(sorted.size())) break;
      want += (min_triangles - got) / 3 + 1;
    }
    red_faces = want;
    refine(s, red, false);
  }
  const int64_t head_triangles = int64_t(s.F.size()), head_vertices = int64_t(s.V.size());
  // Scanner noise along the normal.
  std::mt19937 rng(12);
  std::normal_distribution<float> noise(0.0f, 0.02f);
  for (size_t i = 0; i < s.V.size(); ++i) s.V[i] += noise(rng) * s.N[i];

  Eigen::Vector3f lo = s.V[0], hi = s.V[0];
  for (const Eigen::Vector3f& p : s.V) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f centre = 0.5f * (lo + hi);
  const float half_diagonal = 0.5f * (hi - lo).norm();
  // Scale points: the two ends of the head's x extent (ears), for the run with --scale-points.
  size_t ear_l = 0, ear_r = 0;
  for (size_t i = 0; i < size_t(head_vertices); ++i) {
    if (s.V[i].x() < s.V[ear_l].x()) ear_l = i;
    if (s.V[i].x() > s.V[ear_r].x()) ear_r = i;
  }

  // A piece of floor 15 mm below the neck, 240 mm square, 100 x 100 cells, slightly uneven; UVs in a corner.
  const size_t floor_first = s.F.size();
  {
    const int n = 100;
    const float size = 240.0f, y = lo.y() - 15.0f;
    const int32_t base = int32_t(s.V.size()), tb = int32_t(s.UV.size());
    std::uniform_real_distribution<float> bump(-0.3f, 0.3f);
    for (int i = 0; i <= n; ++i) {
      for (int j = 0; j <= n; ++j) {
        s.V.push_back({centre.x() - 0.5f * size + size * float(j) / n, y + bump(rng),
                       centre.z() - 0.5f * size + size * float(i) / n});
        s.UV.push_back({0.002f + 0.01f * float(j) / n, 0.002f + 0.01f * float(i) / n});
      }
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) {
        const int32_t a = i * (n + 1) + j, b = a + 1, c = a + n + 1, d = c + 1;
        s.F.push_back({base + a, base + c, base + d});
        s.F.push_back({base + a, base + d, base + b});
        s.FUV.push_back({tb + a, tb + c, tb + d});
        s.FUV.push_back({tb + a, tb + d, tb + b});
      }
    }
  }
  const int64_t floor_triangles = int64_t(s.F.size() - floor_first);
  // 16 floaters, 1.5 to 4 mm across, 5 to 40 mm off the head's bounding sphere.
  const size_t floaters_first = s.F.size();
  const int num_floaters = 16;
  {
    std::normal_distribution<float> dir(0.0f, 1.0f);
    std::uniform_real_distribution<float> off(5.0f, 40.0f), rad(0.75f, 2.0f);
    for (int k = 0; k < num_floaters; ++k) {
      Eigen::Vector3f d(dir(rng), dir(rng), dir(rng));
      d.normalize();
      add_blob(s, centre + (half_diagonal + off(rng)) * d, rad(rng), {0.99f, 0.005f});
    }
  }
  const int64_t floater_triangles = int64_t(s.F.size() - floaters_first);

  Mesh big;
  big.V.resize(Eigen::Index(s.V.size()), 3);
  for (size_t i = 0; i < s.V.size(); ++i) big.V.row(Eigen::Index(i)) = s.V[i].transpose();
  big.UV.resize(Eigen::Index(s.UV.size()), 2);
  for (size_t i = 0; i < s.UV.size(); ++i) big.UV.row(Eigen::Index(i)) = s.UV[i].transpose();
  big.F.resize(Eigen::Index(s.F.size()), 3);
  big.FUV.resize(Eigen::Index(s.F.size()), 3);
  for (size_t f = 0; f < s.F.size(); ++f) {
    for (int c = 0; c < 3; ++c) {
      big.F(Eigen::Index(f), c) = s.F[f][size_t(c)];
      big.FUV(Eigen::Index(f), c) = s.FUV[f][size_t(c)];
    }
  }
  s = Soup{};

  // The texture: 8k, cubic upscale plus grain (an upscale alone compresses far better than a real 8k scan
  // texture, and prepare copies the file, so its size is what matters).
  const fs::path tex_path = dir / "big_head_8k.jpg";
  {
    const cv::Mat src = cv::imread(data + "/photogrammetry/Map-COL.jpg", cv::IMREAD_COLOR);
    if (src.empty()) throw std::runtime_error("cannot read Map-COL.jpg");
    cv::Mat up;
    cv::resize(src, up, cv::Size(texture_px, texture_px), 0, 0, cv::INTER_CUBIC);
    cv::Mat grain(up.size(), CV_16SC3);
    cv::randn(grain, cv::Scalar::all(0), cv::Scalar::all(4));
    cv::Mat up16;
    up.convertTo(up16, CV_16SC3);
    up16 += grain;
    up16.convertTo(up, CV_8UC3);
    if (!cv::imwrite(tex_path.string(), up, {cv::IMWRITE_JPEG_QUALITY, 92})) throw std::runtime_error("cannot write the texture");
  }
  big.material.name = "head";
  big.material.texture_path = tex_path.string();
  const fs::path obj = dir / "big_head.obj";
  ObjWriteParams wp;
  wp.mtl_name = "big_head.mtl";
  if (Status st = write_obj(obj.string(), big, wp); !st) throw std::runtime_error(st.error().message);

  json m;
  m["version"] = kInputVersion;
  m["min_triangles"] = min_triangles;
  m["texture_px"] = texture_px;
  m["base_triangles"] = base_triangles;
  m["levels"] = levels;
  m["last_level_red_faces"] = red_faces;
  m["vertices"] = big.V.rows();
  m["uvs"] = big.UV.rows();
  m["triangles"] = big.F.rows();
  m["head_vertices"] = head_vertices;
  m["head_triangles"] = head_triangles;
  m["floor_triangles"] = floor_triangles;
  m["floaters"] = num_floaters;
  m["floater_triangles"] = floater_triangles;
  m["head_size_mm"] = {hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z()};
  m["crop_sphere"] = {centre.x(), centre.y(), centre.z(), half_diagonal + 2.0f};
  m["scale_points"] = {{big.V(Eigen::Index(ear_l), 0), big.V(Eigen::Index(ear_l), 1), big.V(Eigen::Index(ear_l), 2)},
                       {big.V(Eigen::Index(ear_r), 0), big.V(Eigen::Index(ear_r), 1), big.V(Eigen::Index(ear_r), 2)}};
  m["obj_bytes"] = fs::file_size(obj);
  m["texture_bytes"] = fs::file_size(tex_path);
  m["build_seconds"] = wall_now() - t0;
  std::ofstream(dir / "big_head.json") << m.dump(1) << "\n";
  return m;
}

// The cached input when it matches the parameters, else a fresh one, built in a child process so that this
// process stays small: a child's ru_maxrss starts from what it inherits at fork (Linux carries the old
// address space's high-water mark through exec), and the CLI runs below are its children.
InputInfo input(const fs::path& dir, int64_t min_triangles, int texture_px, bool* cached) {
  fs::create_directories(dir);
  auto load = [&]() -> json {
    std::ifstream f(dir / "big_head.json");
    if (!f) return {};
    json m = json::parse(f, nullptr, false);
    if (m.is_discarded() || m.value("version", 0) != kInputVersion || m.value("min_triangles", int64_t(0)) != min_triangles ||
        m.value("texture_px", 0) != texture_px) {
      return {};
    }
    std::error_code ec;
    if (fs::file_size(dir / "big_head.obj", ec) != m.value("obj_bytes", uintmax_t(0)) ||
        fs::file_size(dir / "big_head_8k.jpg", ec) != m.value("texture_bytes", uintmax_t(0)) ||
        !fs::exists(dir / "big_head.mtl")) {
      return {};
    }
    return m;
  };
  json m = load();
  *cached = !m.is_null();
  if (m.is_null()) {
    std::fprintf(stderr, "prepare_bench: building the input in %s\n", dir.c_str());
    fs::remove(dir / "big_head.json");
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        build_input(dir, min_triangles, texture_px);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "prepare_bench: %s\n", e.what());
        _exit(1);
      }
      _exit(0);
    }
    int st = 0;
    waitpid(pid, &st, 0);
    m = load();
    if (m.is_null()) throw std::runtime_error("building the input failed");
  }
  return {dir / "big_head.obj", m};
}

// ---------------------------------------------------------------------------------------------------------
// The CLI runs

struct CliRun {
  std::vector<std::string> args;
  bool terminal = false;       // stderr on a pseudo-terminal
  int exit_code = -1;
  double wall_s = 0, user_s = 0, sys_s = 0;
  long maxrss_kb = 0;           // GNU time's %M for the CLI when /usr/bin/time is there, else wait4's
  long wait4_maxrss_kb = 0;     // wait4's for the child we forked (GNU time's own when it is there)
  bool gnu_time = false;
  std::string err;             // what it wrote to stderr (the terminal's bytes when `terminal`)
  json report;
};

// Runs the CLI under GNU time when it is there: a child's ru_maxrss starts from the address space it had
// before exec (Linux keeps the high-water mark through exec), and this process is far bigger than the small
// /usr/bin/time that then forks the CLI, so time's %M is the CLI's own peak.
CliRun run_cli(const std::vector<std::string>& args, bool terminal, const fs::path& stdout_path) {
  CliRun r;
  r.args = args;
  r.terminal = terminal;
  const fs::path time_out = fs::path(stdout_path).replace_extension(".time");
  std::vector<std::string> full;
  r.gnu_time = access("/usr/bin/time", X_OK) == 0;
  if (r.gnu_time) full = {"/usr/bin/time", "-f", "%e %U %S %M", "-o", time_out.string()};
  full.insert(full.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (const std::string& a : full) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int err_fd = -1, pipe_fd[2] = {-1, -1};
  const double t0 = wall_now();
  pid_t pid = -1;
  if (terminal) {
    winsize ws{};
    ws.ws_row = 40;
    ws.ws_col = 120;
    pid = forkpty(&err_fd, nullptr, nullptr, &ws);
  } else {
    if (pipe(pipe_fd) != 0) throw std::runtime_error("pipe failed");
    pid = fork();
    err_fd = pipe_fd[0];
  }
  if (pid < 0) throw std::runtime_error("fork failed");
  if (pid == 0) {
    const int out = open(stdout_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (out < 0 || dup2(out, STDOUT_FILENO) < 0) _exit(126);
    if (!terminal) {
      if (dup2(pipe_fd[1], STDERR_FILENO) < 0) _exit(126);
      close(pipe_fd[0]);
      close(pipe_fd[1]);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  if (!terminal) close(pipe_fd[1]);
  char buf[4096];
  for (;;) {
    const ssize_t n = read(err_fd, buf, sizeof buf);
    if (n > 0) {
      r.err.append(buf, size_t(n));
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      break;  // EOF, or EIO once the terminal's last writer is gone
    }
  }
  close(err_fd);
  int st = 0;
  rusage ru{};
  wait4(pid, &st, 0, &ru);
  r.wall_s = wall_now() - t0;
  r.exit_code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.user_s = double(ru.ru_utime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec);
  r.sys_s = double(ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_stime.tv_usec);
  r.wait4_maxrss_kb = r.maxrss_kb = ru.ru_maxrss;
  if (r.gnu_time) {
    std::ifstream tf(time_out);
    double e = 0, u = 0, sy = 0;
    long kb = 0;
    // The last line: a killed child makes time write "Command terminated by signal" first.
    for (std::string line; std::getline(tf, line);) {
      if (std::sscanf(line.c_str(), "%lf %lf %lf %ld", &e, &u, &sy, &kb) == 4) {
        r.user_s = u;
        r.sys_s = sy;
        r.maxrss_kb = kb;
      }
    }
  }
  return r;
}

// The progress bar's frames ("\rprepare [###   ]  42% 12.3s stage"), with the bar's own clock.
struct Progress {
  struct Frame {
    double s = 0;
    int pct = 0;
    std::string stage;
  };
  std::vector<Frame> frames;
  struct Stage {
    std::string name;
    double first_s = 0, last_s = 0;
    int first_pct = 0, last_pct = 0;
  };
  std::vector<Stage> stages;  // in order of appearance; a stage that comes back is a new entry
  bool cleared = false;       // finish() erased the line
};

Progress parse_progress(const std::string& tty) {
  Progress p;
  size_t start = 0;
  while (start < tty.size()) {
    size_t end = tty.find_first_of("\r\n", start);
    if (end == std::string::npos) end = tty.size();
    const std::string frame = tty.substr(start, end - start);
    start = end + 1;
    if (frame.rfind("\033[K", 0) == 0) p.cleared = true;
    if (frame.rfind("prepare [", 0) != 0) continue;
    const size_t close = frame.find(']');
    if (close == std::string::npos) continue;
    int pct = 0;
    double secs = 0;
    char stage[64] = {0};
    if (std::sscanf(frame.c_str() + close + 1, " %d%% %lfs %63[^\n]", &pct, &secs, stage) < 2) continue;
    std::string name = stage;
    while (!name.empty() && name.back() == ' ') name.pop_back();
    p.frames.push_back({secs, pct, name});
    if (p.stages.empty() || p.stages.back().name != name) p.stages.push_back({name, secs, secs, pct, pct});
    p.stages.back().last_s = secs;
    p.stages.back().last_pct = pct;
  }
  return p;
}

std::string quoted_command(const std::vector<std::string>& args, const fs::path& root) {
  std::string s;
  for (size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    if (a.rfind(root.string() + "/", 0) == 0) a = a.substr(root.string().size() + 1);
    s += (i ? " " : "") + a;
  }
  return s;
}

double step_seconds(const json& report, const std::string& name) {
  if (!report.contains("steps")) return -1;
  for (const json& s : report["steps"]) {
    if (s.value("step", "") == name) return s.value("seconds", 0.0);
  }
  return -1;
}

// ---------------------------------------------------------------------------------------------------------
// Decimation side by side

struct DecimateSide {
  std::string name, input;
  int64_t vertices = 0, faces = 0;
  double wall_s = 0, cpu_s = 0;
  std::string note;
};

struct SideBySide {
  std::vector<DecimateSide> sides;
  std::vector<std::pair<std::string, double>> parts;  // a function timed alone, its wall seconds
};

// In a child (its memory goes with it): reads the input, cleans it as prepare does (--keep-largest), then
// decimates copies of it three ways; and, while the mesh is there, times alone the functions that the clean
// step and the report's figures are made of. JSON through a pipe.
SideBySide decimate_side_by_side(const fs::path& obj, int64_t budget, bool skip_open3d) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    json out = json::array(), parts = json::array();
    auto timed = [&](const std::string& name, const std::function<void()>& fn) {
      const double t0 = wall_now();
      fn();
      parts.push_back({{"name", name}, {"seconds", wall_now() - t0}});
    };
    ReadMeshParams rp;
    rp.units = Unit::Millimetre;
    auto read = read_mesh(obj.string(), rp);
    if (read) {
      Mesh m = std::move(read->mesh);
      timed("count_boundary_edges on the input (the report's input `boundary_edges`, computed with or without --report)",
            [&] { (void)count_boundary_edges(m.F); });
      CleanParams cp;
      cp.keep_largest_part = true;
      timed("clean_mesh with keep_largest_part (the clean step)", [&] { clean_mesh(m, cp); });
      timed("  of which count_nonmanifold_edges (its last call; timed again on its output)",
            [&] { (void)count_nonmanifold_edges(m.F); });
      timed("  of which face_parts (timed again on its output)", [&] { (void)face_parts(m.F, m.V.rows()); });
      const std::string in = std::to_string(m.V.rows()) + " V, " + std::to_string(m.F.rows()) + " F";
      auto ours = [&](bool with_uvs) {
        Mesh w = m;
        if (!with_uvs) {
          w.UV.resize(0, 2);
          w.FUV.resize(0, 3);
        }
        DecimateParams dp;
        dp.target_vertices = budget;
        const double c0 = cpu_now(), t0 = wall_now();
        auto r = decimate_mesh(w, dp);
        const double wall = wall_now() - t0, cpu = cpu_now() - c0;
        json j = {{"name", with_uvs ? "MeshReel decimate_mesh (meshoptimizer), UV seams kept: as prepare runs it"
                                    : "MeshReel decimate_mesh (meshoptimizer), positions only"},
                  {"input", in}, {"wall_s", wall}, {"cpu_s", cpu}};
        if (r) {
          j["vertices"] = r->vertices_after;
          j["faces"] = r->faces_after;
          j["note"] = std::to_string(r->passes) + " simplifier pass(es) for the " + std::to_string(budget) + "-vertex budget";
        } else {
          j["note"] = r.error().message;
        }
        out.push_back(j);
        return r ? r->faces_after : int64_t(0);
      };
      ours(true);
      const int64_t faces = ours(false);
#if MESHREEL_HAVE_OPEN3D
      if (!skip_open3d && faces > 0) {
        const bench::Open3dDecimateRun o = bench::open3d_decimate(m.V, m.F, faces);
        out.push_back({{"name", "Open3D 0.16 SimplifyQuadricDecimation, positions only"},
                       {"input", in}, {"wall_s", o.wall_s}, {"cpu_s", o.cpu_s}, {"vertices", o.vertices}, {"faces", o.faces},
                       {"note", "target " + std::to_string(faces) + " triangles (the positions-only row's), " +
                                    std::to_string(o.threads) + " OpenMP thread"}});
      }
#else
      (void)faces;
      (void)skip_open3d;
#endif
    } else {
      out.push_back({{"name", "read"}, {"note", read.error().message}});
    }
    const std::string text = json{{"sides", out}, {"parts", parts}}.dump();
    size_t done = 0;
    while (done < text.size()) {
      const ssize_t n = write(fd[1], text.data() + done, text.size() - done);
      if (n <= 0) _exit(2);
      done += size_t(n);
    }
    _exit(0);
  }
  close(fd[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fd[0], buf, sizeof buf)) > 0;) text.append(buf, size_t(n));
  close(fd[0]);
  int st = 0;
  waitpid(pid, &st, 0);
  SideBySide out;
  const json j = json::parse(text, nullptr, false);
  if (!j.is_object()) return out;
  for (const json& e : j["sides"]) {
    out.sides.push_back({e.value("name", ""), e.value("input", ""), e.value("vertices", int64_t(0)), e.value("faces", int64_t(0)),
                         e.value("wall_s", 0.0), e.value("cpu_s", 0.0), e.value("note", "")});
  }
  for (const json& e : j["parts"]) out.parts.push_back({e.value("name", ""), e.value("seconds", 0.0)});
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path work = MESHREEL_BENCH_WORK_DIR;
  int64_t min_triangles = 2000000, budget = 30000;
  int texture_px = 8192;
  bool skip_open3d = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "prepare_bench: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--work") work = next();
    else if (a == "--min-triangles") min_triangles = std::atoll(next().c_str());
    else if (a == "--texture") texture_px = std::atoi(next().c_str());
    else if (a == "--decimate") budget = std::atoll(next().c_str());
    else if (a == "--skip-open3d") skip_open3d = true;
    else {
      std::fprintf(stderr, "usage: prepare_bench [--work DIR] [--min-triangles N] [--texture PX] [--decimate VERTICES] [--skip-open3d]\n");
      return 2;
    }
  }
  const fs::path root = fs::weakly_canonical(fs::path(MESHREEL_SOURCE_DIR));
  work = fs::absolute(work);
  bool cached = false;
  InputInfo in;
  try {
    in = input(work, min_triangles, texture_px, &cached);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "prepare_bench: %s\n", e.what());
    return 1;
  }
  const json& m = in.manifest;
  const std::string cli = MESHREEL_CLI_EXE;
  const fs::path out_dir = work / "out";
  fs::create_directories(out_dir);
  auto num = [](double v, int digits) {
    char b[64];
    std::snprintf(b, sizeof b, "%.*f", digits, v);
    return std::string(b);
  };
  const json& cs = m["crop_sphere"];
  const json& sp = m["scale_points"];
  auto xyz = [&](const json& p) { return num(p[0], 3) + "," + num(p[1], 3) + "," + num(p[2], 3); };
  const double ear_mm = std::sqrt(std::pow(double(sp[0][0]) - double(sp[1][0]), 2) + std::pow(double(sp[0][1]) - double(sp[1][1]), 2) +
                                  std::pow(double(sp[0][2]) - double(sp[1][2]), 2));

  struct Plan {
    std::string label;
    std::vector<std::string> args;
    bool terminal;
  };
  const std::string b = std::to_string(budget);
  std::vector<Plan> plans = {
      {"A: orient, clean, decimate (stderr a terminal)",
       {cli, "prepare", in.obj.string(), (out_dir / "a.obj").string(), "--units", "mm", "--orient", "auto", "--keep-largest",
        "--decimate", b, "--report", (out_dir / "a.json").string()},
       true},
      {"B: + scale, crop (stderr a pipe)",
       {cli, "prepare", in.obj.string(), (out_dir / "b.obj").string(), "--units", "mm", "--scale-points",
        xyz(sp[0]) + ":" + xyz(sp[1]), "--scale-mm", num(ear_mm, 3), "--orient", "auto", "--crop-sphere",
        xyz(cs) + "," + num(cs[3], 3), "--keep-largest", "--decimate", b, "--report", (out_dir / "b.json").string()},
       false},
  };
  const long parent_rss_kb = status_kb("VmRSS:");
  std::vector<CliRun> runs;
  for (const Plan& p : plans) {
    std::fprintf(stderr, "prepare_bench: run %s\n", p.label.c_str());
    CliRun r = run_cli(p.args, p.terminal, out_dir / (p.terminal ? "a.stdout" : "b.stdout"));
    std::ifstream rf(p.args[p.args.size() - 1]);
    if (rf) r.report = json::parse(rf, nullptr, false);
    if (r.exit_code != 0) std::fprintf(stderr, "prepare_bench: the CLI exited with %d:\n%s\n", r.exit_code, r.err.c_str());
    runs.push_back(std::move(r));
  }
  std::fprintf(stderr, "prepare_bench: decimation side by side\n");
  const SideBySide side_by_side = decimate_side_by_side(in.obj, budget, skip_open3d);
  const std::vector<DecimateSide>& sides = side_by_side.sides;

  // ---- the tables
  std::printf("Input (built by `prepare_bench` from `shared/data/photogrammetry/LeePerrySmith.glb` and its `Map-COL.jpg`, %s): "
              "the %lld-triangle scanned head scaled to %.0f x %.0f x %.0f mm, %d full 1-to-4 refinement(s) with Phong-tessellation midpoints "
              "and interpolated UVs, then %lld front faces split 1-to-4 once more (red-green, so no crack), 0.02 mm Gaussian noise along the normals; "
              "plus a 240 mm floor patch 15 mm below the neck (%lld triangles) and %lld floaters (%lld triangles). "
              "OBJ with v, vt and f (9 significant digits, as `write_obj` writes), MTL, JPEG texture (quality 92, grain added).\n\n",
              ((cached ? "cached: an earlier run built it in " : "built in ") + num(m["build_seconds"], 1) + " s").c_str(),
              (long long)m["base_triangles"], double(m["head_size_mm"][0]), double(m["head_size_mm"][1]), double(m["head_size_mm"][2]),
              int(m["levels"]), (long long)m["last_level_red_faces"], (long long)m["floor_triangles"], (long long)m["floaters"],
              (long long)m["floater_triangles"]);
  std::printf("| input | vertices | UVs | triangles (head) | texture | OBJ MiB | texture MiB |\n|---|---:|---:|---:|---|---:|---:|\n");
  std::printf("| `%s` | %lld | %lld | %lld (%lld) | %d x %d JPEG | %.1f | %.1f |\n\n", in.obj.filename().c_str(), (long long)m["vertices"],
              (long long)m["uvs"], (long long)m["triangles"], (long long)m["head_triangles"], texture_px, texture_px,
              mib(double(m["obj_bytes"])), mib(double(m["texture_bytes"])));

  const bool gnu_time = !runs.empty() && runs[0].gnu_time;
  std::printf("Each run is `meshreel prepare` in a child process, %s; wall time measured around it. "
              "Targets: %.0f s wall and 4 GiB (%.0f MiB) peak RSS; ratio = measured / target, below 1 meets it.\n\n",
              gnu_time ? "under `/usr/bin/time -f '%e %U %S %M'` (CPU and peak RSS = time's, i.e. the CLI's ru_maxrss)"
                       : ("CPU and peak RSS from wait4 (which include the " + num(double(parent_rss_kb) / 1024.0, 0) +
                          " MiB this process held when it forked)").c_str(),
              kTargetSeconds, mib(kTargetBytes));
  for (size_t i = 0; i < runs.size(); ++i) {
    std::printf("Run %s: `%s`\n\n", plans[i].label.c_str(), quoted_command(runs[i].args, root).c_str());
  }
  std::printf("| run | exit | output V / F | orient: turn (forward, up confidence) | wall s | CPU s (user + sys) | peak RSS MiB | "
              "wall / 60 s | RSS / 4 GiB | met |\n|---|---:|---|---|---:|---:|---:|---:|---:|---|\n");
  for (size_t i = 0; i < runs.size(); ++i) {
    const CliRun& r = runs[i];
    const json& o = r.report.is_object() && r.report.contains("output") ? r.report["output"] : json::object();
    const double rss = double(r.maxrss_kb) * 1024.0;
    const bool met = r.exit_code == 0 && r.wall_s < kTargetSeconds && rss < kTargetBytes;
    std::string turn = "-";
    if (r.report.is_object() && r.report.contains("steps")) {
      for (const json& st : r.report["steps"]) {
        if (st.value("step", "") == "orient") {
          turn = num(st.value("rotation_deg", 0.0), 1) + " deg (" + num(st.value("forward_confidence", 0.0), 2) + ", " +
                 num(st.value("up_confidence", 0.0), 2) + ")";
        }
      }
    }
    std::printf("| %s | %d | %lld / %lld | %s | %.1f | %.1f | %.0f | %.2f | %.2f | %s |\n", plans[i].label.substr(0, 1).c_str(), r.exit_code,
                (long long)o.value("vertices", int64_t(0)), (long long)o.value("faces", int64_t(0)), turn.c_str(), r.wall_s, r.user_s + r.sys_s,
                mib(rss), r.wall_s / kTargetSeconds, rss / kTargetBytes, met ? "yes" : "**no**");
  }

  // Per step: the report's seconds. On the terminal run the bar's clock (started with the report's) splits
  // the rest: the reader's last frame (100% "read") is never throttled, and the first step's opening frame
  // (its 0%) comes more than the bar's 50 ms throttle after it.
  std::vector<Progress> progress;
  for (const CliRun& r : runs) progress.push_back(parse_progress(r.err));
  struct Split {
    double read = -1, before_steps = -1;
  };
  auto split_of = [&](size_t i) {
    Split sp;
    const auto& st = progress[i].stages;
    for (size_t k = 0; k < st.size(); ++k) {
      if (st[k].name != "read" || st[k].last_pct != 100) continue;
      sp.read = st[k].last_s;
      if (k + 1 < st.size() && st[k + 1].first_s - sp.read > 0.05) sp.before_steps = st[k + 1].first_s - sp.read;
      break;
    }
    return sp;
  };
  const std::vector<std::string> step_names = {"scale", "orient", "crop", "clean", "decimate"};
  auto steps_sum = [&](size_t i) {
    double t = 0;
    for (const std::string& n : step_names) t += std::max(0.0, step_seconds(runs[i].report, n));
    return t;
  };
  std::vector<std::pair<std::string, std::vector<double>>> rows;
  auto row = [&](const std::string& name, const std::function<double(size_t)>& f) {
    std::vector<double> v;
    for (size_t i = 0; i < runs.size(); ++i) v.push_back(f(i));
    rows.push_back({name, v});
  };
  row("read OBJ + MTL (to the bar's 100% \"read\")", [&](size_t i) { return split_of(i).read; });
  row("read to first step: validation, unit, the report's input boundary-edge count",
      [&](size_t i) { return split_of(i).before_steps; });
  for (const std::string& n : step_names) {
    bool any = false;
    for (const CliRun& r : runs) any |= step_seconds(r.report, n) >= 0;
    if (any) row(n, [&](size_t i) { return step_seconds(runs[i].report, n); });
  }
  row("write: texture copy, OBJ + MTL, the report's output figures", [&](size_t i) {
    const Split sp = split_of(i);
    const double total = runs[i].report.value("seconds", -1.0);
    return total >= 0 && sp.read >= 0 && sp.before_steps >= 0 ? total - sp.read - sp.before_steps - steps_sum(i) : -1.0;
  });
  row("everything but the steps (read, checks, write)", [&](size_t i) {
    const double total = runs[i].report.value("seconds", -1.0);
    return total >= 0 ? total - steps_sum(i) : -1.0;
  });
  row("**report total**", [&](size_t i) { return runs[i].report.value("seconds", -1.0); });
  row("process: start-up, the report file, exit", [&](size_t i) {
    const double total = runs[i].report.value("seconds", -1.0);
    return total >= 0 ? runs[i].wall_s - total : -1.0;
  });
  std::printf("\nPer step, seconds and share of the run's wall time: each step's `seconds` from the report (`--report`); "
              "read, read to first step and write split the rest by the progress bar's clock, so only the terminal run "
              "has them.\n\n| step |");
  for (size_t i = 0; i < runs.size(); ++i) std::printf(" %s s | %s share |", plans[i].label.substr(0, 1).c_str(), plans[i].label.substr(0, 1).c_str());
  std::printf("\n|---|");
  for (size_t i = 0; i < runs.size(); ++i) std::printf("---:|---:|");
  std::printf("\n");
  for (const auto& [name, v] : rows) {
    std::printf("| %s |", name.c_str());
    for (size_t i = 0; i < v.size(); ++i) {
      if (v[i] < 0) {
        std::printf(" - | - |");
      } else {
        std::printf(" %.2f | %.0f%% |", v[i], 100.0 * v[i] / runs[i].wall_s);
      }
    }
    std::printf("\n");
  }

  // Progress: what the terminal showed, and its longest still stretch.
  std::printf("\nProgress: ");
  for (size_t i = 0; i < runs.size(); ++i) {
    const Progress& p = progress[i];
    if (runs[i].terminal) {
      std::printf("run %s (stderr a terminal) drew %d frames%s; stages in order (bar's time, first - last, and percent): ",
                  plans[i].label.substr(0, 1).c_str(), int(p.frames.size()), p.cleared ? " and cleared the line at the end" : "");
      for (size_t k = 0; k < p.stages.size(); ++k) {
        const Progress::Stage& s = p.stages[k];
        std::printf("%s%s %.1f-%.1f s (%d-%d%%)", k ? ", " : "", s.name.c_str(), s.first_s, s.last_s, s.first_pct, s.last_pct);
      }
      size_t still = 0;
      double gap = 0;
      for (size_t k = 1; k < p.frames.size(); ++k) {
        if (p.frames[k].s - p.frames[k - 1].s > gap) {
          gap = p.frames[k].s - p.frames[k - 1].s;
          still = k - 1;
        }
      }
      const double total = runs[i].report.value("seconds", 0.0);
      if (!p.frames.empty() && total - p.frames.back().s > gap) {
        gap = total - p.frames.back().s;
        still = p.frames.size() - 1;
      }
      if (!p.frames.empty()) {
        std::printf("; the longest stretch without a redraw: %.1f s from %.1f s, showing \"%d%% %s\"", gap, p.frames[still].s,
                    p.frames[still].pct, p.frames[still].stage.c_str());
      }
      std::printf(". ");
    } else {
      std::printf("run %s (stderr a pipe) drew %d frames (%zu bytes on stderr: %s). ", plans[i].label.substr(0, 1).c_str(),
                  int(p.frames.size()), runs[i].err.size(), runs[i].err.empty() ? "nothing" : "its warnings only");
    }
  }
  std::printf("\n");

  // Decimation side by side.
  if (!sides.empty()) {
    std::printf("\nThe decimate step side by side, on the same mesh (the input read and cleaned with --keep-largest, as prepare's "
                "decimate step gets it), in one child process, one thread each; Open3D keeps no UVs, so the peer is the "
                "positions-only row. Ratios = this row's time / Open3D's, wall and CPU (below 1: faster than Open3D; CPU time is the steadier on a loaded machine).\n\n");
    std::printf("| implementation | input | output V / F | wall s | CPU s | ratio wall | ratio CPU | note |\n|---|---|---|---:|---:|---:|---:|---|\n");
    double peer = 0, peer_cpu = 0;
    for (const DecimateSide& s : sides) {
      if (s.name.find("Open3D") != std::string::npos) {
        peer = s.wall_s;
        peer_cpu = s.cpu_s;
      }
    }
    for (const DecimateSide& s : sides) {
      std::printf("| %s | %s | %lld / %lld | %.2f | %.2f | %s | %s | %s |\n", s.name.c_str(), s.input.c_str(), (long long)s.vertices,
                  (long long)s.faces, s.wall_s, s.cpu_s, peer > 0 ? num(s.wall_s / peer, 3).c_str() : "-",
                  peer_cpu > 0 ? num(s.cpu_s / peer_cpu, 3).c_str() : "-", s.note.c_str());
    }
  }
  if (!side_by_side.parts.empty()) {
    std::printf("\nWhere the clean step and the report's figures go: the functions timed alone on the same mesh, in the same "
                "child, before the decimations above.\n\n| function | wall s |\n|---|---:|\n");
    for (const auto& [name, secs] : side_by_side.parts) std::printf("| %s | %.2f |\n", name.c_str(), secs);
  }
  bool ok = true;
  for (const CliRun& r : runs) ok &= r.exit_code == 0;
  return ok ? 0 : 1;
}
