// The registration pipeline (register_pipeline.h): stages in order, starts, cancel, and the Tracker's warm
// start, failed frames and resume, on a bumpy strip bent further frame by frame.
#include "meshreel/register_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "synthetic.h"

namespace meshreel {
namespace {

Mesh bent(double c) { return test::bent_strip(c); }

double rms(const MatrixX3f& a, const MatrixX3f& b) { return std::sqrt((a - b).rowwise().squaredNorm().mean()); }

// The best a rigid motion can do: Kabsch of the source onto the truth with the true correspondences.
double best_rigid_rms(const Mesh& source, const Mesh& truth) {
  auto T = transform_from_landmarks(source.V.cast<double>(), truth.V.cast<double>());
  EXPECT_TRUE(T.ok());
  return rms(transform_points(source.V, *T), truth.V);
}

RegistrationTarget target_of(const Mesh& m) {
  auto t = make_target(m);
  EXPECT_TRUE(t.ok());
  return std::move(*t);
}

TEST(RegisterPipeline, MethodNamesRoundTrip) {
  for (RegisterMethod m : kRegisterMethods) EXPECT_EQ(parse_method(method_name(m)), m);
  EXPECT_FALSE(parse_method("Graph"));
  EXPECT_FALSE(parse_method(""));
}

TEST(RegisterPipeline, StagesRunInOrderAndTheGraphMeetsTheBend) {
  const Mesh source = bent(0.0), truth = bent(0.001);
  const RegistrationTarget target = target_of(truth);
  RegisterPlan plan;
  plan.start.kind = StartKind::Given;
  plan.method = RegisterMethod::Graph;
  RegisterSession s;
  ASSERT_TRUE(s.init(target, source, plan).ok());
  ASSERT_EQ(s.stage(), RegisterStage::Rigid);
  const int budget = s.iteration_budget();
  EXPECT_GE(budget, plan.rigid.max_iterations);
  std::vector<RegisterStage> seen{s.stage()};
  int steps = 0;
  while (s.step()) {
    if (s.stage() != seen.back()) seen.push_back(s.stage());
    ASSERT_LT(++steps, 1000);
  }
  EXPECT_EQ(seen, (std::vector<RegisterStage>{RegisterStage::Rigid, RegisterStage::Method, RegisterStage::Done}));
  const RegisterResult& r = s.result();
  EXPECT_GT(r.iterations, r.rigid.iterations) << "the graph ran after the rigid stage";
  EXPECT_EQ(r.rms_history_mm.size(), static_cast<size_t>(r.iterations));
  EXPECT_EQ(r.start, "given");
  EXPECT_GT(r.num_nodes, 4);
  EXPECT_EQ(r.node_params.size(), 12 * r.num_nodes);
  // The graph follows the bend (3.6 mm at the ends) far better than the best rigid answer. (A bend twice that
  // in one step leaves the graph at 0.8x the best rigid answer: the rigid stage slides into a poor minimum,
  // 5.0 mm against the best 2.2 mm; tracked over 4 frames, the same bend is met: the Tracker test.)
  const double graph = rms(r.V, truth.V), rigid = best_rigid_rms(source, truth);
  std::printf("bend 0.001: graph %.3f mm, best rigid %.3f mm, rigid stage %.3f mm\n", graph, rigid,
              rms(transform_points(source.V, r.rigid.T_target_source), truth.V));
  EXPECT_LT(graph, 0.5 * rigid);
}

TEST(RegisterPipeline, StartsAndBadInput) {
  const Mesh truth = bent(0.0);
  Mesh source = truth;
  const Eigen::Matrix4d T = test::make_transform(0, 0, 8, Eigen::Vector3d(6, -4, 3));
  source.V = transform_points(truth.V, T.inverse());
  const RegistrationTarget target = target_of(truth);
  RegisterPlan plan;
  // Landmarks: three corners and the middle, exact, give the transform before ICP refines it.
  plan.start.kind = StartKind::Landmarks;
  plan.start.source_landmarks_mm.resize(4, 3);
  plan.start.target_landmarks_mm.resize(4, 3);
  const int ids[4] = {0, 60, 1830, 900};
  for (int k = 0; k < 4; ++k) {
    plan.start.source_landmarks_mm.row(k) = source.V.row(ids[k]).cast<double>();
    plan.start.target_landmarks_mm.row(k) = truth.V.row(ids[k]).cast<double>();
  }
  auto r = register_mesh(target, source, plan);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(rms(r->V, truth.V), 0.05);
  EXPECT_NE(r->start.find("landmarks (4 pairs)"), std::string::npos) << r->start;
  // Two pairs cannot fix a rotation; a source of two points cannot be registered.
  plan.start.source_landmarks_mm.conservativeResize(2, 3);
  plan.start.target_landmarks_mm.conservativeResize(2, 3);
  auto two = register_mesh(target, source, plan);
  ASSERT_FALSE(two.ok());
  EXPECT_NE(two.error().message.find("landmarks"), std::string::npos) << two.error().message;
  Mesh tiny;
  tiny.V = truth.V.topRows(2);
  plan.start.kind = StartKind::Centroid;
  EXPECT_FALSE(register_mesh(target, tiny, plan).ok());
  // A cancel keeps the result so far and says so.
  plan.method = RegisterMethod::Graph;
  int calls = 0;
  auto cancelled = register_mesh(target, source, plan, [&](double, std::string_view) { return ++calls < 3; });
  ASSERT_TRUE(cancelled.ok());
  EXPECT_EQ(cancelled->message, "cancelled");
  EXPECT_FALSE(cancelled->converged);
  EXPECT_EQ(cancelled->V.rows(), source.V.rows());
}

TrackParams track_params() {
  TrackParams p;
  p.plan.start.kind = StartKind::Given;
  p.plan.method = RegisterMethod::Graph;
  return p;
}

TEST(Tracker, FollowsTheBendWithAWarmStartAndKeepsTheLastGoodFrameAfterAFailure) {
  const double curv[4] = {0.0008, 0.0016, 0.0024, 0.0032};
  Tracker tracker(bent(0.0), track_params());
  std::vector<TrackFrameResult> results;
  for (int k = 0; k < 4; ++k) {
    if (k == 2) {
      // A frame of something else far away (a 10 mm patch 400 mm off): it fails, and the tracker keeps the
      // state of frame 1.
      Mesh elsewhere = test::height_field(0, 10, 0, 10, 1.0);
      elsewhere.V.col(2).array() += 400.0f;
      const TrackState before = *tracker.last_good();
      const TrackFrameResult bad = tracker.track(target_of(elsewhere));
      EXPECT_FALSE(bad.ok);
      EXPECT_NE(bad.message.find("failed"), std::string::npos) << bad.message;
      EXPECT_TRUE(tracker.last_good()->T_rest.isApprox(before.T_rest));
      EXPECT_TRUE(tracker.last_good()->node_params.isApprox(before.node_params));
    }
    const Mesh truth = bent(curv[k]);
    results.push_back(tracker.track(target_of(truth)));
    const TrackFrameResult& r = results.back();
    ASSERT_TRUE(r.ok) << "frame " << k << ": " << r.message;
    const double graph = rms(r.V, truth.V), rigid = best_rigid_rms(bent(0.0), truth);
    std::printf("frame %d: graph %.3f mm, best rigid %.3f mm, %d iterations\n", k, graph, rigid, r.iterations);
    EXPECT_LT(graph, 0.5 * rigid) << "frame " << k;
  }
  // Later frames start from the last good shape: a short, soft schedule instead of the full one.
  EXPECT_LT(results[1].iterations, results[0].iterations);
  EXPECT_NE(results[0].start.find("first frame"), std::string::npos);
}

TEST(Tracker, AResumedRunGivesTheSameFrames) {
  const double curv[3] = {0.0008, 0.0016, 0.0024};
  Tracker whole(bent(0.0), track_params());
  std::vector<TrackFrameResult> all;
  for (double c : curv) all.push_back(whole.track(target_of(bent(c))));
  for (const auto& r : all) ASSERT_TRUE(r.ok) << r.message;
  Tracker resumed(bent(0.0), track_params());
  resumed.resume(all[0].state);
  const TrackFrameResult again = resumed.track(target_of(bent(curv[1])));
  ASSERT_TRUE(again.ok);
  EXPECT_LT((again.V - all[1].V).cwiseAbs().maxCoeff(), 1e-4f);
}

}  // namespace
}  // namespace meshreel
