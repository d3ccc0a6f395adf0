// Embedded deformation graph registration.
//  R. W. Sumner, J. Schmid, M. Pauly, "Embedded Deformation for Shape Manipulation", SIGGRAPH 2007
//  (node affine maps, E_rot/E_reg, vertex weights (1 - d/d_max)^2, Gauss-Newton with sparse Cholesky).
//  H. Li, R. W. Sumner, M. Pauly, "Global Correspondence Optimization for Non-Rigid Registration of Depth
//  Scans", SGP 2008 (point-to-point + point-to-plane fitting, confidence weights E_conf, stiffness relaxation).
// Nodes are connected along the mesh (geodesic Voronoi cells that touch), so that the lips or eyelids, close in
// space but not along the surface, do not drag each other. A vertex takes weights from the k nearest among its
// owner node and that node's one ring, so J^T J couples only nodes at most two rings apart: its pattern (12 x 12
// blocks per coupled node pair) is built and analysed once and filled in place every step. The only Eigen
// sparse solver in the project lives here.
#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cassert>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <numeric>
#include <optional>
#include <queue>
#include <random>
#include <unordered_map>

#include "meshreel/deformation_graph.h"
#include "meshreel/kabsch.h"
#include "meshreel/rigid_icp.h"
#include "meshreel/virtual_color_camera.h"
#include "registration/correspondence.h"
#include "registration/nn_index.h"

namespace meshreel {

namespace {

using Clock = std::chrono::steady_clock;
using SpMat = Eigen::SparseMatrix<double>;

// The pose refit onto the scan (apply_shares) moves the held parts by a few tenths of a millimetre (RMS) on
// every synthetic take; a larger move is the ICP sliding along a smooth held surface or pairing with parts
// that moved (the demo's 320 x 240 recording with the whole head as base model: 1.3 to 39 mm), not the pose.
constexpr double kMaxPoseRefitShiftMm = 1.0;

struct Influence {
  int32_t node;
  double w;
};

}  // namespace

struct DeformationGraphSolver::Impl {
  const RegistrationTarget* target = nullptr;
  DeformationGraphParams p;
  MatrixX3d V0;
  MatrixX3i F;
  MatrixX3d G;
  std::vector<std::vector<int32_t>> edges;       // node -> neighbour nodes
  std::vector<std::vector<Influence>> influence; // vertex -> nodes
  std::vector<uint8_t> source_boundary;          // vertex on an open edge (or unused): no reverse pairs land here
  // The last step's nearest points, forward (per source vertex) and reverse (per scan point): the vertices
  // move a little each step, so the last answer bounds the next search from the start (the pairs do not
  // depend on it, ties aside). Perf on the sliding take: the reverse search was 30% of a frame's CPU.
  std::vector<int32_t> forward_hints;
  mutable std::vector<int32_t> reverse_hints;
  Eigen::VectorXd x;                             // 12 per node: A column-major, then t
  // E_temporal: reference maps and the per-node weights of the current Gauss-Newton step (iteratively
  // reweighted: fixed within a step, so the step's energy is a quadratic's).
  struct Prior {
    Eigen::VectorXd ref;
    double w = 0, scale = 0;
    std::vector<double> node_w;
  };
  Prior temporal;
  // E_texture: the source's faces and UVs with its albedo (empty texture: off), this step's constraints and
  // their rest-shape points (each moved with its vertex's influences).
  Mesh textured;
  AlbedoSource albedo;
  std::vector<TextureConstraint> tex;
  std::vector<Eigen::Vector3d> tex_rest;
  bool texture_on() const { return p.texture.w_texture > 0 && !albedo.texture.empty() && target && target->has_color(); }
  // The stiffness schedule has reached its final stage.
  bool at_floor() const { return w_rigid <= p.w_rigid_end && w_smooth <= p.w_smooth_end; }
  // The texture parameters with the flow no finer than the stiff stages': those stages (and the evidence
  // test, which asks whether anything slid, and whose flow_sigma_px was measured there) only need where the
  // skin went, not where to a quarter pixel.
  TextureTermParams stiff_texture() const {
    TextureTermParams t = p.texture;
    t.flow_finest_scale = std::max(t.flow_finest_scale, t.flow_finest_scale_stiff);
    return t;
  }
  // Where a constraint's pixel sees the surface of vertex positions V (its triangle at its barycentrics).
  Eigen::Vector3d surface_point(const MatrixX3d& V, const TextureConstraint& tc) const {
    const double b1 = tc.bary.x(), b2 = tc.bary.y();
    return (1 - b1 - b2) * V.row(F(tc.triangle, 0)).transpose() + b1 * V.row(F(tc.triangle, 1)).transpose() +
           b2 * V.row(F(tc.triangle, 2)).transpose();
  }
  // The evidence test: the rigid answer's maps and each node's share of the fit (empty: off).
  Eigen::VectorXd rigid_ref;
  std::vector<Eigen::VectorXd> rigid_alternatives;  // DeformationGraphPriors::rigid_alternatives
  std::vector<double> share;
  std::vector<uint8_t> seen;  // nodes with measured points of their own
  bool tested = false;  // the evidence test has run for this restart
  bool shared = false;  // the shares have been applied to the result
  double w_rigid = 0, w_smooth = 0;
  double w_point = 0;  // this step's point-to-point share: w_point above the final stiffness, w_point_end there
  int stage_iterations = 0;
  double prev_energy = std::numeric_limits<double>::infinity();
  DeformationGraphResult result;
  bool done = true;
  // E_temporal acts only in a last pass (prior_iterations steps) after the stiffness schedule, started from
  // the free solution: its redescending weight evaluated at the reference would hold real motion back (it
  // starts at full strength there), while evaluated at the free solution it tells noise from motion.
  bool settling = false;
  int settle_left = 0;
  bool has_priors() const { return temporal.w > 0 && temporal.ref.size() == x.size(); }

  // Normal-equation pattern: for node b, the sorted nodes a with a nonzero block (a, b); block_base[blk][c] is the
  // offset in H's value array of the block's row 0 in its column c (rows of a block are contiguous).
  std::vector<std::vector<int32_t>> coupled;
  std::vector<std::array<int64_t, 12>> block_base;
  std::vector<int32_t> block_start;  // node b's blocks are block_start[b] .. block_start[b + 1] - 1
  std::vector<int32_t> vertex_blocks;  // per vertex, k x k block ids (row-major over its influence list)
  std::vector<int32_t> vertex_blocks_start;
  SpMat H;
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::AMDOrdering<int>> chol;
  bool analysed = false;

  Eigen::Index nn() const { return G.rows(); }

