// Repair benchmarks: MeshReel's hole filling against CGAL's triangulate_refine_and_fair_hole, and screened
// Poisson (Open3D 0.16, MeshReel's backend) against CGAL's Poisson_reconstruction_function, with time and
// peak memory. Each Poisson run happens in a forked child so its peak resident set is its own.
//   repair_bench [--holes] [--poisson] [--check] [--points N] [--depth D] [--cgal-radius R] [--skip-open3d]
// (--cgal-radius: CGAL's surface-mesher facet radius bound in average spacings; 30 is CGAL's default and
// gives a far coarser mesh than depth 8, smaller values approach Open3D's resolution at more cost.)
// Prints markdown tables (docs/benchmarks-repair.md).
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <random>
#include <set>
#include <string>

#include "meshreel/boundary_loops.h"
#include "meshreel/hole_filling.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/kdtree.h"
#include "meshreel/poisson.h"
#include "test_shapes.h"

#if MESHREEL_HAVE_CGAL
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/compute_average_spacing.h>
#include <CGAL/poisson_surface_reconstruction.h>
#include <CGAL/property_map.h>
#endif

using namespace meshreel;

namespace {

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

long status_kb(const char* field) {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line)) {
    if (line.rfind(field, 0) == 0) return std::atol(line.c_str() + std::strlen(field));
  }
  return -1;
}

double mesh_area(const Mesh& m) {
  double a = 0.0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)).cast<double>(), p1 = m.V.row(m.F(f, 1)).cast<double>(),
                          p2 = m.V.row(m.F(f, 2)).cast<double>();
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

#if MESHREEL_HAVE_CGAL
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = K::Point_3;
using Vector = K::Vector_3;
using SM = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

SM to_sm(const Mesh& m) {
  SM sm;
  std::vector<SM::Vertex_index> vi;
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) vi.push_back(sm.add_vertex(Point(m.V(i, 0), m.V(i, 1), m.V(i, 2))));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) sm.add_face(vi[size_t(m.F(f, 0))], vi[size_t(m.F(f, 1))], vi[size_t(m.F(f, 2))]);
  return sm;
}

Mesh from_sm(const SM& sm) {
  Mesh m;
  std::map<SM::Vertex_index, int32_t> idx;
  m.V.resize(Eigen::Index(sm.number_of_vertices()), 3);
  int32_t k = 0;
  for (SM::Vertex_index v : sm.vertices()) {
    const Point& p = sm.point(v);
    m.V.row(k) = Eigen::RowVector3f(float(p.x()), float(p.y()), float(p.z()));
    idx[v] = k++;
  }
  m.F.resize(Eigen::Index(sm.number_of_faces()), 3);
  Eigen::Index f = 0;
  for (SM::Face_index fi : sm.faces()) {
    int c = 0;
    for (SM::Vertex_index v : CGAL::vertices_around_face(sm.halfedge(fi), sm)) {
      if (c < 3) m.F(f, c) = idx[v];
      ++c;
    }
    ++f;
  }
  return m;
}

// CGAL on every hole with at most max_edges edges; returns the filled mesh.
Mesh cgal_fill(const Mesh& in, int max_edges, int64_t& filled) {
  SM sm = to_sm(in);
  std::vector<SM::Halfedge_index> borders;
  std::set<SM::Halfedge_index> seen;
  for (SM::Halfedge_index h : sm.halfedges()) {
    if (!sm.is_border(h) || seen.count(h)) continue;
    int n = 0;
    for (SM::Halfedge_index hh : CGAL::halfedges_around_face(h, sm)) {
      seen.insert(hh);
      ++n;
    }
    if (n <= max_edges) borders.push_back(h);
  }
  filled = 0;
  for (SM::Halfedge_index h : borders) {
    std::vector<SM::Face_index> fo;
    std::vector<SM::Vertex_index> vo;
    const auto res = PMP::triangulate_refine_and_fair_hole(sm, h, std::back_inserter(fo), std::back_inserter(vo),
                                                           CGAL::parameters::fairing_continuity(1));
    if (std::get<0>(res)) ++filled;
  }
  return from_sm(sm);
}
#endif

