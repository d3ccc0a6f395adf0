// The registration pipeline (register_pipeline.h): start, rigid stage, method; and frame-by-frame tracking
// after H. Li, R. W. Sumner, M. Pauly, "Global Correspondence Optimization for Non-Rigid Registration of Depth
// Scans", SGP 2008 (each frame warm-started from the previous one's node transforms).
#include "meshreel/register_pipeline.h"

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace meshreel {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A frame after the first (or the second pass): the graph's schedule from warm_stiffness_factor times its floor
// (the shape is already close), E_temporal at w_temporal.
// The plan's graph parameters with its one switch for the pose refinement on the measurements.
DeformationGraphParams graph_params(const RegisterPlan& plan) {
  DeformationGraphParams gp = plan.graph;
  gp.held_pose_refit.reset();
  if (plan.refine_on_measurements) gp.held_pose_refit = plan.measurement_refit;
  return gp;
}

DeformationGraphParams warm_graph_params(const TrackParams& params, double w_temporal) {
  DeformationGraphParams gp = graph_params(params.plan);
  gp.w_rigid_start = std::max(gp.w_rigid_end, params.warm_stiffness_factor * gp.w_rigid_end);
  gp.w_smooth_start = std::max(gp.w_smooth_end, params.warm_stiffness_factor * gp.w_smooth_end);
  gp.w_temporal = w_temporal;
  return gp;
}

// The rigid answer T_pose as node maps about the graph's rest shape (the source at T_rest).
Eigen::VectorXd rigid_reference(const TrackState& s, const DeformationGraphSolver& solver) {
  return compose_rigid(s.T_pose * s.T_rest.inverse(), solver.node_positions(), {});
}

// What the graph leaves for a tracked frame: shape, node maps, the pose as the evidence test refined it.
void take_graph_result(const DeformationGraphResult& r, Eigen::Index source_rows, TrackFrameResult& out) {
  if (r.V.rows() == source_rows) out.V = r.V;
  out.state.node_params = r.node_params;
  out.state.T_pose = r.T_reference_correction * out.state.T_pose;
  out.nodes_held = r.nodes_held;
  out.nodes_partial = r.nodes_partial;
  out.nodes_free = r.nodes_free;
  out.rms_mm = r.rms_mm;
  out.inlier_fraction = r.inlier_fraction;
  out.message = r.message;
}

// A frame is good when its shape is complete and finite and its RMS and inlier share are within the bounds.
bool within_bounds(const TrackFrameResult& out, Eigen::Index source_rows, const TrackParams& params) {
  return out.V.rows() == source_rows && out.V.allFinite() && std::isfinite(out.rms_mm) &&
         out.rms_mm <= params.max_rms_mm && out.inlier_fraction >= params.min_inlier_fraction;
}

struct NamedMethod {
  RegisterMethod method;
  const char* name;
};
constexpr NamedMethod kNames[] = {{RegisterMethod::Rigid, "rigid"},
                                  {RegisterMethod::Affine, "affine"},
                                  {RegisterMethod::Rbf, "rbf"},
                                  {RegisterMethod::Graph, "graph"}};

// Every stage's Result has these fields.
template <class StageResult>
void take_outcome(RegisterResult& r, const StageResult& s, int iterations_before) {
  r.converged = s.converged;
  r.iterations = iterations_before + s.iterations;
  r.rms_mm = s.rms_mm;
  r.inlier_fraction = s.inlier_fraction;
  r.message = s.message;
}

}  // namespace

const char* method_name(RegisterMethod method) {
  for (const NamedMethod& n : kNames)
    if (n.method == method) return n.name;
  return "?";
}

std::optional<RegisterMethod> parse_method(std::string_view name) {
  for (const NamedMethod& n : kNames)
    if (name == n.name) return n.method;
  return std::nullopt;
}

