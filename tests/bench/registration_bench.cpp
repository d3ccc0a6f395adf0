// Registration benchmarks (not part of the test suite): prints markdown tables.
//   registration_bench bunny  [DATA_DIR]   (a) bun045 -> bun000 against ground truth; time per ICP iteration
//   registration_bench face   [DATA_DIR] [FRAMES]   (b) ICT face onto virtual depth scans, per method
//   registration_bench open3d [DATA_DIR] [ITERATIONS]   (c) ours vs Open3D 0.16 ICP, same clouds, one thread
// DATA_DIR defaults to ../shared/data next to the sources.
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "meshreel/affine_icp.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/kdtree.h"
#include "meshreel/normal_estimation.h"
#include "meshreel/rbf_deform.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/registration_io.h"
#include "meshreel/rigid_icp.h"
#include "meshreel/virtual_depth_camera.h"
#if MESHREEL_HAVE_OPEN3D
#include "open3d_icp.h"
#endif

using namespace meshreel;
using Clock = std::chrono::steady_clock;

namespace {

ReadMeshParams in_units(Unit u) {
  ReadMeshParams p;
  p.units = u;
  return p;
}

double secs(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

Eigen::Matrix4d rot_about(const Eigen::Vector3d& axis, double deg) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  return T;
}
double rot_err_deg(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  return Eigen::AngleAxisd(Eigen::Matrix3d(A.topLeftCorner<3, 3>().transpose() * B.topLeftCorner<3, 3>())).angle() * 180 / M_PI;
}
MatrixX3f apply(const Eigen::Matrix4d& T, const MatrixX3f& P) {
  return ((P.cast<double>() * T.topLeftCorner<3, 3>().transpose()).rowwise() + T.topRightCorner<3, 1>().transpose()).cast<float>();
}

// Two independent draws of n points from the bunny scan's vertices V, each with 0.3 mm jitter: the target
// (PCA normals, no boundary) and the source (PCA normals), the source then turned 2 deg about y. Independent
// draws, so that no source point has an exact partner and the final error is the sampling's, not zero.
struct ResampledPair {
  RegistrationTarget target;
  PointCloud source;
  Eigen::Matrix4d T_target_source;  // ground truth
};
MatrixX3f resample(const MatrixX3f& V, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int64_t> pick(0, V.rows() - 1);
  std::normal_distribution<float> jit(0.0f, 0.3f);
  MatrixX3f P(n, 3);
  for (int i = 0; i < n; ++i) {
    // One vertex per point (drawing a vertex per coordinate would fill the bounding box, not the surface).
    const int64_t v = pick(rng);
    for (int d = 0; d < 3; ++d) P(i, d) = V(v, d) + jit(rng);
  }
  return P;
}
ResampledPair resampled_bunny(const MatrixX3f& V, int n) {
  PointCloud t;
  t.P = resample(V, n, n);
  ResampledPair out{*make_target(t, TargetParams{12, false}), {}, {}};
  const MatrixX3f S = resample(V, n, n + 1);
  const Eigen::Matrix4d T_source_target = rot_about(Eigen::Vector3d(0, 1, 0), 2.0);
  out.source.P = apply(T_source_target, S);
  const MatrixX3f N = estimate_normals(S, {.k_neighbours = 12, .orientation = NormalOrientation::AwayFromCentroid}).N;
  out.source.N = (N.cast<double>() * T_source_target.topLeftCorner<3, 3>().transpose()).cast<float>();
  out.T_target_source = T_source_target.inverse();
  return out;
}

// The scans bun045 (source) and bun000 (target) in mm and the ground truth T_bun000_bun045.
struct BunnyScans {
  Mesh source, target;
  Eigen::Matrix4d T_gt;
};
std::optional<BunnyScans> load_bunny(const std::string& data) {
  const std::string dir = data + "/stanford-bunny";
  auto a = read_mesh(dir + "/bun045.ply", in_units(Unit::Metre));
  auto b = read_mesh(dir + "/bun000.ply", in_units(Unit::Metre));
  auto gt = read_transform(dir + "/T_bun000_from_bun045.txt");
  if (!a || !b || !gt) {
    std::fprintf(stderr, "bunny data missing in %s\n", dir.c_str());
    return std::nullopt;
  }
  return BunnyScans{a->mesh, b->mesh, transform_to_mm(*gt, 1000, 1000)};
}

int bunny(const std::string& data) {
  const std::optional<BunnyScans> scans = load_bunny(data);
  if (!scans) return 1;
  const Mesh& a = scans->source;
  const Mesh& b = scans->target;
  const Eigen::Matrix4d& T_gt = scans->T_gt;
  const auto t_target = Clock::now();
  auto target = make_target(b);
  const double target_s = secs(t_target);
  const PointCloud src = registration_source(a);
  std::printf("### (a) Stanford bunny bun045 -> bun000 (%lld -> %lld points), target build %.3f s\n\n",
              (long long)src.size(), (long long)target->size(), target_s);
  std::printf("| metric | start | rot err (deg) | trans err (mm) | iterations | converged | time (s) |\n|---|---|---|---|---|---|---|\n");
  bool identity_ok[2] = {false, false};
  int success[2] = {0, 0};
  for (IcpMetric m : {IcpMetric::PointToPoint, IcpMetric::PointToPlane}) {
    RigidIcpParams p;
    p.metric = m;
    const auto t0 = Clock::now();
    const RigidIcpResult r = align_rigid(*target, src, Eigen::Matrix4d::Identity(), p);
    const double re = rot_err_deg(r.T_target_source, T_gt);
    const double te = (r.T_target_source.topRightCorner<3, 1>() - T_gt.topRightCorner<3, 1>()).norm();
    std::printf("| %s | identity | %.3f | %.3f | %d | %s | %.3f |\n", m == IcpMetric::PointToPoint ? "p2p" : "p2plane",
                re, te, r.iterations, r.converged ? "yes" : "no", secs(t0));
    identity_ok[m == IcpMetric::PointToPlane] = re < 0.5 && te < 1.0;
  }
  // 50 seeded perturbed starts around the ground truth: +-20 deg about a random axis, +-20 mm.
  std::printf("\n| metric | perturbed starts | success (rot < 1 deg, trans < 2 mm) | median rot err | median time (s) |\n|---|---|---|---|---|\n");
  for (IcpMetric m : {IcpMetric::PointToPoint, IcpMetric::PointToPlane}) {
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> u(-1, 1);
    int ok = 0;
    std::vector<double> errs, times;
    for (int k = 0; k < 50; ++k) {
      Eigen::Vector3d axis(u(rng), u(rng), u(rng));
      const double ang = 20 * u(rng);
      Eigen::Matrix4d P = rot_about(axis, ang);
      P.topRightCorner<3, 1>() = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 20.0;
      // Perturb about the source centroid so the rotation does not also swing it far away.
      const Eigen::Vector3d c = src.P.cast<double>().colwise().mean().transpose();
      Eigen::Matrix4d Tc = Eigen::Matrix4d::Identity(), Tci = Eigen::Matrix4d::Identity();
      Tc.topRightCorner<3, 1>() = c;
      Tci.topRightCorner<3, 1>() = -c;
      const Eigen::Matrix4d init = T_gt * Tc * P * Tci;
      RigidIcpParams p;
      p.metric = m;
      const auto t0 = Clock::now();
      const RigidIcpResult r = align_rigid(*target, src, init, p);
      times.push_back(secs(t0));
      const double re = rot_err_deg(r.T_target_source, T_gt);
      const double te = (r.T_target_source.topRightCorner<3, 1>() - T_gt.topRightCorner<3, 1>()).norm();
      errs.push_back(re);
      ok += (re < 1.0 && te < 2.0);
    }
    std::sort(errs.begin(), errs.end());
    std::sort(times.begin(), times.end());
    std::printf("| %s | 50 | %d/50 (%.0f%%) | %.3f | %.3f |\n", m == IcpMetric::PointToPoint ? "p2p" : "p2plane", ok, 2.0 * ok,
                errs[25], times[25]);
    success[m == IcpMetric::PointToPlane] = ok;
  }
  std::printf("\nTargets: from identity rot err < 0.5 deg and trans err < 1 mm: %s (p2p %s, p2plane %s); >= 90%% of "
              "perturbed starts succeed: %s (p2p %d/50, p2plane %d/50).\n",
              identity_ok[0] && identity_ok[1] ? "met" : "NOT met", identity_ok[0] ? "yes" : "no", identity_ok[1] ? "yes" : "no",
              success[0] >= 45 && success[1] >= 45 ? "met" : "NOT met", success[0], success[1]);
  // Time per ICP iteration on 10k / 100k / 300k points: the bunny scans resampled with jitter.
  std::printf("\n| points (each of source, target) | p2p ms/iteration | p2plane ms/iteration |\n|---|---|---|\n");
  for (int n : {10000, 100000, 300000}) {
    const ResampledPair pr = resampled_bunny(b.V, n);
    double ms[2];
    for (int mi = 0; mi < 2; ++mi) {
      RigidIcpParams p;
      p.metric = mi ? IcpMetric::PointToPlane : IcpMetric::PointToPoint;
      p.max_iterations = 10;
      p.rms_change_tolerance_mm = 0;
      const RigidIcpResult r = align_rigid(pr.target, pr.source, Eigen::Matrix4d::Identity(), p);
      ms[mi] = 1000.0 * r.seconds / std::max(1, r.iterations);
    }
    std::printf("| %d | %.1f | %.1f |\n", n, ms[0], ms[1]);
  }
  return 0;
}

// (c) Ours and Open3D 0.16 on the same clouds and normals, both with nearest-neighbour pairs capped at the same
// distance and no other rejection, both exactly `iterations` iterations, both on one thread.
#if MESHREEL_HAVE_OPEN3D
RigidIcpParams matched_params(IcpMetric metric, double max_dist_mm, int iterations) {
  RigidIcpParams p;
  p.metric = metric;
  p.max_iterations = iterations;
  p.rms_change_tolerance_mm = -1;  // never stop early: Open3D runs all iterations too
  p.correspondence.max_correspondence_dist_mm = max_dist_mm;
  p.correspondence.adaptive_rejection_sigma = 0;
  p.correspondence.max_normal_angle_deg = 180;
  p.correspondence.reject_target_boundary = false;
  return p;
}

struct OursRun {
  RigidIcpResult result;
  double cpu_ms_per_iteration = 0, wall_ms_per_iteration = 0, cpu_per_wall = 0;
};
// The steps alone are timed (init copies and orders the source once).
OursRun time_ours(const RegistrationTarget& target, const PointCloud& source, const Eigen::Matrix4d& init,
                  const RigidIcpParams& p) {
  OursRun out;
  RigidIcpSolver solver;
  if (!solver.init(target, source, init, p)) return out;
  const std::clock_t c0 = std::clock();
  const auto t0 = Clock::now();
  while (solver.step()) {
  }
  const double wall_ms = 1000.0 * secs(t0), cpu_ms = 1000.0 * double(std::clock() - c0) / CLOCKS_PER_SEC;
  const int it = std::max(1, solver.result().iterations);
  return {solver.result(), cpu_ms / it, wall_ms / it, cpu_ms / std::max(1e-9, wall_ms)};
}

int open3d_side_by_side(const std::string& data, int iterations) {
  const int repeats = std::getenv("BENCH_ICP_REPEATS") ? std::atoi(std::getenv("BENCH_ICP_REPEATS")) : 3;
  const int threads = bench::open3d_use_one_thread();
  const std::optional<BunnyScans> scans = load_bunny(data);
  if (!scans) return 1;
  std::printf("### (c) Open3D 0.16 side by side (OpenMP threads for Open3D: %d; ours is single-threaded)\n\n", threads);
  std::printf("%d iterations each from the start given, pairs capped at the max distance and nothing else "
              "rejected. Per iteration: process CPU time (the fastest of %d runs, ours and Open3D alternating; ours "
              "timed over the steps, Open3D less a 0-iteration call, i.e. its k-d tree build and first pairing), "
              "then wall time; CPU/wall at or below 1 means one thread (below: the machine's load). Errors are "
              "against the known transform.\n\n",
              iterations, repeats);
  std::printf("| cloud | metric | max dist (mm) | iterations ours / Open3D | ours CPU ms/it | Open3D CPU ms/it | "
              "Open3D / ours (CPU) | wall ms/it ours / Open3D | ours rot / trans err (deg / mm) | Open3D rot / trans "
              "err | inlier RMS ours / Open3D (mm) | CPU/wall ours / Open3D |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  double ratio_100k[2] = {0, 0};
  auto row = [&](const std::string& name, const RegistrationTarget& target, const PointCloud& source,
                 const Eigen::Matrix4d& init, const Eigen::Matrix4d& T_gt, double max_dist_mm) {
    for (IcpMetric m : {IcpMetric::PointToPoint, IcpMetric::PointToPlane}) {
      const RigidIcpParams p = matched_params(m, max_dist_mm, iterations);
      // Alternately, so that both meet the same load; the fastest CPU time of each is kept.
      OursRun ours;
      bench::Open3dIcpRun theirs;
      for (int rep = 0; rep < repeats; ++rep) {
        OursRun o = time_ours(target, source, init, p);
        if (rep == 0 || o.cpu_ms_per_iteration < ours.cpu_ms_per_iteration) ours = std::move(o);
        const bench::Open3dIcpRun t = bench::open3d_icp(target.cloud.P, target.cloud.N, source.P, init,
                                                        m == IcpMetric::PointToPlane, max_dist_mm, iterations);
        if (rep == 0 || t.cpu_ms_per_iteration < theirs.cpu_ms_per_iteration) theirs = t;
      }
      auto trans_err = [&](const Eigen::Matrix4d& T) {
        return (T.topRightCorner<3, 1>() - T_gt.topRightCorner<3, 1>()).norm();
      };
      const RigidIcpResult& r = ours.result;
      // Open3D's RMS is over the pairs after its last update, ours over the pairs of the last iteration,
      // before it: the same quantity one update apart.
      if (name.rfind("resampled 100k", 0) == 0)
        ratio_100k[m == IcpMetric::PointToPlane] = theirs.cpu_ms_per_iteration / std::max(1e-9, ours.cpu_ms_per_iteration);
      std::printf("| %s | %s | %.1f | %d / %d | %.1f | %.1f | **%.2f** | %.1f / %.1f | %.4f / %.4f | %.4f / %.4f | "
                  "%.4f / %.4f | %.2f / %.2f |\n",
                  name.c_str(), m == IcpMetric::PointToPoint ? "p2p" : "p2plane", max_dist_mm, r.iterations,
                  theirs.iterations, ours.cpu_ms_per_iteration, theirs.cpu_ms_per_iteration,
                  theirs.cpu_ms_per_iteration / std::max(1e-9, ours.cpu_ms_per_iteration), ours.wall_ms_per_iteration,
                  theirs.wall_ms_per_iteration, rot_err_deg(r.T_target_source, T_gt), trans_err(r.T_target_source),
                  rot_err_deg(theirs.T_target_source, T_gt), trans_err(theirs.T_target_source), r.rms_mm,
                  theirs.inlier_rmse_mm, ours.cpu_per_wall, theirs.cpu_per_wall);
      std::fflush(stdout);
    }
  };
  // BENCH_ICP_POINTS=N runs that size alone and skips the real pair, =0 the real pair alone: for profiling.
  const char* only = std::getenv("BENCH_ICP_POINTS");
  const int only_n = only ? std::atoi(only) : -1;
  for (int n : only_n > 0 ? std::vector<int>{only_n} : only_n == 0 ? std::vector<int>{} : std::vector<int>{10000, 100000, 300000}) {
    const ResampledPair pr = resampled_bunny(scans->target.V, n);
    row("resampled " + std::to_string(n / 1000) + "k, 2 deg", pr.target, pr.source, Eigen::Matrix4d::Identity(),
        pr.T_target_source, 5.0);
  }
  if (only_n > 0) return 0;
  // The real pair, with bun000's face normals but without its scanner confidence (Open3D has no weights).
  auto full = make_target(scans->target);
  PointCloud tc;
  tc.P = full->cloud.P;
  tc.N = full->cloud.N;
  auto target = make_target(tc, TargetParams{12, false});
  const PointCloud src = registration_source(scans->source);
  // From identity (34 deg off): the cap decides what converges, and how much a bounded search saves.
  for (double cap_mm : {5.0, 10.0, 40.0})
    row("bun045 -> bun000", *target, src, Eigen::Matrix4d::Identity(), scans->T_gt, cap_mm);
  std::printf("\nTarget: ICP at least 1.5x faster per iteration than Open3D on 100k points at equal final error: %s "
              "(p2p %.2fx, p2plane %.2fx; final errors in the table).\n",
              ratio_100k[0] >= 1.5 && ratio_100k[1] >= 1.5 ? "met" : "NOT met", ratio_100k[0], ratio_100k[1]);
  return 0;
}
#else
int open3d_side_by_side(const std::string&, int) {
  std::printf("### (c) Open3D 0.16 side by side\n\nNot run: this registration_bench was built without Open3D "
              "(libopen3d-dev not found by CMake).\n");
  return 0;
}
#endif

struct Stats {
  double rms = 0, p95 = 0;
};
Stats stats(std::vector<double> e) {
  Stats s;
  if (e.empty()) return s;
  double acc = 0;
  for (double x : e) acc += x * x;
  s.rms = std::sqrt(acc / e.size());
  std::sort(e.begin(), e.end());
  s.p95 = e[static_cast<size_t>(0.95 * (e.size() - 1))];
  return s;
}

int face(const std::string& data, int frames) {
  const std::string dir = data + "/ict-facekit";
  auto neutral = read_mesh(dir + "/generic_neutral_mesh.obj", in_units(Unit::Centimetre));
  std::ifstream bin(dir + "/ict_expressions_f32.bin", std::ios::binary);
  if (!neutral || !bin) {
    std::fprintf(stderr, "ICT data missing in %s\n", dir.c_str());
    return 1;
  }
  const int nv_all = 26719, nface = 9409, nshape = 57;
  std::vector<float> ex(static_cast<size_t>(nshape) * nv_all * 3);
  bin.read(reinterpret_cast<char*>(ex.data()), static_cast<std::streamsize>(ex.size() * 4));
  Mesh src;
  src.V = neutral->mesh.V.topRows(nface);
  std::vector<Eigen::Vector3i> tris;
  for (Eigen::Index f = 0; f < neutral->mesh.F.rows(); ++f)
    if (neutral->mesh.F.row(f).maxCoeff() < nface) tris.emplace_back(neutral->mesh.F.row(f).transpose());
  src.F.resize(static_cast<Eigen::Index>(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) src.F.row(static_cast<Eigen::Index>(i)) = tris[i].transpose();
  const Eigen::Vector3d centroid = src.V.cast<double>().colwise().mean().transpose();
  std::printf("### (b) ICT face (%d vertices, %lld triangles) onto virtual Kinect scans, %d frames\n\n", nface,
              (long long)src.F.rows(), frames);
  const char* names[] = {"rigid (p2plane ICP)", "affine", "RBF (thesis, Gaussian)", "deformation graph"};
  std::vector<double> vis_rms[4], vis_p95[4], all_rms[4], all_p95[4], tsec[4];
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  double scan_points = 0;
  std::vector<double> graph_wall, graph_cpu, graph_total_cpu;
  std::vector<double> split_normal[2], split_tangential[2], scan_median, scan_normal_deg;
  for (int fr = 0; fr < frames; ++fr) {
    // A random blend of 3 expressions with weights in [0.3, 1].
    MatrixX3f X = src.V;
    for (int k = 0; k < 3; ++k) {
      const int s = static_cast<int>(u(rng) * nshape) % nshape;
      const double w = 0.3 + 0.7 * u(rng);
      if (std::getenv("DG_DIAG")) std::fprintf(stderr, "frame %d: expression %d weight %.2f\n", fr, s, w);
      for (int i = 0; i < nface; ++i)
        for (int d = 0; d < 3; ++d)
          X(i, d) += float(w * 10.0 * (ex[(static_cast<size_t>(s) * nv_all + i) * 3 + d] - neutral->mesh.V(i, d) / 10.0));
    }
    // Camera: the face (looking along +z, y up in the model) seen from 800 mm, head turned up to 15 deg.
    Eigen::Matrix4d Tm = Eigen::Matrix4d::Identity();
    Tm.topRightCorner<3, 1>() = -centroid;
    const Eigen::Matrix4d flip = rot_about(Eigen::Vector3d::UnitX(), 180);
    const Eigen::Matrix4d pose = rot_about(Eigen::Vector3d(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5), 15 * u(rng));
    Eigen::Matrix4d Tz = Eigen::Matrix4d::Identity();
    Tz.topRightCorner<3, 1>() = Eigen::Vector3d(20 * (u(rng) - 0.5), 20 * (u(rng) - 0.5), 800);
    const Eigen::Matrix4d T_cam_model = Tz * pose * flip * Tm;
    VirtualDepthCameraParams cp;
    cp.seed = 100 + fr;
    const VirtualDepthResult scan = render_depth(X, src.F, Eigen::Isometry3d(T_cam_model), cp);
    TargetParams tp;
    if (const char* e = std::getenv("DG_DENOISE_MM")) tp.denoise_radius_mm = std::atof(e);
    auto target = make_target(back_project(scan.frame), tp);
    if (!target) {
      std::fprintf(stderr, "frame %d: %s\n", fr, target.error().message.c_str());
      continue;
    }
    scan_points += double(target->size());
    const MatrixX3f truth = apply(T_cam_model, X);
    auto evaluate = [&](int mi, const MatrixX3f& V, double t) {
      std::vector<double> ev, ea;
      for (int i = 0; i < nface; ++i) {
        const double e = (V.row(i) - truth.row(i)).norm();
        ea.push_back(e);
        if (scan.vertex_visible[static_cast<size_t>(i)]) ev.push_back(e);
      }
      const Stats sv = stats(ev), sa = stats(ea);
      vis_rms[mi].push_back(sv.rms);
      vis_p95[mi].push_back(sv.p95);
      all_rms[mi].push_back(sa.rms);
      all_p95[mi].push_back(sa.p95);
      tsec[mi].push_back(t);
    };
    // Rigid: the pipeline (register_pipeline.h) with the defaults meshreel register and the Register tab use:
    // the automatic orientation search, then ICP.
    const auto t0 = Clock::now();
    const std::clock_t c_rigid = std::clock();
    RegisterPlan plan;
    plan.method = RegisterMethod::Rigid;
    auto rigid_run = register_mesh(*target, src, plan);
    if (!rigid_run) {
      std::fprintf(stderr, "frame %d: %s\n", fr, rigid_run.error().message.c_str());
      return 1;
    }
    const RigidIcpResult rr = rigid_run->rigid;
    const double t_rigid = secs(t0);
    const double cpu_rigid = double(std::clock() - c_rigid) / CLOCKS_PER_SEC;
    Mesh moved = src;
    moved.V = apply(rr.T_target_source, src.V);
    evaluate(0, moved.V, t_rigid);
    const bool quick = std::getenv("BENCH_GRAPH_ONLY") != nullptr;
    // Every method from the same rigid result (a given start: the rigid stage re-converges at once), so the
    // rows differ by the method alone.
    RegisterPlan from_rigid = plan;
    from_rigid.start.kind = StartKind::Given;
    from_rigid.start.T_target_source_mm = rr.T_target_source;
    auto method_run = [&](RegisterMethod m) {
      RegisterPlan p = from_rigid;
      p.method = m;
      auto r = register_mesh(*target, src, p);
      RegisterResult out;
      out.V = moved.V;
      if (r) out = std::move(*r);
      else std::fprintf(stderr, "  %s: %s\n", method_name(m), r.error().message.c_str());
      return out;
    };
    auto t1 = Clock::now();
    // BENCH_GRAPH_ONLY=1 skips affine and RBF (their rows then repeat the rigid result): for tuning runs.
    RegisterResult ar;
    ar.V = moved.V;
    if (!quick) ar = method_run(RegisterMethod::Affine);
    evaluate(1, ar.V, t_rigid + secs(t1));
    t1 = Clock::now();
    RegisterResult br;
    br.V = moved.V;
    if (!quick) br = method_run(RegisterMethod::Rbf);
    evaluate(2, br.V, t_rigid + secs(t1));
    std::fprintf(stderr, "  rbf: %d controls, %d it, %s, rms %.3f\n", br.num_nodes, br.iterations, br.message.c_str(), br.rms_mm);
    t1 = Clock::now();
    DeformationGraphParams gp;
    if (const char* e = std::getenv("DG_SPACING")) gp.node_spacing_mm = std::atof(e);
    if (const char* e = std::getenv("DG_ITERS")) gp.max_iterations = std::atoi(e);
    if (const char* e = std::getenv("DG_RIGID")) gp.w_rigid_start = std::atof(e);
    if (const char* e = std::getenv("DG_SMOOTH")) gp.w_smooth_start = std::atof(e);
    if (const char* e = std::getenv("DG_RIGID_END")) gp.w_rigid_end = std::atof(e);
    if (const char* e = std::getenv("DG_SMOOTH_END")) gp.w_smooth_end = std::atof(e);
    if (const char* e = std::getenv("DG_STAGE")) gp.iterations_per_stage = std::atoi(e);
    if (const char* e = std::getenv("DG_FIT")) gp.max_fit_vertices = std::atoi(e);
    if (const char* e = std::getenv("DG_CONF")) gp.w_conf = std::atof(e);
    if (const char* e = std::getenv("DG_WFIT")) gp.w_fit = std::atof(e);
    if (const char* e = std::getenv("DG_TOL")) gp.energy_change_tolerance = std::atof(e);
    if (const char* e = std::getenv("DG_DECAY")) gp.stiffness_decay = std::atof(e);
    if (const char* e = std::getenv("DG_SIGMA")) gp.correspondence.adaptive_rejection_sigma = std::atof(e);
    if (const char* e = std::getenv("DG_MAXD")) gp.correspondence.max_correspondence_dist_mm = std::atof(e);
    if (const char* e = std::getenv("DG_ANGLE")) gp.correspondence.max_normal_angle_deg = std::atof(e);
    if (const char* e = std::getenv("DG_WPOINT")) gp.w_point = std::atof(e);
    if (const char* e = std::getenv("DG_K")) gp.nodes_per_vertex = std::atoi(e);
    if (const char* e = std::getenv("DG_REV")) gp.w_reverse = std::atof(e);
    const std::clock_t c_graph = std::clock();
    from_rigid.graph = gp;
    RegisterResult gr = method_run(RegisterMethod::Graph);
    if (const char* e = std::getenv("DG_FINE")) {
      // Experiment: a finer second graph starting from the first one's result.
      Mesh m2 = moved;
      m2.V = gr.V;
      DeformationGraphParams g2 = gp;
      g2.node_spacing_mm = std::atof(e);
      if (const char* r = std::getenv("DG_FINE_RIGID")) g2.w_rigid_start = std::atof(r);
      if (const char* r = std::getenv("DG_FINE_SMOOTH")) g2.w_smooth_start = std::atof(r);
      const DeformationGraphResult fine = deformation_graph_register(*target, m2, g2);
      gr.V = fine.V;
      gr.iterations += fine.iterations;
      gr.message = fine.message;
    }
    if (std::getenv("DG_ORACLE")) {
      // Capacity check: the same graph onto a noise-free target, the true visible vertices (a perfect scan).
      Mesh tm;
      tm.V = truth;
      tm.F = src.F;
      std::vector<Eigen::Vector3i> vt;
      for (Eigen::Index f = 0; f < src.F.rows(); ++f)
        if (scan.vertex_visible[src.F(f, 0)] && scan.vertex_visible[src.F(f, 1)] && scan.vertex_visible[src.F(f, 2)])
          vt.emplace_back(src.F.row(f).transpose());
      tm.F.resize(static_cast<Eigen::Index>(vt.size()), 3);
      for (size_t k = 0; k < vt.size(); ++k) tm.F.row(static_cast<Eigen::Index>(k)) = vt[k].transpose();
      auto ot = make_target(tm);
      if (ot) {
        const DeformationGraphResult oracle = deformation_graph_register(*ot, moved, gp);
        gr.V = oracle.V;
        gr.iterations = oracle.iterations;
        gr.num_nodes = oracle.num_nodes;
        gr.message = oracle.message;
      }
    }
    graph_cpu.push_back(double(std::clock() - c_graph) / CLOCKS_PER_SEC);
    graph_wall.push_back(secs(t1));
    graph_total_cpu.push_back(cpu_rigid + graph_cpu.back());
    evaluate(3, gr.V, t_rigid + secs(t1));
    {
      // Where the error lies: along the true normal or across it (and, with DG_DIAG=1, by how far the vertex moved).
      const MatrixX3f Nt = vertex_normals(truth, src.F);
      const KdTree scan_tree(target->cloud.P);
      const MatrixX3f neutral_cam = apply(T_cam_model, src.V);
      if (std::getenv("DG_DIAG")) {
        // Where on the face the graph's error lies: 20 mm cells of the model's (x, y), the three holding the most
        // squared error over visible vertices, with how far their vertices truly moved.
        std::map<std::pair<int, int>, std::array<double, 3>> cells;
        double total = 0;
        for (int i = 0; i < nface; ++i) {
          if (!scan.vertex_visible[static_cast<size_t>(i)]) continue;
          const double e2 = (gr.V.row(i) - truth.row(i)).squaredNorm();
          auto& c = cells[{int(std::floor(src.V(i, 0) / 20)), int(std::floor(src.V(i, 1) / 20))}];
          c[0] += e2;
          c[1] += 1;
          c[2] += (truth.row(i) - neutral_cam.row(i)).norm();
          total += e2;
        }
        std::vector<std::pair<double, std::pair<int, int>>> order;
        for (const auto& [key, c] : cells) order.push_back({c[0], key});
        std::sort(order.rbegin(), order.rend());
        for (size_t k = 0; k < 3 && k < order.size(); ++k) {
          const auto& c = cells[order[k].second];
          std::fprintf(stderr, "  diag: model x [%d, %d) y [%d, %d) mm: %.0f%% of the squared error, %d vertices, graph RMS %.2f, true motion %.2f mm mean\n",
                       order[k].second.first * 20, order[k].second.first * 20 + 20, order[k].second.second * 20,
                       order[k].second.second * 20 + 20, 100 * order[k].first / total, int(c[1]), std::sqrt(c[0] / c[1]), c[2] / c[1]);
        }
      }
      double sn[2] = {0, 0}, st[2] = {0, 0};
      double bin_e[4] = {0, 0, 0, 0}, bin_r[4] = {0, 0, 0, 0};
      double bin_nn[4] = {0, 0, 0, 0}, bin_fit[4] = {0, 0, 0, 0}, bin_rec[4] = {0, 0, 0, 0};
      int bin_n[4] = {0, 0, 0, 0}, nvis = 0;
      for (int i = 0; i < nface; ++i) {
        if (!scan.vertex_visible[static_cast<size_t>(i)]) continue;
        ++nvis;
        const MatrixX3f* res[2] = {&moved.V, &gr.V};
        for (int m = 0; m < 2; ++m) {
          const Eigen::Vector3f e = (res[m]->row(i) - truth.row(i)).transpose();
          const float en = e.dot(Nt.row(i).transpose());
          sn[m] += en * en;
          st[m] += e.squaredNorm() - en * en;
        }
        const double mv = (truth.row(i) - neutral_cam.row(i)).norm();
        const int b = mv < 1 ? 0 : mv < 3 ? 1 : mv < 6 ? 2 : 3;
        bin_n[b]++;
        bin_e[b] += (gr.V.row(i) - truth.row(i)).squaredNorm();
        bin_r[b] += (moved.V.row(i) - truth.row(i)).squaredNorm();
        const Eigen::Vector3f e = (gr.V.row(i) - truth.row(i)).transpose();
        const float en = e.dot(Nt.row(i).transpose());
        bin_nn[b] += en * en;
        const Eigen::Vector3f want = (truth.row(i) - moved.V.row(i)).transpose(), got = (gr.V.row(i) - moved.V.row(i)).transpose();
        bin_rec[b] += want.squaredNorm() > 1e-6 ? got.dot(want) / want.squaredNorm() : 0.0;
        const int32_t tj = scan_tree.nearest(gr.V.row(i).transpose()).index;
        if (tj >= 0) {
          const float pn = (gr.V.row(i) - target->cloud.P.row(tj)).dot(target->cloud.N.row(tj));
          bin_fit[b] += pn * pn;
        }
      }
      for (int m = 0; m < 2; ++m) {
        split_normal[m].push_back(std::sqrt(sn[m] / nvis));
        split_tangential[m].push_back(std::sqrt(st[m] / nvis));
      }
      {
        // How far the (denoised) scan lies from the true surface: point-to-plane to the nearest true vertex.
        const KdTree truth_tree(truth);
        double s2 = 0, a2 = 0, sm = 0;
        std::vector<double> ad;
        for (Eigen::Index k = 0; k < target->cloud.P.rows(); ++k) {
          const int32_t j = truth_tree.nearest(target->cloud.P.row(k).transpose()).index;
          const float dn = (target->cloud.P.row(k) - truth.row(j)).dot(Nt.row(j));
          s2 += dn * dn;
          sm += dn;
          ad.push_back(std::abs(dn));
          const float ca = std::abs(target->cloud.N.row(k).dot(Nt.row(j)));
          a2 += std::acos(std::min(1.0f, ca)) * 180 / M_PI;
        }
        std::sort(ad.begin(), ad.end());
        scan_median.push_back(ad[ad.size() / 2]);
        scan_normal_deg.push_back(a2 / target->cloud.P.rows());
        if (std::getenv("DG_DIAG")) std::fprintf(stderr, "  diag: scan to true surface %.3f mm RMS (mean signed %.3f, median |d| %.3f, p90 %.3f, p99 %.3f), normal error %.1f deg mean\n",
                     std::sqrt(s2 / target->cloud.P.rows()), sm / ad.size(), ad[ad.size() / 2], ad[ad.size() * 9 / 10], ad[ad.size() * 99 / 100], a2 / target->cloud.P.rows());
      }
      const char* bn[4] = {"<1", "1-3", "3-6", ">6"};
      for (int b = 0; b < 4; ++b)
        if (bin_n[b] && std::getenv("DG_DIAG"))
          std::fprintf(stderr, "  diag: moved %s mm: %d vis vertices, rigid %.3f graph %.3f (normal %.3f, p2plane to scan %.3f, recovered %.2f)\n", bn[b], bin_n[b],
                       std::sqrt(bin_r[b] / bin_n[b]), std::sqrt(bin_e[b] / bin_n[b]), std::sqrt(bin_nn[b] / bin_n[b]), std::sqrt(bin_fit[b] / bin_n[b]), bin_rec[b] / bin_n[b]);
    }
    std::fprintf(stderr, "frame %d: scan %lld pts, rigid %.2f mm (%d it), graph %.2f mm vis (%d it, %d nodes, %s) %.2fs wall %.2fs cpu\n", fr,
                 (long long)target->size(), vis_rms[0].back(), rr.iterations, vis_rms[3].back(), gr.iterations, gr.num_nodes,
                 gr.message.c_str(), graph_wall.back(), graph_cpu.back());
  }
  auto mean = [](const std::vector<double>& v) {
    double s = 0;
    for (double x : v) s += x;
    return v.empty() ? 0.0 : s / v.size();
  };
  std::printf("Mean scan size %.0f points. Errors are per-vertex distances to the true expression positions (mm), "
              "averaged over frames; time includes the rigid stage (auto orientation + ICP) and is one core.\n\n",
              scan_points / std::max(1, frames));
  std::printf("| method | visible RMS | visible p95 | all-face RMS | all-face p95 | s/frame |\n|---|---|---|---|---|---|\n");
  for (int mi = 0; mi < 4; ++mi)
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.2f |\n", names[mi], mean(vis_rms[mi]), mean(vis_p95[mi]),
                mean(all_rms[mi]), mean(all_p95[mi]), mean(tsec[mi]));
  double worst_ratio = 0;
  for (size_t k = 0; k < vis_rms[3].size(); ++k) worst_ratio = std::max(worst_ratio, vis_rms[3][k] / vis_rms[0][k]);
  std::printf("\nDeformation graph per frame: wall %.2f s, CPU %.2f s (graph stage only); CPU %.2f s with the rigid "
              "stage. Visible RMS graph / rigid: mean %.2f, worst frame %.2f.\n",
              mean(graph_wall), mean(graph_cpu), mean(graph_total_cpu), mean(vis_rms[3]) / std::max(1e-9, mean(vis_rms[0])),
              worst_ratio);
  std::printf("\nWhere the error lies, visible vertices (RMS mm, mean over frames): along the true surface normal, "
              "which depth measures, and across it (sliding along the surface), which depth does not. The targets "
              "after denoising lie %.3f mm (median) from the true surface, normals %.1f deg off (mean).\n\n",
              mean(scan_median), mean(scan_normal_deg));
  std::printf("| method | normal RMS | tangential RMS |\n|---|---|---|\n| rigid | %.3f | %.3f |\n| deformation graph | %.3f | %.3f |\n",
              mean(split_normal[0]), mean(split_tangential[0]), mean(split_normal[1]), mean(split_tangential[1]));
  const double g = mean(vis_rms[3]), ratio = g / std::max(1e-9, mean(vis_rms[0]));
  std::printf("\nTargets: graph visible RMS <= 1.0 mm: %s (%.3f mm); <= 0.5x rigid: %s (%.2fx); < 2 s per frame on "
              "one core: %s (%.2f s CPU with the rigid stage).\n",
              g <= 1.0 ? "met" : "NOT met", g, ratio <= 0.5 ? "met" : "NOT met", ratio,
              mean(graph_total_cpu) < 2.0 ? "met" : "NOT met", mean(graph_total_cpu));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  const std::string data = argc > 2 ? argv[2] : std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  const int frames = argc > 3 ? std::atoi(argv[3]) : 10;
  const int icp_iterations = what == "open3d" && argc > 3 ? std::atoi(argv[3]) : 30;
  int rc = 0;
  if (what == "bunny" || what == "all") rc |= bunny(data);
  if (what == "face" || what == "all") rc |= face(data, frames);
  if (what == "open3d" || what == "all") rc |= open3d_side_by_side(data, icp_iterations);
  return rc;
}