  void build_graph(uint64_t seed);
  void build_pattern();
  int32_t block_id(int32_t a, int32_t b) const;
  MatrixX3d deform(const Eigen::VectorXd& xs) const;
  Eigen::Vector3d deform_vertex(const Eigen::VectorXd& xs, int32_t i) const;
  // Energy for fixed pairs and confidences; with g != nullptr, also the Gauss-Newton system (H, g) at xs.
  double energy(const Eigen::VectorXd& xs, const std::vector<detail::Pair>& pairs, const std::vector<double>& conf,
                double fit_scale, Eigen::VectorXd* g, double tex_scale = 0.0);
  // Gathers one 3-vector residual term (M, M r) at a point moved with vertex i's influences (alpha = w (p - g), w).
  void add_point_term(int32_t i, const Eigen::Vector3d& p_rest, const Eigen::Matrix3d& M, const Eigen::Vector3d& Mr,
                      Eigen::VectorXd& g);
  void add_block(int32_t blk, const Eigen::Vector4d& aa, const Eigen::Vector4d& ab, const Eigen::Matrix3d& M);
  // Node j's RMS offset from the reference over its samples (the node and its neighbours' rest positions).
  double prior_offset(const Prior& pr, const Eigen::VectorXd& xs, Eigen::Index j) const;
  void reweight(Prior& pr, const Eigen::VectorXd& xs) const;
  double prior_energy(const Prior& pr, const Eigen::VectorXd& xs, Eigen::VectorXd* g);
  // Per node, how much of the fit the scan supports (DeformationGraphParams::evidence_z_start).
  void test_evidence();
  // test_evidence for rigid_ref and each alternative; keeps the one that explains the most of the seen face.
  void choose_rigid_reference();
  // Moves every node's map back towards the rigid answer by its share (once, when the fit ends).
  void apply_shares();
  // Appends target-to-source pairs after the source-to-target ones.
  void add_reverse_pairs(const MatrixX3d& Vd, const MatrixX3d& Nd, std::vector<detail::Pair>& pairs) const;
};

// Target-to-source pairs (Li et al. 2008 use closest points both ways): every scan point pulls its closest
// deformed vertex. Source-to-target pairs alone cannot pull a vertex towards scan surface it is not already
// closest to, e.g. a chin that moved down along its own surface or lips parting; the scan points there find
// the vertices that should follow. Pairs landing on the source's open boundary are dropped (every scan point
// beyond the model's extent would otherwise drag the border), as are target boundary points, pairs whose
// normals disagree, and pairs beyond the distance cap the source-to-target pairs settled on.
void DeformationGraphSolver::Impl::add_reverse_pairs(const MatrixX3d& Vd, const MatrixX3d& Nd,
                                                     std::vector<detail::Pair>& pairs) const {
  float cap2 = 0;
  for (const auto& pr : pairs) cap2 = std::max(cap2, pr.dist2);
  if (p.correspondence.max_correspondence_dist_mm > 0)
    cap2 = std::min(cap2, float(p.correspondence.max_correspondence_dist_mm * p.correspondence.max_correspondence_dist_mm));
  const MatrixX3f Vf = Vd.cast<float>();
  const detail::NnIndex vindex(Vf);
  const MatrixX3f& TP = target->cloud.P;
  const MatrixX3f& TN = target->cloud.N;
  const bool use_boundary = target->boundary.size() == static_cast<size_t>(TP.rows());
  const bool have_normals = Nd.rows() == Vd.rows() && p.correspondence.max_normal_angle_deg < 180.0;
  const double cos_max = std::cos(p.correspondence.max_normal_angle_deg * M_PI / 180.0);
  // Only pairs within the cap are kept, so the search stops there (a scan point beyond the model's extent
  // then costs a few nodes instead of a descent to the model's far side).
  const float cap = std::sqrt(cap2) * (1.0f + 1e-6f);
  if (reverse_hints.size() != static_cast<size_t>(TP.rows())) reverse_hints.assign(static_cast<size_t>(TP.rows()), -1);
  for (Eigen::Index k = 0; k < TP.rows(); ++k) {
    if (use_boundary && target->boundary[static_cast<size_t>(k)]) continue;
    float d2 = 0;
    int32_t& hint = reverse_hints[static_cast<size_t>(k)];
    const int32_t i = vindex.nearest_within(TP.row(k).data(), cap, hint, &d2);
    hint = i;
    if (i < 0 || d2 > cap2 || source_boundary[static_cast<size_t>(i)]) continue;
    if (have_normals && Nd.row(i).dot(TN.row(k).cast<double>()) < cos_max) continue;
    pairs.push_back({i, static_cast<int32_t>(k), d2});
  }
}

// The evidence test. Around a node where the rigid answer already fits the measured points to within their
// noise, a free fit can only fit the noise (or the denoising's own residual, spatially correlated over its
// radius, which a graph at node spacing follows): there the node keeps the rigid answer. The statistic is
// the misfit of the measured (not denoised) points along the fitted normals, pooled over the node's one ring
// for power: with n pairs of independent noise its ratio to the expected variance has a standard deviation
// of sqrt(2 / n), so z counts how many of those the misfit stands above the noise (taken on the cube root of
// the ratio, which is close to normal even for few pairs; Wilson and Hilferty 1931). Pairs here are searched
// without the adaptive cap: a far pair is strong evidence of motion (a jaw that opened), not an outlier to drop;
// each point's share is clamped at 3 sigma instead, against flying pixels.
void DeformationGraphSolver::Impl::test_evidence() {
  share.clear();
  shared = false;
  if (!(p.evidence_z_full > p.evidence_z_start) || !target->has_noise_model()) return;
  const size_t m = static_cast<size_t>(nn());
  const MatrixX3d Vr = deform(rigid_ref);
  MatrixX3d Nr;
  if (F.rows() > 0) Nr = vertex_normals(Vr.cast<float>(), F).cast<double>();
  // Every measured point once: its closest vertex of the rigid answer (as the reverse pairs are found), its
  // misfit along its normal, and its own noise estimate.
  const MatrixX3f Vf = Vr.cast<float>();
  const detail::NnIndex vindex(Vf);
  const MatrixX3f& TN = target->cloud.N;
  const bool use_boundary = target->boundary.size() == static_cast<size_t>(target->size());
  const bool have_normals = Nr.rows() == Vr.rows() && p.correspondence.max_normal_angle_deg < 180.0;
  const double cos_max = std::cos(p.correspondence.max_normal_angle_deg * M_PI / 180.0);
  struct Sample {
    int32_t node;
    double r2, var;
  };
  std::vector<Sample> samples;
  std::vector<float> vars;
  for (Eigen::Index k = 0; k < target->size(); ++k) {
    const double var = target->noise_var_mm2[static_cast<size_t>(k)];
    if (!(var >= 0) || (use_boundary && target->boundary[static_cast<size_t>(k)])) continue;
    float d2 = 0;
    const int32_t i = vindex.nearest(target->raw_P.row(k).data(), &d2);
    if (i < 0 || source_boundary[static_cast<size_t>(i)] || influence[static_cast<size_t>(i)].empty()) continue;
    const Eigen::Vector3d n = TN.row(k).cast<double>().transpose();
    if (have_normals && Nr.row(i).dot(n) < cos_max) continue;
    const double r = n.dot(target->raw_P.row(k).cast<double>().transpose() - Vr.row(i).transpose());
    samples.push_back({influence[static_cast<size_t>(i)].front().node, r * r, var});
    vars.push_back(static_cast<float>(var));
  }
  if (samples.size() < 10) return;
  // Both the misfit and the noise estimate of a point are (about) sigma^2 chi^2_1 where nothing moved; one
  // clamp at 9 sigma^2 (sigma^2 from the median, 0.455 sigma^2 for chi^2_1) bounds flying pixels in both alike.
  auto mid = vars.begin() + static_cast<std::ptrdiff_t>(vars.size() / 2);
  std::nth_element(vars.begin(), mid, vars.end());
  // A target whose noise is under 0.02 mm (a synthetic or CAD mesh) is not a sensor's: nothing to guard.
  if (!(double(*mid) / 0.455 >= 0.02 * 0.02)) return;
  const double clamp = 9.0 * double(*mid) / 0.455;
  std::vector<double> misfit(m, 0.0), noise(m, 0.0);
  std::vector<int64_t> count(m, 0);
  for (const Sample& q : samples) {
    const auto j = static_cast<size_t>(q.node);
    misfit[j] += std::min(q.r2, clamp);
    noise[j] += std::min(q.var, clamp);
    ++count[j];
  }
  seen.assign(m, 0);
  for (size_t j = 0; j < m; ++j) seen[j] = count[j] > 0;
  share.assign(m, -1.0);  // -1: no pairs around the node
  const double span = p.evidence_z_full - p.evidence_z_start;
  // z of a node and its one ring from the ratio misfit / noise over n samples (the samples counted divided by
  // samples_per_independent); nothing below min_n samples or without noise.
  const auto ring_z = [&](const std::vector<double>& mis, const std::vector<double>& noi, const std::vector<int64_t>& cnt,
                          size_t j, double samples_per_independent, double min_n) -> std::optional<double> {
    double e = mis[j], v = noi[j];
    int64_t c = cnt[j];
    for (int32_t k : edges[j]) {
      e += mis[static_cast<size_t>(k)];
      v += noi[static_cast<size_t>(k)];
      c += cnt[static_cast<size_t>(k)];
    }
    const double n = double(c) / samples_per_independent;
    if (n < min_n || !(v > 0)) return std::nullopt;
    // The ratio is about chi^2_n / n where nothing moved; its cube root is close to normal with mean 1 - 2/(9n)
    // and variance 2/(9n) (Wilson and Hilferty 1931). (ratio - 1) / sqrt(2 / n) takes the chi-square for a
    // normal and overstates its upper tail where n is small: an edge node of the turning take with 14 points
    // reached z 4.6 on a face that had not moved (3.3 here), and freed alone made its frame worse than rigid.
    const double a = 2.0 / (9.0 * n);
    const double z = (std::cbrt(e / v) - (1.0 - a)) / std::sqrt(a);
    if (!std::isfinite(z)) return std::nullopt;  // a non-finite misfit is no evidence: the node holds
    return z;
  };
  for (size_t j = 0; j < m; ++j) {
    // The ratio of two sums of c chi^2_1 terms, strongly correlated (both hold the same points' noise): its
    // spread where nothing moved is at most sqrt(4 / c); sqrt(2 / c) is what tracking_bench --take still
    // measured (docs/registration.md).
    if (const auto z = ring_z(misfit, noise, count, j, 1.0, 10))
      share[j] = std::clamp((*z - p.evidence_z_start) / span, 0.0, 1.0);
  }
  if (texture_on()) {
    // Skin that slid along the surface leaves no depth misfit; the flow sees it. The same test on the rigid
    // answer's texture misfit: sum e^T W e against its expectation under flow noise alone, sigma^2 tr(W)
    // (sigma: flow_sigma_px at the point's depth). Neighbouring pixels share one flow patch, so n counts
    // patches (8 x 8 pixels), not pixels.
    const TextureTermResult tr = texture_constraints(textured, albedo, Vr, target->color, target->point_at_pixel,
                                                     target->intrinsics, stiff_texture());
    result.texture_seconds += tr.seconds;
    std::vector<double> tm(m, 0.0), tv(m, 0.0);
    std::vector<int64_t> tcount(m, 0);
    const double per_patch = std::max(1.0, 64.0 / double(p.texture.stride_px * p.texture.stride_px));
    for (const TextureConstraint& tc : tr.constraints) {
      const auto& inf = influence[static_cast<size_t>(tc.vertex)];
      if (inf.empty()) continue;
      const Eigen::Vector3d q = surface_point(Vr, tc);
      Eigen::Vector2d e;
      Eigen::Matrix<double, 2, 3> J;
      texture_residual(q, tc.target_px, target->intrinsics, e, J);
      const Eigen::Matrix2d Wn = tc.weight / std::max(1e-12, p.texture.w_texture);
      const double sigma_mm = p.texture.flow_sigma_px * q.z() / target->intrinsics.fx;
      const auto j = static_cast<size_t>(inf.front().node);
      tm[j] += e.dot(Wn * e);
      tv[j] += sigma_mm * sigma_mm * Wn.trace();
      ++tcount[j];
    }
    for (size_t j = 0; j < m; ++j) {
      const auto z = ring_z(tm, tv, tcount, j, per_patch, 4);
      if (!z) continue;
      share[j] = std::max(share[j], std::clamp((*z - p.evidence_z_start) / span, 0.0, 1.0));
      seen[j] = 1;
    }
  }
  // A node no measured point supports holds the rigid answer. Letting unseen nodes take their seen
  // neighbours' largest share (for a jaw's underside to follow the open jaw) freed them to carry the seen
  // parts' noise outwards, with nothing to measure them against: on the long turning take the vertices the
  // camera did not see jittered 0.51 mm/frame^2 that way against the truth's 0.06, 0.33 held; the recorded
  // performance's all-face error went 4.240 -> 4.209 mm and the moderate take's visible one 0.463 -> 0.466
  // (tracking_bench, docs/registration.md).
  for (double& a : share) a = std::max(a, 0.0);
}

void DeformationGraphSolver::Impl::choose_rigid_reference() {
  test_evidence();
  if (rigid_alternatives.empty() || share.empty()) return;  // nothing to choose, or the test is off
  // The mean share over the seen nodes: how much of the seen face the rigid answer leaves to the fit (seen
  // is set wherever share is).
  const auto score = [&]() {
    if (share.empty()) return std::numeric_limits<double>::infinity();
    double sum = 0;
    int64_t n = 0;
    for (size_t j = 0; j < share.size(); ++j)
      if (seen[j]) {
        sum += std::max(share[j], 0.0);
        ++n;
      }
    return n > 0 ? sum / double(n) : std::numeric_limits<double>::infinity();
  };
  double best = score();
  result.rigid_reference_scores = {best};
  Eigen::VectorXd best_ref = rigid_ref;
  std::vector<double> best_share = share;
  std::vector<uint8_t> best_seen = seen;
  for (size_t a = 0; a < rigid_alternatives.size(); ++a) {
    rigid_ref = rigid_alternatives[a];
    test_evidence();
    const double sc = score();
    result.rigid_reference_scores.push_back(sc);
    if (sc < best - p.rigid_alternative_margin) {
      best = sc;
      best_ref = rigid_ref;
      best_share = share;
      best_seen = seen;
      result.rigid_reference_used = static_cast<int>(a + 1);
    }
  }
  rigid_ref = std::move(best_ref);
  share = std::move(best_share);
  seen = std::move(best_seen);
}

void DeformationGraphSolver::Impl::apply_shares() {
  if (shared || share.size() != static_cast<size_t>(nn())) return;
  shared = true;
  // The rigid answer itself is refined first: rigid point-to-plane ICP of the rigid answer onto the scan over
  // the held, seen parts (weights 1 - share), where the rigid answer explains the scan up to its noise. The
  // rigid stage's pose was fitted to the whole face and pulled by the expression (the strong take: 0.3 deg
  // mean head-pose error without this step). Fitting the held parts onto the free fit instead (as before)
  // inherited the free fit's pull from the moving parts through the smoothness term: the moderate take's head
  // pose was 0.115 deg off on average that way, 0.044 deg this way; the recorded performance's 0.43 -> 0.18
  // deg (tracking_bench).
  // Where the refit moves the held parts by more than kMaxPoseRefitShiftMm it is not trusted and the free-fit
  // Kabsch is the fallback (every expression frame of the demo's recording, where the refit slid).
  // Only where something moved (a node not held): on a still face the rigid stage's own fit, with every vertex
  // and the fit's looser pair rejection, is the better answer (the still take: 0.063 mm that way, 0.068 mm
  // refitted, worse than rigid on 14 of 20 frames). Waiting for a tenth of the nodes to move instead left the
  // near-neutral frames between expressions on the chained pose (the sliding take: 10 of 64 frames worse
  // than rigid by up to 0.285 mm; with any node, 7 by up to 0.061).
  int64_t moving_nodes = 0;
  for (size_t j = 0; j < share.size(); ++j)
    if (seen[j]) moving_nodes += share[j] > 0;
  if (moving_nodes > 0) {
    const MatrixX3f Vref = deform(rigid_ref).cast<float>();
    MatrixX3f Nref;
    if (F.rows() > 0) Nref = vertex_normals(Vref, F);
    std::vector<int32_t> idx;
    std::vector<float> weight;  // 1 - the vertex's node's share
    for (Eigen::Index i = 0; i < V0.rows(); ++i) {
      const auto& inf = influence[static_cast<size_t>(i)];
      if (inf.empty()) continue;
      const auto j = static_cast<size_t>(inf.front().node);
      if (!seen[j] || share[j] >= 1.0) continue;
      idx.push_back(static_cast<int32_t>(i));
      weight.push_back(static_cast<float>(1.0 - share[j]));
    }
    if (idx.size() >= 100) {
      const auto n = static_cast<Eigen::Index>(idx.size());
      PointCloud held;
      held.P.resize(n, 3);
      held.N.resize(Nref.rows() > 0 ? n : 0, 3);
      held.confidence = Eigen::Map<const VectorXf>(weight.data(), n);
      for (Eigen::Index k = 0; k < n; ++k) {
        const int32_t i = idx[static_cast<size_t>(k)];
        held.P.row(k) = Vref.row(i);
        if (Nref.rows() > 0) held.N.row(k) = Nref.row(i);
      }
      RigidIcpParams ip;
      ip.correspondence = p.correspondence;
      // Tighter than the fit's own cap (3): a held part fits the scan to its noise, and what lies beyond is a
      // part that moved. The demo's mean truth error: 3.36 mm at 3, 2.76 at 1.5; the synthetic takes: the same.
      ip.correspondence.adaptive_rejection_sigma = std::min(ip.correspondence.adaptive_rejection_sigma, 1.5);
      ip.max_iterations = 10;  // from the rigid answer, a few tenths of a degree away: 20 changed nothing
      const RigidIcpResult fit = align_rigid(*target, held, Eigen::Matrix4d::Identity(), ip);
      double shift2 = 0;
      for (Eigen::Index k = 0; k < n; ++k) {
        const Eigen::Vector3d q = held.P.row(k).cast<double>().transpose();
        shift2 += (fit.T_target_source.topLeftCorner<3, 3>() * q + fit.T_target_source.topRightCorner<3, 1>() - q).squaredNorm();
      }
      const double shift = std::sqrt(shift2 / double(n));
      Eigen::Matrix4d C = fit.T_target_source;
      const bool scan_ok = fit.iterations > 0 && fit.num_inliers >= 100 && C.allFinite() && shift <= kMaxPoseRefitShiftMm;
      if (!scan_ok) {
        // The fallback: the rigid motion that best maps the held parts of the rigid answer onto the free fit
        // (Kabsch, same weights); bounded by what the free fit did, which cannot slide along the surface.
        const MatrixX3d Vfree = deform(x);
        MatrixX3d S(n, 3), T(n, 3);
        for (Eigen::Index k = 0; k < n; ++k) {
          S.row(k) = held.P.row(k).cast<double>();
          T.row(k) = Vfree.row(idx[static_cast<size_t>(k)]);
        }
        const RigidFit kf = fit_rigid(S, T, held.confidence.cast<double>());
        C = kf.valid ? kf.T_target_source : Eigen::Matrix4d::Identity();
      }
      // Then refined on the measured points as the rigid stage is (measurement_refit.h), each pair weighted by
      // its closest vertex's held share, from that ICP's answer: ICP's pairs keep it off the parts that moved,
      // the refinement takes the denoising's bias off what is left. The moderate take's head pose 0.044 ->
      // 0.029 deg, its stabilised frames 0.433 -> 0.423 mm; but the sliding take's translation 0.092 -> 0.136
      // mm (docs/registration.md).
      if (p.held_pose_refit && target->organized && target->has_noise_model() && C.allFinite()) {
        Mesh shape;
        shape.V = Vref;
        shape.F = F;
        VectorXf w = VectorXf::Zero(V0.rows());
        for (Eigen::Index k = 0; k < n; ++k) w[idx[static_cast<size_t>(k)]] = held.confidence[k];
        const MeasurementRefitResult m =
            refine_pose_on_measurements(*target, shape, scan_ok ? C : Eigen::Matrix4d::Identity(), *p.held_pose_refit, &w);
        if (m.iterations > 0 && m.moved_mm <= kMaxPoseRefitShiftMm) C = m.T_target_source;
      }
      if (C.allFinite()) {
        result.T_reference_correction = C;
        result.pose_refit_on_scan = scan_ok;
        rigid_ref = compose_rigid(C, G, rigid_ref);
      }
    }
  }
  result.nodes_held = result.nodes_partial = result.nodes_free = 0;
  for (Eigen::Index j = 0; j < nn(); ++j) {
    const double a = share[static_cast<size_t>(j)];
    x.segment<12>(12 * j) = rigid_ref.segment<12>(12 * j) + a * (x.segment<12>(12 * j) - rigid_ref.segment<12>(12 * j));
    if (a <= 0) ++result.nodes_held;
    else if (a >= 1) ++result.nodes_free;
    else ++result.nodes_partial;
  }
  result.node_share = share;
  result.message += "; evidence test: " + std::to_string(result.nodes_held) + " of " + std::to_string(nn()) +
                    " nodes held at the rigid answer, " + std::to_string(result.nodes_partial) + " part way, " +
                    std::to_string(result.nodes_free) + " free";
}

void DeformationGraphSolver::Impl::build_graph(uint64_t seed) {
  const Eigen::Index n = V0.rows();
  const double h = std::max(1e-6, p.node_spacing_mm);
  // Even sampling: vertices in random order, accepted when no node is within the spacing (hash grid).
  std::vector<int32_t> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  auto cell = [&](const Eigen::Vector3d& q) {
    return std::array<int64_t, 3>{int64_t(std::floor(q.x() / h)), int64_t(std::floor(q.y() / h)), int64_t(std::floor(q.z() / h))};
  };
  auto hash = [](const std::array<int64_t, 3>& c) { return (c[0] * 73856093) ^ (c[1] * 19349663) ^ (c[2] * 83492791); };
  std::unordered_multimap<int64_t, int32_t> grid;
  std::vector<int32_t> node_vertex;
  std::vector<uint8_t> used(static_cast<size_t>(n), F.rows() == 0 ? 1 : 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[static_cast<size_t>(F(f, k))] = 1;
  for (int32_t v : order) {
    if (!used[static_cast<size_t>(v)]) continue;
    const Eigen::Vector3d q = V0.row(v).transpose();
    const auto c = cell(q);
    bool free = true;
    for (int dx = -1; dx <= 1 && free; ++dx)
      for (int dy = -1; dy <= 1 && free; ++dy)
        for (int dz = -1; dz <= 1 && free; ++dz) {
          auto r = grid.equal_range(hash({c[0] + dx, c[1] + dy, c[2] + dz}));
          for (auto it = r.first; it != r.second; ++it)
            if ((V0.row(node_vertex[static_cast<size_t>(it->second)]).transpose() - q).norm() < h) {
              free = false;
              break;
            }
        }
    if (!free) continue;
    grid.emplace(hash(c), static_cast<int32_t>(node_vertex.size()));
    node_vertex.push_back(v);
  }
  G.resize(static_cast<Eigen::Index>(node_vertex.size()), 3);
  for (size_t j = 0; j < node_vertex.size(); ++j) G.row(static_cast<Eigen::Index>(j)) = V0.row(node_vertex[j]);
  const Eigen::Index m = G.rows();
  edges.assign(static_cast<size_t>(m), {});
  influence.assign(static_cast<size_t>(n), {});
  const int k = std::max(1, p.nodes_per_vertex);
  const MatrixX3f Gf = G.cast<float>();
  detail::NnIndex gindex(Gf);

  // Owner node of every vertex: multi-source Dijkstra along mesh edges (geodesic Voronoi cells).
  std::vector<int32_t> owner(static_cast<size_t>(n), -1);
  if (F.rows() > 0) {
    std::vector<std::vector<int32_t>> vadj(static_cast<size_t>(n));
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int e = 0; e < 3; ++e) {
        vadj[static_cast<size_t>(F(f, e))].push_back(F(f, (e + 1) % 3));
        vadj[static_cast<size_t>(F(f, (e + 1) % 3))].push_back(F(f, e));
      }
    std::vector<double> dist(static_cast<size_t>(n), std::numeric_limits<double>::infinity());
    using QE = std::pair<double, int32_t>;
    std::priority_queue<QE, std::vector<QE>, std::greater<QE>> pq;
    for (size_t j = 0; j < node_vertex.size(); ++j) {
      dist[static_cast<size_t>(node_vertex[j])] = 0;
      owner[static_cast<size_t>(node_vertex[j])] = static_cast<int32_t>(j);
      pq.emplace(0.0, node_vertex[j]);
    }
    while (!pq.empty()) {
      const auto [d, v] = pq.top();
      pq.pop();
      if (d > dist[static_cast<size_t>(v)]) continue;
      for (int32_t u : vadj[static_cast<size_t>(v)]) {
        const double nd = d + (V0.row(u) - V0.row(v)).norm();
        if (nd < dist[static_cast<size_t>(u)]) {
          dist[static_cast<size_t>(u)] = nd;
          owner[static_cast<size_t>(u)] = owner[static_cast<size_t>(v)];
          pq.emplace(nd, u);
        }
      }
    }
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int e = 0; e < 3; ++e) {
        const int32_t a = owner[static_cast<size_t>(F(f, e))], b = owner[static_cast<size_t>(F(f, (e + 1) % 3))];
        if (a >= 0 && b >= 0 && a != b) {
          edges[static_cast<size_t>(a)].push_back(b);
          edges[static_cast<size_t>(b)].push_back(a);
        }
      }
  } else {
    // No faces: Euclidean neighbours.
    const int kk = std::min<int>(7, static_cast<int>(m));
    std::vector<int32_t> nb(static_cast<size_t>(kk));
    std::vector<float> d2(static_cast<size_t>(kk));
    for (Eigen::Index j = 0; j < m; ++j) {
      const int c = gindex.knn(Gf.row(j).data(), kk, nb.data(), d2.data());
      for (int q = 0; q < c; ++q)
        if (nb[static_cast<size_t>(q)] != j) {
          edges[static_cast<size_t>(j)].push_back(nb[static_cast<size_t>(q)]);
          edges[static_cast<size_t>(nb[static_cast<size_t>(q)])].push_back(static_cast<int32_t>(j));
        }
    }
  }
  for (auto& e : edges) {
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
  }
  // Vertex weights from the k nearest among the owner node and its one ring.
  std::vector<int32_t> cand;
  for (Eigen::Index i = 0; i < n; ++i) {
    int32_t o = owner[static_cast<size_t>(i)];
    if (o < 0) {
      float d2 = 0;
      const float q[3] = {float(V0(i, 0)), float(V0(i, 1)), float(V0(i, 2))};
      o = gindex.nearest(q, &d2);
    }
    if (o < 0) continue;
    cand.assign(1, o);
    for (int32_t a : edges[static_cast<size_t>(o)]) cand.push_back(a);
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    std::vector<std::pair<double, int32_t>> ds;
    for (int32_t c : cand) ds.emplace_back((V0.row(i) - G.row(c)).norm(), c);
    std::sort(ds.begin(), ds.end());
    const size_t use = std::min(ds.size(), static_cast<size_t>(k));
    const double dmax = ds.size() > use ? ds[use].first : ds[use - 1].first * 1.5 + 1e-9;
    double ws = 0;
    for (size_t q = 0; q < use; ++q) {
      const double w = std::pow(std::max(0.0, 1.0 - ds[q].first / std::max(dmax, 1e-9)), 2.0);
      influence[static_cast<size_t>(i)].push_back({ds[q].second, w});
      ws += w;
    }
    if (ws <= 0) {
      influence[static_cast<size_t>(i)].assign(1, {o, 1.0});
    } else {
      for (auto& in : influence[static_cast<size_t>(i)]) in.w /= ws;
    }
  }
}

