// k-d tree benchmark: meshreel::KdTree (nanoflann) against FLANN's exact KDTreeSingleIndex and its
// approximate randomized KDTreeIndex(4) with checks = 32, single thread. Not a test: run by scripts/bench,
// which pastes the markdown it prints into docs/benchmarks.md. FLANN columns appear only when the build
// found FLANN (MESHREEL_HAVE_FLANN).
//
//   meshreel_kdtree_bench [--data DIR] [--queries N] [--reps R]
#include <malloc.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "meshreel/io/ply.h"
#include "meshreel/kdtree.h"

#ifdef MESHREEL_HAVE_FLANN
#include <flann/flann.hpp>
#endif

using meshreel::MatrixX3f;

namespace {

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Median of `reps` runs: robust to the other engineers' builds sharing these cores.
double median_ms(int reps, const std::function<void()>& fn) {
  std::vector<double> t;
  for (int r = 0; r < reps; ++r) {
    const double t0 = now_ms();
    fn();
    t.push_back(now_ms() - t0);
  }
  std::sort(t.begin(), t.end());
  return t[t.size() / 2];
}

// Resident set size now (not the peak: the peak only ever grows, so it cannot show a second structure).
double rss_mb() {
  long pages = 0, resident = 0;
  std::ifstream statm("/proc/self/statm");
  statm >> pages >> resident;
  return double(resident) * double(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

// Memory the structure keeps, measured as the RSS it adds; malloc_trim first so freed pages of an earlier
// structure are not reused invisibly.
template <class Build>
double rss_delta_mb(const Build& build) {
  malloc_trim(0);
  const double before = rss_mb();
  auto keep = build();
  const double after = rss_mb();
  (void)keep;
  return after - before;
}

struct Dataset {
  std::string name;
  MatrixX3f points;
  MatrixX3f queries;
};

MatrixX3f sample_rows(const MatrixX3f& P, int64_t n, std::mt19937& rng) {
  std::vector<int64_t> idx(size_t(P.rows()));
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = int64_t(i);
  std::shuffle(idx.begin(), idx.end(), rng);
  n = std::min<int64_t>(n, P.rows());
  MatrixX3f Q(n, 3);
  for (int64_t i = 0; i < n; ++i) Q.row(i) = P.row(idx[size_t(i)]);
  return Q;
}

// A noisy sphere of radius 100 mm: a closed surface sampled like a scan (points on a 2-manifold, not a
// volume), with queries 2 mm off it as ICP's are before convergence.
Dataset synthetic(int64_t n, int64_t nq, std::mt19937& rng) {
  std::normal_distribution<float> g(0.0f, 1.0f);
  auto on_sphere = [&](int64_t count, float noise_mm) {
    MatrixX3f P(count, 3);
    for (int64_t i = 0; i < count; ++i) {
      Eigen::Vector3f d(g(rng), g(rng), g(rng));
      d.normalize();
      P.row(i) = (d * (100.0f + noise_mm * g(rng))).transpose();
    }
    return P;
  };
  Dataset d;
  d.name = "sphere " + std::to_string(n / 1000) + "k";
  d.points = on_sphere(n, 0.5f);
  d.queries = on_sphere(nq, 2.0f);
  return d;
}

bool load_bunny(const std::string& dir, int64_t nq, std::mt19937& rng, Dataset& out) {
  auto a = meshreel::read_ply(dir + "/stanford-bunny/bun000.ply");
  auto b = meshreel::read_ply(dir + "/stanford-bunny/bun045.ply");
  std::ifstream tf(dir + "/stanford-bunny/T_bun000_from_bun045.txt");
  if (!a || !b || !tf) return false;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  std::string line;
  int row = 0;
  while (row < 4 && std::getline(tf, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::sscanf(line.c_str(), "%lf %lf %lf %lf", &T(row, 0), &T(row, 1), &T(row, 2), &T(row, 3));
    ++row;
  }
  if (row != 4) return false;
  // Both scans to mm; the queries are the second scan placed in the first one's frame by the ground-truth
  // transform, i.e. the correspondences ICP looks up at convergence.
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
  MatrixX3f Q = ((b->V * R.transpose()).rowwise() + t.transpose()) * 1000.0f;
  out.name = "bunny bun000 (" + std::to_string(a->V.rows()) + " pts)";
  out.points = a->V * 1000.0f;
  out.queries = sample_rows(Q, nq, rng);
  return true;
}

struct Row {
  std::string dataset, method;
  double build_ms = 0, nn1_ms = 0, nn10_ms = 0, struct_mb = 0, rss_mb = 0;
  double recall1 = 1, recall10 = 1;
  bool exact = true;
};

// Exact answers (from the tested KdTree) to score approximate searches against. Counting a returned
// neighbour as correct when its distance is within the exact k-th distance keeps ties from counting as misses.
struct Truth {
  Eigen::VectorXf d1;
  meshreel::MatrixXfR d10;
};

constexpr double kMB = 1024.0 * 1024.0;

Row bench_kdtree(const Dataset& d, int reps, Truth& truth) {
  Row r{d.name, "nanoflann (meshreel::KdTree)"};
  r.build_ms = median_ms(reps, [&] { meshreel::KdTree t(d.points); });
  r.rss_mb = rss_delta_mb([&] { return std::make_unique<meshreel::KdTree>(d.points); });
  const meshreel::KdTree tree(d.points);
  // Everything but the as-given copy that points() returns: nodes, permutation, leaf-ordered points.
  r.struct_mb = double(tree.memory_bytes() - size_t(d.points.size()) * sizeof(float)) / kMB;
  Eigen::VectorXi i1;
  meshreel::MatrixXiR i10;
  r.nn1_ms = median_ms(reps, [&] { tree.nearest(d.queries, i1, truth.d1); });
  r.nn10_ms = median_ms(reps, [&] { tree.knn(d.queries, 10, i10, truth.d10); });
  return r;
}

#ifdef MESHREEL_HAVE_FLANN
Row bench_flann(const Dataset& d, int reps, const Truth& truth, bool randomized) {
  using Index = flann::Index<flann::L2_Simple<float>>;
  Row r{d.name, randomized ? "FLANN KDTreeIndex(4), checks=32" : "FLANN KDTreeSingleIndex(leaf 10)"};
  r.exact = !randomized;
  // FLANN's Matrix is a non-owning view; const_cast because its constructor takes T*, it does not write.
  const flann::Matrix<float> data(const_cast<float*>(d.points.data()), size_t(d.points.rows()), 3);
  const flann::Matrix<float> queries(const_cast<float*>(d.queries.data()), size_t(d.queries.rows()), 3);
  const flann::IndexParams params =
      randomized ? flann::IndexParams(flann::KDTreeIndexParams(4)) : flann::IndexParams(flann::KDTreeSingleIndexParams(10));
  auto build = [&] {
    flann::seed_random(42);
    auto index = std::make_unique<Index>(data, params);
    index->buildIndex();
    return index;
  };
  r.build_ms = median_ms(reps, [&] { build(); });
  r.rss_mb = rss_delta_mb(build);
  const auto index = build();
  // usedMemory() counts nodes and permutation only; the exact index (reorder = true) also keeps a
  // leaf-ordered copy of the points, added here so the column compares like with like.
  r.struct_mb = double(size_t(index->usedMemory()) + (randomized ? 0 : size_t(d.points.size()) * sizeof(float))) / kMB;
  // Exact: unlimited checks (FLANN's single index ignores checks anyway); approximate: 32 leaf checks.
  flann::SearchParams sp(randomized ? 32 : flann::FLANN_CHECKS_UNLIMITED);
  sp.cores = 1;
  const size_t nq = size_t(d.queries.rows());
  std::vector<size_t> i1(nq), i10(nq * 10);
  std::vector<float> d1(nq), d10(nq * 10);
  flann::Matrix<size_t> I1(i1.data(), nq, 1), I10(i10.data(), nq, 10);
  flann::Matrix<float> D1(d1.data(), nq, 1), D10(d10.data(), nq, 10);
  r.nn1_ms = median_ms(reps, [&] { index->knnSearch(queries, I1, D1, 1, sp); });
  r.nn10_ms = median_ms(reps, [&] { index->knnSearch(queries, I10, D10, 10, sp); });
  size_t hit1 = 0, hit10 = 0;
  for (size_t q = 0; q < nq; ++q) {
    hit1 += d1[q] <= truth.d1[int64_t(q)];
    for (size_t j = 0; j < 10; ++j) hit10 += d10[q * 10 + j] <= truth.d10(int64_t(q), 9);
  }
  r.recall1 = double(hit1) / double(nq);
  r.recall10 = double(hit10) / double(nq * 10);
  return r;
}
#endif

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir = MESHREEL_SHARED_DATA_DIR;
  int64_t nq = 10000;
  int reps = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (!std::strcmp(argv[i], "--data")) data_dir = argv[i + 1];
    else if (!std::strcmp(argv[i], "--queries")) nq = std::atoll(argv[i + 1]);
    else if (!std::strcmp(argv[i], "--reps")) reps = std::atoi(argv[i + 1]);
  }

  std::mt19937 rng(1);
  std::vector<Dataset> sets;
  Dataset bunny;
  const bool have_bunny = load_bunny(data_dir, nq, rng, bunny);
  if (have_bunny) sets.push_back(std::move(bunny));
  sets.push_back(synthetic(100000, nq, rng));
  sets.push_back(synthetic(300000, nq, rng));

  std::vector<Row> rows;
  for (const Dataset& d : sets) {
    Truth truth;
    rows.push_back(bench_kdtree(d, reps, truth));
#ifdef MESHREEL_HAVE_FLANN
    rows.push_back(bench_flann(d, reps, truth, false));
    rows.push_back(bench_flann(d, reps, truth, true));
#endif
  }

  std::printf("Single thread, %lld queries per search, median of %d runs. Queries: bunny = bun045 mapped into "
              "bun000's frame by the ground-truth transform (sampled); sphere = radius 100 mm, points with 0.5 mm "
              "noise, queries 2 mm off the surface. Structure = nodes, permutation and leaf-ordered copy of the "
              "points (meshreel::KdTree also keeps the points as given, 12 B/point, not counted); RSS delta = "
              "resident memory added by building one, input copies included.\n\n",
              (long long)nq, reps);
  if (!have_bunny) std::printf("Bunny rows skipped: %s/stanford-bunny not found.\n\n", data_dir.c_str());
#ifndef MESHREEL_HAVE_FLANN
  std::printf("FLANN rows skipped: FLANN was not found when this benchmark was configured (pkg-config flann).\n\n");
#endif
  std::printf("| data | method | build ms | 1-NN ms / %lldk q | 10-NN ms / %lldk q | structure MB | RSS delta MB | "
              "recall@1 | recall@10 |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n",
              (long long)nq / 1000, (long long)nq / 1000);
  for (const Row& r : rows) {
    std::printf("| %s | %s | %.1f | %.1f | %.1f | %.2f | %.1f | %.4f | %.4f |\n", r.dataset.c_str(), r.method.c_str(),
                r.build_ms, r.nn1_ms, r.nn10_ms, r.struct_mb, r.rss_mb, r.recall1, r.recall10);
  }
#ifdef MESHREEL_HAVE_FLANN
  std::printf("\nRatios nanoflann / FLANN exact (below 1: nanoflann is faster or smaller), and nanoflann / FLANN "
              "randomized (which is approximate: see its recall).\n\n"
              "| data | build | 1-NN | 10-NN | structure | build vs rand. | 1-NN vs rand. | 10-NN vs rand. |\n"
              "|---|---:|---:|---:|---:|---:|---:|---:|\n");
  for (size_t i = 0; i + 2 < rows.size(); i += 3) {
    const Row &n = rows[i], &f = rows[i + 1], &a = rows[i + 2];
    std::printf("| %s | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |\n", n.dataset.c_str(), n.build_ms / f.build_ms,
                n.nn1_ms / f.nn1_ms, n.nn10_ms / f.nn10_ms, n.struct_mb / f.struct_mb, n.build_ms / a.build_ms,
                n.nn1_ms / a.nn1_ms, n.nn10_ms / a.nn10_ms);
  }
#endif
  return 0;
}
