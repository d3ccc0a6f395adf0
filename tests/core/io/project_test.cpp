#include "meshreel/io/project.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zstd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "compression/synthetic.h"
#include "meshreel/codec_v1.h"
#include "meshreel/compressed_animation.h"
#include "test_support.h"

namespace meshreel {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using test_support::read_text;
using test_support::TempDir;
using test_support::write_bytes;
using test_support::write_text;

// ------------------------------------------------------------------------------------------ sample data

PointCloud make_cloud(int n, float shift, bool normals, bool colors, bool confidence) {
  PointCloud c;
  c.P.resize(n, 3);
  for (int i = 0; i < n; ++i)
    c.P.row(i) = Eigen::RowVector3f(0.1f * float(i) + shift, std::sin(float(i)), 700.0f + shift);
  if (normals) c.N = MatrixX3f::Constant(n, 3, 0.57735f);
  if (colors) {
    c.C.resize(n, 3);
    for (int i = 0; i < n; ++i) c.C.row(i) = Eigen::RowVector3f(float(i) / float(n), 0.25f, 1.0f / 3.0f);
  }
  if (confidence) {
    c.confidence.resize(n);
    for (int i = 0; i < n; ++i) c.confidence[i] = 1.0f / float(i + 1);
  }
  return c;
}

const std::vector<unsigned char> kTexture = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0,
                                             0,    0,   13,  'I', 'H',  'D',  'R',  7,    7};

// A mesh with every optional array: UVs with their own (seam) indices, normals, colours, scalar, texture.
Mesh full_mesh(float bend) {
  Mesh m = test::grid_mesh(4);
  for (Eigen::Index v = 0; v < m.V.rows(); ++v) m.V(v, 2) = bend * std::sin(m.V(v, 0));
  m.UV.conservativeResize(m.UV.rows() + 1, 2);
  m.UV.row(m.UV.rows() - 1) = Eigen::RowVector2f(0.123456789f, 0.987654321f);
  m.FUV(0, 0) = int32_t(m.UV.rows() - 1);
  m.N = vertex_normals(m.V, m.F);
  m.C = MatrixX3f::Constant(m.V.rows(), 3, 0.5f);
  m.C(3, 1) = 0.1f;
  m.Q = VectorXf::LinSpaced(m.V.rows(), -1.0f, 1.0f);
  m.material.name = "skin";
  m.material.diffuse = Eigen::Vector3f(0.1f, 0.2f, 0.3f);
  m.material.texture_path = "/textures/skin.png";
  m.material.texture_data = kTexture;
  m.source_polygon_count = 16;
  return m;
}

struct Sample {
  Project project;
  std::string take_file;  // what take2 refers to
};

Sample sample_project(const fs::path& root) {
  Sample s;
  Project& p = s.project;
  ProjectAsset head;
  head.name = "head";
  head.kind = ProjectAssetKind::Mesh;
  head.mesh = std::make_shared<const Mesh>(full_mesh(1.5f));
  head.source_path = "/scans/head.obj";
  head.format = MeshFormat::Obj;
  head.file_unit = Unit::Centimetre;
  head.unit_was_guessed = true;
  head.visible = false;
  head.coloring = "texture";
  head.depth_camera_frame = true;
  head.extra = {{"registration", {{"method", "rigid-icp"}, {"rms_mm", {0.5, 0.25, 0.125}}}},
                {"note", "ünïcode"}};
  p.assets.push_back(head);

  ProjectAsset copy = head;  // same texture: one blob for both
  copy.name = "head (2)";
  Mesh plain = full_mesh(-2.0f);
  plain.UV.resize(0, 2);
  plain.FUV.resize(0, 3);
  copy.mesh = std::make_shared<const Mesh>(plain);
  copy.extra = nullptr;
  copy.coloring = "scalar";
  p.assets.push_back(copy);

  ProjectAsset scan;
  scan.name = "scan";
  scan.kind = ProjectAssetKind::PointCloud;
  scan.cloud = std::make_shared<const PointCloud>(make_cloud(50, 0.0f, true, true, true));
  scan.format = MeshFormat::Ply;
  scan.coloring = "vertex-color";
  p.assets.push_back(scan);

  auto take = std::make_shared<ProjectTake>();
  take->fps = 29.97;
  take->source = "/takes/smile.oni";
  take->frames.push_back(std::make_shared<const PointCloud>(make_cloud(20, 1.0f, true, false, true)));
  take->frames.push_back(std::make_shared<const PointCloud>(make_cloud(21, 2.0f, false, true, false)));
  take->frames.push_back(take->frames[0]);  // a repeated frame: one blob
  ProjectAsset t1;
  t1.name = "take1";
  t1.kind = ProjectAssetKind::Take;
  t1.take = take;
  p.assets.push_back(t1);

  s.take_file = (root / "takes" / "long.oni").string();
  auto big = std::make_shared<ProjectTake>();
  big->fps = 60.0;
  big->source = s.take_file;
  big->frames.push_back(std::make_shared<const PointCloud>(make_cloud(30, 3.0f, false, false, false)));
  ProjectAsset t2;
  t2.name = "take2";
  t2.kind = ProjectAssetKind::Take;
  t2.take = big;
  t2.take_reference = s.take_file;
  p.assets.push_back(t2);

  Animation tracked = test::rank_k_animation(4, 6, 3);
  tracked.fps = 29.97;
  tracked.topology = full_mesh(0.5f);
  for (int64_t f = 0; f < tracked.num_frames(); ++f) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topLeftCorner<3, 3>() =
        Eigen::AngleAxisd(0.01 * double(f), Eigen::Vector3d(0.1, 1, 0.2).normalized()).toRotationMatrix();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(1.0 / 3.0 * double(f), -2, 750);
    tracked.head_poses.push_back(T);
  }
  ProjectAsset tr;
  tr.name = "tracked";
  tr.kind = ProjectAssetKind::Animation;
  tr.animation = std::make_shared<const Animation>(tracked);
  tr.tracked_take = take;
  tr.extra = {{"tracking", {{"frames_failed", 1}, {"ok", {1, 0, 1, 1, 1, 1}}}}};
  p.assets.push_back(tr);

  const Animation source = test::rank_k_animation(4, 6, 3);
  CodecV1Params cp;
  cp.components = 2;
  auto enc = encode_v1(source, cp);
  EXPECT_TRUE(enc.ok()) << (enc.ok() ? "" : enc.error().message);
  ProjectAsset comp;
  comp.name = "tracked.3ba";
  comp.kind = ProjectAssetKind::Animation;
  if (enc.ok()) {
    comp.compressed_v1 = std::make_shared<const std::string>(enc->bytes);
    comp.animation = std::make_shared<const Animation>(decode_animation(enc->decoded));
  }
  comp.original = std::make_shared<const Animation>(source);
  comp.extra = {{"compression", {{"codec", "v1"}, {"components", 2}}}};
  p.assets.push_back(comp);

  p.selected = "tracked";
  p.settings = {{"register", {{"max_iterations", 50}, {"landmarks", {{1, 2.5, 3}, {4, 5, 6.25}}}}},
                {"theme", "dark"}};
  return s;
}