void DeformationGraphSolver::Impl::build_pattern() {
  const auto m = static_cast<size_t>(nn());
  std::vector<std::vector<int32_t>> c(m);
  for (size_t j = 0; j < m; ++j) {
    c[j].push_back(static_cast<int32_t>(j));
    for (int32_t k : edges[j]) c[j].push_back(k);
  }
  for (const auto& inf : influence)
    for (const auto& a : inf)
      for (const auto& b : inf) c[static_cast<size_t>(b.node)].push_back(a.node);
  for (auto& l : c) {
    std::sort(l.begin(), l.end());
    l.erase(std::unique(l.begin(), l.end()), l.end());
  }
  coupled = std::move(c);
  // Column-major layout: column 12 b + q holds, for each a in coupled[b], rows 12 a .. 12 a + 11.
  const Eigen::Index n = 12 * nn();
  H.resize(n, n);
  Eigen::VectorXi per_col(n);
  for (size_t b = 0; b < m; ++b)
    for (int q = 0; q < 12; ++q) per_col(static_cast<Eigen::Index>(12 * b) + q) = static_cast<int>(12 * coupled[b].size());
  H.reserve(per_col);
  for (size_t b = 0; b < m; ++b)
    for (int q = 0; q < 12; ++q)
      for (int32_t a : coupled[b])
        for (int r = 0; r < 12; ++r) H.insert(12 * a + r, static_cast<Eigen::Index>(12 * b) + q) = 0.0;
  H.makeCompressed();
  block_start.assign(m + 1, 0);
  for (size_t b = 0; b < m; ++b) block_start[b + 1] = block_start[b] + static_cast<int32_t>(coupled[b].size());
  block_base.resize(static_cast<size_t>(block_start[m]));
  const int* outer = H.outerIndexPtr();
  for (size_t b = 0; b < m; ++b)
    for (size_t pos = 0; pos < coupled[b].size(); ++pos)
      for (int q = 0; q < 12; ++q)
        block_base[static_cast<size_t>(block_start[b]) + pos][static_cast<size_t>(q)] =
            outer[12 * b + static_cast<size_t>(q)] + static_cast<int64_t>(12 * pos);
  vertex_blocks.clear();
  vertex_blocks_start.assign(influence.size() + 1, 0);
  for (size_t i = 0; i < influence.size(); ++i) {
    for (const auto& a : influence[i])
      for (const auto& b : influence[i]) vertex_blocks.push_back(block_id(a.node, b.node));
    vertex_blocks_start[i + 1] = static_cast<int32_t>(vertex_blocks.size());
  }
  analysed = false;
}

