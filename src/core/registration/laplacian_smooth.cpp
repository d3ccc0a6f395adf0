// Laplacian smoothing, uniform or cotangent weights (Desbrun et al. 1999), with Taubin's lambda|mu
// non-shrinking variant: G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995.
#include "meshreel/laplacian_smooth.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <vector>

#include "meshreel/registration_target.h"

namespace meshreel {

namespace {

struct HalfWeight {
  int32_t a, b;  // a < b
  double w;
};

}  // namespace

MatrixX3f laplacian_smooth(const MatrixX3f& V, const MatrixX3i& F, const LaplacianSmoothParams& params) {
  const Eigen::Index n = V.rows();
  // One entry per (face, edge); sorted and merged below into one symmetric weight per undirected edge. A
  // sorted vector rather than a map: the repair command smooths Poisson meshes of a million edges.
  std::vector<HalfWeight> halves;
  halves.reserve(static_cast<size_t>(F.rows()) * 3);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = F(f, k), b = F(f, (k + 1) % 3), c = F(f, (k + 2) % 3);
      if (a < 0 || b < 0 || c < 0 || a >= n || b >= n || c >= n) continue;
      double wk = 1.0;
      if (params.cotangent) {
        // The angle at c is opposite edge (a, b).
        const Eigen::Vector3d u = (V.row(a) - V.row(c)).cast<double>(),
                              v = (V.row(b) - V.row(c)).cast<double>();
        const double s = u.cross(v).norm();
        wk = s > 1e-20 ? 0.5 * u.dot(v) / s : 0.0;
      }
      halves.push_back({std::min(a, b), std::max(a, b), wk});
    }
  // Stable, so that an edge's cotangents are summed in face order whatever the sort does.
  std::stable_sort(halves.begin(), halves.end(), [](const HalfWeight& x, const HalfWeight& y) {
    return x.a < y.a || (x.a == y.a && x.b < y.b);
  });
  std::vector<std::vector<std::pair<int32_t, double>>> adj(static_cast<size_t>(n));
  for (size_t i = 0; i < halves.size();) {
    size_t j = i;
    double x = 0.0;
    for (; j < halves.size() && halves[j].a == halves[i].a && halves[j].b == halves[i].b; ++j)
      x += halves[j].w;
    // Uniform weights count an edge once however many faces share it; obtuse cotangent sums are clamped so
    // that the step stays a convex average.
    const double xw = params.cotangent ? std::max(0.0, x) : 1.0;
    adj[static_cast<size_t>(halves[i].a)].emplace_back(halves[i].b, xw);
    adj[static_cast<size_t>(halves[i].b)].emplace_back(halves[i].a, xw);
    i = j;
  }
  std::vector<uint8_t> fixed(static_cast<size_t>(n), 0);
  if (params.fix_boundary) fixed = mesh_boundary_vertices(F, n);
  MatrixX3d X = V.cast<double>(), Y(n, 3);
  auto pass = [&](double step) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const auto& nb = adj[static_cast<size_t>(i)];
      double ws = 0.0;
      Eigen::RowVector3d avg = Eigen::RowVector3d::Zero();
      for (const auto& [j, x] : nb) {
        avg += x * X.row(j);
        ws += x;
      }
      Y.row(i) = (fixed[static_cast<size_t>(i)] || ws <= 0.0)
                     ? X.row(i)
                     : Eigen::RowVector3d(X.row(i) + step * (avg / ws - X.row(i)));
    }
    X.swap(Y);
  };
  for (int it = 0; it < params.iterations; ++it) {
    pass(params.lambda);
    if (params.taubin_mu != 0.0) pass(params.taubin_mu);
  }
  return X.cast<float>();
}

}  // namespace meshreel