// ------------------------------------------------------------------------------------------ comparison

template <class M>
void expect_same(const M& a, const M& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  if (a.size() > 0) {
    EXPECT_EQ(0, std::memcmp(a.data(), b.data(), sizeof(typename M::Scalar) * size_t(a.size())))
        << what << " differs";
  }
}

void expect_mesh(const Mesh& a, const Mesh& b, const std::string& w) {
  expect_same(a.V, b.V, w + " V");
  expect_same(a.F, b.F, w + " F");
  expect_same(a.UV, b.UV, w + " UV");
  expect_same(a.FUV, b.FUV, w + " FUV");
  expect_same(a.N, b.N, w + " N");
  expect_same(a.C, b.C, w + " C");
  expect_same(a.Q, b.Q, w + " Q");
  EXPECT_EQ(a.material.name, b.material.name) << w;
  EXPECT_EQ(a.material.texture_path, b.material.texture_path) << w;
  EXPECT_EQ(a.material.texture_data, b.material.texture_data) << w;
  EXPECT_EQ(a.material.diffuse, b.material.diffuse) << w;
  EXPECT_EQ(a.source_polygon_count, b.source_polygon_count) << w;
}

void expect_cloud(const PointCloud& a, const PointCloud& b, const std::string& w) {
  expect_same(a.P, b.P, w + " P");
  expect_same(a.N, b.N, w + " N");
  expect_same(a.C, b.C, w + " C");
  expect_same(a.confidence, b.confidence, w + " confidence");
}

void expect_take(const ProjectTake& a, const ProjectTake& b, const std::string& w) {
  EXPECT_EQ(a.fps, b.fps) << w;
  EXPECT_EQ(a.source, b.source) << w;
  ASSERT_EQ(a.frames.size(), b.frames.size()) << w;
  for (size_t i = 0; i < a.frames.size(); ++i)
    expect_cloud(*a.frames[i], *b.frames[i], w + " frame " + std::to_string(i));
}

void expect_animation(const Animation& a, const Animation& b, const std::string& w) {
  expect_mesh(a.topology, b.topology, w + " topology");
  EXPECT_EQ(a.fps, b.fps) << w;
  ASSERT_EQ(a.frames.size(), b.frames.size()) << w;
  for (size_t f = 0; f < a.frames.size(); ++f)
    expect_same(a.frames[f], b.frames[f], w + " frame " + std::to_string(f));
  ASSERT_EQ(a.head_poses.size(), b.head_poses.size()) << w;
  for (size_t f = 0; f < a.head_poses.size(); ++f)
    EXPECT_EQ(a.head_poses[f], b.head_poses[f]) << w << " pose " << f;
}

template <class T, class F>
void expect_ptr(const std::shared_ptr<const T>& a, const std::shared_ptr<const T>& b, const std::string& w,
                F compare) {
  ASSERT_EQ(a != nullptr, b != nullptr) << w;
  if (a) compare(*a, *b, w);
}

void expect_asset(const ProjectAsset& a, const ProjectAsset& b) {
  const std::string w = "asset '" + a.name + "'";
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.kind, b.kind) << w;
  EXPECT_EQ(a.source_path, b.source_path) << w;
  EXPECT_EQ(a.format, b.format) << w;
  EXPECT_EQ(a.file_unit, b.file_unit) << w;
  EXPECT_EQ(a.unit_was_guessed, b.unit_was_guessed) << w;
  EXPECT_EQ(a.visible, b.visible) << w;
  EXPECT_EQ(a.coloring, b.coloring) << w;
  EXPECT_EQ(a.depth_camera_frame, b.depth_camera_frame) << w;
  EXPECT_EQ(a.extra, b.extra) << w;
  expect_ptr(a.mesh, b.mesh, w + " mesh", expect_mesh);
  expect_ptr(a.cloud, b.cloud, w + " cloud", expect_cloud);
  expect_ptr(a.take, b.take, w + " take", expect_take);
  expect_ptr(a.tracked_take, b.tracked_take, w + " tracked take", expect_take);
  expect_ptr(a.animation, b.animation, w + " animation", expect_animation);
  expect_ptr(a.original, b.original, w + " original", expect_animation);
  ASSERT_EQ(a.compressed_v1 != nullptr, b.compressed_v1 != nullptr) << w;
  if (a.compressed_v1) {
    EXPECT_EQ(*a.compressed_v1, *b.compressed_v1) << w;
  }
}

