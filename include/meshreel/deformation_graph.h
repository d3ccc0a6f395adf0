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
// The fit term is scaled by w_fit * #nodes / #pairs so that the stiffness weights mean the same for any mesh density.
// Stiffness schedule: (w_rigid, w_smooth) start at *_start and are multiplied by stiffness_decay after every
// stage of iterations_per_stage Gauss-Newton steps (or earlier when the energy settles), down to *_end.
// Unreliable pairs (far, normals apart, target boundary) are dropped; unseen parts follow by E_smooth/E_rigid.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"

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
  double w_point = 0.1;                // point-to-point share of the fit
  double w_plane = 1.0;                // point-to-plane share of the fit
  // Target-to-source pairs (each scan point pulls its closest deformed vertex; none on the source's open
  // border) weigh this much relative to the source-to-target pairs in all; 0: source-to-target only.
  double w_reverse = 1.0;
  double w_conf = 4.0;                 // mm^2: a pair with residual r gets confidence^2 = 1 - r^2 / (2 w_conf)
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
  double seconds = 0.0;                 // wall clock in step()
  double cpu_seconds = 0.0;             // process CPU time in step() (std::clock)
  std::string message;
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
              const Eigen::VectorXd& initial_node_params = {});
  bool step();  // one Gauss-Newton iteration with fresh correspondences
  bool done() const;
  const DeformationGraphResult& result() const;
  const MatrixX3d& node_positions() const;  // #nodes x 3 (rest positions g_j)

 private:
  struct Impl;
  Impl* impl_;
};

DeformationGraphResult deformation_graph_register(const RegistrationTarget& target, const Mesh& source,
                                                  const DeformationGraphParams& params = {},
                                                  const ProgressFn& progress = {},
                                                  const Eigen::VectorXd& initial_node_params = {});

// Node parameters that apply the rigid motion T (4 x 4, mm) after the deformation `node_params` describes:
// exact, because vertex weights sum to one; E_rigid and E_smooth are unchanged by it.
Eigen::VectorXd compose_rigid(const Eigen::Matrix4d& T, const MatrixX3d& node_positions,
                              const Eigen::VectorXd& node_params);

}  // namespace meshreel
