#include "meshreel/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "meshreel/point_cloud.h"
#include "meshreel/types.h"

namespace meshreel {
namespace {

Mesh unit_square() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0,  //
      1, 0, 0,     //
      1, 1, 0,     //
      0, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2,  //
      0, 2, 3;
  m.source_polygon_count = 1;
  return m;
}

// A regular-ish tetrahedron with counter-clockwise (outward) faces.
Mesh tetrahedron() {
  Mesh m;
  m.V.resize(4, 3);
  m.V << 0, 0, 0,  //
      1, 0, 0,     //
      0, 1, 0,     //
      0, 0, 1;
  m.F.resize(4, 3);
  m.F << 0, 2, 1,  // z = 0 face, normal -z
      0, 1, 3,     // y = 0 face, normal -y
      0, 3, 2,     // x = 0 face, normal -x
      1, 2, 3;     // slanted face, normal +(1,1,1)
  m.source_polygon_count = 4;
  return m;
}

Mesh cube() {
  Mesh m;
  m.V.resize(8, 3);
  for (int i = 0; i < 8; ++i) m.V.row(i) << float(i & 1), float((i >> 1) & 1), float((i >> 2) & 1);
  // Quads listed counter-clockwise seen from outside, each split into two triangles.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  m.F.resize(12, 3);
  for (int q = 0; q < 6; ++q) {
    m.F.row(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    m.F.row(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  m.source_polygon_count = 6;
  return m;
}

TEST(VertexNormals, FlatSquarePointsUp) {
  const Mesh m = unit_square();
  const MatrixX3f N = vertex_normals(m.V, m.F);
  ASSERT_EQ(N.rows(), 4);
  for (int i = 0; i < 4; ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(N(i, 0), 0.0f, 1e-6f);
    EXPECT_NEAR(N(i, 1), 0.0f, 1e-6f);
    EXPECT_NEAR(N(i, 2), 1.0f, 1e-6f);
  }
}

TEST(VertexNormals, ReversedWindingPointsDown) {
  Mesh m = unit_square();
  for (int f = 0; f < m.F.rows(); ++f) std::swap(m.F(f, 1), m.F(f, 2));
  const MatrixX3f N = vertex_normals(m.V, m.F);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(N(i, 2), -1.0f, 1e-6f) << i;
}

void expect_outward_unit_normals(const Mesh& m) {
  const MatrixX3f N = vertex_normals(m.V, m.F);
  ASSERT_EQ(N.rows(), m.V.rows());
  const Eigen::Vector3f centroid = m.V.colwise().mean().transpose();
  for (int i = 0; i < m.V.rows(); ++i) {
    SCOPED_TRACE(i);
    const Eigen::Vector3f n = N.row(i).transpose();
    const Eigen::Vector3f out = m.V.row(i).transpose() - centroid;
    EXPECT_NEAR(n.norm(), 1.0f, 1e-5f);
    EXPECT_GT(n.dot(out.normalized()), 0.5f);
  }
}

TEST(VertexNormals, TetrahedronPointsOutward) { expect_outward_unit_normals(tetrahedron()); }

TEST(VertexNormals, CubePointsOutwardAlongDiagonals) {
  const Mesh m = cube();
  expect_outward_unit_normals(m);
  // By symmetry each corner's normal is its diagonal direction when every face contributes equally.
  const MatrixX3f N = vertex_normals(m.V, m.F);
  const Eigen::Vector3f n7 = N.row(7).transpose();
  // Corner 7 touches the three faces through x=1, y=1, z=1; triangle split makes the weights unequal but
  // all three components stay positive.
  EXPECT_GT(n7.x(), 0.0f);
  EXPECT_GT(n7.y(), 0.0f);
  EXPECT_GT(n7.z(), 0.0f);
}

TEST(VertexNormals, AreaWeighted) {
  // Vertex 0 is shared by a big triangle in the xy plane (area 8) and a small one in the xz plane (area 0.5).
  MatrixX3f V(5, 3);
  V << 0, 0, 0,  //
      4, 0, 0,   //
      0, 4, 0,   //
      0, 0, 1,   //
      1, 0, 0;
  MatrixX3i F(2, 3);
  F << 0, 1, 2,  // normal +z, area 8
      0, 3, 4;   // normal (0,0,1)x(1,0,0) = (0,1,0): +y, area 0.5
  const MatrixX3f N = vertex_normals(V, F);
  const Eigen::Vector3f expected = Eigen::Vector3f(0.0f, 0.5f, 8.0f).normalized();
  EXPECT_NEAR(N(0, 0), expected.x(), 1e-5f);
  EXPECT_NEAR(N(0, 1), expected.y(), 1e-5f);
  EXPECT_NEAR(N(0, 2), expected.z(), 1e-5f);
}

TEST(VertexNormals, IsolatedVertexGetsPlusZ) {
  Mesh m = tetrahedron();
  m.V.conservativeResize(5, 3);
  m.V.row(4) << 5, 5, 5;
  const MatrixX3f N = vertex_normals(m.V, m.F);
  ASSERT_EQ(N.rows(), 5);
  EXPECT_FLOAT_EQ(N(4, 0), 0.0f);
  EXPECT_FLOAT_EQ(N(4, 1), 0.0f);
  EXPECT_FLOAT_EQ(N(4, 2), 1.0f);
}

TEST(VertexNormals, NoFacesAllPlusZ) {
  MatrixX3f V(2, 3);
  V << 1, 2, 3, 4, 5, 6;
  const MatrixX3f N = vertex_normals(V, MatrixX3i(0, 3));
  ASSERT_EQ(N.rows(), 2);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(Eigen::Vector3f(N.row(i)), Eigen::Vector3f(0, 0, 1));
}

TEST(ValidateMesh, AcceptsValidMeshes) {
  EXPECT_EQ(validate_mesh(unit_square()), "");
  EXPECT_EQ(validate_mesh(cube()), "");
  Mesh points;
  points.V = MatrixX3f::Random(10, 3);
  EXPECT_EQ(validate_mesh(points), "");
  EXPECT_EQ(validate_mesh(Mesh{}), "");
}

TEST(ValidateMesh, AcceptsMeshWithSeparateUvIndices) {
  Mesh m = unit_square();
  m.UV.resize(6, 2);
  m.UV.setZero();
  m.FUV.resize(2, 3);
  m.FUV << 0, 1, 2, 3, 4, 5;
  m.N = vertex_normals(m.V, m.F);
  EXPECT_EQ(validate_mesh(m), "");
}

TEST(ValidateMesh, CatchesFaceIndexPastEnd) {
  Mesh m = unit_square();
  m.F(1, 2) = 4;
  const std::string msg = validate_mesh(m);
  EXPECT_FALSE(msg.empty());
}

TEST(ValidateMesh, CatchesNegativeFaceIndex) {
  Mesh m = unit_square();
  m.F(0, 1) = -1;
  EXPECT_FALSE(validate_mesh(m).empty());
}

TEST(ValidateMesh, CatchesUvIndexOutOfRange) {
  Mesh m = unit_square();
  m.UV.resize(4, 2);
  m.UV.setZero();
  m.FUV.resize(2, 3);
  m.FUV << 0, 1, 2, 0, 2, 4;
  EXPECT_FALSE(validate_mesh(m).empty());
  m.FUV(1, 2) = -2;
  EXPECT_FALSE(validate_mesh(m).empty());
}

TEST(ValidateMesh, CatchesNonFinitePosition) {
  Mesh m = unit_square();
  m.V(2, 1) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_FALSE(validate_mesh(m).empty());
}

TEST(ScaleMesh, ScalesPositionsNotNormals) {
  Mesh m = unit_square();
  m.N = vertex_normals(m.V, m.F);
  const MatrixX3f N0 = m.N;
  scale_mesh(m, 10.0f);
  EXPECT_EQ(Eigen::Vector3f(m.V.row(2)), Eigen::Vector3f(10, 10, 0));
  EXPECT_EQ(Eigen::Vector3f(m.V.row(3)), Eigen::Vector3f(0, 10, 0));
  EXPECT_TRUE(m.N == N0);
}

TEST(BoundingBox, KnownPoints) {
  MatrixX3f P(3, 3);
  P << -1, 2, 3,  //
      4, -5, 6,   //
      0, 0, -7;
  const AlignedBox3 box = bounding_box(P);
  EXPECT_FALSE(box.empty);
  EXPECT_EQ(box.min, Eigen::Vector3f(-1, -5, -7));
  EXPECT_EQ(box.max, Eigen::Vector3f(4, 2, 6));
  EXPECT_EQ(box.size(), Eigen::Vector3f(5, 7, 13));
  EXPECT_EQ(box.center(), Eigen::Vector3f(1.5f, -1.5f, -0.5f));
  EXPECT_FLOAT_EQ(box.largest_extent(), 13.0f);
}

TEST(BoundingBox, EmptyWhenNoPoints) {
  const AlignedBox3 box = bounding_box(MatrixX3f(0, 3));
  EXPECT_TRUE(box.empty);
  EXPECT_EQ(box.size(), Eigen::Vector3f::Zero());
}

TEST(BoundingBox, SinglePointHasZeroSize) {
  MatrixX3f P(1, 3);
  P << 1, 2, 3;
  const AlignedBox3 box = bounding_box(P);
  EXPECT_FALSE(box.empty);
  EXPECT_EQ(box.min, box.max);
  EXPECT_EQ(box.center(), Eigen::Vector3f(1, 2, 3));
}

// Two triangles share the edge 0-2 in space, but the texture is cut along it: the seam.
Mesh seamed_square() {
  Mesh m = unit_square();
  m.UV.resize(6, 2);
  m.UV << 0.0f, 0.0f,  //
      0.5f, 0.0f,      //
      0.5f, 0.5f,      //
      0.6f, 0.6f,      // vertex 0 again, other side of the seam
      0.9f, 0.9f,      // vertex 2 again, other side of the seam
      0.6f, 0.9f;
  m.FUV.resize(2, 3);
  m.FUV << 0, 1, 2,  //
      3, 4, 5;
  return m;
}

void expect_split_keeps_corners(const Mesh& mesh, const SeamSplit& split) {
  ASSERT_EQ(split.F.rows(), mesh.F.rows());
  ASSERT_EQ(split.UV.rows(), static_cast<Eigen::Index>(split.source_vertex.size()));
  for (int f = 0; f < mesh.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      SCOPED_TRACE(testing::Message() << "face " << f << " corner " << c);
      const int s = split.F(f, c);
      ASSERT_GE(s, 0);
      ASSERT_LT(s, static_cast<int>(split.source_vertex.size()));
      EXPECT_EQ(split.source_vertex[s], mesh.F(f, c));
      EXPECT_EQ(Eigen::Vector3f(mesh.V.row(split.source_vertex[s])),
                Eigen::Vector3f(mesh.V.row(mesh.F(f, c))));
      EXPECT_EQ(Eigen::Vector2f(split.UV.row(s)), Eigen::Vector2f(mesh.UV.row(mesh.FUV(f, c))));
    }
  }
}

TEST(SplitSeams, KeepsEveryCornerUvAndPosition) {
  const Mesh m = seamed_square();
  const SeamSplit split = split_seams(m);
  expect_split_keeps_corners(m, split);
  // Vertices 0 and 2 each appear with two UVs: 4 + 2 = 6 split vertices.
  EXPECT_EQ(split.source_vertex.size(), 6u);
}

TEST(SplitSeams, SharedUvsAreNotDuplicated) {
  Mesh m = unit_square();
  m.UV = m.V.leftCols<2>();
  m.FUV = m.F;
  const SeamSplit split = split_seams(m);
  expect_split_keeps_corners(m, split);
  EXPECT_EQ(split.source_vertex.size(), 4u);
}

TEST(SplitSeams, SameVertexSameUvThroughDifferentUvIndicesIsOneVertexOrTwo) {
  // Two UV rows with equal values: whether they merge is up to the implementation, the corners must hold.
  Mesh m = seamed_square();
  m.UV.row(3) = m.UV.row(0);
  expect_split_keeps_corners(m, split_seams(m));
}

TEST(SplitSeams, CubeWithPerFaceUvs) {
  Mesh m = cube();
  m.UV.resize(4, 2);
  m.UV << 0, 0, 1, 0, 1, 1, 0, 1;
  m.FUV.resize(12, 3);
  for (int q = 0; q < 6; ++q) {
    m.FUV.row(2 * q) << 0, 1, 2;
    m.FUV.row(2 * q + 1) << 0, 2, 3;
  }
  const SeamSplit split = split_seams(m);
  expect_split_keeps_corners(m, split);
  std::set<std::pair<int, int>> pairs;
  for (int f = 0; f < 12; ++f)
    for (int c = 0; c < 3; ++c) pairs.insert({m.F(f, c), m.FUV(f, c)});
  EXPECT_EQ(split.source_vertex.size(), pairs.size());
}

TEST(SplitSeams, NoUvsGivesEmptyUvAndValidFaces) {
  const Mesh m = cube();
  const SeamSplit split = split_seams(m);
  EXPECT_EQ(split.UV.rows(), 0);
  ASSERT_EQ(split.F.rows(), m.F.rows());
  for (int f = 0; f < m.F.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      const int s = split.F(f, c);
      ASSERT_GE(s, 0);
      ASSERT_LT(s, static_cast<int>(split.source_vertex.size()));
      EXPECT_EQ(split.source_vertex[s], m.F(f, c));
    }
}

TEST(PointCloud, MeshToCloudCarriesAttributes) {
  Mesh m = tetrahedron();
  m.N = vertex_normals(m.V, m.F);
  m.C = MatrixX3f::Constant(4, 3, 0.5f);
  m.Q = VectorXf::LinSpaced(4, 1.0f, 4.0f);
  const PointCloud pc = to_point_cloud(m);
  EXPECT_EQ(pc.size(), 4);
  EXPECT_TRUE(pc.P == m.V);
  EXPECT_TRUE(pc.N == m.N);
  EXPECT_TRUE(pc.C == m.C);
  ASSERT_TRUE(pc.has_confidence());
  EXPECT_TRUE(pc.confidence == m.Q);
}

TEST(PointCloud, CloudToMeshHasNoFaces) {
  PointCloud pc;
  pc.P = MatrixX3f::Random(7, 3);
  pc.confidence = VectorXf::Constant(7, 2.0f);
  const Mesh m = to_point_mesh(pc);
  EXPECT_EQ(m.num_vertices(), 7);
  EXPECT_EQ(m.num_faces(), 0);
  EXPECT_TRUE(m.V == pc.P);
  EXPECT_FALSE(m.has_normals());
  ASSERT_TRUE(m.has_scalar());
  EXPECT_TRUE(m.Q == pc.confidence);
  EXPECT_EQ(validate_mesh(m), "");
}

}  // namespace
}  // namespace meshreel
