// The Compress, Register and open-.3ba job factories: they run on the worker, report progress, can be
// cancelled, and land their results in the workspace. No display needed.
#include "commands.h"
#include "drain.h"

#include <gtest/gtest.h>

#include <algorithm>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <thread>
#include <unistd.h>

#include "meshreel/io/mesh_io.h"
#include "meshreel/legacy_3ba.h"
#include "synthetic.h"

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
  s.plan.method = RegisterMethod::Rigid;
  s.plan.start.kind = StartKind::Given;  // identity: the shift is the rigid stage's to find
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
  s.plan.start.kind = StartKind::Given;
  s.plan.rigid.rms_change_tolerance_mm = 0.0;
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
  // In the view frame, as the Capture tab shows depth data: turned 180 degrees about x (the wall at z = -800).
  EXPECT_NEAR(cloud->P.col(2).mean(), -800.0f, 1.0f);
  EXPECT_EQ(ws.assets().at(0).frame, AssetFrame::DepthCamera);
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

namespace meshreel::app {
namespace {

namespace fs = std::filesystem;

fs::path test_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meshreel_app_" + name + "_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

Mesh bent_bumpy(double c) { return meshreel::test::bent_strip(c); }

Mesh read_mm(const fs::path& p) {
  ReadMeshParams rp;
  rp.units = Unit::Millimetre;
  auto m = read_mesh(p.string(), rp);
  EXPECT_TRUE(m.ok()) << (m ? "" : m.error().message);
  return m ? m->mesh : Mesh{};
}

// The Register tab and `meshreel register` run the same pipeline with the same defaults: on the same files
// they give the same vertices (to the 9 digits the OBJ holds).
TEST(Commands, RegisterJobGivesTheSameVerticesAsTheCli) {
  const fs::path d = test_dir("cli_equal");
  Mesh target = bent_bumpy(0.0006), source = bent_bumpy(0.0);
  source.V.col(0).array() += 4.0f;
  source.V.col(1).array() -= 3.0f;
  WriteMeshParams wp;
  wp.units = Unit::Millimetre;
  ASSERT_TRUE(write_mesh((d / "source.obj").string(), source, wp).ok());
  ASSERT_TRUE(write_mesh((d / "target.obj").string(), target, wp).ok());
  for (RegisterMethod method : {RegisterMethod::Rigid, RegisterMethod::Graph}) {
    const fs::path out = d / (std::string(method_name(method)) + ".obj");
    const std::string cmd = std::string("'") + MESHREEL_CLI_EXE + "' register --units mm --source '" + (d / "source.obj").string() +
                            "' --target '" + (d / "target.obj").string() + "' --method " + method_name(method) + " --out '" +
                            out.string() + "' > /dev/null 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    const Mesh cli = read_mm(out);

    RegisterSettings s;  // the tab's defaults
    s.plan.method = method;
    auto session = std::make_shared<RegisterSession>(std::make_shared<const Mesh>(read_mm(d / "source.obj")),
                                                     RegisterTargetData(std::make_shared<const Mesh>(read_mm(d / "target.obj"))),
                                                     s, 1, 2, "app");
    std::vector<double> fractions;
    JobOutput job = run_direct(make_register_job(session, 0), fractions);
    ASSERT_FALSE(job.error) << job.error->message;
    const MatrixX3f app = session->result_mesh()->V;
    ASSERT_EQ(app.rows(), cli.V.rows());
    const float scale = std::max(1.0f, app.cwiseAbs().maxCoeff());
    EXPECT_LT((app - cli.V).cwiseAbs().maxCoeff(), 1e-6f * scale) << method_name(method);
    // And it is a registration, not two copies of one mistake: rigid well under where it started (5 mm shift
    // and the bend; closest-point ICP slides along a bent strip, 1.37 mm against the best rigid 0.87 mm), the
    // graph well under the best rigid answer (Kabsch with the true correspondences).
    auto best = transform_from_landmarks(source.V.cast<double>(), target.V.cast<double>());
    ASSERT_TRUE(best.ok());
    const double best_rigid = std::sqrt((transform_points(source.V, *best) - target.V).rowwise().squaredNorm().mean());
    const double got = std::sqrt((app - target.V).rowwise().squaredNorm().mean());
    const double start = std::sqrt((source.V - target.V).rowwise().squaredNorm().mean());
    if (method == RegisterMethod::Rigid) EXPECT_LT(got, 0.5 * start);
    else EXPECT_LT(got, 0.5 * best_rigid);
  }
  fs::remove_all(d);
}

std::shared_ptr<TakeFrames> store_take(const std::vector<double>& bends) {
  auto take = std::make_shared<TakeFrames>();
  take->fps = 24;
  take->source = "bent strips";
  for (double c : bends) {
    auto cloud = std::make_shared<PointCloud>();
    cloud->P = bent_bumpy(c).V;
    take->frames.push_back(cloud);
  }
  return take;
}

TEST(Commands, TrackJobMakesAnAnimationInTheModelsTopologyAtTheTakesRate) {
  auto source = std::make_shared<Mesh>(bent_bumpy(0.0));
  source->UV = MatrixX2f::Random(source->V.rows(), 2);
  source->FUV = source->F;
  source->material.texture_path = "skin.png";
  RegisterSettings s;
  s.plan.method = RegisterMethod::Graph;
  s.plan.start.kind = StartKind::Given;
  s.stabilize = false;  // the frames where they were seen (the stabilised default: the test below)
  const std::vector<double> bends = {0.0004, 0.0008, 0.0012};
  TakeInput in;
  in.store = store_take(bends);
  auto live = std::make_shared<TrackLive>();
  std::vector<double> fractions;
  JobOutput out = run_direct(make_track_job(source, in, s, "tracked", live), fractions);
  ASSERT_FALSE(out.error) << out.error->message;
  EXPECT_NE(out.summary.find("3 of 3 frames tracked (0 failed)"), std::string::npos) << out.summary;
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  ASSERT_EQ(live->frames.size(), 3u);
  ASSERT_NE(live->newest, nullptr);
  EXPECT_EQ(live->newest->Q.size(), source->V.rows()) << "the newest frame carries its distance to the scan";
  Workspace ws;
  out.apply(ws);
  ASSERT_EQ(ws.assets().size(), 1u);
  const Asset& a = ws.assets()[0];
  EXPECT_EQ(ws.selected(), a.id) << "selected, so Compress and Play take it";
  const Animation* anim = a.animation();
  ASSERT_NE(anim, nullptr);
  EXPECT_DOUBLE_EQ(anim->fps, 24);
  ASSERT_EQ(anim->num_frames(), 3);
  EXPECT_EQ(anim->topology.F, source->F);
  EXPECT_EQ(anim->topology.UV, source->UV);
  EXPECT_EQ(anim->topology.material.texture_path, "skin.png");
  for (size_t k = 0; k < bends.size(); ++k) {
    const MatrixX3f truth = bent_bumpy(bends[k]).V;
    EXPECT_LT(std::sqrt((anim->frames[k] - truth).rowwise().squaredNorm().mean()), 0.5) << "frame " << k;
  }
  ASSERT_NE(a.tracked_take, nullptr);
  EXPECT_EQ(a.tracked_take->frames.size(), 3u);
  ASSERT_NE(a.tracking, nullptr);
  EXPECT_EQ(a.tracking->frames_failed, 0);
  EXPECT_TRUE(anim->head_poses.empty());
  EXPECT_EQ(a.frame, AssetFrame::DepthCamera) << "a store take's frames are depth data shown upright";
}

// The Register tab's default: the head's rigid motion comes out of every frame. A strip whose last third
// bends (the "jaw") while the whole moves rigidly (the "head"): the animation holds the bend in the model's
// frame, and each frame's head pose (kept in a depth camera's frame, drawn turned into the view frame) puts it
// back where it was seen.
TEST(Commands, TrackJobStabilisesTheHeadByDefault) {
  auto jaw = [](double c) {
    Mesh m = bent_bumpy(0.0);
    for (Eigen::Index i = 0; i < m.V.rows(); ++i)
      if (m.V(i, 0) > 80) m.V(i, 2) += float(c * (m.V(i, 0) - 80) * (m.V(i, 0) - 80));
    return m;
  };
  auto source = std::make_shared<Mesh>(jaw(0.0));
  RegisterSettings s;
  ASSERT_TRUE(s.stabilize) << "on by default";
  s.plan.method = RegisterMethod::Graph;
  s.plan.start.kind = StartKind::Given;
  auto take = std::make_shared<TakeFrames>();
  take->fps = 30;
  std::vector<Eigen::Matrix4d> poses;
  const double curv[4] = {0.0, 0.001, 0.002, 0.003};
  for (int k = 0; k < 4; ++k) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(0.02 * k, Eigen::Vector3d(0.3, 1, 0.2).normalized()).toRotationMatrix();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(1.5 * k, -1.0 * k, 1.0 * k);
    poses.push_back(T);
    auto cloud = std::make_shared<PointCloud>();
    cloud->P = transform_points(jaw(curv[k]).V, T);
    take->frames.push_back(cloud);
  }
  TakeInput in;
  in.store = take;
  auto live = std::make_shared<TrackLive>();
  std::vector<double> fractions;
  JobOutput out = run_direct(make_track_job(source, in, s, "stabilised", live), fractions);
  ASSERT_FALSE(out.error) << out.error->message;
  Workspace ws;
  out.apply(ws);
  const Asset& a = ws.assets().at(0);
  const Animation* anim = a.animation();
  ASSERT_NE(anim, nullptr);
  ASSERT_EQ(anim->head_poses.size(), 4u);
  EXPECT_EQ(a.frame, AssetFrame::Model);
  for (int k = 0; k < 4; ++k) {
    const MatrixX3f expression = jaw(curv[k]).V;
    EXPECT_LT(std::sqrt((anim->frames[size_t(k)] - expression).rowwise().squaredNorm().mean()), 0.5)
        << "frame " << k << ": the bend in the model's frame";
    // Drawn: view_from_camera() * pose places the face where the store's take shows it.
    const Eigen::Matrix4d shown = view_from_camera() * anim->head_poses[size_t(k)];
    const MatrixX3f placed = transform_points(anim->frames[size_t(k)], shown);
    EXPECT_LT(std::sqrt((placed - take->frames[size_t(k)]->P).rowwise().squaredNorm().mean()), 0.5) << "frame " << k;
    const Eigen::Matrix3d dR = shown.topLeftCorner<3, 3>() * poses[size_t(k)].topLeftCorner<3, 3>().transpose();
    EXPECT_LT(Eigen::AngleAxisd(dR).angle() * 180 / 3.14159265358979, 0.5) << "frame " << k;
  }
  // The Register tab's second pass over the take: the same animation, each frame registered again.
  s.second_pass = true;
  std::vector<double> fractions2;
  JobOutput out2 = run_direct(make_track_job(source, in, s, "two passes", live), fractions2);
  ASSERT_FALSE(out2.error) << out2.error->message;
  EXPECT_NE(out2.summary.find("4 of 4 frames tracked (0 failed), then a second pass"), std::string::npos) << out2.summary;
  EXPECT_TRUE(std::is_sorted(fractions2.begin(), fractions2.end())) << "one progress bar over both passes";
  EXPECT_DOUBLE_EQ(fractions2.back(), 1.0);
  Workspace ws2;
  out2.apply(ws2);
  const Animation* anim2 = ws2.assets().at(0).animation();
  ASSERT_NE(anim2, nullptr);
  ASSERT_EQ(anim2->num_frames(), 4);
  ASSERT_EQ(anim2->head_poses.size(), 4u);
  EXPECT_TRUE(ws2.assets().at(0).tracking->second_pass);
  for (int k = 0; k < 4; ++k) {
    EXPECT_LT(std::sqrt((anim2->frames[size_t(k)] - jaw(curv[k]).V).rowwise().squaredNorm().mean()), 0.5)
        << "frame " << k << " after the second pass";
    const MatrixX3f placed = transform_points(anim2->frames[size_t(k)], view_from_camera() * anim2->head_poses[size_t(k)]);
    EXPECT_LT(std::sqrt((placed - take->frames[size_t(k)]->P).rowwise().squaredNorm().mean()), 0.5) << "frame " << k;
  }
}

// A take Capture's Generate meshes made from a recording holds point clouds (the grid mesh's points, not
// denoised, without the depth image's layout). Tracking it reads the recording again: the depth frames,
// denoised, with the sensor's noise model, so the evidence test holds a still face where the clouds alone let
// the graph fit the noise. The bundled recording holds the neutral face still for its first 10 frames. Where
// the recording is gone, the take's clouds are tracked as they are, and the summary says so.
TEST(Commands, TrackJobReadsAStoreTakeAgainFromItsRecording) {
  const std::string oni = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_face_expressions.oni";
  const std::string base = std::string(MESHREEL_REPO_DIR) + "/data/ict-face/ict_neutral.obj";
  auto model = read_mesh(base);
  ASSERT_TRUE(model.ok()) << model.error().message;
  TakeGeneration gen;
  auto spec = capture::parse_source_spec("oni:" + oni);
  ASSERT_TRUE(spec.ok()) << spec.error().message;
  gen.source = *spec;
  gen.mesh = capture::ScanMesh::Grid;
  gen.max_depth_mm = 800;  // the face, not the wall behind it
  gen.max_frames = 2;
  std::vector<double> fractions;
  auto store = generate_take(gen, {});
  ASSERT_TRUE(store.ok()) << store.error().message;
  ASSERT_EQ((*store)->frames.size(), 2u);
  auto source = std::make_shared<Mesh>(model->mesh);
  RegisterSettings s;
  s.plan.method = RegisterMethod::Graph;
  s.plan.graph.node_spacing_mm = 30;  // as the click-through test: fewer nodes, a shorter test
  // The still frames' motion from frame to frame in the model's frame (the head pose taken out).
  auto still_motion = [&](const TakeInput& in, std::string& summary) {
    auto live = std::make_shared<TrackLive>();
    JobOutput out = run_direct(make_track_job(source, in, s, "still", live), fractions);
    EXPECT_FALSE(out.error) << out.error->message;
    if (out.error) return -1.0;
    summary = out.summary;
    Workspace ws;
    out.apply(ws);
    const Animation* anim = ws.assets().at(0).animation();
    EXPECT_NE(anim, nullptr);
    if (!anim || anim->num_frames() != 2) return -1.0;
    return double(std::sqrt((anim->frames[1] - anim->frames[0]).rowwise().squaredNorm().mean()));
  };
  TakeInput in;
  in.store = *store;
  std::string summary;
  const double reread = still_motion(in, summary);
  EXPECT_NE(summary.find("2 of 2 frames tracked (0 failed)"), std::string::npos) << summary;
  EXPECT_NE(summary.find("frames read from the recording " + oni), std::string::npos) << summary;
  // The same take whose recording has moved away: its clouds, as they are.
  auto moved = std::make_shared<TakeFrames>(**store);
  moved->generation->source.location = oni + ".moved";
  in.store = moved;
  std::string summary_clouds;
  const double clouds = still_motion(in, summary_clouds);
  EXPECT_NE(summary_clouds.find("2 of 2 frames tracked (0 failed)"), std::string::npos) << summary_clouds;
  EXPECT_NE(summary_clouds.find("point clouds tracked as they are"), std::string::npos) << summary_clouds;
  EXPECT_NE(summary_clouds.find(oni + ".moved is not there any more"), std::string::npos) << summary_clouds;
  std::printf("still frames' motion: %.3f mm from the recording, %.3f mm from the clouds\n", reread, clouds);
  EXPECT_GE(reread, 0.0);
  EXPECT_LT(reread, 0.6 * clouds) << "the recording's noise model holds a still face";
}

TEST(Commands, TrackJobCancelKeepsTheFramesDoneAndBadTakesAreClearErrors) {
  auto source = std::make_shared<Mesh>(bent_bumpy(0.0));
  RegisterSettings s;
  s.plan.start.kind = StartKind::Given;
  s.plan.method = RegisterMethod::Rigid;
  TakeInput in;
  in.store = store_take({0.0, 0.0001, 0.0002, 0.0003});
  // Cancel at the first report of the third frame: two frames stay.
  auto live = std::make_shared<TrackLive>();
  bool cancelled = false;
  JobOutput out = make_track_job(source, in, s, "partial", live)([&](double, std::string_view stage) {
    cancelled = cancelled || stage.rfind("frame 3 of 4", 0) == 0;
    return !cancelled;
  });
  ASSERT_FALSE(out.error);
  EXPECT_TRUE(out.keep_when_cancelled);
  Workspace ws;
  out.apply(ws);
  ASSERT_EQ(ws.assets().size(), 1u);
  EXPECT_EQ(ws.assets()[0].animation()->num_frames(), 2);
  EXPECT_TRUE(ws.assets()[0].tracking->cancelled);

  std::vector<double> fractions;
  auto error_of = [&](TakeInput take, std::shared_ptr<const Mesh> model) {
    JobOutput o = run_direct(make_track_job(model, std::move(take), s, "bad", std::make_shared<TrackLive>()), fractions);
    return o.error ? o.error->message : std::string();
  };
  TakeInput empty;
  empty.store = std::make_shared<TakeFrames>();
  EXPECT_NE(error_of(empty, source).find("no frames"), std::string::npos);
  TakeInput nothing;
  nothing.spec = (test_dir("none") / "*.ply").string();
  EXPECT_NE(error_of(nothing, source).find("matches no depth images"), std::string::npos) << error_of(nothing, source);
  auto cloud_only = std::make_shared<Mesh>();
  cloud_only->V = source->V;
  EXPECT_NE(error_of(in, cloud_only).find("no faces"), std::string::npos);
  // Depth images of two sizes are two takes, not one.
  const fs::path d = test_dir("sizes");
  DepthFrame a, b;
  a.intrinsics.width = 64;
  a.intrinsics.height = 48;
  a.depth.assign(64 * 48, 700);
  b.intrinsics.width = 32;
  b.intrinsics.height = 24;
  b.depth.assign(32 * 24, 700);
  ASSERT_TRUE(write_depth_png((d / "d0.png").string(), a).ok());
  ASSERT_TRUE(write_depth_png((d / "d1.png").string(), b).ok());
  TakeInput sizes;
  sizes.spec = d.string();
  CameraIntrinsics K;
  K.fx = K.fy = 60;
  K.cx = 31.5;
  K.cy = 23.5;
  sizes.params.intrinsics = K;
  s.plan.start.kind = StartKind::Centroid;
  const std::string e = error_of(sizes, source);
  EXPECT_NE(e.find("d1.png"), std::string::npos) << e;
  EXPECT_NE(e.find("32x24 pixels, but the take's first frame is 64x48"), std::string::npos) << e;
  fs::remove_all(d);
}

}  // namespace
}  // namespace meshreel::app
