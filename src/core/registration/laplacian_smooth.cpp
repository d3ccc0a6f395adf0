// Laplacian smoothing, uniform or cotangent weights (Desbrun et al. 1999), with Taubin's lambda|mu
// non-shrinking variant: G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "meshreel/laplacian_smooth.h"
#include "meshreel/registration_target.h"

namespace meshreel {

MatrixX3f laplacian_smooth(const MatrixX3f& V, const MatrixX3i& F, const LaplacianSmoothParams& params) {
  const Eigen::Index n = V.rows();
  // Symmetric weights per undirected edge.
  std::map<std::pair<int32_t, int32_t>, double> w;
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int32_t a = F(f, k), b = F(f, (k + 1) % 3), c = F(f, (k + 2) % 3);
      if (a < 0 || b < 0 || c < 0 || a >= n || b >= n || c >= n) continue;
      double wk = 1.0;
      if (params.cotangent) {
        // The angle at c is opposite edge (a, b).
        const Eigen::Vector3d u = (V.row(a) - V.row(c)).cast<double>(), v = (V.row(b) - V.row(c)).cast<double>();
        const double s = u.cross(v).norm();
        wk = s > 1e-20 ? 0.5 * u.dot(v) / s : 0.0;
      }
      auto key = std::minmax(a, b);
      auto it = w.find(key);
      if (it == w.end()) w.emplace(key, params.cotangent ? wk : 1.0);
      else if (params.cotangent) it->second += wk;
    }
  std::vector<std::vector<std::pair<int32_t, double>>> adj(static_cast<size_t>(n));
  for (const auto& [e, x] : w) {
    const double xw = std::max(0.0, x);  // clamp obtuse negatives so the step stays a convex average
    adj[static_cast<size_t>(e.first)].emplace_back(e.second, xw);
    adj[static_cast<size_t>(e.second)].emplace_back(e.first, xw);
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
      Y.row(i) = (fixed[static_cast<size_t>(i)] || ws <= 0.0) ? X.row(i) : Eigen::RowVector3d(X.row(i) + step * (avg / ws - X.row(i)));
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