// Everything a project holds, hashed: equal fingerprints mean equal projects (for the crash test's
// "old or new" question).
std::string fingerprint(const Project& p) {
  std::ostringstream s;
  const auto h = [&](const auto& m) {
    s << std::hex << project_hash(m.data(), size_t(m.size()) * sizeof(m.data()[0])) << ",";
  };
  const auto mesh = [&](const Mesh& m) {
    h(m.V), h(m.F), h(m.UV), h(m.FUV), h(m.N), h(m.C), h(m.Q);
    s << m.material.name << m.material.texture_data.size() << ";";
  };
  const auto cloud = [&](const PointCloud& c) { h(c.P), h(c.N), h(c.C), h(c.confidence); };
  const auto anim = [&](const Animation& a) {
    mesh(a.topology);
    for (const auto& f : a.frames) h(f);
    s << a.head_poses.size() << "@" << a.fps << ";";
  };
  s << p.selected << "|" << p.settings.dump() << "|";
  for (const ProjectAsset& a : p.assets) {
    s << a.name << "/" << int(a.kind) << "/" << a.visible << a.coloring << a.extra.dump() << ":";
    if (a.mesh) mesh(*a.mesh);
    if (a.cloud) cloud(*a.cloud);
    // A take kept by reference reads back without its frames (embed_takes off).
    if (a.take && a.take_reference.empty())
      for (const auto& f : a.take->frames) cloud(*f);
    if (a.tracked_take && a.tracked_take_reference.empty())
      for (const auto& f : a.tracked_take->frames) cloud(*f);
    s << fs::path(a.take_reference).lexically_normal().string() << ";";
    if (a.animation) anim(*a.animation);
    if (a.original) anim(*a.original);
    if (a.compressed_v1) s << project_hash(a.compressed_v1->data(), a.compressed_v1->size());
    s << "\n";
  }
  return s.str();
}

std::set<std::string> files_in(const fs::path& dir) {
  std::set<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) names.insert(e.path().filename().string());
  return names;
}

// The blob files the manifest names, as data/... paths.
std::set<std::string> referenced_blobs(const fs::path& project) {
  std::set<std::string> names;
  const std::string text = read_text((project / "project.json").string());
  for (size_t at = text.find("\"data/"); at != std::string::npos; at = text.find("\"data/", at + 1)) {
    names.insert(text.substr(at + 6, text.find('"', at + 6) - at - 6));
  }
  return names;
}

// ------------------------------------------------------------------------------------------ tests

TEST(ProjectHash, MatchesXxh64ReferenceValues) {
  EXPECT_EQ(project_hash("", 0), 0xEF46DB3751D8E999ull);
  EXPECT_EQ(project_hash("abc", 3), 0x44BC2CF5AD770999ull);
  const std::string s = "Nobody inspects the spammish repetition";  // 39 bytes: the 32-byte stripe path
  EXPECT_EQ(project_hash(s.data(), s.size()), 0xFBCEA83C8A378BF1ull);
}

TEST(ProjectRoundTrip, EveryAssetKindAndOptionalArrayComesBackExactly) {
  TempDir tmp;
  const Sample s = sample_project(tmp.path());
  const std::string dir = tmp.file("session.mrproj");
  auto saved = save_project(s.project, dir);
  ASSERT_TRUE(saved.ok()) << saved.error().message;
  EXPECT_GT(saved->blobs_written, 5);
  EXPECT_EQ(saved->blobs_reused, 0);

  auto back = read_project(dir);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->selected, "tracked");
  EXPECT_EQ(back->settings, s.project.settings);
  ASSERT_EQ(back->assets.size(), s.project.assets.size());
  for (size_t i = 0; i < s.project.assets.size(); ++i) {
    const ProjectAsset& want = s.project.assets[i];
    const ProjectAsset& got = back->assets[i];
    if (want.name == "take2") {
      // Kept by reference (embed_takes off): fps and source, no frames, the path made absolute again.
      EXPECT_EQ(got.take_reference, fs::path(s.take_file).lexically_normal().string());
      ASSERT_TRUE(got.take);
      EXPECT_TRUE(got.take->frames.empty());
      EXPECT_EQ(got.take->fps, 60.0);
      EXPECT_EQ(got.take->source, s.take_file);
      continue;
    }
    expect_asset(want, got);
  }
  // Stored relative to the project folder.
  const json manifest = json::parse(read_text(dir + "/project.json"));
  EXPECT_EQ(manifest["assets"][4]["take"]["reference"], "../takes/long.oni");
  EXPECT_FALSE(manifest["assets"][4]["take"].contains("frames"));
  // Shared data is stored once and shared again on reading: the tracked take's frames are the take's.
  EXPECT_EQ(back->assets[5].tracked_take->frames[0].get(), back->assets[3].take->frames[0].get());
  EXPECT_EQ(back->assets[3].take->frames[2].get(), back->assets[3].take->frames[0].get());
  EXPECT_EQ(manifest["assets"][0]["mesh"]["material"]["texture"],
            manifest["assets"][1]["mesh"]["material"]["texture"]);
  // The .3ba is stored as is: it decodes to what the app showed.
  auto decoded = decode_v1(*back->assets[6].compressed_v1, "project");
  ASSERT_TRUE(decoded.ok()) << decoded.error().message;
  expect_animation(decode_animation(*decoded), *back->assets[6].animation, "decoded");
  // Reading the manifest path works as well as the folder.
  auto by_manifest = read_project(dir + "/project.json");
  ASSERT_TRUE(by_manifest.ok()) << by_manifest.error().message;
  EXPECT_EQ(fingerprint(*by_manifest), fingerprint(*back));
}