int32_t DeformationGraphSolver::Impl::block_id(int32_t a, int32_t b) const {
  const auto& l = coupled[static_cast<size_t>(b)];
  const auto it = std::lower_bound(l.begin(), l.end(), a);
  assert(it != l.end() && *it == a);
  return block_start[static_cast<size_t>(b)] + static_cast<int32_t>(it - l.begin());
}

// Block (a, b) += kron(aa ab^T, M): every residual here has a Jacobian kron(alpha^T, I3) (or M^(1/2) times it)
// in a node's 12 unknowns, ordered [A(:,0); A(:,1); A(:,2); t].
void DeformationGraphSolver::Impl::add_block(int32_t blk, const Eigen::Vector4d& aa, const Eigen::Vector4d& ab,
                                            const Eigen::Matrix3d& M) {
  double* val = H.valuePtr();
  const auto& base = block_base[static_cast<size_t>(blk)];
  for (int l = 0; l < 4; ++l) {
    if (ab(l) == 0.0) continue;
    for (int e = 0; e < 3; ++e) {
      double* col = val + base[static_cast<size_t>(3 * l + e)];
      for (int k = 0; k < 4; ++k) {
        const double s = aa(k) * ab(l);
        col[3 * k + 0] += s * M(0, e);
        col[3 * k + 1] += s * M(1, e);
        col[3 * k + 2] += s * M(2, e);
      }
    }
  }
}