const char* start_kind_name(StartKind kind) {
  switch (kind) {
    case StartKind::Automatic: return "automatic";
    case StartKind::Centroid: return "centroid";
    case StartKind::Given: return "given";
    case StartKind::Landmarks: return "landmarks";
  }
  return "?";
}

MatrixX3f transform_points(const MatrixX3f& V, const Eigen::Matrix4d& T) {
  return ((V.cast<double>() * T.topLeftCorner<3, 3>().transpose()).rowwise() + T.topRightCorner<3, 1>().transpose())
      .cast<float>();
}

// Where the rigid stage's pose is refined on the measured points: a depth frame (viewing rays from the camera's
// centre) that was denoised (it keeps the measurements and a noise model).
static bool refines_on_measurements(const RegistrationTarget& target, const RegisterPlan& plan) {
  return plan.refine_on_measurements && !plan.rigid.estimate_scale && target.organized && target.has_noise_model();
}

// A tracking frame's rigid step (ICP of `shape`, already placed, from the identity) refined as the rigid stage is.
static void refine_step_on_measurements(const RegistrationTarget& target, const Mesh& shape, const RegisterPlan& plan,
                                        RigidIcpResult& step) {
  if (!refines_on_measurements(target, plan) || !step.T_target_source.allFinite()) return;
  const MeasurementRefitResult m = refine_pose_on_measurements(target, shape, step.T_target_source, plan.measurement_refit);
  if (m.iterations > 0) step.T_target_source = m.T_target_source;
}

// A later frame's rigid step: ICP of `placed` (the last frame's shape, already placed) from the identity, refined
// as the rigid stage is. The one step both the rigid method and the graph's carried rigid tracker take.
static RigidIcpResult warm_rigid_step(const RegistrationTarget& target, const Mesh& placed, const TrackParams& params,
                                      const ProgressFn& progress) {
  RigidIcpParams ip = params.plan.rigid;
  ip.max_iterations = std::min(ip.max_iterations, params.warm_rigid_iterations);
  RigidIcpResult rr = align_rigid(target, registration_source(placed), Eigen::Matrix4d::Identity(), ip, progress);
  refine_step_on_measurements(target, placed, params.plan, rr);
  return rr;
}

// The evidence test ran and freed no node: nothing moved clearly beyond the sensor's noise.
static bool nothing_moved(int held, int partial, int free) { return free == 0 && held + partial > 0; }

// Where the graph's held pose and the carried rigid tracker's differ by more than this (RMS displacement of the
// source's vertices), the rigid tracker has slipped (an expression pulled it) and the graph's answer stands.
// Two estimates of a still pose differ by a few hundredths (tracking_bench --take still).
constexpr double kMaxRigidAnswerGapMm = 1.0;

static double pose_gap_mm(const MatrixX3f& V, const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  if (V.rows() == 0) return 0.0;
  return std::sqrt((transform_points(V, A) - transform_points(V, B)).rowwise().squaredNorm().mean());
}

// A frame the rule made the rigid tracker's answer: its pose is that tracker's, bit for bit.
static bool is_rigid_answer(const TrackState& s) { return s.T_rigid && s.T_pose == *s.T_rigid; }

// The rigid method's frame at pose T (its step `s` gave the RMS and inliers) meets the tracker's bounds.
static bool rigid_within_bounds(const Mesh& source, const Eigen::Matrix4d& T, const RigidIcpResult& s,
                                const TrackParams& params) {
  TrackFrameResult alone;
  alone.V = transform_points(source.V, T);
  alone.rms_mm = s.rms_mm;
  alone.inlier_fraction = s.inlier_fraction;
  return T.allFinite() && within_bounds(alone, source.V.rows(), params);
}