TEST(ProjectRoundTrip, EmbeddedTakeWithReferenceKeepsBoth) {
  TempDir tmp;
  const Sample s = sample_project(tmp.path());
  const std::string dir = tmp.file("p.mrproj");
  ProjectSaveParams params;
  params.embed_takes = true;
  ASSERT_TRUE(save_project(s.project, dir, params).ok());
  auto back = read_project(dir);
  ASSERT_TRUE(back.ok()) << back.error().message;
  const ProjectAsset& t2 = back->assets[4];
  EXPECT_EQ(t2.take_reference, fs::path(s.take_file).lexically_normal().string());
  ASSERT_TRUE(t2.take);
  expect_take(*s.project.assets[4].take, *t2.take, "take2");
}

TEST(ProjectRoundTrip, ArraysThatCompressBeyondTheInflationBoundArePaddedAndReadBack) {
  TempDir tmp;
  // 1.2 MB of one value: zstd makes it a few hundred bytes, past the reader's 1024:1 bound, so the writer
  // pads.
  PointCloud flat;
  flat.P = MatrixX3f::Constant(100000, 3, 250.0f);
  Project p;
  ProjectAsset a;
  a.name = "flat";
  a.kind = ProjectAssetKind::PointCloud;
  a.cloud = std::make_shared<const PointCloud>(flat);
  p.assets.push_back(a);
  const std::string dir = tmp.file("flat.mrproj");
  ASSERT_TRUE(save_project(p, dir).ok());
  const json manifest = json::parse(read_text(dir + "/project.json"));
  const uint64_t bytes = manifest["assets"][0]["cloud"]["blob"]["bytes"].get<uint64_t>();
  EXPECT_GE(bytes, 1200000u / 1024);
  EXPECT_LT(bytes, 4000u);
  auto back = read_project(dir);
  ASSERT_TRUE(back.ok()) << back.error().message;
  expect_cloud(*back->assets[0].cloud, flat, "flat");
}

TEST(ProjectRead, CancellingStopsWithAnError) {
  TempDir tmp;
  const std::string dir = tmp.file("p.mrproj");
  ASSERT_TRUE(save_project(sample_project(tmp.path()).project, dir).ok());
  int calls = 0;
  ProjectReadParams params;
  params.progress = [&](double, std::string_view) { return ++calls < 3; };
  auto r = read_project(dir, params);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("cancelled"), std::string::npos) << r.error().message;
  EXPECT_EQ(calls, 3);
}

TEST(ProjectSave, SecondSaveReusesUnchangedBlobsAndRemovesUnreferencedOnes) {
  TempDir tmp;
  Sample s = sample_project(tmp.path());
  const std::string dir = tmp.file("p.mrproj");
  auto first = save_project(s.project, dir);
  ASSERT_TRUE(first.ok()) << first.error().message;
  const std::set<std::string> blobs_before = files_in(fs::path(dir) / "data");
  EXPECT_EQ(int(blobs_before.size()), first->blobs_written);

  auto again = save_project(s.project, dir);
  ASSERT_TRUE(again.ok()) << again.error().message;
  EXPECT_EQ(again->blobs_written, 0);
  EXPECT_EQ(again->blobs_reused, first->blobs_written);
  EXPECT_EQ(again->blobs_removed, 0);

  // Change one mesh and drop the point cloud: one new blob, two gone (the old mesh, the cloud).
  Mesh moved = *s.project.assets[0].mesh;
  moved.V(0, 0) += 1.0f;
  s.project.assets[0].mesh = std::make_shared<const Mesh>(moved);
  s.project.assets.erase(s.project.assets.begin() + 2);
  auto third = save_project(s.project, dir);
  ASSERT_TRUE(third.ok()) << third.error().message;
  EXPECT_EQ(third->blobs_written, 1);
  EXPECT_EQ(third->blobs_removed, 2);
  EXPECT_EQ(third->blobs_reused, first->blobs_written - 2);
  EXPECT_EQ(files_in(fs::path(dir) / "data"), referenced_blobs(dir));
  auto back = read_project(dir);
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(fingerprint(*back), fingerprint(s.project));
  expect_mesh(*back->assets[0].mesh, moved, "moved");
}

TEST(ProjectSave, RefusesAFolderThatIsNotAProject) {
  TempDir tmp;
  write_text(tmp.file("home/notes.txt"), "mine");
  write_text(tmp.file("home/data/keep.bin"), "also mine");
  auto r = save_project(sample_project(tmp.path()).project, tmp.file("home"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("not a MeshReel project"), std::string::npos) << r.error().message;
  EXPECT_EQ(files_in(tmp.path() / "home" / "data"), std::set<std::string>{"keep.bin"});
}

TEST(ProjectSave, RefusesAssetsWhoseDataDoesNotMatchTheirKind) {
  TempDir tmp;
  Project p;
  ProjectAsset a;
  a.name = "empty";
  a.kind = ProjectAssetKind::Mesh;
  p.assets.push_back(a);
  auto r = save_project(p, tmp.file("p.mrproj"));
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("asset 'empty'"), std::string::npos) << r.error().message;
  a.mesh = std::make_shared<const Mesh>(full_mesh(0));
  a.cloud = std::make_shared<const PointCloud>();
  p.assets[0] = a;
  EXPECT_FALSE(save_project(p, tmp.file("p.mrproj")).ok());
}

class ProjectCrash : public ::testing::Test {
 protected:
  void SetUp() override {
    old_ = sample_project(tmp_.path()).project;
    // The new session: one mesh changed, an asset dropped, one added, settings changed.
    next_ = old_;
    Mesh m = *next_.assets[0].mesh;
    m.V *= 2.0f;
    next_.assets[0].mesh = std::make_shared<const Mesh>(m);
    next_.assets.erase(next_.assets.begin() + 2);
    ProjectAsset extra;
    extra.name = "new scan";
    extra.kind = ProjectAssetKind::PointCloud;
    extra.cloud = std::make_shared<const PointCloud>(make_cloud(40, 9.0f, true, false, false));
    next_.assets.push_back(extra);
    next_.settings["theme"] = "light";
    base_ = tmp_.path() / "base.mrproj";
    ASSERT_TRUE(save_project(old_, base_.string()).ok());
  }

