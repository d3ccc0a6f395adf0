// The Compress, Register and open-.3ba job factories: they run on the worker, report progress, can be
// cancelled, and land their results in the workspace. No display needed.
#include "commands.h"
#include "drain.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include "meshreel/legacy_3ba.h"

namespace meshreel::app {
namespace {

using namespace std::chrono_literals;

using test::drain;

std::shared_ptr<const Animation> wave(int n, int frames) {
  auto anim = std::make_shared<Animation>();
  Mesh& t = anim->topology;
  t.V.resize(n * n, 3);
  t.F.resize(2 * (n - 1) * (n - 1), 3);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) t.V.row(y * n + x) << 10.0f * x, 10.0f * y, 0.0f;
  }
  int k = 0;
  for (int y = 0; y + 1 < n; ++y) {
    for (int x = 0; x + 1 < n; ++x) {
      const int a = y * n + x;
      t.F.row(k++) << a, a + 1, a + n;
      t.F.row(k++) << a + 1, a + n + 1, a + n;
    }
  }
  for (int f = 0; f < frames; ++f) {
    MatrixX3f V = t.V;
    for (int i = 0; i < V.rows(); ++i) V(i, 2) = 15.0f * std::sin(0.03f * V(i, 0) + 0.4f * f);
    anim->frames.push_back(V);
  }
  return anim;
}

// A surface bumpy in both directions, so a shift along it is observable by ICP.
Mesh bumpy() {
  Mesh m = wave(16, 1)->topology;
  for (int i = 0; i < m.V.rows(); ++i) {
    m.V(i, 2) = 15.0f * std::sin(0.05f * m.V(i, 0)) + 12.0f * std::cos(0.045f * m.V(i, 1));
  }
  return m;
}

// Calls the job directly (as the worker would), recording the progress it reports.
JobOutput run_direct(const JobFn& fn, std::vector<double>& fractions, int cancel_after = -1) {
  return fn([&](double f, std::string_view) {
    fractions.push_back(f);
    return cancel_after < 0 || static_cast<int>(fractions.size()) <= cancel_after;
  });
}

TEST(Commands, CompressJobReportsProgressAndAddsAResult) {
  for (Codec codec : {Codec::Legacy, Codec::V1}) {
    CompressSettings s;
    s.codec = codec;
    s.components = 4;
    s.max_curve_points = 3;
    auto input = wave(10, 8);
    std::vector<double> fractions;
    JobOutput out = run_direct(make_compress_job(input, "wave", s), fractions);
    ASSERT_FALSE(out.error) << out.error->message;
    ASSERT_TRUE(out.apply);
    EXPECT_GT(fractions.size(), 2u);
    EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
    Workspace ws;
    out.apply(ws);
    ASSERT_EQ(ws.assets().size(), 1u);
    const Asset& a = ws.assets()[0];
    EXPECT_EQ(a.name, "wave.3ba");
    ASSERT_TRUE(a.compressed && a.compression && a.original);
    EXPECT_EQ(a.compression->components, 4);
    EXPECT_GT(a.compression->file_bytes, 0u);
    EXPECT_GE(a.compression->curve.size(), 3u);
    ASSERT_NE(a.animation(), nullptr);
    EXPECT_EQ(a.animation()->num_frames(), 8);
    ASSERT_TRUE(a.compression->error.has_value());
    EXPECT_LT(a.compression->error->max_mm, 15.0);
  }
}

TEST(Commands, CompressJobStopsWhenCancelled) {
  CompressSettings s;
  s.codec = Codec::Legacy;
  s.components = 3;
  std::vector<double> fractions;
  JobOutput out = run_direct(make_compress_job(wave(10, 8), "wave", s), fractions, 1);
  EXPECT_FALSE(out.apply);
  EXPECT_FALSE(out.error);
}

TEST(Commands, CompressRunsOnTheWorkerAndSaveWritesA3baThatOpens) {
  Jobs jobs;
  Workspace ws;
  CompressSettings s;
  s.codec = Codec::Legacy;
  s.max_error_mm = 0.5;
  s.rate_distortion = false;
  jobs.submit("compress", make_compress_job(wave(10, 8), "wave", s));
  auto reports = drain(jobs, ws);
  ASSERT_EQ(reports.size(), 1u);
  ASSERT_EQ(reports[0].state, JobState::Done) << reports[0].message;
  const Asset& a = ws.assets().at(0);
  const std::string path = (std::filesystem::temp_directory_path() / "meshreel_commands_test.3ba").string();
  jobs.submit("save", make_save_3ba_job(a.compressed, a.compression->v1_bytes, path));
  reports = drain(jobs, ws);
  ASSERT_EQ(reports.at(0).state, JobState::Done) << reports[0].message;
  EXPECT_EQ(classify_open_path(path, {}), OpenKind::ThreeBa);
  open_file(jobs, path);
  reports = drain(jobs, ws);
  ASSERT_EQ(reports.at(0).state, JobState::Done) << reports[0].message;
  ASSERT_EQ(ws.assets().size(), 2u);
  const Asset& opened = ws.assets()[1];
  ASSERT_TRUE(opened.compressed && opened.compression);
  EXPECT_EQ(opened.compression->codec, "legacy");
  EXPECT_EQ(opened.animation()->num_frames(), 8);
  std::filesystem::remove(path);
}

