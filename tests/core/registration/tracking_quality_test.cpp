// Tracking quality on virtual Kinect scans of the ICT face (../shared/data/ict-facekit): the rigid stage on a
// noisy scan, the deformation graph on a scan of the undeformed face (nothing to deform: what it adds is noise
// it fitted), and the temporal term on a still take (noise must not make it shimmer).
// Most scans are 320 x 240 to keep the suite fast; tests/bench/tracking_bench measures full-size takes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "meshreel/depth_frame.h"
#include "meshreel/head_stabilization.h"
#include "meshreel/ict_sequence.h"
#include "meshreel/kabsch.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/virtual_depth_camera.h"

namespace meshreel {
namespace {

const std::string kIct = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit";

struct Face {
  Mesh source;                      // the face part, model frame (mm)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  IctFaceModel model;
};

const Face* face() {
  static const Face* f = [] {
    Face* out = nullptr;
    if (!std::filesystem::exists(kIct + "/ict_expressions_f32.bin")) return out;
    auto model = load_ict_face_model(kIct);
    if (!model) return out;
    out = new Face;
    out->source = ict_face_part(model->neutral);
    out->centre = out->source.V.cast<double>().colwise().mean().transpose();
    out->model = std::move(*model);
    return out;
  }();
  return f;
}

// The face seen from 800 mm, turned by (yaw, pitch) degrees: model to camera (x right, y down, z forward).
Eigen::Matrix4d camera_pose(const Face& f, double yaw_deg, double pitch_deg, const Eigen::Vector3d& shift_mm) {
  const double d = 3.14159265358979323846 / 180.0;
  Eigen::Matrix3d R = (Eigen::AngleAxisd(3.14159265358979323846, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitX()))
                          .toRotationMatrix();
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(0, 0, 800) + shift_mm - R * f.centre;
  return T;
}

struct Scan {
  RegistrationTarget target;
  MatrixX3f truth;               // the source's vertices where they truly are (camera frame)
  std::vector<uint8_t> visible;  // per source vertex
};

Scan scan_of(const Face& f, const MatrixX3f& V_model, const Eigen::Matrix4d& T_cam_model, uint64_t seed,
             bool full_size = false) {
  VirtualDepthCameraParams cp;
  if (!full_size) cp.intrinsics = CameraIntrinsics{320, 240, 262.5, 262.5, 159.5, 119.5};
  cp.seed = seed;
  const VirtualDepthResult r = render_depth(V_model, f.source.F, Eigen::Isometry3d(T_cam_model), cp);
  auto t = make_target(back_project(r.frame));
  EXPECT_TRUE(t.ok());
  Scan s;
  if (t) s.target = std::move(*t);
  s.truth = transform_points(V_model, T_cam_model);
  s.visible = r.vertex_visible;
  return s;
}

double visible_rms(const MatrixX3f& V, const Scan& s) {
  double acc = 0;
  int n = 0;
  for (Eigen::Index i = 0; i < V.rows(); ++i)
    if (s.visible[size_t(i)]) acc += (V.row(i) - s.truth.row(i)).squaredNorm(), ++n;
  return n ? std::sqrt(acc / n) : 1e9;
}

// A moderate smile with the jaw a little open (face part, model frame); empty if the model lacks a shape.
MatrixX3f smile_with_jaw(const Face& f) {
  std::vector<double> w(f.model.deltas.size(), 0.0);
  for (const char* name : {"mouthSmile_L", "mouthSmile_R", "jawOpen"}) {
    const int k = f.model.shape_index(name);
    if (k < 0) return {};
    w[size_t(k)] = std::string(name) == "jawOpen" ? 0.25 : 0.5;
  }
  return f.model.pose(w).topRows(f.source.V.rows());
}

// The rigid stage from the automatic start, then the graph from its answer; `plan` is left set for the graph.
void rigid_then_graph(const Face& f, const Scan& s, RegisterPlan& plan, std::optional<RegisterResult>& rigid,
                      std::optional<RegisterResult>& graph) {
  auto r = register_mesh(s.target, f.source, plan);
  ASSERT_TRUE(r) << r.error().message;
  rigid = std::move(*r);
  plan.method = RegisterMethod::Graph;
  plan.start.kind = StartKind::Given;
  plan.start.T_target_source_mm = rigid->T_target_source;
  auto g = register_mesh(s.target, f.source, plan);
  ASSERT_TRUE(g) << g.error().message;
  graph = std::move(*g);
}

TEST(TrackingQuality, RigidStageRecoversTheHeadPoseOnANoisyScan) {
  const Face* f = face();
  if (!f) GTEST_SKIP() << "no ICT FaceKit in " << kIct;
  // Full size (a Kinect's 640 x 480), three poses and noise draws. The best rigid answer is exact here (the
  // face is undeformed), so the rigid stage's error is its own. ICP alone, on the denoised points, was 0.031 to
  // 0.131 mm off over nine such draws (mean 0.084; 0.038 with the noise off: the quadric's bias); refined on
  // the measured points under the sensor's noise model (measurement_refit.h) 0.036 to 0.075 (mean 0.054).
  struct Draw { double yaw, pitch; Eigen::Vector3d shift; uint64_t seed; };
  const Draw draws[] = {{12, -6, {8, -5, 10}, 3}, {0, 0, {0, 0, 0}, 5}, {-12, 6, {-8, 5, -10}, 5}};
  double sum_icp = 0, sum_refined = 0;
  for (const Draw& d : draws) {
    const Scan s = scan_of(*f, f->source.V, camera_pose(*f, d.yaw, d.pitch, d.shift), d.seed, true);
    RegisterPlan plan;  // the defaults: automatic start, point-to-plane ICP, refined on the measurements
    auto r = register_mesh(s.target, f->source, plan);
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_GT(r->measurement_refit.iterations, 0) << r->measurement_refit.message;
    plan.refine_on_measurements = false;
    auto icp = register_mesh(s.target, f->source, plan);
    ASSERT_TRUE(icp) << icp.error().message;
    EXPECT_EQ(icp->measurement_refit.iterations, 0);
    const double e = visible_rms(r->V, s), e_icp = visible_rms(icp->V, s);
    std::printf("rigid stage on the undeformed face (yaw %g, seed %d): %.3f mm visible RMS (ICP alone %.3f; %s)\n",
                d.yaw, int(d.seed), e, e_icp, r->measurement_refit.message.c_str());
    // Issue 15's bound for the rigid stage: within 0.1 mm of the best rigid alignment on a neutral face.
    EXPECT_LT(e, 0.1) << r->measurement_refit.message;
    sum_icp += e_icp;
    sum_refined += e;
  }
  EXPECT_LT(sum_refined, 0.85 * sum_icp) << "the refinement should gain on average";
}

TEST(TrackingQuality, GraphOnAnUndeformedScanStaysWithTheRigidAnswer) {
  const Face* f = face();
  if (!f) GTEST_SKIP() << "no ICT FaceKit in " << kIct;
  // Full size: at 320 x 240 a node sees a quarter of the points and the graph fits twice the noise.
  const Scan s = scan_of(*f, f->source.V, camera_pose(*f, -8, 5, {-6, 4, 0}), 5, true);
  RegisterPlan plan;
  std::optional<RegisterResult> rigid, graph;
  ASSERT_NO_FATAL_FAILURE(rigid_then_graph(*f, s, plan, rigid, graph));
  // The same without the evidence test: the free fit, which follows the noise.
  plan.graph.evidence_z_full = 0;
  auto free = register_mesh(s.target, f->source, plan);
  ASSERT_TRUE(free) << free.error().message;
  const double e_rigid = visible_rms(rigid->V, s), e_graph = visible_rms(graph->V, s), e_free = visible_rms(free->V, s);
  std::printf("undeformed face: rigid %.3f mm, graph %.3f mm, graph without the evidence test %.3f mm "
              "(visible RMS to the truth)\n", e_rigid, e_graph, e_free);
  // Nothing to deform: whatever the graph moves is noise it fitted. Without the evidence test the graph ends
  // 0.3 mm from the truth, where the rigid answer is 0.06 mm; with it, the scan supports no node's change.
  EXPECT_GT(e_free, e_rigid + 0.1) << "the free fit should show the noise it fits (else this test proves nothing)";
  EXPECT_LT(e_graph, e_rigid + 0.02) << "rigid " << e_rigid << " mm, graph " << e_graph << " mm";
  EXPECT_GT(graph->num_nodes, 0);
  EXPECT_EQ(graph->nodes_held + graph->nodes_partial + graph->nodes_free, graph->num_nodes);
  EXPECT_GE(graph->nodes_held, 0.9 * graph->num_nodes) << graph->nodes_partial << " partial, " << graph->nodes_free << " free";
  EXPECT_LT(graph->rms_mm, 1.5 * rigid->rms_mm + 0.05) << "the graph fits the scan at least about as well";
}

// Issue 15's "graph <= rigid on every frame": two estimates of the same still pose differ by their noise, so
// the graph tracker is the rigid tracker itself on a frame where the evidence test freed no node, exactly, and
// its own answer on a frame where the face moved.
TEST(TrackingQuality, GraphTrackerIsTheRigidTrackerWhereNothingMoved) {
  const Face* f = face();
  if (!f) GTEST_SKIP() << "no ICT FaceKit in " << kIct;
  const MatrixX3f smile = smile_with_jaw(*f);
  ASSERT_EQ(smile.rows(), f->source.V.rows()) << "the ICT model lacks a smile or jawOpen";
  // 320 x 240 (the still frames' nodes all held or part way there as at full size); the head turns a little.
  std::vector<Scan> take;
  take.push_back(scan_of(*f, f->source.V, camera_pose(*f, 4, -2, {2, 1, 0}), 21));
  take.push_back(scan_of(*f, f->source.V, camera_pose(*f, 5, -2, {2, 1, 1}), 22));
  take.push_back(scan_of(*f, smile, camera_pose(*f, 6, -2, {3, 1, 1}), 23));
  TrackParams tp;
  tp.plan.method = RegisterMethod::Rigid;
  Tracker rigid(f->source, tp);
  tp.plan.method = RegisterMethod::Graph;
  Tracker graph(f->source, tp);
  MatrixX3f rigid_frame1;
  std::vector<TrackState> states;
  for (size_t k = 0; k < take.size(); ++k) {
    const TrackFrameResult r = rigid.track(take[k].target), g = graph.track(take[k].target);
    if (k == 1) rigid_frame1 = r.V;
    states.push_back(g.state);
    ASSERT_TRUE(r.ok && g.ok) << r.message << " / " << g.message;
    ASSERT_TRUE(g.state.T_rigid.has_value()) << "the graph carries the rigid tracker along";
    const double e_rigid = visible_rms(r.V, take[k]), e_graph = visible_rms(g.V, take[k]);
    std::printf("frame %zu: rigid %.4f mm, graph %.4f mm; nodes held %d, partial %d, free %d\n", k, e_rigid, e_graph,
                g.nodes_held, g.nodes_partial, g.nodes_free);
    // The carried rigid tracker is the rigid method's own, frame after frame, whatever the graph did.
    EXPECT_EQ((*g.state.T_rigid - r.state.T_rest).cwiseAbs().maxCoeff(), 0.0) << "frame " << k;
    if (k < 2) {
      EXPECT_EQ(g.nodes_free, 0) << "frame " << k << ": the undeformed face; " << g.message;
      EXPECT_EQ((g.V - r.V).cwiseAbs().maxCoeff(), 0.0f) << "frame " << k;
      EXPECT_TRUE(g.rigid_answer) << g.message;
      EXPECT_NE(g.message.find("no node free"), std::string::npos) << g.message;
    } else {
      EXPECT_GT(g.nodes_free, 0) << "the smile: " << g.message;
      EXPECT_FALSE(g.rigid_answer);
      EXPECT_LT(e_graph, 0.8 * e_rigid) << "the smile: rigid " << e_rigid << " mm, graph " << e_graph << " mm";
    }
  }
  // Off, the graph's later still frame is its own estimate of the pose (chained through its own shape, refitted
  // over the parts it held): another draw of the noise, not the rigid tracker's.
  tp.rigid_when_nothing_moved = false;
  Tracker own(f->source, tp);
  TrackFrameResult g1;
  for (size_t k = 0; k < 2; ++k) g1 = own.track(take[k].target);
  ASSERT_TRUE(g1.ok) << g1.message;
  EXPECT_FALSE(g1.rigid_answer);
  EXPECT_FALSE(g1.state.T_rigid.has_value()) << "off, nothing is carried";
  EXPECT_EQ(g1.message.find("no node free"), std::string::npos) << g1.message;
  EXPECT_GT((g1.V - rigid_frame1).cwiseAbs().maxCoeff(), 0.0f) << "else this test shows nothing";
  // The second pass leaves a frame that was the rigid tracker's answer as it is.
  tp.rigid_when_nothing_moved = true;
  const TrackFrameResult again = retrack_frame(f->source, tp, take[1].target, states[1], &states[0], &states[2]);
  EXPECT_FALSE(again.ok);
  EXPECT_NE(again.message.find("nothing moved"), std::string::npos) << again.message;
}

TEST(TrackingQuality, EvidenceTestLetsTheGraphFollowAnExpression) {
  const Face* f = face();
  if (!f) GTEST_SKIP() << "no ICT FaceKit in " << kIct;
  // A moderate smile with the jaw a little open: the nodes around the mouth must be freed, the forehead held.
  const MatrixX3f X = smile_with_jaw(*f);
  ASSERT_EQ(X.rows(), f->source.V.rows()) << "the ICT model lacks a smile or jawOpen";
  const Eigen::Matrix4d T_true = camera_pose(*f, 6, -4, {3, -2, 5});
  const Scan s = scan_of(*f, X, T_true, 11, true);
  RegisterPlan plan;
  std::optional<RegisterResult> rigid, graph;
  ASSERT_NO_FATAL_FAILURE(rigid_then_graph(*f, s, plan, rigid, graph));
  const double e_rigid = visible_rms(rigid->V, s), e_graph = visible_rms(graph->V, s);
  // The head's pose: the rigid stage's is pulled by the smile; the graph refits it to the scan over the parts
  // the evidence test held (T_pose), where the face did not move.
  const PoseError p_rigid = pose_error(rigid->T_pose, T_true, f->centre);
  const PoseError p_graph = pose_error(graph->T_pose, T_true, f->centre);
  std::printf("smile: rigid %.3f mm, graph %.3f mm; nodes held %d, partial %d, free %d; head pose off by %.3f deg "
              "%.3f mm (rigid stage), %.3f deg %.3f mm (graph)\n", e_rigid, e_graph, graph->nodes_held,
              graph->nodes_partial, graph->nodes_free, p_rigid.rotation_deg, p_rigid.translation_mm,
              p_graph.rotation_deg, p_graph.translation_mm);
  EXPECT_GT(graph->nodes_free, 0);
  EXPECT_GT(graph->nodes_held, 0);
  EXPECT_LT(e_graph, 0.8 * e_rigid) << "rigid " << e_rigid << " mm, graph " << e_graph << " mm";
  // Measured: rigid stage 0.146 deg and 0.206 mm (the smile pulls it), graph 0.046 deg and 0.080 mm (0.049 mm
  // before the held parts' refit was refined on the measured points, docs/registration.md).
  EXPECT_LT(p_graph.translation_mm, 0.5 * p_rigid.translation_mm);
  EXPECT_LT(p_graph.rotation_deg, 0.1);
  EXPECT_LT(p_graph.translation_mm, 0.15);
}

// The rigid answer the evidence test measures against may have drifted (in tracking, the pose chained through
// each frame's deformed shape). Given the head's true pose as an alternative, the test must keep it: it
// explains the scan up to its noise where the drifted one explains nothing. And it must keep the reference
// when the alternative is no better.
TEST(TrackingQuality, EvidenceTestKeepsTheRigidAnswerThatExplainsTheFace) {
  const Face* f = face();
  if (!f) GTEST_SKIP() << "no ICT FaceKit in " << kIct;
  const Eigen::Matrix4d T_true = camera_pose(*f, 5, -3, {2, 3, 0});
  const Scan s = scan_of(*f, f->source.V, T_true, 17, true);
  Mesh placed = f->source;
  placed.N.resize(0, 3);
  placed.V = s.truth;  // the rest shape where the head truly is: identity node maps are the true answer
  // A drift of 1 degree about the face's centre and 1 mm: what the demo's pose chain reached after its jaw.
  const Eigen::Vector3d c = transform_points(f->source.V.colwise().mean(), T_true).row(0).cast<double>();
  Eigen::Matrix4d D = Eigen::Matrix4d::Identity();
  D.topLeftCorner<3, 3>() = Eigen::AngleAxisd(1.0 * 3.14159265358979323846 / 180.0,
                                              Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  D.topRightCorner<3, 1>() = c - D.topLeftCorner<3, 3>() * c + Eigen::Vector3d(1.0, 0, 0);
  DeformationGraphParams gp;
  DeformationGraphSolver solver;
  ASSERT_TRUE(solver.init(s.target, placed, gp).ok());
  const Eigen::VectorXd drifted = compose_rigid(D, solver.node_positions(), {});
  const Eigen::VectorXd truth = compose_rigid(Eigen::Matrix4d::Identity(), solver.node_positions(), {});
  const auto run = [&](const Eigen::VectorXd& reference, std::vector<Eigen::VectorXd> alternatives) {
    DeformationGraphPriors priors;
    priors.rigid_reference = reference;
    priors.rigid_alternatives = std::move(alternatives);
    EXPECT_TRUE(solver.restart(gp, reference, priors).ok());
    return run_deformation_graph(solver, gp);
  };
  const DeformationGraphResult alone = run(drifted, {});
  const DeformationGraphResult chosen = run(drifted, {truth});
  const DeformationGraphResult kept = run(truth, {drifted});
  std::printf("drifted rigid answer: alone %.3f mm (%d of %d nodes held), with the true pose as alternative %.3f mm "
              "(%d held; unexplained share %.3f drifted, %.3f true)\n", visible_rms(alone.V, s), alone.nodes_held,
              alone.num_nodes, visible_rms(chosen.V, s), chosen.nodes_held,
              chosen.rigid_reference_scores.size() == 2 ? chosen.rigid_reference_scores[0] : -1.0,
              chosen.rigid_reference_scores.size() == 2 ? chosen.rigid_reference_scores[1] : -1.0);
  EXPECT_EQ(alone.rigid_reference_used, 0);
  EXPECT_TRUE(alone.rigid_reference_scores.empty());
  ASSERT_EQ(chosen.rigid_reference_scores.size(), 2u);
  EXPECT_EQ(chosen.rigid_reference_used, 1);
  EXPECT_LT(chosen.rigid_reference_scores[1], chosen.rigid_reference_scores[0] - gp.rigid_alternative_margin);
  EXPECT_GT(chosen.nodes_held, alone.nodes_held);
  EXPECT_LT(visible_rms(chosen.V, s), visible_rms(alone.V, s)) << "the true pose's answer is closer to the truth";
  EXPECT_LT(visible_rms(chosen.V, s), 0.15);
  EXPECT_EQ(kept.rigid_reference_used, 0) << "the drifted alternative explains less";
  // An alternative no better than the reference (here the same pose) leaves it: ties go to the reference.
  const DeformationGraphResult tie = run(truth, {truth});
  EXPECT_EQ(tie.rigid_reference_used, 0);
}

TEST(TrackingQuality, TemporalTermAndSecondPassDampNoiseOnAStillTake) {
  const Face* f = face();
  if (!f) GTEST_SKIP() << "no ICT FaceKit in " << kIct;
  const Eigen::Matrix4d T = camera_pose(*f, 5, 0, {0, 0, 0});
#ifdef MESHREEL_SANITIZED
  const int frames = 4;  // two accelerations: enough to compare, at a third of the sanitizer's time
#else
  const int frames = 6;
#endif
  std::vector<Scan> take;
  for (int k = 0; k < frames; ++k) take.push_back(scan_of(*f, f->source.V, T, 100 + uint64_t(k)));
  // Jitter: RMS over vertices of the frame-to-frame acceleration; the truth's is 0 (nothing moves).
  TrackParams tp;
  tp.plan.method = RegisterMethod::Graph;
  // The temporal terms alone: with the evidence test a still face is held at the rigid answer anyway.
  tp.plan.graph.evidence_z_full = 0;
  struct Run {
    std::vector<MatrixX3f> V;
    std::vector<TrackState> states;
  };
  auto track_take = [&](double w_temporal) {
    TrackParams p = tp;
    p.w_temporal = w_temporal;
    Tracker tracker(f->source, p);
    Run out;
    for (const Scan& s : take) {
      const TrackFrameResult r = tracker.track(s.target);
      EXPECT_TRUE(r.ok) << r.message;
      out.V.push_back(r.V);
      out.states.push_back(r.state);
    }
    return out;
  };
  auto jitter = [&](const std::vector<MatrixX3f>& out) {
    double acc = 0;
    for (int k = 1; k + 1 < frames; ++k) acc += (out[k + 1] - 2 * out[k] + out[k - 1]).rowwise().squaredNorm().mean();
    return std::sqrt(acc / (frames - 2));
  };
  const Run free_run = track_take(0.0), tied_run = track_take(100.0);
  // The second pass over the free run: every frame again, tied to the mean of its neighbours' maps.
  std::vector<MatrixX3f> second;
  for (int k = 0; k < frames; ++k) {
    const TrackState* before = k > 0 ? &free_run.states[size_t(k - 1)] : nullptr;
    const TrackState* after = k + 1 < frames ? &free_run.states[size_t(k + 1)] : nullptr;
    const TrackFrameResult r = retrack_frame(f->source, tp, take[size_t(k)].target, free_run.states[size_t(k)], before, after);
    EXPECT_EQ(r.ok, k > 0 && k + 1 < frames) << r.message << ": the ends stay as tracked";
    second.push_back(r.ok ? r.V : free_run.V[size_t(k)]);
  }
  const double free = jitter(free_run.V), tied = jitter(tied_run.V), two_pass = jitter(second);
  std::printf("still take jitter: %.3f mm/frame^2 free, %.3f with w_temporal 100, %.3f after the second pass\n", free,
              tied, two_pass);
  EXPECT_LT(tied, 0.6 * free) << "jitter " << free << " mm/frame^2 free, " << tied << " with the temporal term";
  EXPECT_LT(two_pass, 0.7 * free) << "jitter " << free << " mm/frame^2 free, " << two_pass << " after the second pass";
  // The second pass is graph only and needs a neighbour.
  TrackParams rigid = tp;
  rigid.plan.method = RegisterMethod::Rigid;
  EXPECT_FALSE(retrack_frame(f->source, rigid, take[0].target, free_run.states[0], &free_run.states[1], nullptr).ok);
  EXPECT_FALSE(retrack_frame(f->source, tp, take[0].target, free_run.states[0], nullptr, &free_run.states[1]).ok);
}

}  // namespace
}  // namespace meshreel