// The frame becomes the rigid answer at pose T: node maps `node_params` (that pose about the graph's rest
// shape), RMS and inliers from the rigid step `s`.
static void take_rigid_answer(const Mesh& source, const Eigen::Matrix4d& T, Eigen::VectorXd node_params,
                              const RigidIcpResult& s, TrackFrameResult& out) {
  out.V = transform_points(source.V, T);
  out.state.T_pose = T;
  out.state.node_params = std::move(node_params);
  out.rms_mm = s.rms_mm;
  out.inlier_fraction = s.inlier_fraction;
  out.rigid_answer = true;
  out.message += "; no node free: the rigid tracker's answer";
}

// Where the graph's evidence test runs: sensor data (a noise model) and the test switched on.
static bool evidence_runs(const RegistrationTarget& target, const DeformationGraphParams& gp) {
  return target.has_noise_model() && gp.evidence_z_full > gp.evidence_z_start;
}

// ---- RegisterSession --------------------------------------------------------------------------------------

struct RegisterSession::Impl {
  const RegistrationTarget* target = nullptr;
  RegisterPlan plan;
  Mesh source;
  PointCloud source_cloud;  // positions and normals the rigid and affine stages use
  Mesh moved;               // the source after the rigid stage (the non-rigid methods start from it)
  RegisterStage stage = RegisterStage::Done;
  RigidIcpSolver rigid;
  AffineIcpSolver affine;
  RbfDeformSolver rbf;
  DeformationGraphSolver graph;
  RegisterResult result;
  double start_seconds = 0.0;  // the start search's time; the stages' own times are added to it

  // Moves the result on from the rigid stage to the method's.
  Status begin_method() {
    result.rigid = rigid.result();
    if (refines_on_measurements(*target, plan)) {
      result.measurement_refit =
          refine_pose_on_measurements(*target, source, result.rigid.T_target_source, plan.measurement_refit);
      if (result.measurement_refit.iterations > 0) result.rigid.T_target_source = result.measurement_refit.T_target_source;
    }
    result.T_target_source = result.T_pose = result.rigid.T_target_source;
    result.V = transform_points(source.V, result.T_target_source);
    take_outcome(result, result.rigid, 0);
    moved = source;
    moved.V = result.V;
    moved.N.resize(0, 3);
    Status st = Status::Ok();
    switch (plan.method) {
      case RegisterMethod::Rigid: stage = RegisterStage::Done; return st;
      case RegisterMethod::Affine: st = affine.init(*target, source_cloud, result.T_target_source, plan.affine); break;
      case RegisterMethod::Rbf: st = rbf.init(*target, moved, plan.rbf); break;
      case RegisterMethod::Graph:
        st = graph.init(*target, moved, graph_params(plan), plan.graph_initial_node_params);
        // A warm start whose node count does not fit this source (another mesh, other params) starts cold.
        if (!st && plan.graph_initial_node_params.size() > 0) st = graph.init(*target, moved, graph_params(plan));
        break;
    }
    if (!st) {
      stage = RegisterStage::Done;
      return st;
    }
    stage = RegisterStage::Method;
    return Status::Ok();
  }

  void refresh_method_result() {
    // What every method's Result shares: the outcome, the shape, the RMS history after the rigid stage's, the time.
    double stage_seconds = 0.0;
    auto take_common = [&](const auto& r) {
      take_outcome(result, r, result.rigid.iterations);
      if (r.V.rows() == source.V.rows()) result.V = r.V;
      result.rms_history_mm = result.rigid.rms_history_mm;
      result.rms_history_mm.insert(result.rms_history_mm.end(), r.rms_history_mm.begin(), r.rms_history_mm.end());
      stage_seconds = r.seconds;
    };
    result.T_pose = result.rigid.T_target_source;
    switch (plan.method) {
      case RegisterMethod::Rigid: break;
      case RegisterMethod::Affine:
        take_common(affine.result());
        result.T_target_source = affine.result().T_target_source;
        break;
      case RegisterMethod::Rbf:
        take_common(rbf.result());
        result.num_nodes = rbf.result().num_control_points;
        break;
      case RegisterMethod::Graph:
        take_common(graph.result());
        result.node_params = graph.result().node_params;
        result.num_nodes = graph.result().num_nodes;
        result.nodes_held = graph.result().nodes_held;
        result.nodes_partial = graph.result().nodes_partial;
        result.nodes_free = graph.result().nodes_free;
        result.T_pose = graph.result().T_reference_correction * result.T_target_source;
        break;
    }
    result.seconds = start_seconds + result.rigid.seconds + stage_seconds;
  }
};

