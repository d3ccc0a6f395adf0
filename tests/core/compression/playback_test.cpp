#include "meshreel/playback.h"

#include <gtest/gtest.h>

#include "compression/synthetic.h"

namespace meshreel {
namespace {

TEST(Playback, NormalsOfAKnownMesh) {
  // A unit tetrahedron corner: the apex vertex normal is the normalised sum of the area-weighted faces.
  MatrixX3f V(4, 3);
  V << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  MatrixX3i F(3, 3);
  F << 0, 2, 1,  // z = 0 plane, normal -z
      0, 1, 3,   // y = 0 plane, normal -y
      0, 3, 2;   // x = 0 plane, normal -x
  const MatrixX3f N = vertex_normals(V, F);
  const float s = 1.0f / std::sqrt(3.0f);
  EXPECT_NEAR(N(0, 0), -s, 1e-6);
  EXPECT_NEAR(N(0, 1), -s, 1e-6);
  EXPECT_NEAR(N(0, 2), -s, 1e-6);
  // Vertex 1 lies on the z=0 and y=0 faces only.
  EXPECT_NEAR(N(1, 0), 0.0f, 1e-6);
  EXPECT_NEAR(N(1, 1), -std::sqrt(0.5f), 1e-6);
  EXPECT_NEAR(N(1, 2), -std::sqrt(0.5f), 1e-6);
  // A flat grid has +z normals everywhere.
  const Mesh g = test::grid_mesh(4);
  const MatrixX3f Ng = vertex_normals(g.V, g.F);
  for (Eigen::Index i = 0; i < Ng.rows(); ++i) EXPECT_NEAR(Ng(i, 2), 1.0f, 1e-6);
}

TEST(Playback, SeamSplitKeepsEveryTrianglesUvs) {
  Mesh m = test::grid_mesh(3);
  // Make a seam: the right column of triangles uses a second copy of its UVs, shifted.
  const Eigen::Index base = m.UV.rows();
  m.UV.conservativeResize(2 * base, 2);
  m.UV.bottomRows(base) = m.UV.topRows(base).array() + 0.5f;
  for (Eigen::Index f = 0; f < m.F.rows(); f += 3) m.FUV.row(f) = m.FUV.row(f).array() + int(base);
  const SeamSplit s = split_seams(m);
  EXPECT_GT(s.source_vertex.size(), size_t(m.V.rows()));
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(s.source_vertex[size_t(s.F(f, c))], m.F(f, c));
      EXPECT_EQ(s.UV.row(s.F(f, c)), m.UV.row(m.FUV(f, c)));
    }
  }
}

TEST(Playback, DecoderMatchesTheReconstruction) {
  const Animation a = test::rank_k_animation(8, 12, 3);
  PcaParams p;
  p.components = 3;
  auto r = pca_compress(a, p);
  ASSERT_TRUE(r.ok());
  const CompressedAnimation c = make_compressed(a, r->pca);
  PlaybackDecoder dec(c);
  const MatrixXfR D = pca_reconstruct(c.pca);
  MatrixX3f V, P, N;
  for (int64_t f = 0; f < dec.num_frames(); ++f) {
    dec.decode_positions(f, V);
    EXPECT_LT((V - frame_of(D, f)).cwiseAbs().maxCoeff(), 1e-4);
    EXPECT_LT((V - a.frames[size_t(f)]).cwiseAbs().maxCoeff(), 1e-3);
    dec.decode_split(f, P, N);
    EXPECT_EQ(P.rows(), Eigen::Index(dec.split().source_vertex.size()));
  }
}

}  // namespace
}  // namespace meshreel