  fs::path fresh_copy(const std::string& name) {
    const fs::path dir = tmp_.path() / name;
    fs::copy(base_, dir, fs::copy_options::recursive);
    return dir;
  }

  TempDir tmp_;
  Project old_, next_;
  fs::path base_;
};

TEST_F(ProjectCrash, KilledAtEveryStepLeavesTheOldOrTheNewProjectWhole) {
  // How many progress calls a whole save makes.
  int calls = 0;
  ProjectSaveParams counting;
  counting.progress = [&](double, std::string_view) { return ++calls, true; };
  ASSERT_TRUE(save_project(next_, fresh_copy("count.mrproj").string(), counting).ok());
  ASSERT_GT(calls, 8);

  const std::string old_print = fingerprint(old_), new_print = fingerprint(next_);
  int saw_old = 0, saw_new = 0;
  for (int k = 1; k <= calls; ++k) {
    const fs::path dir = fresh_copy("kill" + std::to_string(k) + ".mrproj");
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      // The child dies at the k-th step as under SIGKILL: no destructors, no clean-up, files left open.
      int n = 0;
      ProjectSaveParams dying;
      dying.progress = [&](double, std::string_view) {
        if (++n == k) ::_exit(42);
        return true;
      };
      (void)save_project(next_, dir.string(), dying);
      ::_exit(0);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 42) << "step " << k;
    auto back = read_project(dir.string());
    ASSERT_TRUE(back.ok()) << "killed at step " << k << ": " << back.error().message;
    const std::string print = fingerprint(*back);
    ASSERT_TRUE(print == old_print || print == new_print) << "killed at step " << k << ": a mixed project";
    (print == old_print ? saw_old : saw_new) += 1;
    // The next save finishes the job and leaves nothing behind.
    auto again = save_project(next_, dir.string());
    ASSERT_TRUE(again.ok()) << again.error().message;
    EXPECT_EQ(files_in(dir / "data"), referenced_blobs(dir)) << "step " << k;
    EXPECT_EQ(files_in(dir), (std::set<std::string>{"data", "project.json"})) << "step " << k;
  }
  EXPECT_GT(saw_old, 5);
  EXPECT_GE(saw_new, 1);  // killed after the manifest's rename, before or during the clean-up
}

TEST_F(ProjectCrash, CancelledSaveLeavesTheOldProjectAndNoNewFiles) {
  const fs::path dir = fresh_copy("cancel.mrproj");
  const std::set<std::string> before = files_in(dir / "data");
  const std::string manifest_before = read_text((dir / "project.json").string());
  int n = 0;
  ProjectSaveParams params;
  params.progress = [&](double, std::string_view) { return ++n < 4; };
  auto r = save_project(next_, dir.string(), params);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("cancelled"), std::string::npos) << r.error().message;
  EXPECT_EQ(files_in(dir / "data"), before);
  EXPECT_EQ(read_text((dir / "project.json").string()), manifest_before);
  auto back = read_project(dir.string());
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(fingerprint(*back), fingerprint(old_));
}

TEST_F(ProjectCrash, TornOrFlippedBlobIsAnErrorNamingTheBlobAndAsset) {
  // The first asset's mesh blob: the first .mrb the manifest names.
  const json manifest = json::parse(read_text((base_ / "project.json").string()));
  const std::string mesh_blob = manifest["assets"][0]["mesh"]["blob"]["file"].get<std::string>().substr(5);
  const std::string texture =
      manifest["assets"][0]["mesh"]["material"]["texture"]["file"].get<std::string>().substr(5);
  {
    const fs::path dir = fresh_copy("torn.mrproj");
    const std::string bytes = read_text((dir / "data" / mesh_blob).string());
    write_bytes((dir / "data" / mesh_blob).string(), bytes.substr(0, bytes.size() / 2));
    auto r = read_project(dir.string());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find(mesh_blob), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("asset 'head'"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("torn"), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos);
  }
  {
    const fs::path dir = fresh_copy("flipped.mrproj");
    std::string bytes = read_text((dir / "data" / mesh_blob).string());
    bytes[bytes.size() / 2] ^= 0x10;
    write_bytes((dir / "data" / mesh_blob).string(), bytes);
    auto r = read_project(dir.string());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find(mesh_blob), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("checksum"), std::string::npos) << r.error().message;
  }
  {
    const fs::path dir = fresh_copy("texture.mrproj");
    std::string bytes = read_text((dir / "data" / texture).string());
    bytes[3] ^= 1;
    write_bytes((dir / "data" / texture).string(), bytes);
    auto r = read_project(dir.string());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find(texture), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("texture"), std::string::npos) << r.error().message;
  }
  {
    const fs::path dir = fresh_copy("missing.mrproj");
    fs::remove(dir / "data" / mesh_blob);
    auto r = read_project(dir.string());
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find(mesh_blob), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("missing"), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find("asset 'head'"), std::string::npos) << r.error().message;
  }
}