struct FillStats {
  int64_t holes_filled = 0, boundary_after = 0, nonmanifold = 0, added_v = 0, added_f = 0;
  double area = 0.0, dev_max = 0.0, dev_mean = 0.0, seconds = 0.0;
};

// deviation: for the sphere, |r - R| of the new vertices; otherwise empty (compared between methods below).
FillStats stats(const Mesh& before, const Mesh& after, double seconds, int64_t filled, double sphere_R) {
  FillStats s;
  s.holes_filled = filled;
  s.boundary_after = count_boundary_edges(after.F);
  s.nonmanifold = count_nonmanifold_edges(after.F);
  s.added_v = after.V.rows() - before.V.rows();
  s.added_f = after.F.rows() - before.F.rows();
  s.area = mesh_area(after);
  s.seconds = seconds;
  if (sphere_R > 0.0 && s.added_v > 0) {
    for (Eigen::Index i = before.V.rows(); i < after.V.rows(); ++i) {
      const double e = std::abs(double(after.V.row(i).norm()) - sphere_R);
      s.dev_max = std::max(s.dev_max, e);
      s.dev_mean += e;
    }
    s.dev_mean /= double(s.added_v);
  }
  return s;
}

// Max and mean distance from the new vertices of `a` to the vertices (old and new) of `b`. Used only by the
// CGAL comparison; compiled without CGAL too, so that it cannot rot unseen.
[[maybe_unused]] std::pair<double, double> new_vertex_distance(const Mesh& before, const Mesh& a, const Mesh& b) {
  const KdTree index(b.V);
  double mx = 0.0, mean = 0.0;
  for (Eigen::Index i = before.V.rows(); i < a.V.rows(); ++i) {
    const double d = std::sqrt(double(index.nearest(a.V.row(i).transpose()).squared_distance_mm2));
    mx = std::max(mx, d);
    mean += d;
  }
  const Eigen::Index n = a.V.rows() - before.V.rows();
  return {mx, n > 0 ? mean / double(n) : 0.0};
}

