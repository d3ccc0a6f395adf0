// Registration benchmarks (not part of the test suite): prints markdown tables.
//   registration_bench bunny  [DATA_DIR]   (a) bun045 -> bun000 against ground truth; time per ICP iteration
//   registration_bench face   [DATA_DIR] [FRAMES]   (b) ICT face onto virtual depth scans, per method
// DATA_DIR defaults to ../shared/data next to the sources.
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "meshreel/affine_icp.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/rbf_deform.h"
#include "meshreel/registration_io.h"
#include "meshreel/rigid_icp.h"
#include "meshreel/virtual_depth_camera.h"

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
  out.source.N = (estimate_normals(S, 12).cast<double>() * T_source_target.topLeftCorner<3, 3>().transpose()).cast<float>();
  out.T_target_source = T_source_target.inverse();
  return out;
}

int bunny(const std::string& data) {
  const std::string dir = data + "/stanford-bunny";
  auto a = read_mesh(dir + "/bun045.ply", in_units(Unit::Metre));
  auto b = read_mesh(dir + "/bun000.ply", in_units(Unit::Metre));
  auto gt = read_transform(dir + "/T_bun000_from_bun045.txt");
  if (!a || !b || !gt) {
    std::fprintf(stderr, "bunny data missing in %s\n", dir.c_str());
    return 1;
  }
  const Eigen::Matrix4d T_gt = transform_to_mm(*gt, 1000, 1000);
  const auto t_target = Clock::now();
  auto target = make_target(b->mesh);
  const double target_s = secs(t_target);
  const PointCloud src = registration_source(a->mesh);
  std::printf("### (a) Stanford bunny bun045 -> bun000 (%lld -> %lld points), target build %.3f s\n\n",
              (long long)src.size(), (long long)target->size(), target_s);
  std::printf("| metric | start | rot err (deg) | trans err (mm) | iterations | converged | time (s) |\n|---|---|---|---|---|---|---|\n");
  for (IcpMetric m : {IcpMetric::PointToPoint, IcpMetric::PointToPlane}) {
    RigidIcpParams p;
    p.metric = m;
    const auto t0 = Clock::now();
    const RigidIcpResult r = align_rigid(*target, src, Eigen::Matrix4d::Identity(), p);
    std::printf("| %s | identity | %.3f | %.3f | %d | %s | %.3f |\n", m == IcpMetric::PointToPoint ? "p2p" : "p2plane",
                rot_err_deg(r.T_target_source, T_gt), (r.T_target_source.topRightCorner<3, 1>() - T_gt.topRightCorner<3, 1>()).norm(),
                r.iterations, r.converged ? "yes" : "no", secs(t0));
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
  }
  // Time per ICP iteration on 10k / 100k / 300k points: the bunny scans resampled with jitter.
  std::printf("\n| points (source = target) | p2p ms/iteration | p2plane ms/iteration |\n|---|---|---|\n");
  for (int n : {10000, 100000, 300000}) {
    const ResampledPair pr = resampled_bunny(b->mesh.V, n);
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
  for (int fr = 0; fr < frames; ++fr) {
    // A random blend of 3 expressions with weights in [0.3, 1].
    MatrixX3f X = src.V;
    for (int k = 0; k < 3; ++k) {
      const int s = static_cast<int>(u(rng) * nshape) % nshape;
      const double w = 0.3 + 0.7 * u(rng);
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
    auto target = make_target(back_project(scan.frame));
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
    // Rigid: automatic orientation, then ICP.
    const auto t0 = Clock::now();
    const std::clock_t c_rigid = std::clock();
    const PointCloud sp = registration_source(src);
    const AutoOrientResult o = find_initial_orientation(*target, sp);
    RigidIcpParams rp;
    const RigidIcpResult rr = align_rigid(*target, sp, o.T_target_source, rp);
    const double t_rigid = secs(t0);
    const double cpu_rigid = double(std::clock() - c_rigid) / CLOCKS_PER_SEC;
    Mesh moved = src;
    moved.V = apply(rr.T_target_source, src.V);
    evaluate(0, moved.V, t_rigid);
    const bool quick = std::getenv("BENCH_GRAPH_ONLY") != nullptr;
    auto t1 = Clock::now();
    // BENCH_GRAPH_ONLY=1 skips affine and RBF (their rows then repeat the rigid result): for tuning runs.
    AffineIcpResult ar;
    ar.V = moved.V;
    if (!quick) ar = align_affine(*target, sp, rr.T_target_source);
    evaluate(1, ar.V, t_rigid + secs(t1));
    t1 = Clock::now();
    RbfDeformParams bp;
    bp.rbf.regularization = 1e-3;
    RbfDeformResult br;
    br.V = moved.V;
    if (!quick) br = rbf_deform(*target, moved, bp);
    evaluate(2, br.V, t_rigid + secs(t1));
    std::fprintf(stderr, "  rbf: %d controls, %d it, %s, rms %.3f\n", br.num_control_points, br.iterations, br.message.c_str(), br.rms_mm);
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
    const std::clock_t c_graph = std::clock();
    const DeformationGraphResult gr = deformation_graph_register(*target, moved, gp);
    graph_cpu.push_back(double(std::clock() - c_graph) / CLOCKS_PER_SEC);
    graph_wall.push_back(secs(t1));
    graph_total_cpu.push_back(cpu_rigid + graph_cpu.back());
    evaluate(3, gr.V, t_rigid + secs(t1));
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
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string what = argc > 1 ? argv[1] : "all";
  const std::string data = argc > 2 ? argv[2] : std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  const int frames = argc > 3 ? std::atoi(argv[3]) : 10;
  int rc = 0;
  if (what == "bunny" || what == "all") rc |= bunny(data);
  if (what == "face" || what == "all") rc |= face(data, frames);
  return rc;
}