TEST_F(ProjectCrash, InspectListsAssetsWithoutReadingBlobs) {
  const fs::path dir = fresh_copy("inspect.mrproj");
  const json manifest = json::parse(read_text((dir / "project.json").string()));
  fs::remove(dir / manifest["assets"][2]["cloud"]["blob"]["file"].get<std::string>());
  auto info = inspect_project(dir.string());
  ASSERT_TRUE(info.ok()) << info.error().message;
  ASSERT_EQ(info->assets.size(), old_.assets.size());
  EXPECT_EQ(info->version, 1);
  EXPECT_EQ(info->selected, "tracked");
  const ProjectAssetInfo& head = info->assets[0];
  EXPECT_EQ(head.kind, ProjectAssetKind::Mesh);
  EXPECT_EQ(head.vertices, old_.assets[0].mesh->V.rows());
  EXPECT_EQ(head.faces, old_.assets[0].mesh->F.rows());
  EXPECT_EQ(head.uvs, old_.assets[0].mesh->UV.rows());
  EXPECT_TRUE(head.textured);
  EXPECT_EQ(head.blobs, 2);
  EXPECT_EQ(head.blobs_missing, 0);
  EXPECT_EQ(info->assets[2].vertices, 50);
  EXPECT_EQ(info->assets[2].blobs_missing, 1);
  EXPECT_EQ(info->assets[3].frames, 3);
  EXPECT_EQ(info->assets[3].vertices, 20 + 21 + 20);
  EXPECT_FALSE(info->assets[4].take_reference.empty());
  EXPECT_EQ(info->assets[5].frames, 6);
  EXPECT_TRUE(info->assets[6].compressed_v1);
  EXPECT_TRUE(info->assets[6].has_original);
  uint64_t on_disk = 0;
  for (const auto& e : fs::directory_iterator(base_ / "data")) on_disk += e.file_size();
  EXPECT_EQ(info->blob_bytes, on_disk);
  const std::string text = describe_project(*info);
  EXPECT_NE(text.find("scan (point-cloud): 50 points"), std::string::npos) << text;
  EXPECT_NE(text.find("MISSING"), std::string::npos) << text;
  // The whole read names what is missing.
  auto r = read_project(dir.string());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("asset 'scan'"), std::string::npos) << r.error().message;
}

TEST(ProjectRecovery, PathIsBesideTheProject) {
  EXPECT_EQ(recovery_path("/a/session.mrproj"), "/a/session.mrproj.recovery");
  EXPECT_EQ(recovery_path("/a/session.mrproj/"), "/a/session.mrproj.recovery");
}

// ------------------------------------------------------------------------------------------ hostile input

// Blobs written here by hand from the layout in docs/formats.md, so that the reader is checked against the
// document rather than against its own writer.
struct HandArray {
  std::string name;
  uint8_t type;  // 0 u8, 1 i32, 2 f32, 3 f64
  uint64_t rows, cols;
  std::string bytes;
};

template <class T>
std::string le(T v) {
  return std::string(reinterpret_cast<const char*>(&v), sizeof v);
}

template <class M>
HandArray hand_array(const std::string& name, uint8_t type, const M& m) {
  return {name, type, uint64_t(m.rows()), uint64_t(m.cols()),
          std::string(reinterpret_cast<const char*>(m.data()), size_t(m.size()) * sizeof(m.data()[0]))};
}

struct HandBlob {
  std::string name, bytes;
};

// raw_override / stored_override forge the header's sizes (the checksum still matches: a forged file).
HandBlob hand_blob(const std::vector<HandArray>& arrays, std::optional<uint64_t> raw_override = {}) {
  std::string table, raw;
  for (const HandArray& a : arrays) {
    table += char(a.name.size()) + a.name + char(a.type) + le<uint64_t>(a.rows) + le<uint64_t>(a.cols);
    raw += a.bytes;
  }
  const std::string content = table + raw;
  const uint64_t hash = project_hash(content.data(), content.size());
  std::string frame;
  if (!raw.empty()) {
    frame.resize(ZSTD_compressBound(raw.size()));
    frame.resize(ZSTD_compress(frame.data(), frame.size(), raw.data(), raw.size(), 1));
  }
  const uint64_t declared = raw_override.value_or(raw.size());
  std::string file = std::string("\x89MRB\r\n\x1a\n", 8) + le<uint32_t>(1) +
                     le<uint32_t>(uint32_t(arrays.size())) + le<uint64_t>(hash) + le<uint64_t>(declared) +
                     le<uint64_t>(frame.size()) + le<uint64_t>(0) + table + frame;
  file += le<uint64_t>(project_hash(file.data(), file.size()));
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(hash));
  return {std::string(hex) + ".mrb", file};
}

json mesh_manifest(const HandBlob& b, int64_t vertices, int64_t faces) {
  return {{"format", "meshreel-project"},
          {"version", 1},
          {"assets", json::array({json{{"name", "m"},
                                       {"kind", "mesh"},
                                       {"mesh",
                                        {{"blob", {{"file", "data/" + b.name}, {"bytes", b.bytes.size()}}},
                                         {"vertices", vertices},
                                         {"faces", faces},
                                         {"uvs", 0}}}}})}};
}

class ProjectHostile : public ::testing::Test {
 protected:
  std::string put(const json& manifest, const std::vector<HandBlob>& blobs = {}) {
    return put_text(manifest.dump(), blobs);
  }
  std::string put_text(const std::string& manifest, const std::vector<HandBlob>& blobs = {}) {
    const fs::path dir = tmp_.path() / ("p" + std::to_string(n_++) + ".mrproj");
    write_text((dir / "project.json").string(), manifest);
    fs::create_directories(dir / "data");
    for (const HandBlob& b : blobs) write_bytes((dir / "data" / b.name).string(), b.bytes);
    return dir.string();
  }
  // Reading fails with one line naming `file` and saying `problem`; inspect agrees for manifest problems.
  void expect_error(const std::string& dir, const std::string& file, const std::string& problem) {
    auto r = read_project(dir);
    ASSERT_FALSE(r.ok()) << "read " << dir;
    EXPECT_NE(r.error().message.find(file), std::string::npos) << r.error().message;
    EXPECT_NE(r.error().message.find(problem), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().message.find('\n'), std::string::npos) << r.error().message;
  }

  Mesh tri() {
    Mesh m;
    m.V = MatrixX3f::Identity(3, 3);
    m.F.resize(1, 3);
    m.F << 0, 1, 2;
    return m;
  }

  TempDir tmp_;
  int n_ = 0;
};