RegisterSession::RegisterSession() : impl_(std::make_unique<Impl>()) {}
RegisterSession::~RegisterSession() = default;

Status RegisterSession::init(const RegistrationTarget& target, const Mesh& source, const RegisterPlan& plan,
                             const ProgressFn& progress) {
  const auto t0 = Clock::now();
  impl_ = std::make_unique<Impl>();  // a session can be initialised again
  Impl& s = *impl_;
  s.target = &target;
  s.plan = plan;
  s.source = source;
  s.result.method = plan.method;
  if (source.num_vertices() < 3 || !source.V.allFinite())
    return Error{"the source needs 3 or more vertices, all finite (has " + std::to_string(source.num_vertices()) + ")"};
  if (target.size() < 3) return Error{"the target has fewer than 3 points"};
  s.source_cloud = registration_source(source);

  Eigen::Matrix4d T0 = Eigen::Matrix4d::Identity();
  switch (plan.start.kind) {
    case StartKind::Given:
      T0 = plan.start.T_target_source_mm;
      if (!T0.allFinite()) return Error{"the given start transform is not finite"};
      s.result.start = "given";
      break;
    case StartKind::Landmarks: {
      const auto& A = plan.start.source_landmarks_mm;
      const auto& B = plan.start.target_landmarks_mm;
      if (A.rows() != B.rows()) return Error{"landmarks: the source and target lists differ in length"};
      auto T = transform_from_landmarks(A, B);
      if (!T) return Error{"landmarks: " + T.error().message};
      T0 = *T;
      s.result.start = "landmarks (" + std::to_string(A.rows()) + " pairs)";
      break;
    }
    case StartKind::Centroid:
      T0 = centroid_alignment(target.cloud.P, source.V);
      s.result.start = "centroid";
      break;
    case StartKind::Automatic: {
      bool cancelled = false;
      const AutoOrientResult o = find_initial_orientation(target, s.source_cloud, plan.start.orient,
                                                          [&](double f, std::string_view stage) {
                                                            cancelled = !report(progress, f, stage);
                                                            return !cancelled;
                                                          });
      if (cancelled) return Error{"cancelled"};
      if (o.best_start < 0) return Error{"the automatic orientation search found no start"};
      T0 = o.T_target_source;
      char buf[96];
      std::snprintf(buf, sizeof buf, "automatic orientation (start %d of 24, score %.4f)", o.best_start, o.best_score);
      s.result.start = buf;
      break;
    }
  }
  if (Status st = s.rigid.init(target, s.source_cloud, T0, plan.rigid); !st) return st;
  s.start_seconds = seconds_since(t0);
  s.result.T_target_source = s.result.T_pose = T0;
  s.result.V = transform_points(source.V, T0);
  s.result.seconds = s.start_seconds;
  s.stage = RegisterStage::Rigid;
  return Status::Ok();
}

