// Non-rigid registration with an embedded deformation graph (R. W. Sumner, J. Schmid, M. Pauly, "Embedded
// deformation for shape manipulation", SIGGRAPH 2007; H. Li, R. W. Sumner, M. Pauly, "Global correspondence
// optimization for non-rigid registration of depth scans", SGP 2008).
// Nodes g_j sampled evenly on the source carry an affine map (A_j, t_j); a vertex moves by
//   v' = sum_j w_j(v) [A_j (v - g_j) + g_j + t_j]    over its k nearest nodes (along the mesh).
// Minimised energy (Gauss-Newton on the normal equations J^T J dx = -J^T r, assembled directly in 12 x 12 blocks
// per node pair with a fixed sparsity pattern, sparse LDL^T: the pattern is analysed once, factorised per step):
//   E = w_rigid E_rigid + w_smooth E_smooth + w_fit (w_point E_point + w_plane E_plane) / #pairs * #nodes + E_conf
//   E_rigid  = sum_j (c1.c2)^2 + (c1.c3)^2 + (c2.c3)^2 + (1-c1.c1)^2 + (1-c2.c2)^2 + (1-c3.c3)^2, c = columns of A_j
//   E_smooth = sum_j sum_{k~j} |A_j (g_k - g_j) + g_j + t_j - (g_k + t_k)|^2
//   E_point  = sum_i c_i^2 |v_i' - q_i|^2,  E_plane = sum_i c_i^2 (n_i . (v_i' - q_i))^2  (closest target points,
//              re-found every iteration, from the source vertices)
//   E_conf   = w_conf sum_i (1 - c_i^2)^2  (Li 2008: per-correspondence confidence, optimised in closed form)
//   E_temporal = sum_j rho_j mean_{d in {0} + {g_k - g_j : k ~ j}} |(A_j - A'_j) d + t_j - t'_j|^2 towards the
//              previous frame's maps (A', t') when tracking, with a redescending weight rho_j = w_temporal s^2 /
//              (s^2 + D_j^2), D_j the node's RMS offset from them (s = temporal_scale_mm): offsets of the size
//              sensor noise makes a graph fit are held back, motion passes. It acts in a last pass of
//              prior_iterations steps after the schedule, from the free solution (its weights evaluated there,
//              not at the reference, where they would hold real motion back)
// The fit term is scaled by w_fit * #nodes / #pairs so that the stiffness weights mean the same for any mesh density.
// Stiffness schedule: (w_rigid, w_smooth) start at *_start and are multiplied by stiffness_decay after every
// stage of iterations_per_stage Gauss-Newton steps (or earlier when the energy settles), down to *_end.
// Unreliable pairs (far, normals apart, target boundary) are dropped; unseen parts follow by E_smooth/E_rigid.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "meshreel/measurement_refit.h"
#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"
#include "meshreel/texture_term.h"