TEST_F(ProjectHostile, HandWrittenBlobFollowingTheDocumentIsRead) {
  const Mesh m = tri();
  const HandBlob b = hand_blob({hand_array("V", 2, m.V), hand_array("F", 1, m.F)});
  auto r = read_project(put(mesh_manifest(b, 3, 1), {b}));
  ASSERT_TRUE(r.ok()) << r.error().message;
  expect_mesh(*r->assets[0].mesh, m, "hand-written");
}

TEST_F(ProjectHostile, ManifestProblemsNameTheField) {
  const Mesh m = tri();
  const HandBlob b = hand_blob({hand_array("V", 2, m.V), hand_array("F", 1, m.F)});
  const json good = mesh_manifest(b, 3, 1);

  expect_error(put_text("{ this is not json", {b}), "project.json", "not JSON");
  expect_error(put_text("[1, 2]", {b}), "project.json", "not a JSON object");
  json j = good;
  j["version"] = 2;
  expect_error(put(j, {b}), "project.json", "version 2 is not supported");
  j = good;
  j["format"] = "something-else";
  expect_error(put(j, {b}), "project.json", "format");
  j = good;
  j.erase("assets");
  expect_error(put(j, {b}), "project.json", "assets: missing");
  j = good;
  j["assets"][0]["mesh"]["blob"].erase("file");
  expect_error(put(j, {b}), "project.json", "assets[0].mesh.blob.file: missing");
  j = good;
  j["assets"][0]["mesh"]["vertices"] = -3;
  expect_error(put(j, {b}), "project.json", "assets[0].mesh.vertices: is not a count");
  j = good;
  j["assets"][0]["kind"] = "hologram";
  expect_error(put(j, {b}), "project.json", "unknown kind 'hologram'");
  j = good;
  j["assets"][0]["coloring"] = "rainbow";
  expect_error(put(j, {b}), "project.json", "assets[0].coloring");
  j = good;
  j["assets"][0]["mesh"]["blob"]["file"] = "../../etc/passwd";
  expect_error(put(j, {b}), "project.json", "leaves the project folder");
  j = good;
  j["assets"][0]["mesh"]["blob"]["file"] = "data/../../secret";
  expect_error(put(j, {b}), "project.json", "leaves the project folder");
  j = good;
  j["assets"][0]["mesh"]["blob"]["file"] = "/etc/passwd";
  expect_error(put(j, {b}), "project.json", "absolute path");
  j = good;
  j["assets"][0]["kind"] = "take";
  j["assets"][0]["take"] = {{"fps", 30}, {"frame_count", 0}, {"reference", "/abs/take.oni"}};
  expect_error(put(j, {b}), "project.json", "is absolute");
  // Deep nesting is refused before parsing.
  expect_error(put_text(std::string(100000, '[') + std::string(100000, ']')), "project.json", "levels deep");
  // inspect_project checks the same manifest.
  j = good;
  j["assets"][0]["mesh"]["blob"].erase("bytes");
  auto info = inspect_project(put(j, {b}));
  ASSERT_FALSE(info.ok());
  EXPECT_NE(info.error().message.find("assets[0].mesh.blob.bytes: missing"), std::string::npos)
      << info.error().message;
}

TEST_F(ProjectHostile, BlobProblemsNameTheBlob) {
  const Mesh m = tri();
  // Huge declared shapes in a tiny blob: refused from the header, nothing allocated.
  HandBlob huge = hand_blob({{"V", 2, uint64_t(1) << 40, 3, {}}});
  expect_error(put(mesh_manifest(huge, 3, 0), {huge}), huge.name, "does not fit");
  HandBlob overflow = hand_blob({{"V", 2, uint64_t(1) << 40, uint64_t(1) << 40, {}}});
  expect_error(put(mesh_manifest(overflow, 3, 0), {overflow}), overflow.name, "does not fit");
  HandBlob bomb = hand_blob({{"V", 2, (uint64_t(1) << 29) / 3, 3, std::string(12, '\0')}},
                            ((uint64_t(1) << 29) / 3) * 12);
  expect_error(put(mesh_manifest(bomb, 3, 0), {bomb}), bomb.name, "inflation");
  HandBlob too_big = hand_blob({{"V", 2, uint64_t(1) << 30, 3, {}}}, (uint64_t(1) << 30) * 12);
  expect_error(put(mesh_manifest(too_big, 3, 0), {too_big}), too_big.name, "2 GiB");
  // Indices out of range, mismatched rows, wrong types, unknown arrays and element types.
  Mesh bad = m;
  bad.F(0, 2) = 3;
  HandBlob oob = hand_blob({hand_array("V", 2, bad.V), hand_array("F", 1, bad.F)});
  expect_error(put(mesh_manifest(oob, 3, 1), {oob}), oob.name, "face 0 refers to vertex 3 but there are 3");
  const MatrixX3f two_normals = MatrixX3f::Ones(2, 3);
  HandBlob rows = hand_blob({hand_array("V", 2, m.V), hand_array("N", 2, two_normals)});
  expect_error(put(mesh_manifest(rows, 3, 0), {rows}), rows.name, "N (normals) has 2 rows, expected 3");
  HandBlob type = hand_blob({hand_array("V", 3, Eigen::Matrix3d::Identity().eval())});
  expect_error(put(mesh_manifest(type, 3, 0), {type}), type.name, "array 'V' is f64 3 x 3, expected f32");
  HandBlob unknown = hand_blob({hand_array("V", 2, m.V), hand_array("W", 2, m.V)});
  expect_error(put(mesh_manifest(unknown, 3, 0), {unknown}), unknown.name, "unknown array 'W'");
  HandBlob elem = hand_blob({{"V", 9, 0, 3, {}}});
  expect_error(put(mesh_manifest(elem, 0, 0), {elem}), elem.name, "unknown element type 9");
  // The manifest's counts must agree with the blob.
  HandBlob good = hand_blob({hand_array("V", 2, m.V), hand_array("F", 1, m.F)});
  expect_error(put(mesh_manifest(good, 4, 1), {good}), good.name, "the manifest says 4");
  // A blob under another blob's name (content hash and name disagree).
  HandBlob renamed = good;
  renamed.name = "0123456789abcdef.mrb";
  expect_error(put(mesh_manifest(renamed, 3, 1), {renamed}), renamed.name, "differs from its file name");
  // Bad magic, unknown version.
  HandBlob magic = good;
  magic.bytes[1] = 'X';
  expect_error(put(mesh_manifest(magic, 3, 1), {magic}), magic.name, "bad magic");
  HandBlob version = good;
  version.bytes[8] = 7;
  expect_error(put(mesh_manifest(version, 3, 1), {version}), version.name, "blob version 7");
}

