#include "meshreel/animation_io.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "compression/synthetic.h"
#include "meshreel/io/obj.h"

namespace meshreel {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("meshreel_anim_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(AnimationIo, NaturalOrder) {
  EXPECT_TRUE(natural_less("frame_2.obj", "frame_10.obj"));
  EXPECT_FALSE(natural_less("frame_10.obj", "frame_2.obj"));
  EXPECT_TRUE(natural_less("a.obj", "b.obj"));
  EXPECT_TRUE(natural_less("f9", "f010"));
}

TEST(AnimationIo, ObjFolderInNaturalOrder) {
  const fs::path d = fresh_dir("objs");
  Mesh m = test::grid_mesh(3);
  for (int i : {10, 2, 1}) {
    Mesh f = m;
    f.V.col(2).setConstant(float(i));
    ASSERT_TRUE(write_obj((d / ("frame_" + std::to_string(i) + ".obj")).string(), f).ok());
  }
  AnimationLoadParams p;
  p.units = Unit::Millimetre;
  auto a = load_animation(d.string(), p);
  ASSERT_TRUE(a.ok()) << a.error().message;
  ASSERT_EQ(a->animation.num_frames(), 3);
  EXPECT_FLOAT_EQ(a->animation.frames[0](0, 2), 1.0f);
  EXPECT_FLOAT_EQ(a->animation.frames[1](0, 2), 2.0f);
  EXPECT_FLOAT_EQ(a->animation.frames[2](0, 2), 10.0f);
  EXPECT_TRUE(a->animation.topology.has_uvs());
  auto g = load_animation((d / "frame_1*.obj").string(), p);
  ASSERT_TRUE(g.ok()) << g.error().message;
  EXPECT_EQ(g->animation.num_frames(), 2);
}

TEST(AnimationIo, FrameWithOtherVertexCountNamesTheFile) {
  const fs::path d = fresh_dir("bad");
  ASSERT_TRUE(write_obj((d / "f1.obj").string(), test::grid_mesh(3)).ok());
  ASSERT_TRUE(write_obj((d / "f2.obj").string(), test::grid_mesh(4)).ok());
  auto a = load_animation(d.string());
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.error().message.find("f2.obj"), std::string::npos) << a.error().message;
}

TEST(AnimationIo, Pc2RoundTrip) {
  const fs::path d = fresh_dir("pc2");
  const Animation a = test::rank_k_animation(5, 7, 2);
  ASSERT_TRUE(write_obj((d / "topo.obj").string(), a.topology).ok());
  ASSERT_TRUE(write_pc2((d / "a.pc2").string(), a).ok());
  AnimationLoadParams p;
  p.units = Unit::Millimetre;
  p.topology_path = (d / "topo.obj").string();
  auto b = load_animation((d / "a.pc2").string(), p);
  ASSERT_TRUE(b.ok()) << b.error().message;
  ASSERT_EQ(b->animation.num_frames(), 7);
  for (int f = 0; f < 7; ++f) EXPECT_EQ(b->animation.frames[size_t(f)], a.frames[size_t(f)]);
  EXPECT_FALSE(load_animation((d / "a.pc2").string()).ok());  // no topology
}

TEST(AnimationIo, Pc2RejectsBadSizes) {
  const fs::path d = fresh_dir("pc2bad");
  const Animation a = test::rank_k_animation(3, 3, 1);
  const std::string path = (d / "a.pc2").string();
  ASSERT_TRUE(write_pc2(path, a).ok());
  fs::resize_file(path, fs::file_size(path) - 5);
  auto r = read_pc2_frames(path);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("bytes"), std::string::npos);
}

TEST(AnimationIo, GltfMorphTargets) {
  const std::string path = test::shared_data("gltf-animations/MorphStressTest.gltf");
  if (!fs::exists(path)) GTEST_SKIP() << "no " << path;
  AnimationLoadParams p;
  p.fps = 24;
  auto a = load_animation(path, p);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_GT(a->animation.num_frames(), 10);
  // The weights change the shape: some frame differs from the first.
  double moved = 0;
  for (const MatrixX3f& f : a->animation.frames) moved = std::max(moved, double((f - a->animation.frames[0]).norm()));
  EXPECT_GT(moved, 1e-3);
}

TEST(AnimationIo, GltfSkin) {
  const std::string path = test::shared_data("gltf-animations/Fox.glb");
  if (!fs::exists(path)) GTEST_SKIP() << "no " << path;
  AnimationLoadParams p;
  p.gltf_animation = 1;  // Walk
  auto a = load_animation(path, p);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_EQ(a->animation.num_vertices(), 1728);
  EXPECT_GT(a->animation.num_frames(), 10);
  double moved = 0;
  for (const MatrixX3f& f : a->animation.frames) moved = std::max(moved, double((f - a->animation.frames[0]).cwiseAbs().maxCoeff()));
  EXPECT_GT(moved, 1.0);  // mm
  // Skinned vertices stay near the rest mesh's size: no exploded joints.
  const double extent = bounding_box(a->animation.topology.V).largest_extent();
  for (const MatrixX3f& f : a->animation.frames) EXPECT_LT(bounding_box(f).largest_extent(), 2.0 * extent);
}

}  // namespace
}  // namespace meshreel
