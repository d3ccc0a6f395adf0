// The tree must agree with an O(N) scan. Distances are compared exactly where the tree cannot differ (it
// sums in the same order as the scan) and the chosen index only up to ties, which either answer satisfies.
#include "meshreel/kdtree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <numeric>
#include <random>
#include <set>

#include "meshreel/io/ply.h"

namespace meshreel {
namespace {

float sq_dist(const MatrixX3f& P, int64_t i, const Eigen::Vector3f& q) {
  float d2 = 0.0f;
  for (int c = 0; c < 3; ++c) {
    const float diff = q[c] - P(i, c);
    d2 += diff * diff;
  }
  return d2;
}

MatrixX3f random_points(int64_t n, float extent_mm, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-extent_mm, extent_mm);
  MatrixX3f P(n, 3);
  for (int64_t i = 0; i < n; ++i) P.row(i) << u(rng), u(rng), u(rng);
  return P;
}

// All squared distances, sorted (what any correct k-NN must reproduce position by position).
std::vector<float> sorted_distances(const MatrixX3f& P, const Eigen::Vector3f& q) {
  std::vector<float> d(size_t(P.rows()));
  for (int64_t i = 0; i < P.rows(); ++i) d[size_t(i)] = sq_dist(P, i, q);
  std::sort(d.begin(), d.end());
  return d;
}

std::set<int32_t> brute_radius(const MatrixX3f& P, const Eigen::Vector3f& q, float r) {
  std::set<int32_t> s;
  for (int64_t i = 0; i < P.rows(); ++i)
    if (sq_dist(P, i, q) <= r * r) s.insert(int32_t(i));
  return s;
}

void expect_nearest_matches(const KdTree& tree, const Eigen::Vector3f& q) {
  const Neighbor b = brute_force_nearest(tree.points(), q);
  const Neighbor t = tree.nearest(q);
  ASSERT_GE(t.index, 0);
  EXPECT_EQ(t.squared_distance_mm2, sq_dist(tree.points(), t.index, q));
  EXPECT_EQ(t.squared_distance_mm2, b.squared_distance_mm2) << "tree index " << t.index << ", scan " << b.index;
}

void expect_knn_matches(const KdTree& tree, const Eigen::Vector3f& q, int k) {
  std::vector<int32_t> idx;
  std::vector<float> d2;
  const int found = tree.knn(q, k, idx, d2);
  const std::vector<float> all = sorted_distances(tree.points(), q);
  const int expected = int(std::min<size_t>(size_t(std::max(k, 0)), all.size()));
  ASSERT_EQ(found, expected);
  ASSERT_EQ(idx.size(), size_t(found));
  EXPECT_EQ(std::set<int32_t>(idx.begin(), idx.end()).size(), idx.size()) << "an index repeats";
  for (int j = 0; j < found; ++j) {
    EXPECT_EQ(d2[size_t(j)], sq_dist(tree.points(), idx[size_t(j)], q));
    EXPECT_EQ(d2[size_t(j)], all[size_t(j)]) << "rank " << j;
  }
}

void expect_radius_matches(const KdTree& tree, const Eigen::Vector3f& q, float r) {
  std::vector<Neighbor> out;
  const int found = tree.radius(q, r, out);
  ASSERT_EQ(size_t(found), out.size());
  std::set<int32_t> got;
  for (size_t j = 0; j < out.size(); ++j) {
    got.insert(out[j].index);
    EXPECT_EQ(out[j].squared_distance_mm2, sq_dist(tree.points(), out[j].index, q));
    if (j > 0) {
      EXPECT_LE(out[j - 1].squared_distance_mm2, out[j].squared_distance_mm2) << "not sorted";
    }
  }
  EXPECT_EQ(got, brute_radius(tree.points(), q, r));
}

TEST(KdTree, AgreesWithBruteForceOnRandomClouds) {
  std::mt19937 rng(7);
  for (int64_t n : {1, 2, 9, 10, 11, 100, 2000}) {
    SCOPED_TRACE("N = " + std::to_string(n));
    const KdTree tree(random_points(n, 50.0f, rng));
    ASSERT_EQ(tree.size(), n);
    const MatrixX3f queries = random_points(200, 60.0f, rng);
    for (int64_t i = 0; i < queries.rows(); ++i) {
      const Eigen::Vector3f q = queries.row(i).transpose();
      expect_nearest_matches(tree, q);
      expect_knn_matches(tree, q, 1);
      expect_knn_matches(tree, q, 7);
      expect_radius_matches(tree, q, 8.0f);
    }
  }
}

TEST(KdTree, LeafSizeDoesNotChangeAnswers) {
  std::mt19937 rng(11);
  const MatrixX3f P = random_points(3000, 20.0f, rng);
  const MatrixX3f queries = random_points(100, 25.0f, rng);
  for (int leaf : {1, 3, 10, 64, 5000}) {
    SCOPED_TRACE("leaf_max_size = " + std::to_string(leaf));
    const KdTree tree(P, KdTreeParams{leaf});
    for (int64_t i = 0; i < queries.rows(); ++i) {
      expect_nearest_matches(tree, queries.row(i).transpose());
      expect_knn_matches(tree, queries.row(i).transpose(), 5);
    }
  }
}

TEST(KdTree, EmptyTreeFindsNothing) {
  const KdTree trees[] = {KdTree(), KdTree(MatrixX3f(0, 3))};
  for (const KdTree& tree : trees) {
    EXPECT_TRUE(tree.empty());
    const Neighbor n = tree.nearest(Eigen::Vector3f(1, 2, 3));
    EXPECT_EQ(n.index, -1);
    EXPECT_EQ(n.squared_distance_mm2, std::numeric_limits<float>::infinity());
    std::vector<int32_t> idx{5};
    std::vector<float> d2{1.0f};
    EXPECT_EQ(tree.knn(Eigen::Vector3f::Zero(), 4, idx, d2), 0);
    EXPECT_TRUE(idx.empty());
    EXPECT_TRUE(d2.empty());
    std::vector<Neighbor> out(3);
    EXPECT_EQ(tree.radius(Eigen::Vector3f::Zero(), 1e9f, out), 0);
    EXPECT_TRUE(out.empty());

    const MatrixX3f Q = MatrixX3f::Zero(4, 3);
    Eigen::VectorXi I;
    Eigen::VectorXf D;
    tree.nearest(Q, I, D);
    ASSERT_EQ(I.size(), 4);
    EXPECT_TRUE((I.array() == -1).all());
    EXPECT_TRUE((D.array() == std::numeric_limits<float>::infinity()).all());
    MatrixXiR KI;
    MatrixXfR KD;
    tree.knn(Q, 3, KI, KD);
    EXPECT_EQ(KI.rows(), 4);
    EXPECT_EQ(KI.cols(), 0);
    std::vector<std::vector<Neighbor>> R;
    tree.radius(Q, 1.0f, R);
    ASSERT_EQ(R.size(), 4u);
    EXPECT_TRUE(R[0].empty());
  }
}

TEST(KdTree, KLargerThanNReturnsEveryPoint) {
  std::mt19937 rng(3);
  const KdTree tree(random_points(5, 10.0f, rng));
  std::vector<int32_t> idx;
  std::vector<float> d2;
  EXPECT_EQ(tree.knn(Eigen::Vector3f::Zero(), 50, idx, d2), 5);
  EXPECT_EQ(std::set<int32_t>(idx.begin(), idx.end()), (std::set<int32_t>{0, 1, 2, 3, 4}));
  expect_knn_matches(tree, Eigen::Vector3f(1, -2, 3), 50);
  EXPECT_EQ(tree.knn(Eigen::Vector3f::Zero(), 0, idx, d2), 0);
  EXPECT_EQ(tree.knn(Eigen::Vector3f::Zero(), -3, idx, d2), 0);

  MatrixXiR KI;
  MatrixXfR KD;
  tree.knn(random_points(10, 10.0f, rng), 50, KI, KD);
  EXPECT_EQ(KI.rows(), 10);
  EXPECT_EQ(KI.cols(), 5);
}

TEST(KdTree, DuplicatePoints) {
  std::mt19937 rng(5);
  const MatrixX3f base = random_points(200, 10.0f, rng);
  MatrixX3f P(600, 3);
  P << base, base, base;  // every point three times: rows i, i + 200, i + 400
  const KdTree tree(P);
  for (int64_t i = 0; i < base.rows(); i += 17) {
    const Eigen::Vector3f q = base.row(i).transpose();
    std::vector<int32_t> idx;
    std::vector<float> d2;
    ASSERT_EQ(tree.knn(q, 3, idx, d2), 3);
    EXPECT_EQ(std::set<int32_t>(idx.begin(), idx.end()),
              (std::set<int32_t>{int32_t(i), int32_t(i + 200), int32_t(i + 400)}));
    EXPECT_EQ(d2[2], 0.0f);
    expect_radius_matches(tree, q, 0.0f);  // radius 0 is inclusive: exactly the three copies
    expect_knn_matches(tree, q, 10);
  }

  // A cloud that is one point 1000 times: nothing to split on.
  const KdTree same(MatrixX3f(MatrixX3f::Constant(1000, 3, 2.5f)));
  std::vector<Neighbor> out;
  EXPECT_EQ(same.radius(Eigen::Vector3f::Constant(2.5f), 0.0f, out), 1000);
  expect_knn_matches(same, Eigen::Vector3f(0, 1, 2), 20);
  expect_nearest_matches(same, Eigen::Vector3f(9, 9, 9));
}

TEST(KdTree, RadiusIsInclusiveAtTheBoundary) {
  MatrixX3f P(4, 3);
  P << 3, 4, 0,  // exactly 5 from the origin, in exact float arithmetic
      0, 0, 5,    //
      0, 0, 5.001f,  //
      1, 1, 1;
  const KdTree tree(P);
  std::vector<Neighbor> out;
  ASSERT_EQ(tree.radius(Eigen::Vector3f::Zero(), 5.0f, out), 3);
  EXPECT_EQ(out[0].index, 3);
  EXPECT_EQ(out[1].index, 0);  // ties sorted by index
  EXPECT_EQ(out[2].index, 1);
  EXPECT_EQ(tree.radius(Eigen::Vector3f::Zero(), -1.0f, out), 0);
}

// nearest_within must give the capped nearest whatever the hint: none, the true answer, a poor point or a
// point beyond the cap.
TEST(KdTree, NearestWithinAgreesWithBruteForceForAnyHint) {
  std::mt19937 rng(19);
  const KdTree tree(random_points(2000, 50.0f, rng));
  const MatrixX3f queries = random_points(300, 60.0f, rng);
  std::uniform_int_distribution<int32_t> any(0, int32_t(tree.size()) - 1);
  for (float cap : {0.5f, 3.0f, 8.0f, 1e6f}) {
    SCOPED_TRACE("cap = " + std::to_string(cap));
    for (int64_t i = 0; i < queries.rows(); ++i) {
      const Eigen::Vector3f q = queries.row(i).transpose();
      const Neighbor b = brute_force_nearest(tree.points(), q);
      const bool within = b.squared_distance_mm2 <= cap * cap;
      for (int32_t hint : {int32_t(-1), b.index, any(rng), any(rng)}) {
        const Neighbor t = tree.nearest_within(q, cap, hint);
        if (!within) {
          EXPECT_EQ(t.index, -1) << "hint " << hint;
          continue;
        }
        ASSERT_GE(t.index, 0) << "hint " << hint;
        EXPECT_EQ(t.squared_distance_mm2, sq_dist(tree.points(), t.index, q));
        EXPECT_EQ(t.squared_distance_mm2, b.squared_distance_mm2) << "hint " << hint;
      }
    }
  }
}

TEST(KdTree, NearestWithinIsInclusiveAndRejectsBadInput) {
  MatrixX3f P(2, 3);
  P << 3, 4, 0,  // exactly 5 from the origin
      0, 0, 7;
  const KdTree tree(P);
  EXPECT_EQ(tree.nearest_within(Eigen::Vector3f::Zero(), 5.0f).index, 0);
  EXPECT_EQ(tree.nearest_within(Eigen::Vector3f::Zero(), 5.0f, 1).index, 0);
  EXPECT_EQ(tree.nearest_within(Eigen::Vector3f::Zero(), 4.99f).index, -1);
  EXPECT_EQ(tree.nearest_within(Eigen::Vector3f::Zero(), -1.0f).index, -1);
  EXPECT_EQ(tree.nearest_within(Eigen::Vector3f::Zero(), 10.0f, 99).index, 0);  // an out-of-range hint is ignored
  EXPECT_EQ(KdTree().nearest_within(Eigen::Vector3f::Zero(), 10.0f).index, -1);
}

TEST(KdTree, QueriesFarAway) {
  std::mt19937 rng(13);
  const KdTree tree(random_points(1000, 100.0f, rng));
  for (const Eigen::Vector3f& q : {Eigen::Vector3f(1e7f, 0, 0), Eigen::Vector3f(-3e6f, 2e6f, 5e6f),
                                    Eigen::Vector3f(0, 0, -1e8f), Eigen::Vector3f(1e4f, 1e4f, 1e4f)}) {
    expect_nearest_matches(tree, q);
    expect_knn_matches(tree, q, 8);
    std::vector<Neighbor> out;
    EXPECT_EQ(tree.radius(q, 10.0f, out), 0);
  }
}

TEST(KdTree, BatchAgreesWithSingleQueriesOnAnyThreadCount) {
  std::mt19937 rng(17);
  const KdTree tree(random_points(5000, 30.0f, rng));
  const MatrixX3f Q = random_points(4000, 35.0f, rng);
  for (int threads : {1, 3, 0}) {
    SCOPED_TRACE("threads = " + std::to_string(threads));
    Eigen::VectorXi I;
    Eigen::VectorXf D;
    tree.nearest(Q, I, D, threads);
    MatrixXiR KI;
    MatrixXfR KD;
    tree.knn(Q, 6, KI, KD, threads);
    std::vector<std::vector<Neighbor>> R;
    tree.radius(Q, 3.0f, R, true, threads);
    ASSERT_EQ(I.size(), Q.rows());
    ASSERT_EQ(KI.rows(), Q.rows());
    ASSERT_EQ(KI.cols(), 6);
    ASSERT_EQ(R.size(), size_t(Q.rows()));
    for (int64_t i = 0; i < Q.rows(); i += 7) {
      const Eigen::Vector3f q = Q.row(i).transpose();
      const Neighbor n = tree.nearest(q);
      EXPECT_EQ(I[i], n.index);
      EXPECT_EQ(D[i], n.squared_distance_mm2);
      std::vector<int32_t> idx;
      std::vector<float> d2;
      tree.knn(q, 6, idx, d2);
      for (int j = 0; j < 6; ++j) {
        EXPECT_EQ(KI(i, j), idx[size_t(j)]);
        EXPECT_EQ(KD(i, j), d2[size_t(j)]);
      }
      std::vector<Neighbor> out;
      tree.radius(q, 3.0f, out);
      ASSERT_EQ(R[size_t(i)].size(), out.size());
      for (size_t j = 0; j < out.size(); ++j) EXPECT_EQ(R[size_t(i)][j].index, out[j].index);
    }
  }
}

TEST(KdTree, OwnsItsPointsAndSurvivesMoves) {
  std::mt19937 rng(19);
  MatrixX3f P = random_points(500, 10.0f, rng);
  const MatrixX3f copy = P;
  KdTree a(P);
  P.setZero();  // the caller's matrix is not referenced
  EXPECT_TRUE(a.points().isApprox(copy));
  EXPECT_GT(a.memory_bytes(), size_t(500 * 3 * sizeof(float)));
  KdTree b(std::move(a));
  expect_nearest_matches(b, Eigen::Vector3f(1, 2, 3));
  KdTree c;
  c = std::move(b);
  expect_knn_matches(c, Eigen::Vector3f(-1, 0, 4), 9);
  EXPECT_EQ(a.size(), 0);  // NOLINT(bugprone-use-after-move): a moved-from tree reads as empty
  EXPECT_EQ(a.nearest(Eigen::Vector3f::Zero()).index, -1);
}

TEST(BruteForceNearest, LowestIndexOnTiesAndEmpty) {
  MatrixX3f P(3, 3);
  P << 1, 0, 0, -1, 0, 0, 1, 0, 0;
  const Neighbor n = brute_force_nearest(P, Eigen::Vector3f::Zero());
  EXPECT_EQ(n.index, 0);
  EXPECT_EQ(n.squared_distance_mm2, 1.0f);
  EXPECT_EQ(brute_force_nearest(MatrixX3f(), Eigen::Vector3f::Zero()).index, -1);
}

TEST(KdTree, StanfordBunnyAgreesWithBruteForce) {
  const std::string path = std::string(MESHREEL_SHARED_DATA_DIR) + "/stanford-bunny/bun000.ply";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << "real data absent: " << path << " (see ../shared/data/README.md)";
  Expected<Mesh> mesh = read_ply(path);
  ASSERT_TRUE(mesh.ok()) << mesh.error().message;
  scale_mesh(*mesh, 1000.0);  // the scan is in metres; MeshReel works in mm
  ASSERT_GT(mesh->num_vertices(), 40000);
  const KdTree tree(mesh->V);

  // Queries spread over the scan's bounding box grown by 10%, so most are off the surface, some far.
  const AlignedBox3 box = bounding_box(mesh->V);
  const Eigen::Vector3f lo = box.min - 0.1f * box.size(), hi = box.max + 0.1f * box.size();
  std::mt19937 rng(23);
  MatrixX3f Q(500, 3);
  for (int64_t i = 0; i < Q.rows(); ++i)
    for (int c = 0; c < 3; ++c) Q(i, c) = std::uniform_real_distribution<float>(lo[c], hi[c])(rng);
  Eigen::VectorXi I;
  Eigen::VectorXf D;
  tree.nearest(Q, I, D);
  for (int64_t i = 0; i < Q.rows(); ++i) {
    const Eigen::Vector3f q = Q.row(i).transpose();
    const Neighbor b = brute_force_nearest(mesh->V, q);
    ASSERT_EQ(D[i], b.squared_distance_mm2) << "query " << i;
    EXPECT_EQ(D[i], sq_dist(mesh->V, I[i], q));
    if (i % 10 == 0) {
      expect_knn_matches(tree, q, 10);
      expect_radius_matches(tree, mesh->V.row(I[i]).transpose(), 2.0f);  // a 2 mm patch on the surface
    }
  }
}

}  // namespace
}  // namespace meshreel