bool RegisterSession::step() {
  Impl& s = *impl_;
  switch (s.stage) {
    case RegisterStage::Done: return false;
    case RegisterStage::Rigid: {
      const bool more = s.rigid.step();
      const RigidIcpResult& r = s.rigid.result();
      s.result.rigid = r;
      s.result.T_target_source = s.result.T_pose = r.T_target_source;
      s.result.V = transform_points(s.source.V, r.T_target_source);
      s.result.rms_history_mm = r.rms_history_mm;
      take_outcome(s.result, r, 0);
      s.result.seconds = s.start_seconds + r.seconds;
      if (!more || s.rigid.done()) {
        if (Status st = s.begin_method(); !st) {
          s.result.converged = false;
          s.result.message = std::string(method_name(s.plan.method)) + ": " + st.error().message;
        }
      }
      return s.stage != RegisterStage::Done || more;
    }
    case RegisterStage::Method: {
      bool more = false;
      switch (s.plan.method) {
        case RegisterMethod::Rigid: break;
        case RegisterMethod::Affine: more = s.affine.step() && !s.affine.done(); break;
        case RegisterMethod::Rbf: more = s.rbf.step() && !s.rbf.done(); break;
        case RegisterMethod::Graph: more = s.graph.step() && !s.graph.done(); break;
      }
      s.refresh_method_result();
      if (!more) s.stage = RegisterStage::Done;
      return true;
    }
  }
  return false;
}

bool RegisterSession::done() const { return impl_->stage == RegisterStage::Done; }
RegisterStage RegisterSession::stage() const { return impl_->stage; }
const RegisterResult& RegisterSession::result() const { return impl_->result; }

int method_iteration_budget(const RegisterPlan& plan) {
  switch (plan.method) {
    case RegisterMethod::Rigid: return 0;
    case RegisterMethod::Affine: return plan.affine.max_iterations;
    case RegisterMethod::Rbf: return plan.rbf.outer_iterations;
    case RegisterMethod::Graph: return plan.graph.max_iterations;
  }
  return 0;
}

int RegisterSession::iteration_budget() const {
  const Impl& s = *impl_;
  const int method = method_iteration_budget(s.plan);
  switch (s.stage) {
    case RegisterStage::Rigid:
      return std::max(0, s.plan.rigid.max_iterations - s.result.rigid.iterations) + method;
    case RegisterStage::Method: return std::max(0, s.result.rigid.iterations + method - s.result.iterations);
    case RegisterStage::Done: return 0;
  }
  return 0;
}

Expected<RegisterResult> register_mesh(const RegistrationTarget& target, const Mesh& source, const RegisterPlan& plan,
                                       const ProgressFn& progress) {
  RegisterSession session;
  // The start search takes the first tenth of the bar, the stages the rest.
  const double search_share = plan.start.kind == StartKind::Automatic ? 0.1 : 0.0;
  Status st = session.init(target, source, plan, [&](double f, std::string_view stage) {
    return report(progress, search_share * f, stage);
  });
  if (!st) return st.error();
  const double total = std::max(1, session.iteration_budget());
  while (session.step()) {
    const RegisterResult& r = session.result();
    const char* stage = session.stage() == RegisterStage::Rigid ? "rigid ICP" : method_name(plan.method);
    if (!report(progress, search_share + (1 - search_share) * std::min(1.0, r.iterations / total), stage)) {
      RegisterResult out = r;
      out.converged = false;
      out.message = "cancelled";
      return out;
    }
  }
  return session.result();
}

// ---- Tracker ----------------------------------------------------------------------------------------------

Tracker::Tracker(Mesh source, TrackParams params) : source_(std::move(source)), params_(std::move(params)) {}

void Tracker::resume(const TrackState& last_good) { good_ = last_good; }