bool run_holes(bool check) {
  struct Case {
    std::string name;
    Mesh mesh;
    double R;
    int max_edges;
  };
  std::vector<Case> cases;
  cases.push_back({"icosphere R=50 mm (5,120 faces), 2 round holes",
                   test::cut_cap(test::cut_cap(test::icosphere(50.0, 4), {0, 0, 1}, 0.45), {0.3, 1, 0}, 0.3), 50.0, 200});
  const std::string ict = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/generic_neutral_mesh.obj";
  if (std::filesystem::exists(ict)) {
    auto m = read_mesh(ict);
    if (m.ok()) cases.push_back({"ICT head (26,719 vertices), holes <= 300 edges", m->mesh, 0.0, 300});
  } else {
    std::printf("(ICT data not found at %s: skipped)\n", ict.c_str());
  }
  bool ok = true;
  std::printf("\n### Hole filling: MeshReel (Liepa 2003) vs CGAL 5.5 triangulate_refine_and_fair_hole\n\n");
  std::printf("| mesh | method | holes filled | boundary edges after | non-manifold edges | added vertices | added faces | area (mm^2) | new-vertex deviation max / mean (mm) | time (s) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Case& c : cases) {
    const int64_t holes = int64_t(boundary_loops(c.mesh.V, c.mesh.F).size());
    Mesh ours = c.mesh;
    HoleFillParams p;
    p.max_hole_edges = c.max_edges;
    double t = now_s();
    const HoleFillResult r = fill_holes(ours, p);
    const FillStats so = stats(c.mesh, ours, now_s() - t, r.holes_filled, c.R);
#if MESHREEL_HAVE_CGAL
    int64_t cf = 0;
    t = now_s();
    const Mesh theirs = cgal_fill(c.mesh, c.max_edges, cf);
    const FillStats sc = stats(c.mesh, theirs, now_s() - t, cf, c.R);
#endif
    auto row = [&](const char* method, const FillStats& s, double dmax, double dmean) {
      std::printf("| %s | %s | %lld of %lld | %lld | %lld | %lld | %lld | %.1f | %.3f / %.3f | %.3f |\n", c.name.c_str(), method,
                  (long long)s.holes_filled, (long long)holes, (long long)s.boundary_after, (long long)s.nonmanifold,
                  (long long)s.added_v, (long long)s.added_f, s.area, dmax, dmean, s.seconds);
    };
#if MESHREEL_HAVE_CGAL
    if (c.R > 0.0) {
      row("MeshReel", so, so.dev_max, so.dev_mean);
      row("CGAL", sc, sc.dev_max, sc.dev_mean);
    } else {
      const auto [om, oa] = new_vertex_distance(c.mesh, ours, theirs);
      const auto [cm, ca] = new_vertex_distance(c.mesh, theirs, ours);
      row("MeshReel (to CGAL's)", so, om, oa);
      row("CGAL (to MeshReel's)", sc, cm, ca);
    }
    // Matching CGAL: the same holes closed, watertight where CGAL is, vertex count and area within 25% / 1%.
    const bool match = so.holes_filled == sc.holes_filled && so.boundary_after <= sc.boundary_after &&
                       so.nonmanifold <= sc.nonmanifold &&
                       std::abs(double(so.added_v - sc.added_v)) <= 0.25 * double(std::max<int64_t>(sc.added_v, 8)) &&
                       std::abs(so.area - sc.area) <= 0.01 * sc.area &&
                       (c.R <= 0.0 || so.dev_max <= std::max(1.5 * sc.dev_max, 0.01 * c.R));
    if (!match) {
      std::printf("| %s | MISMATCH with CGAL | | | | | | | | |\n", c.name.c_str());
      ok = false;
    }
#else
    row("MeshReel", so, so.dev_max, so.dev_mean);
#endif
  }
  (void)check;
  return ok;
}

struct PoissonRun {
  double seconds = -1.0;
  long rss_start_kb = 0, rss_peak_kb = 0;
  int64_t V = 0, F = 0, boundary = 0;
  double err_mean = 0.0, err_p95 = 0.0, err_max = 0.0;
  char failure[160] = {0};
};

// Runs `fn` in a child process; returns what it reported.
PoissonRun in_child(const std::function<void(PoissonRun&)>& fn) {
  int fd[2];
  if (pipe(fd) != 0) return {};
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    PoissonRun r;
    r.rss_start_kb = status_kb("VmRSS:");
    fn(r);
    r.rss_peak_kb = status_kb("VmHWM:");
    if (write(fd[1], &r, sizeof r) != ssize_t(sizeof r)) _exit(2);
    _exit(0);
  }
  close(fd[1]);
  PoissonRun r;
  if (read(fd[0], &r, sizeof r) != ssize_t(sizeof r)) std::snprintf(r.failure, sizeof r.failure, "child died");
  close(fd[0]);
  int st = 0;
  waitpid(pid, &st, 0);
  return r;
}

// Errors of the output vertices: against the analytic sphere, or the distance to the nearest input point.
void measure(const Mesh& m, const PointCloud& cloud, double sphere_R, PoissonRun& r) {
  r.V = m.V.rows();
  r.F = m.F.rows();
  r.boundary = count_boundary_edges(m.F);
  std::vector<double> e(size_t(m.V.rows()));
  const KdTree index(cloud.P);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    e[size_t(i)] = sphere_R > 0.0 ? std::abs(double(m.V.row(i).norm()) - sphere_R)
                                  : std::sqrt(double(index.nearest(m.V.row(i).transpose()).squared_distance_mm2));
  }
  if (e.empty()) return;
  double s = 0.0;
  for (double x : e) s += x;
  r.err_mean = s / double(e.size());
  std::sort(e.begin(), e.end());
  r.err_p95 = e[size_t(0.95 * double(e.size() - 1))];
  r.err_max = e.back();
}