TEST(Commands, RigidRegisterJobRecoversAShiftAndStepsOneIteration) {
  auto target = std::make_shared<const Mesh>(bumpy());
  auto source = std::make_shared<Mesh>(*target);
  source->V.col(0).array() += 4.0f;
  source->V.col(1).array() -= 3.0f;
  RegisterSettings s;
  s.method = RegisterMethod::Rigid;
  s.centroid_start = false;
  auto session = std::make_shared<RegisterSession>(source, RegisterTargetData(target), s, 100, 200, "reg");

  std::vector<double> fractions;
  JobOutput step = run_direct(make_register_job(session, 1), fractions);
  ASSERT_FALSE(step.error) << step.error->message;
  EXPECT_EQ(session->info()->iterations, 1);
  Workspace ws;
  step.apply(ws);
  ASSERT_EQ(ws.assets().size(), 1u);
  EXPECT_EQ(ws.assets()[0].registration->iterations, 1);

  fractions.clear();
  JobOutput run = run_direct(make_register_job(session, 0), fractions);
  ASSERT_FALSE(run.error) << run.error->message;
  EXPECT_TRUE(session->done());
  EXPECT_GT(fractions.size(), 2u);
  run.apply(ws);
  ASSERT_EQ(ws.assets().size(), 1u) << "the result asset is updated, not duplicated";
  const Asset& res = ws.assets()[0];
  const Mesh* m = res.mesh();
  ASSERT_NE(m, nullptr);
  ASSERT_TRUE(m->has_scalar());
  EXPECT_LT(m->Q.maxCoeff(), 1.0f);  // distance to the target after registration
  EXPECT_LT((m->V - target->V).cwiseAbs().maxCoeff(), 1.0f);
  EXPECT_GT(res.registration->rms_history_mm.size(), 1u);
}

TEST(Commands, RegisterJobStopsWhenCancelled) {
  auto target = std::make_shared<const Mesh>(bumpy());
  auto source = std::make_shared<Mesh>(*target);
  source->V.col(2).array() += 5.0f;
  RegisterSettings s;
  s.rigid.rms_change_tolerance_mm = 0.0;
  auto session = std::make_shared<RegisterSession>(source, RegisterTargetData(target), s, 100, 200, "reg");
  std::vector<double> fractions;
  // The first report (building the target) goes on; the one before the first iteration cancels.
  JobOutput out = run_direct(make_register_job(session, 0), fractions, 1);
  EXPECT_FALSE(out.apply);
  EXPECT_EQ(session->info()->iterations, 0);
  EXPECT_FALSE(session->done());
}

TEST(Commands, DepthPngOpensAsAPointCloud) {
  DepthFrame frame;
  frame.intrinsics.width = 64;
  frame.intrinsics.height = 48;
  frame.intrinsics.cx = 31.5;
  frame.intrinsics.cy = 23.5;
  frame.depth.assign(64 * 48, 800);  // a wall 800 mm away
  const std::string path = (std::filesystem::temp_directory_path() / "meshreel_commands_depth.png").string();
  ASSERT_TRUE(write_depth_png(path, frame).ok());
  OpenParams p;
  p.intrinsics = frame.intrinsics;
  p.depth_stride_px = 1;
  EXPECT_EQ(classify_open_path(path, p), OpenKind::DepthImage);
  Jobs jobs;
  Workspace ws;
  open_file(jobs, path, p);
  const auto reports = drain(jobs, ws);
  ASSERT_EQ(reports.at(0).state, JobState::Done) << reports[0].message;
  const PointCloud* cloud = ws.assets().at(0).point_cloud();
  ASSERT_NE(cloud, nullptr);
  EXPECT_GT(cloud->size(), 64 * 48 / 2);
  EXPECT_NEAR(cloud->P.col(2).mean(), 800.0f, 1.0f);
  std::filesystem::remove(path);
}

TEST(Commands, PickHitsTheNearestTriangleAndTheNearestPoint) {
  MatrixX3f V(4, 3);
  V << 0, 0, 0, 10, 0, 0, 0, 10, 0, 10, 10, 0;
  MatrixX3i F(2, 3);
  F << 0, 1, 2, 1, 3, 2;
  auto hit = pick_point(V, F, Eigen::Vector3f(2, 3, 50), Eigen::Vector3f(0, 0, -1), 1.0f);
  ASSERT_TRUE(hit);
  EXPECT_NEAR((*hit - Eigen::Vector3f(2, 3, 0)).norm(), 0.0f, 1e-4f);
  EXPECT_FALSE(pick_point(V, F, Eigen::Vector3f(20, 3, 50), Eigen::Vector3f(0, 0, -1), 1.0f));
  auto point = pick_point(V, MatrixX3i(), Eigen::Vector3f(9.6f, 9.7f, 50), Eigen::Vector3f(0, 0, -1), 1.0f);
  ASSERT_TRUE(point);
  EXPECT_EQ(*point, Eigen::Vector3f(10, 10, 0));
}

}  // namespace
}  // namespace meshreel::app