TrackFrameResult Tracker::track(const RegistrationTarget& target, const ProgressFn& progress) {
  const auto t0 = Clock::now();
  TrackFrameResult out;
  std::optional<Eigen::Matrix4d> carried;  // this frame's step of the carried rigid tracker, where it met the bounds
  const RegisterMethod method = params_.plan.method;
  bool cancelled = false;
  auto sub = [&](double from, double to) {
    return [&, from, to](double f, std::string_view stage) {
      cancelled = cancelled || !report(progress, from + (to - from) * f, stage);
      return !cancelled;
    };
  };
  if (source_.num_vertices() < 3) {
    out.message = "the source needs 3 or more vertices";
    return out;
  }
  if (!good_) {
    // The first frame: the whole plan (start search, rigid stage, method).
    out.start = "first frame";
    auto r = register_mesh(target, source_, params_.plan, sub(0.0, 1.0));
    if (!r) {
      out.message = r.error().message;
      return out;
    }
    out.start += ": " + r->start;
    out.V = std::move(r->V);
    out.state.T_rest = r->T_target_source;
    out.state.T_pose = r->T_pose;
    out.state.node_params = r->node_params;
    out.nodes_held = r->nodes_held;
    out.nodes_partial = r->nodes_partial;
    out.nodes_free = r->nodes_free;
    out.rms_mm = r->rms_mm;
    out.inlier_fraction = r->inlier_fraction;
    out.iterations = r->iterations;
    out.message = r->message;
    // The rigid stage's answer is the rigid method's own first frame: the carried rigid tracker starts there
    // (where that frame would fail, it starts later).
    const Eigen::Matrix4d& T_rigid = r->rigid.T_target_source;
    if (method == RegisterMethod::Graph && params_.rigid_when_nothing_moved &&
        evidence_runs(target, graph_params(params_.plan)) && rigid_within_bounds(source_, T_rigid, r->rigid, params_)) {
      out.state.T_rigid = T_rigid;
      if (nothing_moved(r->nodes_held, r->nodes_partial, r->nodes_free) &&
          pose_gap_mm(source_.V, r->T_pose, T_rigid) <= kMaxRigidAnswerGapMm) {
        // The graph's rest shape is the source at that pose (T_rest), so the rigid answer is every node's identity.
        Eigen::VectorXd identity = Eigen::VectorXd::Zero(r->node_params.size());
        for (Eigen::Index j = 0; j + 12 <= identity.size(); j += 12) identity(j) = identity(j + 4) = identity(j + 8) = 1;
        take_rigid_answer(source_, T_rigid, std::move(identity), r->rigid, out);
      }
    }
  } else {
    // Later frames: a short rigid step from the last good deformed shape onto this frame, composed with that
    // frame's state, then the method from there (the graph warm-started).
    out.start = "from the last good frame";
    const TrackState& prev = *good_;
    Mesh rest = source_;
    rest.N.resize(0, 3);
    rest.V = transform_points(source_.V, prev.T_rest);
    Mesh prev_shape = rest;
    DeformationGraphSolver replay;
    const bool warm_graph = method == RegisterMethod::Graph && prev.node_params.size() > 0 &&
                            replay.init(target, rest, params_.plan.graph, prev.node_params).ok();
    if (warm_graph) prev_shape.V = replay.result().V;
    // Refined for the graph too, though the shape moved is the last frame's deformed one: unrefined, the still
    // take's graph stayed at ICP's 0.065 mm where the refined chain gives 0.042 (docs/registration.md).
    RigidIcpResult rr = warm_rigid_step(target, prev_shape, params_, sub(0.0, 0.2));
    out.state = prev;
    if (method != RegisterMethod::Graph) out.state.T_rigid.reset();  // e.g. resumed from a graph run
    out.state.T_pose = rr.T_target_source * prev.T_pose;
    if (warm_graph) {
      out.state.node_params = compose_rigid(rr.T_target_source, replay.node_positions(), prev.node_params);
    } else {
      out.state.T_rest = rr.T_target_source * prev.T_rest;
      out.state.node_params.resize(0);
    }
    out.V = transform_points(source_.V, out.state.T_rest);
    out.rms_mm = rr.rms_mm;
    out.inlier_fraction = rr.inlier_fraction;
    out.iterations = rr.iterations;
    out.message = rr.message;
    if (!cancelled) {
      rest.V = transform_points(source_.V, out.state.T_rest);
      switch (method) {
        case RegisterMethod::Rigid: break;
        case RegisterMethod::Affine: {
          const AffineIcpResult r =
              align_affine(target, registration_source(source_), out.state.T_rest, params_.plan.affine, sub(0.2, 1.0));
          out.state.T_rest = r.T_target_source;
          out.V = r.V;
          out.rms_mm = r.rms_mm;
          out.inlier_fraction = r.inlier_fraction;
          out.iterations += r.iterations;
          out.message = r.message;
          break;
        }
        case RegisterMethod::Rbf: {
          const RbfDeformResult r = rbf_deform(target, rest, params_.plan.rbf, sub(0.2, 1.0));
          if (r.V.rows() == source_.V.rows()) out.V = r.V;
          out.rms_mm = r.rms_mm;
          out.inlier_fraction = r.inlier_fraction;
          out.iterations += r.iterations;
          out.message = r.message;
          break;
        }
        case RegisterMethod::Graph: {
          // The tie to the last frame damps sensor noise; a target without a noise model (a clean mesh or
          // cloud) has none to damp, and there the tie only lags (TrackParams::w_temporal).
          const DeformationGraphParams gp =
              warm_graph_params(params_, target.has_noise_model() ? params_.w_temporal : 0.0);
          // The graph replayed above is this frame's solver: same rest shape and target, so it restarts from
          // the warm start, tied to it by the temporal term, without building the graph again.
          DeformationGraphPriors priors;
          if (warm_graph) priors.temporal = out.state.node_params;
          // The rigid answer as node maps about the graph's rest shape (the source at T_rest).
          if (warm_graph) priors.rigid_reference = rigid_reference(out.state, replay);
          // The second candidate: the undeformed source from the chained pose, rigid ICP onto this frame. Only
          // where the evidence test runs (sensor data with a noise model), which is what chooses between them.
          std::optional<Eigen::Matrix4d> source_pose;
          const bool evidence_on = evidence_runs(target, gp);
          if (warm_graph && params_.source_pose_candidate && evidence_on) {
            Mesh posed = source_;
            posed.N.resize(0, 3);
            posed.V = transform_points(source_.V, out.state.T_pose);
            const RigidIcpResult rs = warm_rigid_step(target, posed, params_, {});
            if (rs.T_target_source.allFinite() && rs.iterations > 0) {
              TrackState candidate = out.state;
              candidate.T_pose = rs.T_target_source * out.state.T_pose;
              priors.rigid_alternatives.push_back(rigid_reference(candidate, replay));
              source_pose = candidate.T_pose;
            }
          }
          // The rigid tracker carried alongside: the rigid method's own step from its own last pose (from the
          // graph's, where a state saved before it was kept or the last frames had no noise model).
          std::optional<Eigen::Matrix4d> rigid_pose;
          RigidIcpResult rigid_step;
          if (params_.rigid_when_nothing_moved && evidence_on) {
            const Eigen::Matrix4d T_last = prev.T_rigid ? *prev.T_rigid : prev.T_pose;
            Mesh placed = source_;
            placed.N.resize(0, 3);
            placed.V = transform_points(source_.V, T_last);
            rigid_step = warm_rigid_step(target, placed, params_, {});
            const Eigen::Matrix4d T = rigid_step.T_target_source * T_last;
            if (rigid_within_bounds(source_, T, rigid_step, params_)) rigid_pose = T;
          }
          DeformationGraphResult r;
          if (warm_graph && replay.restart(gp, out.state.node_params, priors).ok()) {
            r = run_deformation_graph(replay, gp, sub(0.2, 1.0));
          } else {
            r = deformation_graph_register(target, rest, gp, sub(0.2, 1.0), out.state.node_params);
          }
          if (source_pose && r.rigid_reference_used == 1) out.state.T_pose = *source_pose;
          take_graph_result(r, source_.V.rows(), out);
          // Where the carried tracker did not run (off, or a target without a noise model) it is not carried on.
          if (rigid_pose) out.state.T_rigid = carried = rigid_pose;
          else if (!(params_.rigid_when_nothing_moved && evidence_on)) out.state.T_rigid.reset();
          if (rigid_pose && warm_graph && nothing_moved(r.nodes_held, r.nodes_partial, r.nodes_free) &&
              pose_gap_mm(source_.V, out.state.T_pose, *rigid_pose) <= kMaxRigidAnswerGapMm) {
            TrackState at_rigid = out.state;
            at_rigid.T_pose = *rigid_pose;
            take_rigid_answer(source_, *rigid_pose, rigid_reference(at_rigid, replay), rigid_step, out);
          }
          if (r.rigid_reference_scores.size() == 2) {
            char buf[160];
            std::snprintf(buf, sizeof buf, "; rigid answer: %s (unexplained share %.3f chained, %.3f source)",
                          r.rigid_reference_used == 1 ? "the source's own ICP" : "the chained pose",
                          r.rigid_reference_scores[0], r.rigid_reference_scores[1]);
            out.message += buf;
          }
          out.iterations += r.iterations;
          break;
        }
      }
    }
  }
  out.seconds = seconds_since(t0);
  if (cancelled) {
    out.ok = false;
    out.message = "cancelled";
    return out;
  }
  out.ok = within_bounds(out, source_.V.rows(), params_);
  // A rigid tracker on its own would have moved on where its step met the bounds, whatever the graph did.
  if (!out.ok && carried && good_) good_->T_rigid = carried;
  if (!out.ok) {
    char buf[192];
    std::snprintf(buf, sizeof buf, "failed: RMS %.3f mm (bound %.3f), inliers %.1f%% (bound %.1f%%); ", out.rms_mm,
                  params_.max_rms_mm, 100 * out.inlier_fraction, 100 * params_.min_inlier_fraction);
    out.message = buf + out.message;
  } else {
    good_ = out.state;
  }
  return out;
}