namespace meshreel {

struct DeformationGraphParams {
  CorrespondenceParams correspondence;
  double node_spacing_mm = 18.0;       // nodes are at least this far apart, sampled evenly over the surface
  int nodes_per_vertex = 4;            // k nearest nodes (among the owner node's one ring) influence a vertex
  double w_rigid_start = 1000.0;       // stiffness schedule: start ... (dimensionless, per node)
  double w_smooth_start = 100.0;       // (per mm^2 of node-to-node residual)
  double w_rigid_end = 10.0;           // ... and floor
  double w_smooth_end = 1.0;
  double stiffness_decay = 0.1;        // factor applied to both stiffness weights after each stage
  int iterations_per_stage = 3;        // Gauss-Newton steps per stiffness stage (the last stage: up to twice)
  // Fit weight per node: E_fit is scaled by w_fit * #nodes / #pairs, so about w_fit per node and mm^2 of residual
  // whatever the mesh density. At 1 the final stiffness (10, 1) outweighs the fit and a bend is left ~0.5 mm
  // short (rms) with 1.5 mm worst; 15 .. 50 meet the bend, partial-view and track tests, 30 is in the middle.
  double w_fit = 30.0;
  // Point-to-point share of the fit: w_point while the stiffness is above its floor, w_point_end at the floor.
  // At the floor a point-to-point pull drags a vertex sideways towards the scan's nearest sample (up to half a
  // pixel's footprint away along the surface): on a noise-free scan of the undeformed face 0.1 leaves the graph
  // 0.23 mm (visible RMS) from the truth, 0 everywhere 0.13 mm. But 0 at the floor alone lets the final stage
  // slide along the surface (a bent strip: 0.82 mm RMS instead of 0.2; the undeformed face at 320 x 240: 0.93
  // instead of 0.39), so both stay at 0.1 (tests/bench/tracking_bench, docs/benchmarks.md).
  double w_point = 0.1;
  double w_point_end = 0.1;
  double w_plane = 1.0;                // point-to-plane share of the fit
  // Target-to-source pairs (each scan point pulls its closest deformed vertex; none on the source's open
  // border) weigh this much relative to the source-to-target pairs in all; 0: source-to-target only.
  double w_reverse = 1.0;
  double w_conf = 4.0;                 // mm^2: a pair with residual r gets confidence^2 = 1 - r^2 / (2 w_conf)
  // E_temporal (above): weight per node and mm^2 like w_fit (w = w_fit holds a node as firmly as its scan
  // pulls it); the scale s (mm) is where the weight has fallen to half; s <= 0: a plain quadratic.
  double w_temporal = 0.0;             // used only when a temporal reference is given
  double temporal_scale_mm = 0.25;
  int prior_iterations = 4;            // the last pass's Gauss-Newton steps (when E_temporal is on)
  // The evidence test: how much deformation the scan supports. Before the fit, the rigid answer (the source
  // as given, identity maps) is compared with the measured points around each node and its one ring: the
  // squared misfit along the normals (each point's clamped at 3 sigma) against the noise variance the
  // target's denoising measured there (RegistrationTarget::noise_var_mm2), as the z of that ratio over the n
  // pairs (Wilson and Hilferty's cube root of a chi-square's ratio, about (ratio - 1) / sqrt(2 / n) for many
  // pairs). A node keeps none of the fit's change to its map where z <= evidence_z_start
  // (the rigid answer already explains the scan up to its noise), all of it where z >= evidence_z_full, and a
  // linear share between; nodes with no pairs hold the rigid answer. On a still face under Kinect
  // noise the free fit moves the surface 0.34 mm (visible RMS) from the truth, the rigid answer 0.07 mm
  // (tracking_bench --take still). Off (every node keeps the fit) when evidence_z_full <= evidence_z_start or
  // the target carries no noise model (not denoised).
  double evidence_z_start = 2.0;
  double evidence_z_full = 4.0;
  // DeformationGraphPriors::rigid_alternatives: an alternative replaces the rigid reference only when it leaves
  // at least this much less of the seen face unexplained (mean share over the seen nodes). Two poses that
  // explain the face alike are told apart by noise; the reference (in tracking, the chained pose) is then the
  // steadier one.
  double rigid_alternative_margin = 0.1;
  // The evidence test's refit of the held parts ends with the pose refined on the measured points
  // (measurement_refit.h) where the target is a depth frame with a noise model; empty: its ICP as it is. The
  // pipeline sets it from RegisterPlan::refine_on_measurements and measurement_refit, so one switch covers
  // every refinement.
  std::optional<MeasurementRefitParams> held_pose_refit = MeasurementRefitParams{};
  // E_texture (texture_term.h): 2D reprojection constraints from optical flow between the source's texture
  // rendered at the current estimate and the target's colour image, sum_c (e_c^T W_c e_c) scaled like E_fit
  // (w_fit * #nodes / #constraints, times texture.w_texture), re-made every step, on through the whole
  // stiffness schedule. Used when the target has colour registered to its depth image (organized) and the
  // source has a texture; texture.w_texture = 0 turns it off.
  TextureTermParams texture;
  int max_fit_vertices = 0;            // E_fit uses at most this many paired vertices (evenly strided); 0: all
  int max_iterations = 40;             // Gauss-Newton iterations in all (each re-pairs)
  double energy_change_tolerance = 1e-3;  // relative; ends a stage early (or the last one: converged)
};

struct DeformationGraphResult {
  MatrixX3f V;                          // #V x 3 deformed source (target frame, mm)
  bool converged = false;
  int iterations = 0;
  std::vector<double> rms_history_mm;   // RMS point-to-point distance of the accepted pairs per iteration
  std::vector<double> energy_history;
  double rms_mm = 0.0;
  double inlier_fraction = 0.0;
  int num_nodes = 0;
  Eigen::VectorXd node_params;          // 12 per node: A_j column-major, then t_j (warm start for the next frame)
  // The evidence test (DeformationGraphParams::evidence_z_start): per node the share of the fit it kept
  // (empty when the test was off), and how many nodes kept none, part, all of it.
  std::vector<double> node_share;
  int nodes_held = 0, nodes_partial = 0, nodes_free = 0;
  // The rigid motion (target frame, mm) that refined the rigid answer before the held nodes went back to it:
  // rigid point-to-plane ICP of the rigid answer onto the scan over the held parts, each vertex weighted by
  // 1 - its node's share (identity when the evidence test was off).
  Eigen::Matrix4d T_reference_correction = Eigen::Matrix4d::Identity();
  bool pose_refit_on_scan = false;      // the correction came from the scan (else from the free fit, or none)
  // Which rigid answer the evidence test kept: 0 DeformationGraphPriors::rigid_reference, k its
  // rigid_alternatives[k - 1]; and the mean share over the seen nodes each left (the same order).
  int rigid_reference_used = 0;
  std::vector<double> rigid_reference_scores;
  // E_texture: the constraints of the last step, and the time spent making them (render, flow) in all.
  int64_t texture_constraints = 0;
  double texture_median_flow_px = 0.0;
  double texture_seconds = 0.0;
  double seconds = 0.0;                 // wall clock in step()
  double cpu_seconds = 0.0;             // process CPU time in step() (std::clock)
  std::string message;
};

// E_temporal's reference node maps (12 per node, or empty: no temporal term), and the rigid answer the
// evidence test measures the scan against and holds unsupported nodes at (12 per node, all nodes moved by one
// rigid motion, e.g. compose_rigid(T, positions, {}); empty: identity, the source as given).
struct DeformationGraphPriors {
  Eigen::VectorXd temporal;
  Eigen::VectorXd rigid_reference;
  // Other rigid answers (12 per node each, like rigid_reference) the evidence test weighs against it: the one
  // that leaves the least of the seen face unexplained (the smallest mean share over the seen nodes) becomes
  // the rigid answer; rigid_reference wins ties. A consensus test: a pose the expression pulled fits no part of
  // the face to its noise, the head's own pose fits the parts that did not move.
  std::vector<Eigen::VectorXd> rigid_alternatives;
};

class DeformationGraphSolver {
 public:
  DeformationGraphSolver();
  ~DeformationGraphSolver();
  DeformationGraphSolver(const DeformationGraphSolver&) = delete;
  DeformationGraphSolver& operator=(const DeformationGraphSolver&) = delete;
  // source: mesh already in the target frame (after the rigid stage); F may be empty (Euclidean neighbours).
  // initial_node_params: 12 per node (a previous result's node_params for this source and params); empty:
  // identity. The graph depends only on the source and params, so a warm start maps node for node.
  Status init(const RegistrationTarget& target, const Mesh& source, const DeformationGraphParams& params = {},
              const Eigen::VectorXd& initial_node_params = {}, const DeformationGraphPriors& priors = {});
  // Starts again on the same graph (no rebuild) from new node parameters, with `params`' stiffness schedule
  // and weights (its node spacing and nodes_per_vertex are kept from init) and new references.
  Status restart(const DeformationGraphParams& params, const Eigen::VectorXd& initial_node_params,
                 const DeformationGraphPriors& priors = {});
  bool step();  // one Gauss-Newton iteration with fresh correspondences
  bool done() const;
  const DeformationGraphResult& result() const;
  const MatrixX3d& node_positions() const;  // #nodes x 3 (rest positions g_j)