Eigen::Vector3d DeformationGraphSolver::Impl::deform_vertex(const Eigen::VectorXd& xs, int32_t i) const {
  const Eigen::Vector3d v = V0.row(i).transpose();
  const auto& inf = influence[static_cast<size_t>(i)];
  if (inf.empty()) return v;
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();
  for (const auto& in : inf) {
    const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * in.node);
    const Eigen::Vector3d g = G.row(in.node).transpose();
    acc += in.w * (A * (v - g) + g + xs.segment<3>(12 * in.node + 9));
  }
  return acc;
}

MatrixX3d DeformationGraphSolver::Impl::deform(const Eigen::VectorXd& xs) const {
  MatrixX3d out(V0.rows(), 3);
  for (Eigen::Index i = 0; i < V0.rows(); ++i) out.row(i) = deform_vertex(xs, static_cast<int32_t>(i)).transpose();
  return out;
}

void DeformationGraphSolver::Impl::add_point_term(int32_t i, const Eigen::Vector3d& p_rest, const Eigen::Matrix3d& M,
                                                  const Eigen::Vector3d& Mr, Eigen::VectorXd& g) {
  std::array<Eigen::Vector4d, 16> alpha;
  const auto& inf = influence[static_cast<size_t>(i)];
  for (size_t a = 0; a < inf.size(); ++a) {
    alpha[a] << inf[a].w * (p_rest - G.row(inf[a].node).transpose()), inf[a].w;
    for (int kk = 0; kk < 4; ++kk) g.segment<3>(12 * inf[a].node + 3 * kk) += alpha[a](kk) * Mr;
  }
  const int32_t* blk = vertex_blocks.data() + vertex_blocks_start[static_cast<size_t>(i)];
  for (size_t a = 0; a < inf.size(); ++a)
    for (size_t b = 0; b < inf.size(); ++b) add_block(blk[a * inf.size() + b], alpha[a], alpha[b], M);
}