TrackFrameResult retrack_frame(const Mesh& source, const TrackParams& params, const RegistrationTarget& target,
                               const TrackState& state, const TrackState* before, const TrackState* after,
                               const ProgressFn& progress) {
  const auto t0 = Clock::now();
  TrackFrameResult out;
  out.state = state;
  out.start = "second pass";
  const auto usable = [&](const TrackState* s) { return s && s->node_params.size() == state.node_params.size(); };
  if (params.plan.method != RegisterMethod::Graph || state.node_params.size() == 0) {
    out.message = "the second pass needs a frame tracked with the deformation graph";
    return out;
  }
  if (is_rigid_answer(state)) {
    // Nothing moved there beyond the noise: tying the frame to its neighbours would only move it off the pose.
    out.message = "the first pass found nothing moved: the frame stays the rigid tracker's answer";
    return out;
  }
  if (!usable(before) || !usable(after)) {
    // One neighbour is no midpoint: tied to it alone a frame lags towards it (measured: an end frame of a
    // moving strip 0.57 mm off after, well under 0.5 before), so the ends of a take stay as tracked.
    out.message = "the second pass needs the frames before and after, tracked with the same graph";
    return out;
  }
  Mesh rest = source;
  rest.N.resize(0, 3);
  rest.V = transform_points(source.V, state.T_rest);
  DeformationGraphSolver solver;
  if (Status st = solver.init(target, rest, params.plan.graph, state.node_params); !st) {
    out.message = st.error().message;
    return out;
  }
  const DeformationGraphParams gp = warm_graph_params(params, params.second_pass_w_temporal);
  DeformationGraphPriors priors;
  priors.temporal = 0.5 * (before->node_params + after->node_params);
  priors.rigid_reference = rigid_reference(state, solver);
  if (Status st = solver.restart(gp, state.node_params, priors); !st) {
    out.message = st.error().message;
    return out;
  }
  const DeformationGraphResult r = run_deformation_graph(solver, gp, progress);
  take_graph_result(r, source.V.rows(), out);
  out.iterations = r.iterations;
  out.seconds = seconds_since(t0);
  out.ok = r.message != "cancelled" && within_bounds(out, source.V.rows(), params);
  if (!out.ok && r.message != "cancelled") out.message = "failed: " + out.message;
  return out;
}

}  // namespace meshreel
