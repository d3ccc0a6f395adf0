#include "workspace.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "commands.h"
#include "drain.h"
#include "jobs.h"

namespace meshreel::app {
namespace {

std::shared_ptr<const Mesh> triangle(float size) {
  auto m = std::make_shared<Mesh>();
  m->V.resize(3, 3);
  m->V << 0, 0, 0, size, 0, 0, 0, size, 0;
  m->F.resize(1, 3);
  m->F << 0, 1, 2;
  return m;
}

Asset mesh_asset(const std::string& name, float size, Unit unit = Unit::Millimetre) {
  Asset a;
  a.name = name;
  a.data = triangle(size);
  a.file_unit = unit;
  return a;
}

TEST(Workspace, NamesAreUniqueAndIdsStable) {
  Workspace ws;
  const uint64_t a = ws.add(mesh_asset("face.obj", 1));
  const uint64_t b = ws.add(mesh_asset("face.obj", 1));
  EXPECT_NE(a, b);
  EXPECT_EQ(ws.find(a)->name, "face.obj");
  EXPECT_EQ(ws.find(b)->name, "face.obj (2)");
  ws.select(b);
  EXPECT_TRUE(ws.remove(b));
  EXPECT_FALSE(ws.selected().has_value());
  EXPECT_EQ(ws.find(b), nullptr);
  const uint64_t c = ws.add(mesh_asset("face.obj", 1));
  EXPECT_NE(c, b) << "ids are never reused";
}

TEST(Workspace, RevisionMovesOnDataChangesOnly) {
  Workspace ws;
  const uint64_t id = ws.add(mesh_asset("m", 10));
  const uint64_t r0 = ws.find(id)->revision;
  ws.set_visible(id, false);
  ws.set_coloring(id, Coloring::Scalar);
  EXPECT_EQ(ws.find(id)->revision, r0) << "display flags need no re-upload";
  ws.set_data(id, triangle(20));
  EXPECT_GT(ws.find(id)->revision, r0);
}

// The Import tab's steps are edits: undo gives back the data before, redo the edit again, a new edit drops
// what was undone, and no more than kMaxUndo are kept.
TEST(Workspace, EditsUndoAndRedo) {
  Workspace ws;
  const uint64_t id = ws.add(mesh_asset("m", 10));
  const Mesh* original = ws.find(id)->mesh();
  auto big = triangle(20), bigger = triangle(30);
  ASSERT_TRUE(ws.apply_edit(id, big, "scale x2"));
  ASSERT_TRUE(ws.apply_edit(id, bigger, "scale x1.5"));
  EXPECT_EQ(ws.find(id)->mesh(), bigger.get());
  EXPECT_EQ(ws.undo(id), std::optional<std::string>("scale x1.5"));
  EXPECT_EQ(ws.find(id)->mesh(), big.get());
  const uint64_t r = ws.find(id)->revision;
  EXPECT_EQ(ws.undo(id), std::optional<std::string>("scale x2"));
  EXPECT_EQ(ws.find(id)->mesh(), original);
  EXPECT_GT(ws.find(id)->revision, r) << "an undo is a change the renderer must see";
  EXPECT_FALSE(ws.undo(id).has_value()) << "nothing left to undo";
  EXPECT_EQ(ws.redo(id), std::optional<std::string>("scale x2"));
  EXPECT_EQ(ws.find(id)->mesh(), big.get());
  ASSERT_TRUE(ws.apply_edit(id, triangle(5), "crop"));
  EXPECT_FALSE(ws.redo(id).has_value()) << "a new edit drops the undone ones";
  for (size_t k = 0; k < Workspace::kMaxUndo + 4; ++k) ws.apply_edit(id, triangle(float(k + 1)), "edit");
  EXPECT_EQ(ws.find(id)->undo.size(), Workspace::kMaxUndo);
  EXPECT_FALSE(ws.apply_edit(id + 100, triangle(1), "none")) << "an unknown asset";
}

TEST(Workspace, ChangingTheFileUnitRescalesByTheRatio) {
  Workspace ws;
  const uint64_t id = ws.add(mesh_asset("m", 100, Unit::Millimetre));  // 100 mm as read under "mm"
  std::shared_ptr<const Mesh> before = std::get<std::shared_ptr<const Mesh>>(ws.find(id)->data);
  const uint64_t r0 = ws.find(id)->revision;
  ASSERT_TRUE(ws.set_file_unit(id, Unit::Centimetre));
  const Asset* a = ws.find(id);
  EXPECT_EQ(a->file_unit, Unit::Centimetre);
  EXPECT_FALSE(a->unit_was_guessed);
  EXPECT_GT(a->revision, r0);
  EXPECT_FLOAT_EQ(a->mesh()->V(1, 0), 1000.0f);
  EXPECT_FLOAT_EQ(before->V(1, 0), 100.0f) << "a job holding the old data must not see it change";
  ASSERT_TRUE(ws.set_file_unit(id, Unit::Metre));
  EXPECT_FLOAT_EQ(ws.find(id)->mesh()->V(1, 0), 100000.0f);
  ASSERT_TRUE(ws.set_file_unit(id, Unit::Millimetre));
  EXPECT_FLOAT_EQ(ws.find(id)->mesh()->V(1, 0), 100.0f);
}

TEST(Workspace, VisibleBoundsSkipHiddenAssets) {
  Workspace ws;
  ws.add(mesh_asset("small", 10));
  const uint64_t big = ws.add(mesh_asset("big", 1000));
  EXPECT_FLOAT_EQ(ws.visible_bounds().max.x(), 1000.0f);
  ws.set_visible(big, false);
  EXPECT_FLOAT_EQ(ws.visible_bounds().max.x(), 10.0f);
}

TEST(Commands, OpenMeshJobAddsTheImportedAsset) {
  const std::string path = std::string(MESHREEL_APP_TEST_DATA_DIR) + "/checker_quad.obj";
  Jobs jobs;
  Workspace ws;
  open_mesh(jobs, path);
  const std::vector<JobReport> reports = test::drain(jobs, ws);
  ASSERT_EQ(reports.size(), 1u);
  ASSERT_EQ(reports[0].state, JobState::Done) << reports[0].message;
  ASSERT_EQ(ws.assets().size(), 1u);
  const Asset& a = ws.assets()[0];
  EXPECT_EQ(a.name, "checker_quad.obj");
  EXPECT_EQ(ws.selected(), a.id);
  EXPECT_EQ(a.source_path, path);
  ASSERT_NE(a.mesh(), nullptr);
  EXPECT_EQ(a.mesh()->num_vertices(), 4);
  EXPECT_EQ(a.mesh()->num_faces(), 2);
  EXPECT_TRUE(a.mesh()->has_uvs());
  EXPECT_EQ(std::filesystem::path(a.mesh()->material.texture_path).filename(), "checker.png");
}

TEST(Commands, OpenMeshJobReportsAMissingFile) {
  Jobs jobs;
  Workspace ws;
  open_mesh(jobs, "/nonexistent/nothing.obj");
  const std::vector<JobReport> reports = test::drain(jobs, ws);
  ASSERT_EQ(reports.size(), 1u);
  EXPECT_EQ(reports[0].state, JobState::Failed);
  EXPECT_NE(reports[0].message.find("nothing.obj"), std::string::npos) << reports[0].message;
  EXPECT_TRUE(ws.empty());
}

}  // namespace
}  // namespace meshreel::app