double DeformationGraphSolver::Impl::energy(const Eigen::VectorXd& xs, const std::vector<detail::Pair>& pairs,
                                            const std::vector<double>& conf, double fit_scale, Eigen::VectorXd* g,
                                            double tex_scale) {
  const bool sys = g != nullptr;
  if (sys) {
    std::fill(H.valuePtr(), H.valuePtr() + H.nonZeros(), 0.0);
    g->setZero(xs.size());
  }
  double E = 0.0;
  const MatrixX3f& TP = target->cloud.P;
  const MatrixX3f& TN = target->cloud.N;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto& pr = pairs[k];
    const Eigen::Vector3d vd = deform_vertex(xs, pr.source);
    const Eigen::Vector3d q = TP.row(pr.target).cast<double>().transpose();
    const Eigen::Vector3d nq = TN.row(pr.target).cast<double>().transpose();
    const double c2 = conf[k] * conf[k] * fit_scale;
    const Eigen::Vector3d d = vd - q;
    const double dn = nq.dot(d);
    E += c2 * (w_point * d.squaredNorm() + p.w_plane * dn * dn);
    if (!sys) continue;
    const Eigen::Matrix3d M = c2 * (w_point * Eigen::Matrix3d::Identity() + p.w_plane * nq * nq.transpose());
    add_point_term(pr.source, V0.row(pr.source).transpose(), M, M * d, *g);
  }
  // E_texture: e = J p' (linear in the moved point p', texture_residual), weighted by the constraint's tensor.
  for (size_t c = 0; c < tex.size() && tex_scale > 0; ++c) {
    const TextureConstraint& tc = tex[c];
    const auto& inf = influence[static_cast<size_t>(tc.vertex)];
    Eigen::Vector3d pd = tex_rest[c];
    if (!inf.empty()) {
      pd.setZero();
      for (const auto& in : inf) {
        const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * in.node);
        const Eigen::Vector3d gj = G.row(in.node).transpose();
        pd += in.w * (A * (tex_rest[c] - gj) + gj + xs.segment<3>(12 * in.node + 9));
      }
    }
    Eigen::Vector2d e;
    Eigen::Matrix<double, 2, 3> J;
    texture_residual(pd, tc.target_px, target->intrinsics, e, J);
    const Eigen::Matrix2d Wc = tex_scale * tc.weight;
    E += e.dot(Wc * e);
    if (!sys) continue;
    add_point_term(tc.vertex, tex_rest[c], J.transpose() * Wc * J, J.transpose() * (Wc * e), *g);
  }
  const Eigen::Matrix3d Ms = w_smooth * Eigen::Matrix3d::Identity();
  const Eigen::Vector4d et(0, 0, 0, -1);
  for (Eigen::Index j = 0; j < nn(); ++j) {
    const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * j);
    const Eigen::Vector3d gj = G.row(j).transpose();
    const auto jj = static_cast<int32_t>(j);
    for (int32_t kk : edges[static_cast<size_t>(j)]) {
      const Eigen::Vector3d dg = G.row(kk).transpose() - gj;
      const Eigen::Vector3d e = A * dg - dg + xs.segment<3>(12 * j + 9) - xs.segment<3>(12 * kk + 9);
      E += w_smooth * e.squaredNorm();
      if (!sys) continue;
      Eigen::Vector4d aj;
      aj << dg, 1.0;
      const Eigen::Vector3d Mr = w_smooth * e;
      for (int q = 0; q < 4; ++q) g->segment<3>(12 * j + 3 * q) += aj(q) * Mr;
      g->segment<3>(12 * kk + 9) -= Mr;
      add_block(block_id(jj, jj), aj, aj, Ms);
      add_block(block_id(kk, jj), et, aj, Ms);
      add_block(block_id(jj, kk), aj, et, Ms);
      add_block(block_id(kk, kk), et, et, Ms);
    }
  }
  E += prior_energy(temporal, xs, g);
  // E_rigid: 6 residuals on the columns of A_j; its 9 x 9 Gauss-Newton block goes on the diagonal.
  const int pa[3] = {0, 0, 1}, pb[3] = {1, 2, 2};
  for (Eigen::Index j = 0; j < nn(); ++j) {
    const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * j);
    Eigen::Matrix<double, 6, 9> Jr = Eigen::Matrix<double, 6, 9>::Zero();
    Eigen::Matrix<double, 6, 1> r;
    for (int q = 0; q < 3; ++q) {
      r(q) = A.col(pa[q]).dot(A.col(pb[q]));
      r(3 + q) = A.col(q).squaredNorm() - 1.0;
      Jr.block<1, 3>(q, 3 * pa[q]) = A.col(pb[q]).transpose();
      Jr.block<1, 3>(q, 3 * pb[q]) = A.col(pa[q]).transpose();
      Jr.block<1, 3>(3 + q, 3 * q) = 2.0 * A.col(q).transpose();
    }
    E += w_rigid * r.squaredNorm();
    if (!sys) continue;
    g->segment<9>(12 * j) += w_rigid * Jr.transpose() * r;
    const Eigen::Matrix<double, 9, 9> Hr = w_rigid * Jr.transpose() * Jr;
    const auto& base = block_base[static_cast<size_t>(block_id(static_cast<int32_t>(j), static_cast<int32_t>(j)))];
    double* val = H.valuePtr();
    for (int c = 0; c < 9; ++c)
      for (int rr = 0; rr < 9; ++rr) val[base[static_cast<size_t>(c)] + rr] += Hr(rr, c);
  }
  return E;
}

double DeformationGraphSolver::Impl::prior_offset(const Prior& pr, const Eigen::VectorXd& xs, Eigen::Index j) const {
  const auto& nb = edges[static_cast<size_t>(j)];
  const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * j), Ap(pr.ref.data() + 12 * j);
  const Eigen::Vector3d dt = xs.segment<3>(12 * j + 9) - pr.ref.segment<3>(12 * j + 9);
  double s2 = dt.squaredNorm();
  for (const int32_t k : nb) s2 += ((A - Ap) * (G.row(k) - G.row(j)).transpose() + dt).squaredNorm();
  return std::sqrt(s2 / double(1 + nb.size()));
}

void DeformationGraphSolver::Impl::reweight(Prior& pr, const Eigen::VectorXd& xs) const {
  pr.node_w.assign(static_cast<size_t>(nn()), 0.0);
  if (pr.ref.size() != xs.size() || pr.w <= 0) return;
  for (Eigen::Index j = 0; j < nn(); ++j) {
    double w = pr.w;
    if (pr.scale > 0) {
      const double d = prior_offset(pr, xs, j);
      w *= pr.scale * pr.scale / (pr.scale * pr.scale + d * d);
    }
    pr.node_w[static_cast<size_t>(j)] = w;
  }
}

double DeformationGraphSolver::Impl::prior_energy(const Prior& pr, const Eigen::VectorXd& xs, Eigen::VectorXd* g) {
  if (pr.ref.size() != xs.size() || pr.node_w.size() != static_cast<size_t>(nn())) return 0.0;
  double E = 0.0;
  for (Eigen::Index j = 0; j < nn(); ++j) {
    const auto jj = static_cast<int32_t>(j);
    const auto& nb = edges[static_cast<size_t>(j)];
    const double w = pr.node_w[static_cast<size_t>(j)] / double(1 + nb.size());
    if (w <= 0) continue;
    const Eigen::Matrix3d Mt = w * Eigen::Matrix3d::Identity();
    const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * j), Ap(pr.ref.data() + 12 * j);
    const Eigen::Vector3d dt = xs.segment<3>(12 * j + 9) - pr.ref.segment<3>(12 * j + 9);
    for (size_t q = 0; q <= nb.size(); ++q) {
      const Eigen::Vector3d dg =
          q == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(G.row(nb[q - 1]).transpose() - G.row(j).transpose());
      const Eigen::Vector3d e = (A - Ap) * dg + dt;
      const Eigen::Vector3d Me = Mt * e;
      E += e.dot(Me);
      if (!g) continue;
      Eigen::Vector4d aj;
      aj << dg, 1.0;
      for (int c = 0; c < 4; ++c) g->segment<3>(12 * j + 3 * c) += aj(c) * Me;
      add_block(block_id(jj, jj), aj, aj, Mt);
    }
  }
  return E;
}

