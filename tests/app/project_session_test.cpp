// The workbench's asset store to a project and back (project_session.h), headless: what each asset kind
// keeps, a take kept by reference to its recording, a recording that moved, and the background saver.
#include "project_session.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "meshreel/codec_v1.h"

namespace meshreel::app {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meshreel_project_session_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::shared_ptr<const Mesh> triangle_mesh(float z) {
  auto m = std::make_shared<Mesh>();
  m->V.resize(3, 3);
  m->V << 0, 0, z, 10, 0, z, 0, 10, z;
  m->F.resize(1, 3);
  m->F << 0, 1, 2;
  return m;
}

std::shared_ptr<const PointCloud> cloud_of(int n, float z) {
  auto c = std::make_shared<PointCloud>();
  c->P.resize(n, 3);
  for (int i = 0; i < n; ++i) c->P.row(i) << float(i), float(2 * i), z;
  return c;
}

TEST(ProjectSession, StoreRoundTripsThroughAProjectFolder) {
  const fs::path dir = fresh_dir("round_trip");
  // A recording the take refers to (its content does not matter until it is read again).
  const fs::path recording = dir / "take.oni";
  std::ofstream(recording) << "stand-in";

  Workspace ws;
  Asset mesh;
  mesh.name = "base";
  mesh.data = triangle_mesh(0);
  mesh.file_unit = Unit::Centimetre;
  mesh.unit_was_guessed = true;
  mesh.visible = false;
  mesh.coloring = Coloring::Scalar;
  auto reg = std::make_shared<RegistrationInfo>();
  reg->method = "graph";
  reg->iterations = 7;
  reg->rms_history_mm = {3.0, 2.0, 1.5};
  mesh.registration = reg;
  ws.add(std::move(mesh));

  Asset cloud;
  cloud.name = "scan";
  cloud.data = cloud_of(5, 700);
  cloud.frame = AssetFrame::DepthCamera;
  const uint64_t cloud_id = ws.add(std::move(cloud));

  auto take = std::make_shared<TakeFrames>();
  take->frames = {cloud_of(4, 600), cloud_of(4, 601)};
  take->fps = 25;
  take->source = recording.string();
  TakeGeneration gen;
  gen.source.kind = capture::SourceKind::OniFile;
  gen.source.location = recording.string();
  gen.max_depth_mm = 900;
  take->generation = gen;
  Asset t;
  t.name = "take";
  t.data = std::shared_ptr<const TakeFrames>(take);
  ws.add(std::move(t));

  // A v1-compressed animation: saved as its .3ba bytes, its frames decoded again on open.
  auto anim = std::make_shared<Animation>();
  anim->topology = *triangle_mesh(0);
  for (int f = 0; f < 6; ++f) anim->frames.push_back(triangle_mesh(float(f))->V);
  anim->fps = 24;
  CodecV1Params cp;
  cp.components = 2;
  auto enc = encode_v1(*anim, cp);
  ASSERT_TRUE(enc.ok()) << enc.error().message;
  Asset a;
  a.name = "anim.3ba";
  auto compressed = std::make_shared<const CompressedAnimation>(enc->decoded);
  auto decoded = std::make_shared<Animation>(decode_animation(*compressed));
  decoded->fps = 24;
  a.data = std::shared_ptr<const Animation>(decoded);
  a.compressed = compressed;
  CompressionInfo ci;
  ci.codec = "v1";
  ci.components = 2;
  ci.file_bytes = enc->bytes.size();
  ci.v1_bytes = std::make_shared<const std::string>(enc->bytes);
  ci.curve = {{1, 3.5, 0.9, 0.1}, {2, 5.0, 0.1, 0.01}};
  a.compression = ci;
  a.original = anim;
  a.tracked_take = take;  // tracked from the take: its scans are the take's frames
  ws.add(std::move(a));
  ws.select(cloud_id);

  const nlohmann::json settings = {{"set", {{"register.method", "graph"}}}};
  const Project p = snapshot_project(ws, settings);
  ASSERT_EQ(p.assets.size(), 4u);
  EXPECT_EQ(p.assets[2].take_reference, fs::absolute(recording).string()) << "a take of a recording is kept by reference";
  EXPECT_TRUE(p.assets[3].compressed_v1 && !p.assets[3].animation) << "a v1 result is stored as its .3ba bytes";
  auto saved = save_project(p, (dir / "s.mrproj").string());
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  auto read = read_project((dir / "s.mrproj").string());
  ASSERT_TRUE(read.ok()) << read.error().message;
  const RestoredProject r = restore_project(*read);
  EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
  ASSERT_EQ(r.assets.size(), 4u);
  ASSERT_TRUE(r.selected.has_value());
  EXPECT_EQ(*r.selected, 1u);
  EXPECT_EQ(r.settings, settings);

  const Asset& m = r.assets[0];
  EXPECT_EQ(m.name, "base");
  EXPECT_EQ(m.file_unit, Unit::Centimetre);
  EXPECT_TRUE(m.unit_was_guessed);
  EXPECT_FALSE(m.visible);
  EXPECT_EQ(m.coloring, Coloring::Scalar);
  ASSERT_TRUE(m.registration);
  EXPECT_EQ(m.registration->iterations, 7);
  EXPECT_EQ(m.registration->rms_history_mm, (std::vector<double>{3.0, 2.0, 1.5}));
  ASSERT_TRUE(m.mesh());
  EXPECT_TRUE(m.mesh()->V.isApprox(triangle_mesh(0)->V));

  EXPECT_EQ(r.assets[1].frame, AssetFrame::DepthCamera);
  ASSERT_TRUE(r.assets[1].point_cloud());
  EXPECT_EQ(r.assets[1].point_cloud()->P, cloud_of(5, 700)->P);

  // The take by reference: no frames in the project; the app reads them again from the recording.
  ASSERT_TRUE(r.assets[2].take());
  EXPECT_TRUE(r.assets[2].take()->frames.empty());
  // One read of the recording for both the take and the animation tracked from it.
  ASSERT_EQ(r.regenerate.size(), 1u);
  EXPECT_EQ(r.regenerate[0].take_assets, std::vector<size_t>{2});
  EXPECT_EQ(r.regenerate[0].tracked_by, std::vector<size_t>{3});
  EXPECT_FALSE(r.assets[3].tracked_take) << "the scans come with the read, not from the project";
  EXPECT_EQ(r.regenerate[0].generation.max_depth_mm, 900);
  EXPECT_EQ(r.regenerate[0].generation.source.location, fs::absolute(recording).string());

  const Asset& an = r.assets[3];
  ASSERT_TRUE(an.animation() && an.compressed && an.compression);
  EXPECT_EQ(an.animation()->num_frames(), 6);
  EXPECT_EQ(an.animation()->fps, 24);
  EXPECT_EQ(an.compression->codec, "v1");
  EXPECT_EQ(an.compression->curve.size(), 2u);
  ASSERT_TRUE(an.compression->v1_bytes);
  EXPECT_EQ(*an.compression->v1_bytes, enc->bytes);
  for (int f = 0; f < 6; ++f) EXPECT_TRUE(an.animation()->frames[f].isApprox(decoded->frames[f])) << f;
  ASSERT_TRUE(an.original);
  EXPECT_EQ(an.original->frames[5], anim->frames[5]);

  // Embedded when asked: the frames travel in the project.
  SnapshotParams embed;
  embed.embed_takes = true;
  const Project pe = snapshot_project(ws, settings, embed);
  EXPECT_TRUE(pe.assets[2].take_reference.empty());
  ASSERT_TRUE(save_project(pe, (dir / "e.mrproj").string()).ok());
  auto re = read_project((dir / "e.mrproj").string());
  ASSERT_TRUE(re.ok()) << re.error().message;
  const RestoredProject rr = restore_project(*re);
  EXPECT_TRUE(rr.regenerate.empty());
  ASSERT_EQ(rr.assets[2].take()->frames.size(), 2u);
  ASSERT_TRUE(rr.assets[3].tracked_take);
  ASSERT_EQ(rr.assets[3].tracked_take->frames.size(), 2u);
  EXPECT_EQ(rr.assets[3].tracked_take->frames[0]->P, cloud_of(4, 600)->P);
  EXPECT_EQ(rr.assets[2].take()->frames[1]->P, cloud_of(4, 601)->P);
}

TEST(ProjectSession, ARecordingThatMovedIsNamedAndTheTakeStaysEmpty) {
  const fs::path dir = fresh_dir("moved");
  const fs::path recording = dir / "take.oni";
  std::ofstream(recording) << "stand-in";
  Workspace ws;
  auto take = std::make_shared<TakeFrames>();
  take->frames = {cloud_of(3, 500)};
  take->source = recording.string();
  TakeGeneration gen;
  gen.source.kind = capture::SourceKind::OniFile;
  gen.source.location = recording.string();
  take->generation = gen;
  Asset t;
  t.name = "take";
  t.data = std::shared_ptr<const TakeFrames>(take);
  ws.add(std::move(t));
  ASSERT_TRUE(save_project(snapshot_project(ws, {}), (dir / "m.mrproj").string()).ok());
  fs::rename(recording, dir / "elsewhere.oni");
  auto read = read_project((dir / "m.mrproj").string());
  ASSERT_TRUE(read.ok()) << read.error().message;
  const RestoredProject r = restore_project(*read);
  EXPECT_TRUE(r.regenerate.empty());
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_NE(r.warnings[0].find("take.oni"), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.warnings[0].find("moved"), std::string::npos) << r.warnings[0];
  ASSERT_EQ(r.assets.size(), 1u);
  EXPECT_TRUE(r.assets[0].take()->frames.empty());
}

TEST(ProjectSession, SaverRunsOneSaveAtATimeAndReportsIt) {
  const fs::path dir = fresh_dir("saver");
  Workspace ws;
  Asset m;
  m.name = "base";
  m.data = triangle_mesh(1);
  ws.add(std::move(m));
  ProjectSaver saver;
  ASSERT_TRUE(saver.start(snapshot_project(ws, {}), (dir / "a.mrproj").string(), false, ws.change_count()));
  EXPECT_FALSE(saver.start(snapshot_project(ws, {}), (dir / "b.mrproj").string(), false, 0) && saver.busy());
  saver.wait();
  auto done = saver.poll();
  ASSERT_TRUE(done.has_value());
  ASSERT_TRUE(done->result.ok()) << done->result.error().message;
  EXPECT_EQ(done->change_count, ws.change_count());
  EXPECT_FALSE(done->autosave);
  EXPECT_TRUE(read_project((dir / "a.mrproj").string()).ok());
}

TEST(ProjectSession, ChangeCountMovesOnEveryRecordedChange) {
  Workspace ws;
  uint64_t c = ws.change_count();
  Asset m;
  m.name = "base";
  m.data = triangle_mesh(1);
  const uint64_t id = ws.add(std::move(m));
  EXPECT_NE(ws.change_count(), c);
  for (auto change : std::vector<std::function<void()>>{[&] { ws.set_visible(id, false); },
                                                         [&] { ws.set_coloring(id, Coloring::Plain); },
                                                         [&] { ws.set_file_unit(id, Unit::Centimetre); },
                                                         [&] { ws.set_data(id, triangle_mesh(2)); },
                                                         [&] { ws.remove(id); }}) {
    c = ws.change_count();
    change();
    EXPECT_NE(ws.change_count(), c);
  }
  c = ws.change_count();
  ws.select(std::nullopt);
  EXPECT_EQ(ws.change_count(), c) << "selecting is not an unsaved change";
}

}  // namespace
}  // namespace meshreel::app
