#include "meshreel/hole_filling.h"

#include <gtest/gtest.h>

#include "meshreel/boundary_loops.h"
#include "test_shapes.h"

using namespace meshreel;

namespace {

double mesh_area(const Mesh& m) {
  double a = 0.0;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const Eigen::Vector3d p0 = m.V.row(m.F(f, 0)).cast<double>(), p1 = m.V.row(m.F(f, 1)).cast<double>(),
                          p2 = m.V.row(m.F(f, 2)).cast<double>();
    a += 0.5 * (p1 - p0).cross(p2 - p0).norm();
  }
  return a;
}

// A flat grid in z = 0 of side x side quads (1 mm), with the quads in [lo, hi) x [lo, hi) left out.
Mesh grid_with_hole(int side, int lo, int hi) {
  Mesh m;
  m.V.resize((side + 1) * (side + 1), 3);
  for (int y = 0; y <= side; ++y) {
    for (int x = 0; x <= side; ++x) m.V.row(y * (side + 1) + x) = Eigen::RowVector3f(float(x), float(y), 0.0f);
  }
  std::vector<Eigen::RowVector3i> f;
  for (int y = 0; y < side; ++y) {
    for (int x = 0; x < side; ++x) {
      if (x >= lo && x < hi && y >= lo && y < hi) continue;
      const int a = y * (side + 1) + x, b = a + 1, c = a + side + 2, d = a + side + 1;
      f.emplace_back(a, b, c);
      f.emplace_back(a, c, d);
    }
  }
  m.F.resize(Eigen::Index(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) = f[i];
  return m;
}

}  // namespace

TEST(BoundaryLoops, FindsHolesWithSizes) {
  const Mesh closed = test::icosphere(50.0, 3);
  EXPECT_TRUE(boundary_loops(closed.V, closed.F).empty());
  EXPECT_EQ(count_boundary_edges(closed.F), 0);
  const Mesh open = test::cut_cap(test::cut_cap(closed, {0, 0, 1}, 0.35), {1, 0, 0}, 0.6);
  const auto loops = boundary_loops(open.V, open.F);
  ASSERT_EQ(loops.size(), 2u);
  int64_t edges = 0;
  for (const auto& l : loops) {
    edges += l.num_edges();
    EXPECT_GT(l.perimeter_mm, 0.0);
  }
  EXPECT_EQ(edges, count_boundary_edges(open.F));

  const Mesh g = grid_with_hole(10, 4, 6);
  const auto gl = boundary_loops(g.V, g.F);
  ASSERT_EQ(gl.size(), 2u);  // the outer rim and the 2x2 hole
  std::vector<int64_t> sizes = {gl[0].num_edges(), gl[1].num_edges()};
  std::sort(sizes.begin(), sizes.end());
  EXPECT_EQ(sizes[0], 8);
  EXPECT_EQ(sizes[1], 40);
}

TEST(HoleFilling, MakesAnOpenSphereWatertight) {
  const double R = 50.0;
  const Mesh closed = test::icosphere(R, 4);
  Mesh open = test::cut_cap(test::cut_cap(closed, {0, 0, 1}, 0.45), {0.3, 1, 0}, 0.3);
  ASSERT_GT(count_boundary_edges(open.F), 0);
  const HoleFillResult r = fill_holes(open);
  EXPECT_EQ(r.holes_found, 2);
  EXPECT_EQ(r.holes_filled, 2);
  EXPECT_TRUE(r.fairing_converged);
  EXPECT_GT(r.added_vertices, 20);
  EXPECT_EQ(count_boundary_edges(open.F), 0);
  EXPECT_EQ(count_nonmanifold_edges(open.F), 0);
  EXPECT_TRUE(validate_mesh(open).empty()) << validate_mesh(open);
  // The thin-plate patch follows the sphere: new vertices stay close to it, area close to the sphere's.
  double worst = 0.0;
  for (Eigen::Index i = closed.V.rows(); i < open.V.rows(); ++i) {
    worst = std::max(worst, std::abs(double(open.V.row(i).norm()) - R));
  }
  EXPECT_LT(worst, 0.05 * R);
  EXPECT_NEAR(mesh_area(open), mesh_area(closed), 0.02 * mesh_area(closed));
  // Refinement matches the rim's density: new edges are about as long as the old ones.
  EXPECT_GT(double(r.added_faces), 0.5 * double(closed.F.rows() - test::cut_cap(test::cut_cap(closed, {0, 0, 1}, 0.45), {0.3, 1, 0}, 0.3).F.rows()));
}

TEST(HoleFilling, FlatHoleStaysFlatAndSkipsLargeLoops) {
  Mesh g = grid_with_hole(20, 6, 14);  // an 8x8 hole (32 rim edges); the outer rim has 80 edges
  HoleFillParams p;
  p.max_hole_edges = 50;
  const HoleFillResult r = fill_holes(g, p);
  EXPECT_EQ(r.holes_found, 2);
  EXPECT_EQ(r.holes_filled, 1);
  EXPECT_EQ(r.holes_skipped, 1);
  EXPECT_GT(r.added_vertices, 10);
  const auto loops = boundary_loops(g.V, g.F);
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_EQ(loops[0].num_edges(), 80);
  EXPECT_EQ(count_nonmanifold_edges(g.F), 0);
  for (Eigen::Index i = 0; i < g.V.rows(); ++i) EXPECT_NEAR(g.V(i, 2), 0.0f, 1e-4f);
  double area = 0.0;
  for (Eigen::Index f = 0; f < g.F.rows(); ++f) {
    const Eigen::Vector3f a = g.V.row(g.F(f, 0)), b = g.V.row(g.F(f, 1)), c = g.V.row(g.F(f, 2));
    const float z = (b - a).cross(c - a).z();
    EXPECT_GT(z, 0.0f) << "face " << f << " flipped";
    area += 0.5 * double(z);
  }
  EXPECT_NEAR(area, 400.0, 1e-3);
}

TEST(HoleFilling, TriangulationOnlyAndAttributes) {
  Mesh m = test::cut_cap(test::icosphere(30.0, 3), {0, 0, 1}, 0.5);
  m.C = MatrixX3f::Constant(m.V.rows(), 3, 0.5f);
  m.Q = VectorXf::Constant(m.V.rows(), 2.0f);
  m.N = vertex_normals(m.V, m.F);
  HoleFillParams p;
  p.refine = false;
  const HoleFillResult r = fill_holes(m, p);
  EXPECT_EQ(r.holes_filled, 1);
  EXPECT_EQ(r.added_vertices, 0);
  EXPECT_EQ(count_boundary_edges(m.F), 0);
  EXPECT_TRUE(validate_mesh(m).empty());
  // An n-gon needs n - 2 triangles.
  EXPECT_EQ(r.added_faces, r.holes[0].boundary_edges - 2);

  Mesh m2 = test::cut_cap(test::icosphere(30.0, 3), {0, 0, 1}, 0.5);
  m2.C = MatrixX3f::Constant(m2.V.rows(), 3, 0.5f);
  m2.Q = VectorXf::Constant(m2.V.rows(), 2.0f);
  const HoleFillResult r2 = fill_holes(m2);
  ASSERT_GT(r2.added_vertices, 0);
  EXPECT_TRUE(m2.has_colors());
  EXPECT_TRUE(m2.has_scalar());
  EXPECT_FLOAT_EQ(m2.Q(m2.V.rows() - 1), 2.0f);
}