DeformationGraphSolver::DeformationGraphSolver() : impl_(new Impl) {}
DeformationGraphSolver::~DeformationGraphSolver() { delete impl_; }
bool DeformationGraphSolver::done() const { return impl_->done; }
const DeformationGraphResult& DeformationGraphSolver::result() const { return impl_->result; }
const MatrixX3d& DeformationGraphSolver::node_positions() const { return impl_->G; }

Status DeformationGraphSolver::init(const RegistrationTarget& target, const Mesh& source,
                                    const DeformationGraphParams& params, const Eigen::VectorXd& initial_node_params,
                                    const DeformationGraphPriors& priors) {
  Impl& s = *impl_;
  s.~Impl();
  new (&s) Impl{};
  if (source.V.rows() < 4) return Error{"deformation graph needs at least 4 source vertices"};
  if (!source.V.allFinite()) return Error{"source has non-finite vertices"};
  for (Eigen::Index f = 0; f < source.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (source.F(f, k) < 0 || source.F(f, k) >= source.V.rows()) return Error{"source face " + std::to_string(f) + " has a bad index"};
  if (target.size() < 3 || !target.index) return Error{"target has fewer than 3 points"};
  if (!(params.node_spacing_mm > 0)) return Error{"node_spacing_mm must be positive"};
  if (!(params.stiffness_decay > 0 && params.stiffness_decay <= 1)) return Error{"stiffness_decay must be in (0, 1]"};
  s.target = &target;
  s.p = params;
  s.V0 = source.V.cast<double>();
  s.F = source.F;
  // Open-border vertices, and vertices no face uses, take no target-to-source pairs.
  s.source_boundary = mesh_boundary_vertices(source.F, source.V.rows());
  if (source.F.rows() > 0) {
    std::vector<uint8_t> used(s.source_boundary.size(), 0);
    for (Eigen::Index f = 0; f < source.F.rows(); ++f)
      for (int k = 0; k < 3; ++k) used[static_cast<size_t>(source.F(f, k))] = 1;
    for (size_t i = 0; i < used.size(); ++i) s.source_boundary[i] |= static_cast<uint8_t>(!used[i]);
  }
  s.build_graph(1);
  s.build_pattern();
  if (params.texture.w_texture > 0 && source.has_uvs() && target.has_color()) {
    // A texture that does not load leaves the term off; depth still registers.
    if (auto a = load_albedo(source)) {
      s.albedo = std::move(*a);
      s.textured.F = source.F;
      s.textured.UV = source.UV;
      s.textured.FUV = source.FUV;
    }
  }
  return restart(params, initial_node_params, priors);
}

Status DeformationGraphSolver::restart(const DeformationGraphParams& params, const Eigen::VectorXd& initial_node_params,
                                       const DeformationGraphPriors& priors) {
  Impl& s = *impl_;
  if (!s.target) return Error{"deformation graph: restart before init"};
  if (!(params.stiffness_decay > 0 && params.stiffness_decay <= 1)) return Error{"stiffness_decay must be in (0, 1]"};
  std::vector<const Eigen::VectorXd*> given = {&initial_node_params, &priors.temporal, &priors.rigid_reference};
  for (const Eigen::VectorXd& a : priors.rigid_alternatives) {
    if (a.size() == 0) return Error{"node parameters: an empty rigid alternative"};
    given.push_back(&a);
  }
  for (const Eigen::VectorXd* v : given)
    if (v->size() > 0 && (v->size() != 12 * s.nn() || !v->allFinite()))
      return Error{"node parameters: expected " + std::to_string(12 * s.nn()) + " finite values, got " +
                   std::to_string(v->size())};
  // The graph was built for init's spacing and neighbour count; the rest may change from frame to frame.
  const double spacing = s.p.node_spacing_mm;
  const int k = s.p.nodes_per_vertex;
  s.p = params;
  s.p.node_spacing_mm = spacing;
  s.p.nodes_per_vertex = k;
  Eigen::VectorXd identity = Eigen::VectorXd::Zero(12 * s.nn());
  for (Eigen::Index j = 0; j < s.nn(); ++j) identity(12 * j + 0) = identity(12 * j + 4) = identity(12 * j + 8) = 1;
  s.x = initial_node_params.size() > 0 ? initial_node_params : identity;
  s.temporal = Impl::Prior{priors.temporal, priors.temporal.size() > 0 ? params.w_temporal : 0.0,
                           params.temporal_scale_mm, {}};
  s.rigid_ref = priors.rigid_reference.size() > 0 ? priors.rigid_reference : identity;
  s.rigid_alternatives = priors.rigid_alternatives;
  s.share.clear();
  s.shared = false;
  s.tested = false;  // at the first step: a solver set up only to replay node maps never pays for it
  s.w_rigid = std::max(params.w_rigid_start, params.w_rigid_end);
  s.w_smooth = std::max(params.w_smooth_start, params.w_smooth_end);
  s.stage_iterations = 0;
  s.prev_energy = std::numeric_limits<double>::infinity();
  s.settling = false;
  s.settle_left = 0;
  s.result = DeformationGraphResult{};
  s.result.V = s.deform(s.x).cast<float>();
  s.result.node_params = s.x;
  s.result.num_nodes = static_cast<int>(s.nn());
  s.done = params.max_iterations <= 0;
  return Status::Ok();
}

bool DeformationGraphSolver::step() {
  Impl& s = *impl_;
  if (s.done) return false;
  const auto t0 = Clock::now();
  const std::clock_t c0 = std::clock();
  if (!s.tested) {
    s.tested = true;
    s.choose_rigid_reference();
  }
  const MatrixX3d Vd = s.deform(s.x);
  MatrixX3d Nd;
  if (s.F.rows() > 0) Nd = vertex_normals(Vd.cast<float>(), s.F).cast<double>();
  std::vector<int32_t> subset;
  if (s.p.max_fit_vertices > 0 && Vd.rows() > s.p.max_fit_vertices) {
    // An even stride (shifted every iteration) keeps the fit spread over the whole surface.
    const double stride = double(Vd.rows()) / s.p.max_fit_vertices;
    const double shift = std::fmod(0.618034 * s.result.iterations, 1.0) * stride;
    for (int k = 0; k < s.p.max_fit_vertices; ++k)
      subset.push_back(std::min<int32_t>(static_cast<int32_t>(Vd.rows() - 1), static_cast<int32_t>(shift + k * stride)));
  }
  auto pairs = detail::find_pairs(*s.target, Vd, Nd, subset, s.p.correspondence, nullptr, &s.forward_hints);
  const size_t forward_pairs = pairs.size();
  if (s.p.w_reverse > 0 && !pairs.empty()) s.add_reverse_pairs(Vd, Nd, pairs);
  ++s.result.iterations;
  ++s.stage_iterations;
  const double queried = subset.empty() ? double(Vd.rows()) : double(subset.size());
  // Paired source vertices only: the reverse pairs are scan points, and counting them gave fractions over 1.
  s.result.inlier_fraction = double(forward_pairs) / std::max(1.0, queried);
  auto finish_timing = [&] {
    s.result.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    s.result.cpu_seconds += double(std::clock() - c0) / CLOCKS_PER_SEC;
  };
  if (pairs.size() < 4) {
    s.result.message = "only " + std::to_string(pairs.size()) + " correspondences survived rejection";
    s.done = true;
    finish_timing();
    return false;
  }
  std::vector<double> conf(pairs.size());
  double e2 = 0.0, conf_energy = 0.0;
  for (size_t k = 0; k < pairs.size(); ++k) {
    e2 += pairs[k].dist2;
    const double c2 = std::clamp(1.0 - pairs[k].dist2 / (2.0 * std::max(1e-9, s.p.w_conf)), 0.0, 1.0);
    conf[k] = std::sqrt(c2);
    conf_energy += s.p.w_conf * (1 - c2) * (1 - c2);
  }
  // The reverse pairs together weigh w_reverse times the forward ones, whatever the scan's density.
  const size_t reverse_pairs = pairs.size() - forward_pairs;
  if (reverse_pairs > 0) {
    const double scale = std::sqrt(s.p.w_reverse * double(forward_pairs) / double(reverse_pairs));
    for (size_t k = forward_pairs; k < pairs.size(); ++k) conf[k] *= scale;
  }
  const double rms = std::sqrt(e2 / double(pairs.size()));
  const double fit_scale = s.p.w_fit * double(s.nn()) / double(pairs.size());
  double tex_scale = 0.0;
  s.tex.clear();
  s.tex_rest.clear();
  if (s.texture_on()) {
    // Full-resolution flow where it pays: at the final stiffness.
    TextureTermResult tr = texture_constraints(s.textured, s.albedo, Vd, s.target->color, s.target->point_at_pixel,
                                               s.target->intrinsics, s.at_floor() ? s.p.texture : s.stiff_texture());
    s.result.texture_seconds += tr.seconds;
    s.result.texture_constraints = tr.pixels_kept;
    s.result.texture_median_flow_px = tr.median_flow_px;
    s.tex = std::move(tr.constraints);
    s.tex_rest.reserve(s.tex.size());
    for (const TextureConstraint& tc : s.tex) s.tex_rest.push_back(s.surface_point(s.V0, tc));
    if (!s.tex.empty()) tex_scale = s.p.w_fit * double(s.nn()) / double(s.tex.size());
  }
  s.w_point = s.at_floor() ? s.p.w_point_end : s.p.w_point;
  if (s.settling) s.reweight(s.temporal, s.x);
  else s.temporal.node_w.clear();
  Eigen::VectorXd g;
  const double E0 = s.energy(s.x, pairs, conf, fit_scale, &g, tex_scale);
  // A tiny Levenberg term keeps nodes without any fit or with collinear neighbours solvable.
  const double mu = 1e-8 * (s.H.diagonal().maxCoeff() + 1.0);
  for (Eigen::Index d = 0; d < s.H.rows(); ++d) s.H.coeffRef(d, d) += mu;
  if (!s.analysed) {
    s.chol.analyzePattern(s.H);
    s.analysed = true;
  }
  s.chol.factorize(s.H);
  double E = E0;
  if (s.chol.info() == Eigen::Success) {
    const Eigen::VectorXd dx = s.chol.solve(-g);
    if (dx.allFinite()) {
      // Step halving on the same pairs: E_rigid is not quadratic.
      for (double t = 1.0; t > 0.1; t *= 0.5) {
        const Eigen::VectorXd xn = s.x + t * dx;
        const double En = s.energy(xn, pairs, conf, fit_scale, nullptr, tex_scale);
        if (En <= E0) {
          s.x = xn;
          E = En;
          break;
        }
      }
    }
  }
  const double energy = E + conf_energy;
  s.result.rms_history_mm.push_back(rms);
  s.result.energy_history.push_back(energy);
  s.result.rms_mm = rms;
  const double rel = std::abs(s.prev_energy - energy) / std::max(1e-12, energy);
  s.prev_energy = energy;
  const bool at_floor = s.at_floor();
  const int stage_cap = std::max(1, s.p.iterations_per_stage) * (at_floor ? 2 : 1);
  if (s.settling) {
    if (--s.settle_left <= 0 || rel < s.p.energy_change_tolerance) {
      s.done = true;
      s.result.converged = true;
      s.result.message = "settled with the temporal term after the final stiffness";
    }
  } else if (rel < s.p.energy_change_tolerance || s.stage_iterations >= stage_cap) {
    if (!at_floor) {
      s.w_rigid = std::max(s.p.w_rigid_end, s.p.stiffness_decay * s.w_rigid);
      s.w_smooth = std::max(s.p.w_smooth_end, s.p.stiffness_decay * s.w_smooth);
      s.prev_energy = std::numeric_limits<double>::infinity();
      s.stage_iterations = 0;
    } else if (s.has_priors() && s.p.prior_iterations > 0) {
      s.settling = true;
      s.settle_left = s.p.prior_iterations;
      s.prev_energy = std::numeric_limits<double>::infinity();
    } else {
      s.done = true;
      s.result.converged = rel < s.p.energy_change_tolerance;
      s.result.message = s.result.converged ? "energy settled at the final stiffness"
                                            : "final stiffness stage ended before the energy settled";
    }
  }
  if (!s.done && !s.settling && s.result.iterations >= s.p.max_iterations) {
    s.done = true;
    s.result.converged = false;
    s.result.message = "reached max_iterations (" + std::to_string(s.p.max_iterations) + ") before the stiffness schedule ended";
  }
  MatrixX3d Vx = s.deform(s.x);
  if (s.done && !s.shared && !s.share.empty()) {
    s.apply_shares();
    // The figures of the result as held, not of the free fit.
    Vx = s.deform(s.x);
    MatrixX3d Nh;
    if (s.F.rows() > 0) Nh = vertex_normals(Vx.cast<float>(), s.F).cast<double>();
    const auto held = detail::find_pairs(*s.target, Vx, Nh, {}, s.p.correspondence);
    if (!held.empty()) {
      double e = 0;
      for (const auto& pr : held) e += pr.dist2;
      s.result.rms_mm = std::sqrt(e / double(held.size()));
      s.result.inlier_fraction = double(held.size()) / std::max<double>(1.0, double(Vx.rows()));
    }
  }
  s.result.V = Vx.cast<float>();
  s.result.node_params = s.x;
  finish_timing();
  return !s.done;
}

DeformationGraphResult run_deformation_graph(DeformationGraphSolver& s, const DeformationGraphParams& params,
                                             const ProgressFn& progress) {
  while (s.step())
    if (!report(progress, double(s.result().iterations) / std::max(1, params.max_iterations), "deformation graph")) {
      DeformationGraphResult r = s.result();
      r.converged = false;
      r.message = "cancelled";
      return r;
    }
  return s.result();
}

DeformationGraphResult deformation_graph_register(const RegistrationTarget& target, const Mesh& source,
                                                  const DeformationGraphParams& params, const ProgressFn& progress,
                                                  const Eigen::VectorXd& initial_node_params,
                                                  const DeformationGraphPriors& priors) {
  DeformationGraphSolver s;
  if (Status st = s.init(target, source, params, initial_node_params, priors); !st) {
    DeformationGraphResult r;
    r.V = source.V;
    r.message = st.error().message;
    return r;
  }
  return run_deformation_graph(s, params, progress);
}

std::optional<std::pair<double, double>> parse_evidence_z(std::string_view text) {
  const std::string t(text);
  double a = 0, b = 0;
  char tail = 0;
  if (std::sscanf(t.c_str(), "%lf:%lf%c", &a, &b, &tail) != 2 || !(a >= 0) || !(b >= 0) || (b > 0 && !(b > a)))
    return std::nullopt;
  return std::make_pair(a, b);
}

Eigen::VectorXd compose_rigid(const Eigen::Matrix4d& T, const MatrixX3d& node_positions, const Eigen::VectorXd& node_params) {
  Eigen::VectorXd id;
  if (node_params.size() == 0) {
    id = Eigen::VectorXd::Zero(12 * node_positions.rows());
    for (Eigen::Index j = 0; j < node_positions.rows(); ++j) id(12 * j) = id(12 * j + 4) = id(12 * j + 8) = 1;
  }
  const Eigen::VectorXd& x = node_params.size() == 0 ? id : node_params;
  assert(x.size() == 12 * node_positions.rows());
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d tau = T.topRightCorner<3, 1>();
  Eigen::VectorXd out = x;
  for (Eigen::Index j = 0; j < node_positions.rows(); ++j) {
    const Eigen::Map<const Eigen::Matrix3d> A(x.data() + 12 * j);
    Eigen::Map<Eigen::Matrix3d>(out.data() + 12 * j) = R * A;
    const Eigen::Vector3d g = node_positions.row(j).transpose();
    out.segment<3>(12 * j + 9) = R * (g + x.segment<3>(12 * j + 9)) + tau - g;
  }
  return out;
}

}  // namespace meshreel
