// Normal estimation and consistent orientation.
//   H. Hoppe, T. DeRose, T. Duchamp, J. McDonald, W. Stuetzle, "Surface reconstruction from unorganized
//   points", SIGGRAPH 1992: tangent planes by PCA of the k nearest neighbours, orientation propagated along a
//   minimum spanning tree of the Riemannian (k-NN) graph with edge cost 1 - |n_i . n_j|.
// Here the tree is rooted at the point nearest the sensor, whose normal is made to face it, so the whole
// connected surface ends up facing the sensor where the sensor can see it.
#include "meshreel/normal_estimation.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <numeric>
#include <queue>

#include "meshreel/kdtree.h"

namespace meshreel {

NormalResult estimate_normals(const MatrixX3f& P, const NormalParams& params, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  NormalResult r;
  const Eigen::Index n = P.rows();
  r.N.resize(n, 3);
  if (n == 0) return r;
  const size_t k = size_t(std::max(3, params.k_neighbours));
  // 16-point leaves: for these k >= 12 queries they ran 5-10% faster than KdTree's default of 10 (300k points
  // of a depth patch, build included), and answers differ only in ties between equidistant neighbours.
  // KdTree's default leaves, as every other search here. 16-point leaves answer these k-NN queries 5-10%
  // faster, but break ties between equidistant neighbours differently, and a scanner's quantised points are
  // full of ties: that moved the bunny ICP results in docs/benchmarks.md.
  const KdTree index(P);

  const bool build_graph = params.orientation == NormalOrientation::ConsistentFromViewpoint;
  std::vector<uint32_t> graph;  // n x k neighbour lists (k-NN graph), only for propagation
  if (build_graph) graph.assign(size_t(n) * k, UINT32_MAX);

  std::vector<int32_t> idx;
  std::vector<float> d2;
  for (Eigen::Index i = 0; i < n; ++i) {
    if ((i & 8191) == 0 && !report(progress, 0.7 * double(i) / double(n), "normals: plane fits")) {
      r.cancelled = true;
      return r;
    }
    index.knn(P.row(i).transpose(), int(k), idx, d2);
    if (build_graph) std::copy(idx.begin(), idx.end(), graph.begin() + ptrdiff_t(size_t(i) * k));
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int32_t j : idx) c += P.row(j).cast<double>().transpose();
    c /= double(idx.size());
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (int32_t j : idx) {
      const Eigen::Vector3d d = P.row(j).cast<double>().transpose() - c;
      cov += d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    // Rank < 2 means the neighbours are one point or collinear: no plane.
    const Eigen::Vector3d ev = es.eigenvalues();
    if (idx.size() < 3 || ev(1) <= 1e-12 * std::max(ev(2), 1e-300)) {
      ++r.degenerate;
      r.N.row(i) = Eigen::RowVector3f(0.0f, 0.0f, 1.0f);
    } else {
      r.N.row(i) = es.eigenvectors().col(0).normalized().cast<float>().transpose();
    }
  }

  const Eigen::RowVector3f view = params.viewpoint_mm.cast<float>().transpose();
  auto faces_view = [&](Eigen::Index i) { return r.N.row(i).dot(view - P.row(i)) >= 0.0f; };

  if (params.orientation == NormalOrientation::TowardsViewpoint) {
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!faces_view(i)) r.N.row(i) *= -1.0f;
    }
  } else if (params.orientation == NormalOrientation::AwayFromCentroid) {
    // In double: the centroid of a few hundred thousand float points, and the sign test for points near it.
    const Eigen::Vector3d centroid = P.cast<double>().colwise().mean().transpose();
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Vector3d away = P.row(i).cast<double>().transpose() - centroid;
      if (r.N.row(i).cast<double>().dot(away) < 0.0) r.N.row(i) *= -1.0f;
    }
  } else if (build_graph) {
    // Symmetrise the k-NN graph so the tree can cross between neighbourhoods that are not mutual.
    std::vector<std::vector<uint32_t>> adj(static_cast<size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) {
      for (size_t a = 0; a < k; ++a) {
        const uint32_t j = graph[size_t(i) * k + a];
        if (j == UINT32_MAX || j == uint32_t(i)) continue;
        adj[size_t(i)].push_back(j);
        adj[j].push_back(uint32_t(i));
      }
    }
    graph.clear();
    graph.shrink_to_fit();
    std::vector<uint32_t> order(static_cast<size_t>(n));
    std::iota(order.begin(), order.end(), 0u);
    std::vector<float> dist_view(static_cast<size_t>(n));
    for (Eigen::Index i = 0; i < n; ++i) dist_view[size_t(i)] = (P.row(i) - view).squaredNorm();
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) { return dist_view[a] < dist_view[b]; });

    std::vector<char> done(static_cast<size_t>(n), 0);
    using Item = std::pair<float, std::pair<uint32_t, uint32_t>>;  // cost, (from, to)
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    int64_t visited = 0;
    for (uint32_t root : order) {
      if (done[root]) continue;
      ++r.components;
      if (!faces_view(root)) r.N.row(root) *= -1.0f;
      done[root] = 1;
      ++visited;
      auto push_edges = [&](uint32_t i) {
        for (uint32_t j : adj[i]) {
          if (!done[j]) heap.push({1.0f - std::abs(r.N.row(i).dot(r.N.row(j))), {i, j}});
        }
      };
      push_edges(root);
      while (!heap.empty()) {
        const auto [cost, e] = heap.top();
        heap.pop();
        const uint32_t j = e.second;
        if (done[j]) continue;
        if (r.N.row(e.first).dot(r.N.row(j)) < 0.0f) r.N.row(j) *= -1.0f;
        done[j] = 1;
        ++visited;
        if ((visited & 16383) == 0 && !report(progress, 0.7 + 0.3 * double(visited) / double(n), "normals: orientation")) {
          r.cancelled = true;
          return r;
        }
        push_edges(j);
      }
    }
  }
  for (Eigen::Index i = 0; i < n; ++i) r.facing_viewpoint += faces_view(i) ? 1 : 0;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report(progress, 1.0, "normals: done");
  return r;
}

}  // namespace meshreel