void run_poisson(int n, int depth, double cgal_radius, bool skip_open3d) {
  struct Data {
    std::string name;
    PointCloud cloud;
    double R;
  };
  std::vector<Data> sets;
  {
    Data d{"sphere R=100 mm, 2 holes of 15 deg, noise 0.1 mm", {}, 100.0};
    test::sphere_points(n, 100.0, {{0, 0, 1}, {1, 0, 0}}, 15.0 * M_PI / 180.0, d.cloud.P, d.cloud.N, 1, 0.1);
    sets.push_back(std::move(d));
  }
  const std::string ict = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit/generic_neutral_mesh.obj";
  if (auto m = read_mesh(ict); m.ok()) {
    // Area-uniform samples of the face, head and neck (vertices 0..11247), normals from the faces.
    const Mesh& h = m->mesh;
    std::vector<Eigen::Index> tris;
    std::vector<double> cum;
    double total = 0.0;
    for (Eigen::Index f = 0; f < h.F.rows(); ++f) {
      if (h.F.row(f).maxCoeff() > 11247) continue;
      const Eigen::Vector3d a = h.V.row(h.F(f, 0)).cast<double>(), b = h.V.row(h.F(f, 1)).cast<double>(),
                            c = h.V.row(h.F(f, 2)).cast<double>();
      total += 0.5 * (b - a).cross(c - a).norm();
      tris.push_back(f);
      cum.push_back(total);
    }
    Data d{"ICT head and neck surface samples (open at the neck)", {}, 0.0};
    d.cloud.P.resize(n, 3);
    d.cloud.N.resize(n, 3);
    std::mt19937 rng(2);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int i = 0; i < n; ++i) {
      const size_t k = size_t(std::lower_bound(cum.begin(), cum.end(), u(rng) * total) - cum.begin());
      const Eigen::Index f = tris[std::min(k, tris.size() - 1)];
      double s = u(rng), t = u(rng);
      if (s + t > 1.0) s = 1.0 - s, t = 1.0 - t;
      const Eigen::Vector3d a = h.V.row(h.F(f, 0)).cast<double>(), b = h.V.row(h.F(f, 1)).cast<double>(),
                            c = h.V.row(h.F(f, 2)).cast<double>();
      d.cloud.P.row(i) = (a + s * (b - a) + t * (c - a)).cast<float>().transpose();
      d.cloud.N.row(i) = (b - a).cross(c - a).normalized().cast<float>().transpose();
    }
    sets.push_back(std::move(d));
  }
  std::printf("\n### Screened Poisson, %d oriented points, depth %d\n\n", n, depth);
  std::printf("| data | backend | time (s) | peak RSS (MiB) | RSS growth (MiB) | vertices | triangles | boundary edges | error mean / p95 / max (mm) |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const Data& d : sets) {
    auto row = [&](const char* backend, const PoissonRun& r) {
      if (r.failure[0]) {
        std::printf("| %s | %s | failed: %s | | | | | | |\n", d.name.c_str(), backend, r.failure);
        return;
      }
      std::printf("| %s | %s | %.2f | %.0f | %.0f | %lld | %lld | %lld | %.3f / %.3f / %.3f |\n", d.name.c_str(), backend,
                  r.seconds, double(r.rss_peak_kb) / 1024.0, double(r.rss_peak_kb - r.rss_start_kb) / 1024.0,
                  (long long)r.V, (long long)r.F, (long long)r.boundary, r.err_mean, r.err_p95, r.err_max);
      std::fflush(stdout);
    };
    for (int threads : {1, 2}) {
      if (skip_open3d) break;
      for (double trim : {0.0, 0.02}) {
        if (threads == 2 && trim > 0.0) continue;
        const PoissonRun r = in_child([&](PoissonRun& out) {
          PoissonParams p;
          p.depth = depth;
          p.threads = threads;
          p.density_trim_quantile = trim;
          const double t = now_s();
          auto res = reconstruct_poisson(d.cloud, p);
          out.seconds = now_s() - t;
          if (!res) {
            std::snprintf(out.failure, sizeof out.failure, "%s", res.error().message.c_str());
            return;
          }
          measure(res->mesh, d.cloud, d.R, out);
        });
        const std::string label = "Open3D 0.16 (PoissonRecon), " + std::to_string(threads) + " thread" +
                                  (threads > 1 ? "s" : "") + (trim > 0 ? ", trim 0.02" : ", no trim");
        row(label.c_str(), r);
      }
    }
#if MESHREEL_HAVE_CGAL
    const PoissonRun r = in_child([&](PoissonRun& out) {
      std::vector<std::pair<Point, Vector>> pts;
      pts.reserve(size_t(d.cloud.size()));
      for (Eigen::Index i = 0; i < d.cloud.size(); ++i) {
        pts.emplace_back(Point(d.cloud.P(i, 0), d.cloud.P(i, 1), d.cloud.P(i, 2)),
                         Vector(d.cloud.N(i, 0), d.cloud.N(i, 1), d.cloud.N(i, 2)));
      }
      const double t = now_s();
      const double spacing = CGAL::compute_average_spacing<CGAL::Sequential_tag>(
          pts, 6, CGAL::parameters::point_map(CGAL::First_of_pair_property_map<std::pair<Point, Vector>>()));
      SM out_mesh;
      const bool ok = CGAL::poisson_surface_reconstruction_delaunay(
          pts.begin(), pts.end(), CGAL::First_of_pair_property_map<std::pair<Point, Vector>>(),
          CGAL::Second_of_pair_property_map<std::pair<Point, Vector>>(), out_mesh, spacing, 20.0, cgal_radius, 0.375);
      out.seconds = now_s() - t;
      if (!ok) {
        std::snprintf(out.failure, sizeof out.failure, "CGAL returned false");
        return;
      }
      measure(from_sm(out_mesh), d.cloud, d.R, out);
    });
    char label[160];
    std::snprintf(label, sizeof label, "CGAL 5.5 Poisson_reconstruction_function (angle 20, radius %g, distance 0.375 x spacing%s)",
                  cgal_radius, cgal_radius == 30.0 ? ": defaults" : "");
    row(label, r);
#endif
  }
}

}  // namespace

int main(int argc, char** argv) {
  bool holes = false, poisson = false, check = false;
  int n = 100000, depth = 8;
  double cgal_radius = 30.0;
  bool skip_open3d = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--holes") holes = true;
    else if (a == "--poisson") poisson = true;
    else if (a == "--check") check = true;
    else if (a == "--points" && i + 1 < argc) n = std::atoi(argv[++i]);
    else if (a == "--depth" && i + 1 < argc) depth = std::atoi(argv[++i]);
    else if (a == "--cgal-radius" && i + 1 < argc) cgal_radius = std::atof(argv[++i]);
    else if (a == "--skip-open3d") skip_open3d = true;
    else {
      std::fprintf(stderr, "usage: repair_bench [--holes] [--poisson] [--check] [--points N] [--depth D] [--cgal-radius R] [--skip-open3d]\n");
      return 1;
    }
  }
  if (!holes && !poisson) holes = poisson = true;
  bool ok = true;
  if (holes) ok = run_holes(check);
  if (poisson) run_poisson(n, depth, cgal_radius, skip_open3d);
  return check && !ok ? 1 : 0;
}
