#include "meshreel/pca_codec.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "compression/synthetic.h"
#include "meshreel/ict_sequence.h"

namespace meshreel {
namespace {

TEST(PcaCodec, AllComponentsReproduceTheInputToFloatPrecision) {
  const Animation a = test::rank_k_animation(12, 20, 40);  // 60 rows, 169 vertices: full rank
  PcaParams p;
  p.components = 60;
  auto r = pca_compress(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->pca.num_components(), 60);
  EXPECT_LT(r->error.max_mm, 1e-4);  // positions are ~30 mm: a few float ulps
}

TEST(PcaCodec, RankKAnimationIsExactWithKComponents) {
  const Animation a = test::rank_k_animation(20, 60, 5);
  PcaParams p;
  p.components = 5;
  auto r = pca_compress(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  // rank_k_animation's fields are not zero-mean: the centroid removal leaves rank <= 5 anyway.
  EXPECT_LT(r->error.max_mm, 1e-3);
  EXPECT_LT(r->error.kg_percent, 1e-3);
  p.components = 4;
  auto r4 = pca_compress(a, p);
  ASSERT_TRUE(r4.ok());
  EXPECT_GT(r4->error.max_mm, 1e-2);
}

TEST(PcaCodec, TallMatrixUsesTheVertexGram) {
  // More rows (3F) than vertices: the V x V Gram path.
  const Animation a = test::rank_k_animation(4, 50, 3);
  PcaParams p;
  p.components = 3;
  auto r = pca_compress(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->error.max_mm, 1e-3);
}

TEST(PcaCodec, RandomizedPathMatchesOnLowRank) {
  const Animation a = test::rank_k_animation(20, 60, 6);
  PcaParams p;
  p.components = 6;
  p.max_gram_size = 50;  // force the randomized SVD
  p.randomized_rank = 10;
  auto r = pca_compress(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->randomized);
  EXPECT_LT(r->error.max_mm, 1e-3);
}

TEST(PcaCodec, ComponentsForMaxErrorIsTheSmallestCountMeetingTheBound) {
  const Animation a = test::rank_k_animation(20, 60, 6);
  auto truncated = [&](int k) {
    PcaParams p;
    p.components = k;
    return pca_compress(a, p);
  };
  auto all = truncated(6), two = truncated(2), three = truncated(3);
  ASSERT_TRUE(all.ok() && two.ok() && three.ok());
  ASSERT_GT(two->error.max_mm, three->error.max_mm);
  const MatrixXfR D = trajectory_matrix(a);
  EXPECT_EQ(components_for_max_error(D, all->pca, 0.5 * (two->error.max_mm + three->error.max_mm)), 3);
  EXPECT_EQ(components_for_max_error(D, all->pca, 1e9), 0);
  EXPECT_EQ(components_for_max_error(D, all->pca, 1e-9), -1);  // float noise stays above it
}

TEST(PcaCodec, KgBoundIsMet) {
  const Animation a = test::rank_k_animation(16, 40, 8);
  PcaParams p;
  p.kg_percent = 1.0;
  auto r = pca_compress(a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LE(r->error.kg_percent, 1.0 + 1e-6);
  EXPECT_TRUE(r->bound_met);
}

TEST(PcaCodec, RejectsMissingBound) {
  const Animation a = test::rank_k_animation(4, 4, 1);
  EXPECT_FALSE(pca_compress(a, PcaParams{}).ok());
  EXPECT_FALSE(pca_compress(Animation{}, PcaParams{}).ok());
}

TEST(PcaCodec, ErrorBoundSearchMeetsItsBoundOnRealData) {
  const std::string dir = test::shared_data("ict-facekit");
  if (!std::filesystem::exists(dir + "/ict_expressions_f32.bin")) GTEST_SKIP() << "no ICT FaceKit data in " << dir;
  IctSequenceParams sp;
  sp.frames = 60;
  auto a = make_ict_sequence(dir, sp);
  ASSERT_TRUE(a.ok()) << a.error().message;
  PcaParams p;
  p.max_error_mm = 0.5;
  auto r = pca_compress(*a, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_TRUE(r->bound_met);
  EXPECT_LE(r->error.max_mm, 0.5);
  // The search returns the smallest count: one fewer must break the bound.
  PcaParams q;
  q.components = int(r->pca.num_components()) - 1;
  auto r2 = pca_compress(*a, q);
  ASSERT_TRUE(r2.ok());
  EXPECT_GT(r2->error.max_mm, 0.5);
}

}  // namespace
}  // namespace meshreel
