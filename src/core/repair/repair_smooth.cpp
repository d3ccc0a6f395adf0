// Taubin smoothing: G. Taubin, "A signal processing approach to fair surface design", SIGGRAPH 1995.
#include "meshreel/repair_smooth.h"

#include <algorithm>
#include <unordered_set>
#include <vector>

#include "meshreel/boundary_loops.h"

namespace meshreel {

void repair_taubin_smooth(MatrixX3f& V, const MatrixX3i& F, const TaubinParams& params) {
  const Eigen::Index nv = V.rows();
  std::vector<std::vector<int32_t>> nbr(static_cast<size_t>(nv));
  for (Eigen::Index f = 0; f < F.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int32_t a = F(f, c), b = F(f, (c + 1) % 3);
      nbr[size_t(a)].push_back(b);
      nbr[size_t(b)].push_back(a);
    }
  }
  for (auto& n : nbr) {
    std::sort(n.begin(), n.end());
    n.erase(std::unique(n.begin(), n.end()), n.end());
  }
  std::vector<char> fixed(static_cast<size_t>(nv), 0);
  if (params.fix_boundary) {
    for (const BoundaryLoop& l : boundary_loops(V, F)) {
      for (int32_t v : l.vertices) fixed[size_t(v)] = 1;
    }
  }
  MatrixX3f D(nv, 3);
  auto step = [&](float w) {
    for (Eigen::Index i = 0; i < nv; ++i) {
      const auto& n = nbr[size_t(i)];
      if (n.empty() || fixed[size_t(i)]) {
        D.row(i).setZero();
        continue;
      }
      Eigen::RowVector3f m = Eigen::RowVector3f::Zero();
      for (int32_t j : n) m += V.row(j);
      D.row(i) = m / float(n.size()) - V.row(i);
    }
    V += w * D;
  };
  for (int it = 0; it < params.iterations; ++it) {
    step(float(params.lambda));
    step(float(params.mu));
  }
}

}  // namespace meshreel