 private:
  struct Impl;
  Impl* impl_;
};

// "A:B" (evidence_z_start : evidence_z_full) as the command line and the workbench's settings write it:
// 0 <= A < B, or 0:0 (off). Empty when the text is not that.
std::optional<std::pair<double, double>> parse_evidence_z(std::string_view text);

DeformationGraphResult deformation_graph_register(const RegistrationTarget& target, const Mesh& source,
                                                  const DeformationGraphParams& params = {},
                                                  const ProgressFn& progress = {},
                                                  const Eigen::VectorXd& initial_node_params = {},
                                                  const DeformationGraphPriors& priors = {});
// Runs a solver (after init or restart) to the end; progress over params.max_iterations.
DeformationGraphResult run_deformation_graph(DeformationGraphSolver& solver, const DeformationGraphParams& params,
                                             const ProgressFn& progress = {});

// Node parameters that apply the rigid motion T (4 x 4, mm) after the deformation `node_params` describes:
// exact, because vertex weights sum to one; E_rigid and E_smooth are unchanged by it. Empty node_params:
// the identity maps (the rigid motion alone).
Eigen::VectorXd compose_rigid(const Eigen::Matrix4d& T, const MatrixX3d& node_positions,
                              const Eigen::VectorXd& node_params);

}  // namespace meshreel