// ------------------------------------------------------------------------------------------ fuzz seeds

// The fuzz harness (tests/fuzz/fuzz_project.cpp) takes the manifest, then up to three blobs cut at this
// separator, written as data/fuzz.blob, data/fuzz-2.blob, data/fuzz-3.blob.
constexpr std::string_view kFuzzSeparator = "\n@@meshreel-fuzz-part@@\n";
const char* const kFuzzNames[] = {"fuzz.blob", "fuzz-2.blob", "fuzz-3.blob"};

// A saved project turned into a harness input: its blob names replaced by the harness's.
std::string fuzz_input_from(const fs::path& project) {
  std::string manifest = read_text((project / "project.json").string());
  std::vector<std::string> order;
  for (size_t at = manifest.find("\"data/"); at != std::string::npos; at = manifest.find("\"data/", at + 1)) {
    const std::string name = manifest.substr(at + 6, manifest.find('"', at + 6) - at - 6);
    if (std::find(order.begin(), order.end(), name) == order.end()) order.push_back(name);
  }
  EXPECT_LE(order.size(), 3u);
  std::string input;
  for (size_t i = 0; i < order.size(); ++i) {
    for (size_t at = manifest.find(order[i]); at != std::string::npos; at = manifest.find(order[i], at)) {
      manifest.replace(at, order[i].size(), kFuzzNames[i]);
    }
  }
  input = manifest;
  for (const std::string& name : order)
    input += std::string(kFuzzSeparator) + read_text((project / "data" / name).string());
  return input;
}

std::map<std::string, Project> fuzz_seed_projects() {
  std::map<std::string, Project> seeds;
  Mesh m = full_mesh(1.0f);
  m.material.texture_data.clear();
  ProjectAsset mesh;
  mesh.name = "head";
  mesh.mesh = std::make_shared<const Mesh>(m);
  mesh.extra = {{"note", "fuzz seed"}};
  seeds["seed-mesh"].assets.push_back(mesh);
  seeds["seed-mesh"].settings = {{"panel", {{"iterations", 3}}}};
  seeds["seed-mesh"].selected = "head";

  auto take = std::make_shared<ProjectTake>();
  take->frames.push_back(std::make_shared<const PointCloud>(make_cloud(6, 0.0f, true, true, true)));
  take->frames.push_back(std::make_shared<const PointCloud>(make_cloud(5, 1.0f, false, false, true)));
  ProjectAsset t;
  t.name = "take";
  t.kind = ProjectAssetKind::Take;
  t.take = take;
  seeds["seed-take"].assets.push_back(t);

  Animation a = test::rank_k_animation(2, 3, 2);
  a.head_poses.assign(3, Eigen::Matrix4d::Identity());
  ProjectAsset an;
  an.name = "animation";
  an.kind = ProjectAssetKind::Animation;
  an.animation = std::make_shared<const Animation>(a);
  seeds["seed-animation"].assets.push_back(an);
  return seeds;
}

// What the harness does with an input.
Expected<Project> read_like_the_harness(const std::string& input, const fs::path& dir) {
  std::vector<std::string> parts;
  size_t start = 0;
  for (size_t at; parts.size() < 3 && (at = input.find(kFuzzSeparator, start)) != std::string::npos;) {
    parts.push_back(input.substr(start, at - start));
    start = at + kFuzzSeparator.size();
  }
  parts.push_back(input.substr(start));
  write_bytes((dir / "project.json").string(), parts[0]);
  for (size_t i = 1; i < parts.size(); ++i)
    write_bytes((dir / "data" / kFuzzNames[i - 1]).string(), parts[i]);
  ProjectReadParams params;
  params.verify_checksums = false;
  return read_project(dir.string(), params);
}

// The committed seeds (tests/fuzz/corpus/project/) still reach deep into the reader: they read in full.
// MESHREEL_WRITE_FUZZ_SEEDS=1 rewrites them from the writer first.
TEST(ProjectFuzzSeeds, CommittedSeedsReadInFull) {
  const fs::path corpus = fs::path(MESHREEL_TEST_DATA_DIR) / ".." / "fuzz" / "corpus" / "project";
  TempDir tmp;
  const auto seeds = fuzz_seed_projects();
  if (std::getenv("MESHREEL_WRITE_FUZZ_SEEDS")) {
    fs::create_directories(corpus);
    for (const auto& [name, project] : seeds) {
      const fs::path dir = tmp.path() / (name + ".mrproj");
      ASSERT_TRUE(save_project(project, dir.string()).ok());
      write_bytes((corpus / name).string(), fuzz_input_from(dir));
    }
  }
  for (const auto& [name, project] : seeds) {
    const std::string path = (corpus / name).string();
    ASSERT_TRUE(fs::exists(path)) << path << " (MESHREEL_WRITE_FUZZ_SEEDS=1 writes it)";
    const fs::path dir = tmp.path() / ("replay-" + name);
    fs::create_directories(dir / "data");
    auto back = read_like_the_harness(read_text(path), dir);
    ASSERT_TRUE(back.ok()) << name << ": " << back.error().message;
    EXPECT_EQ(fingerprint(*back), fingerprint(project)) << name;
  }
}

}  // namespace
}  // namespace meshreel
