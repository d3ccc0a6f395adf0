// Embedded deformation graph registration.
//  R. W. Sumner, J. Schmid, M. Pauly, "Embedded Deformation for Shape Manipulation", SIGGRAPH 2007
//  (node affine maps, E_rot/E_reg, vertex weights (1 - d/d_max)^2, Gauss-Newton with sparse Cholesky).
//  H. Li, R. W. Sumner, M. Pauly, "Global Correspondence Optimization for Non-Rigid Registration of Depth
//  Scans", SGP 2008 (point-to-point + point-to-plane fitting, confidence weights E_conf, stiffness relaxation).
// Nodes are connected along the mesh (geodesic Voronoi cells that touch), so that the lips or eyelids, close in
// space but not along the surface, do not drag each other. The only Eigen sparse solver in the project lives here.
#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <queue>
#include <random>
#include <unordered_map>

#include "meshreel/deformation_graph.h"
#include "registration/correspondence.h"
#include "registration/nn_index.h"

namespace meshreel {

namespace {

using Clock = std::chrono::steady_clock;
using SpMat = Eigen::SparseMatrix<double>;

struct Influence {
  int32_t node;
  double w;
};

}  // namespace

struct DeformationGraphSolver::Impl {
  const RegistrationTarget* target = nullptr;
  DeformationGraphParams p;
  MatrixX3d V0;
  MatrixX3i F;
  MatrixX3d G;
  std::vector<std::vector<int32_t>> edges;       // node -> neighbour nodes
  std::vector<std::vector<Influence>> influence; // vertex -> nodes
  Eigen::VectorXd x;                             // 12 per node: A column-major, then t
  double w_rigid = 0, w_smooth = 0;
  double prev_energy = std::numeric_limits<double>::infinity();
  double lm_mu = 1e-4;
  DeformationGraphResult result;
  bool done = true;

  Eigen::Index nn() const { return G.rows(); }

  void build_graph(uint64_t seed);
  MatrixX3d deform(const Eigen::VectorXd& xs) const;
  // Residuals (and Jacobian when J != nullptr) for fixed pairs and confidences.
  Eigen::VectorXd residuals(const Eigen::VectorXd& xs, const std::vector<detail::Pair>& pairs,
                            const std::vector<double>& conf, const MatrixX3d& Nq, SpMat* J) const;
};

void DeformationGraphSolver::Impl::build_graph(uint64_t seed) {
  const Eigen::Index n = V0.rows();
  const double h = std::max(1e-6, p.node_spacing_mm);
  // Even sampling: vertices in random order, accepted when no node is within the spacing (hash grid).
  std::vector<int32_t> order(static_cast<size_t>(n));
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(seed);
  std::shuffle(order.begin(), order.end(), rng);
  auto cell = [&](const Eigen::Vector3d& q) {
    return std::array<int64_t, 3>{int64_t(std::floor(q.x() / h)), int64_t(std::floor(q.y() / h)), int64_t(std::floor(q.z() / h))};
  };
  auto hash = [](const std::array<int64_t, 3>& c) { return (c[0] * 73856093) ^ (c[1] * 19349663) ^ (c[2] * 83492791); };
  std::unordered_multimap<int64_t, int32_t> grid;
  std::vector<int32_t> node_vertex;
  std::vector<uint8_t> used(static_cast<size_t>(n), F.rows() == 0 ? 1 : 0);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) used[static_cast<size_t>(F(f, k))] = 1;
  for (int32_t v : order) {
    if (!used[static_cast<size_t>(v)]) continue;
    const Eigen::Vector3d q = V0.row(v).transpose();
    const auto c = cell(q);
    bool free = true;
    for (int dx = -1; dx <= 1 && free; ++dx)
      for (int dy = -1; dy <= 1 && free; ++dy)
        for (int dz = -1; dz <= 1 && free; ++dz) {
          auto r = grid.equal_range(hash({c[0] + dx, c[1] + dy, c[2] + dz}));
          for (auto it = r.first; it != r.second; ++it)
            if ((V0.row(node_vertex[static_cast<size_t>(it->second)]).transpose() - q).norm() < h) {
              free = false;
              break;
            }
        }
    if (!free) continue;
    grid.emplace(hash(c), static_cast<int32_t>(node_vertex.size()));
    node_vertex.push_back(v);
  }
  G.resize(static_cast<Eigen::Index>(node_vertex.size()), 3);
  for (size_t j = 0; j < node_vertex.size(); ++j) G.row(static_cast<Eigen::Index>(j)) = V0.row(node_vertex[j]);
  const Eigen::Index m = G.rows();
  edges.assign(static_cast<size_t>(m), {});
  influence.assign(static_cast<size_t>(n), {});
  const int k = std::max(1, p.nodes_per_vertex);
  const MatrixX3f Gf = G.cast<float>();
  detail::NnIndex gindex(Gf);

  // Owner node of every vertex: multi-source Dijkstra along mesh edges (geodesic Voronoi cells).
  std::vector<int32_t> owner(static_cast<size_t>(n), -1);
  if (F.rows() > 0) {
    std::vector<std::vector<int32_t>> vadj(static_cast<size_t>(n));
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int e = 0; e < 3; ++e) {
        vadj[static_cast<size_t>(F(f, e))].push_back(F(f, (e + 1) % 3));
        vadj[static_cast<size_t>(F(f, (e + 1) % 3))].push_back(F(f, e));
      }
    std::vector<double> dist(static_cast<size_t>(n), std::numeric_limits<double>::infinity());
    using QE = std::pair<double, int32_t>;
    std::priority_queue<QE, std::vector<QE>, std::greater<QE>> pq;
    for (size_t j = 0; j < node_vertex.size(); ++j) {
      dist[static_cast<size_t>(node_vertex[j])] = 0;
      owner[static_cast<size_t>(node_vertex[j])] = static_cast<int32_t>(j);
      pq.emplace(0.0, node_vertex[j]);
    }
    while (!pq.empty()) {
      const auto [d, v] = pq.top();
      pq.pop();
      if (d > dist[static_cast<size_t>(v)]) continue;
      for (int32_t u : vadj[static_cast<size_t>(v)]) {
        const double nd = d + (V0.row(u) - V0.row(v)).norm();
        if (nd < dist[static_cast<size_t>(u)]) {
          dist[static_cast<size_t>(u)] = nd;
          owner[static_cast<size_t>(u)] = owner[static_cast<size_t>(v)];
          pq.emplace(nd, u);
        }
      }
    }
    for (Eigen::Index f = 0; f < F.rows(); ++f)
      for (int e = 0; e < 3; ++e) {
        const int32_t a = owner[static_cast<size_t>(F(f, e))], b = owner[static_cast<size_t>(F(f, (e + 1) % 3))];
        if (a >= 0 && b >= 0 && a != b) {
          edges[static_cast<size_t>(a)].push_back(b);
          edges[static_cast<size_t>(b)].push_back(a);
        }
      }
  } else {
    // No faces: Euclidean neighbours.
    const int kk = std::min<int>(7, static_cast<int>(m));
    std::vector<int32_t> nb(static_cast<size_t>(kk));
    std::vector<float> d2(static_cast<size_t>(kk));
    for (Eigen::Index j = 0; j < m; ++j) {
      const int c = gindex.knn(Gf.row(j).data(), kk, nb.data(), d2.data());
      for (int q = 0; q < c; ++q)
        if (nb[static_cast<size_t>(q)] != j) {
          edges[static_cast<size_t>(j)].push_back(nb[static_cast<size_t>(q)]);
          edges[static_cast<size_t>(nb[static_cast<size_t>(q)])].push_back(static_cast<int32_t>(j));
        }
    }
  }
  for (auto& e : edges) {
    std::sort(e.begin(), e.end());
    e.erase(std::unique(e.begin(), e.end()), e.end());
  }
  // Vertex weights from the k nearest among the owner node and its neighbours (two rings).
  std::vector<int32_t> cand;
  for (Eigen::Index i = 0; i < n; ++i) {
    int32_t o = owner[static_cast<size_t>(i)];
    if (o < 0) {
      float d2 = 0;
      const float q[3] = {float(V0(i, 0)), float(V0(i, 1)), float(V0(i, 2))};
      o = gindex.nearest(q, &d2);
    }
    if (o < 0) continue;
    cand.assign(1, o);
    for (int32_t a : edges[static_cast<size_t>(o)]) {
      cand.push_back(a);
      for (int32_t b : edges[static_cast<size_t>(a)]) cand.push_back(b);
    }
    std::sort(cand.begin(), cand.end());
    cand.erase(std::unique(cand.begin(), cand.end()), cand.end());
    std::vector<std::pair<double, int32_t>> ds;
    for (int32_t c : cand) ds.emplace_back((V0.row(i) - G.row(c)).norm(), c);
    std::sort(ds.begin(), ds.end());
    const size_t use = std::min(ds.size(), static_cast<size_t>(k));
    const double dmax = ds.size() > use ? ds[use].first : ds[use - 1].first * 1.5 + 1e-9;
    double ws = 0;
    for (size_t q = 0; q < use; ++q) {
      const double w = std::pow(std::max(0.0, 1.0 - ds[q].first / std::max(dmax, 1e-9)), 2.0);
      influence[static_cast<size_t>(i)].push_back({ds[q].second, w});
      ws += w;
    }
    if (ws <= 0) {
      influence[static_cast<size_t>(i)].assign(1, {o, 1.0});
    } else {
      for (auto& in : influence[static_cast<size_t>(i)]) in.w /= ws;
    }
  }
}

MatrixX3d DeformationGraphSolver::Impl::deform(const Eigen::VectorXd& xs) const {
  MatrixX3d out = MatrixX3d::Zero(V0.rows(), 3);
  for (Eigen::Index i = 0; i < V0.rows(); ++i) {
    const Eigen::Vector3d v = V0.row(i).transpose();
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    if (influence[static_cast<size_t>(i)].empty()) acc = v;
    for (const auto& in : influence[static_cast<size_t>(i)]) {
      const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * in.node);
      const Eigen::Vector3d g = G.row(in.node).transpose();
      acc += in.w * (A * (v - g) + g + xs.segment<3>(12 * in.node + 9));
    }
    out.row(i) = acc.transpose();
  }
  return out;
}

Eigen::VectorXd DeformationGraphSolver::Impl::residuals(const Eigen::VectorXd& xs, const std::vector<detail::Pair>& pairs,
                                                       const std::vector<double>& conf, const MatrixX3d& Nq,
                                                       SpMat* J) const {
  const Eigen::Index m = nn();
  size_t n_smooth = 0;
  for (const auto& e : edges) n_smooth += e.size();
  const Eigen::Index rows = static_cast<Eigen::Index>(pairs.size() * 4 + n_smooth * 3 + static_cast<size_t>(m) * 6);
  Eigen::VectorXd r = Eigen::VectorXd::Zero(rows);
  std::vector<Eigen::Triplet<double>> tr;
  if (J) tr.reserve(pairs.size() * 4 * 16 + n_smooth * 15 + static_cast<size_t>(m) * 36);
  Eigen::Index row = 0;
  const double sp = std::sqrt(p.w_point), sl = std::sqrt(p.w_plane), ss = std::sqrt(w_smooth), sr = std::sqrt(w_rigid);
  const MatrixX3f& TP = target->cloud.P;
  const MatrixX3f& TN = target->cloud.N;
  for (size_t k = 0; k < pairs.size(); ++k) {
    const auto& pr = pairs[k];
    const Eigen::Vector3d v = V0.row(pr.source).transpose();
    Eigen::Vector3d vd = Eigen::Vector3d::Zero();
    for (const auto& in : influence[static_cast<size_t>(pr.source)]) {
      const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * in.node);
      const Eigen::Vector3d g = G.row(in.node).transpose();
      vd += in.w * (A * (v - g) + g + xs.segment<3>(12 * in.node + 9));
    }
    const Eigen::Vector3d q = TP.row(pr.target).cast<double>().transpose();
    const Eigen::Vector3d nq = TN.row(pr.target).cast<double>().transpose();
    const double c = conf[k];
    for (int d = 0; d < 3; ++d) r(row + d) = sp * c * (vd(d) - q(d));
    r(row + 3) = sl * c * nq.dot(vd - q);
    if (J)
      for (const auto& in : influence[static_cast<size_t>(pr.source)]) {
        const Eigen::Vector3d u = v - G.row(in.node).transpose();
        const int base = 12 * in.node;
        for (int d = 0; d < 3; ++d) {
          for (int mm = 0; mm < 3; ++mm) {
            tr.emplace_back(row + d, base + mm * 3 + d, sp * c * in.w * u(mm));
            tr.emplace_back(row + 3, base + mm * 3 + d, sl * c * nq(d) * in.w * u(mm));
          }
          tr.emplace_back(row + d, base + 9 + d, sp * c * in.w);
          tr.emplace_back(row + 3, base + 9 + d, sl * c * nq(d) * in.w);
        }
      }
    row += 4;
  }
  (void)Nq;
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * j);
    const Eigen::Vector3d gj = G.row(j).transpose();
    for (int32_t kk : edges[static_cast<size_t>(j)]) {
      const Eigen::Vector3d gk = G.row(kk).transpose();
      const Eigen::Vector3d e = A * (gk - gj) + gj + xs.segment<3>(12 * j + 9) - gk - xs.segment<3>(12 * kk + 9);
      for (int d = 0; d < 3; ++d) r(row + d) = ss * e(d);
      if (J)
        for (int d = 0; d < 3; ++d) {
          for (int mm = 0; mm < 3; ++mm) tr.emplace_back(row + d, 12 * j + mm * 3 + d, ss * (gk - gj)(mm));
          tr.emplace_back(row + d, 12 * j + 9 + d, ss);
          tr.emplace_back(row + d, 12 * kk + 9 + d, -ss);
        }
      row += 3;
    }
  }
  for (Eigen::Index j = 0; j < m; ++j) {
    const Eigen::Map<const Eigen::Matrix3d> A(xs.data() + 12 * j);
    const Eigen::Vector3d c0 = A.col(0), c1 = A.col(1), c2 = A.col(2);
    const Eigen::Vector3d* cols[3] = {&c0, &c1, &c2};
    const int pa[3] = {0, 0, 1}, pb[3] = {1, 2, 2};
    for (int q = 0; q < 3; ++q) {
      r(row + q) = sr * cols[pa[q]]->dot(*cols[pb[q]]);
      r(row + 3 + q) = sr * (cols[q]->squaredNorm() - 1.0);
      if (J)
        for (int d = 0; d < 3; ++d) {
          tr.emplace_back(row + q, 12 * j + pa[q] * 3 + d, sr * (*cols[pb[q]])(d));
          tr.emplace_back(row + q, 12 * j + pb[q] * 3 + d, sr * (*cols[pa[q]])(d));
          tr.emplace_back(row + 3 + q, 12 * j + q * 3 + d, sr * 2.0 * (*cols[q])(d));
        }
    }
    row += 6;
  }
  if (J) {
    J->resize(rows, 12 * m);
    J->setFromTriplets(tr.begin(), tr.end());
  }
  return r;
}

DeformationGraphSolver::DeformationGraphSolver() : impl_(new Impl) {}
DeformationGraphSolver::~DeformationGraphSolver() { delete impl_; }
bool DeformationGraphSolver::done() const { return impl_->done; }
const DeformationGraphResult& DeformationGraphSolver::result() const { return impl_->result; }
const MatrixX3d& DeformationGraphSolver::node_positions() const { return impl_->G; }

Status DeformationGraphSolver::init(const RegistrationTarget& target, const Mesh& source,
                                    const DeformationGraphParams& params) {
  Impl& s = *impl_;
  s = Impl{};
  if (source.V.rows() < 4) return Error{"deformation graph needs at least 4 source vertices"};
  if (!source.V.allFinite()) return Error{"source has non-finite vertices"};
  for (Eigen::Index f = 0; f < source.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      if (source.F(f, k) < 0 || source.F(f, k) >= source.V.rows()) return Error{"source face " + std::to_string(f) + " has a bad index"};
  if (target.size() < 3 || !target.index) return Error{"target has fewer than 3 points"};
  if (!(params.node_spacing_mm > 0)) return Error{"node_spacing_mm must be positive"};
  s.target = &target;
  s.p = params;
  s.V0 = source.V.cast<double>();
  s.F = source.F;
  s.build_graph(1);
  s.x = Eigen::VectorXd::Zero(12 * s.nn());
  for (Eigen::Index j = 0; j < s.nn(); ++j) {
    s.x(12 * j + 0) = 1;
    s.x(12 * j + 4) = 1;
    s.x(12 * j + 8) = 1;
  }
  s.w_rigid = params.w_rigid_start;
  s.w_smooth = params.w_smooth_start;
  s.result.V = source.V;
  s.result.num_nodes = static_cast<int>(s.nn());
  s.done = params.max_iterations <= 0;
  return Status::Ok();
}

bool DeformationGraphSolver::step() {
  Impl& s = *impl_;
  if (s.done) return false;
  const auto t0 = Clock::now();
  const MatrixX3d Vd = s.deform(s.x);
  MatrixX3d Nd;
  if (s.F.rows() > 0) Nd = vertex_normals(Vd.cast<float>(), s.F).cast<double>();
  auto pairs = detail::find_pairs(*s.target, Vd, Nd, {}, s.p.correspondence);
  ++s.result.iterations;
  std::vector<detail::Pair> all_pairs;
  if (s.p.max_fit_vertices > 0 && pairs.size() > static_cast<size_t>(s.p.max_fit_vertices)) {
    // Fewer fit rows keep J^T J cheap; the graph has far fewer unknowns than vertices anyway.
    std::mt19937_64 rng(static_cast<uint64_t>(s.result.iterations));
    std::shuffle(pairs.begin(), pairs.end(), rng);
    all_pairs.assign(pairs.begin() + s.p.max_fit_vertices, pairs.end());
    pairs.resize(static_cast<size_t>(s.p.max_fit_vertices));
  }
  s.result.inlier_fraction = double(pairs.size()) / double(std::max<Eigen::Index>(1, Vd.rows()));
  if (pairs.size() < 4) {
    s.result.message = "only " + std::to_string(pairs.size()) + " correspondences survived rejection";
    s.done = true;
    return false;
  }
  std::vector<double> conf(pairs.size());
  double e2 = 0.0, conf_energy = 0.0;
  for (const auto& pr : all_pairs) e2 += pr.dist2;
  for (size_t k = 0; k < pairs.size(); ++k) {
    e2 += pairs[k].dist2;
    const double c2 = std::clamp(1.0 - pairs[k].dist2 / (2.0 * std::max(1e-9, s.p.w_conf)), 0.0, 1.0);
    conf[k] = std::sqrt(c2);
    conf_energy += s.p.w_conf * (1 - c2) * (1 - c2);
  }
  const double rms = std::sqrt(e2 / double(pairs.size() + all_pairs.size()));
  SpMat J;
  const Eigen::VectorXd r = s.residuals(s.x, pairs, conf, Nd, &J);
  const double E0 = r.squaredNorm();
  const SpMat JtJ = (J.transpose() * J).pruned();
  const Eigen::VectorXd g = J.transpose() * r;
  Eigen::SimplicialLDLT<SpMat> chol;
  double E = E0;
  SpMat Id(JtJ.rows(), JtJ.cols());
  Id.setIdentity();
  for (int attempt = 0; attempt < 6; ++attempt) {
    chol.compute(JtJ + s.lm_mu * Id);
    if (chol.info() != Eigen::Success) {
      s.lm_mu *= 10;
      continue;
    }
    const Eigen::VectorXd dx = chol.solve(-g);
    const Eigen::VectorXd xn = s.x + dx;
    const double En = s.residuals(xn, pairs, conf, Nd, nullptr).squaredNorm();
    if (dx.allFinite() && En <= E0) {
      s.x = xn;
      E = En;
      s.lm_mu = std::max(1e-8, s.lm_mu / 3);
      break;
    }
    s.lm_mu *= 10;
  }
  const double energy = E + conf_energy;
  s.result.rms_history_mm.push_back(rms);
  s.result.energy_history.push_back(energy);
  s.result.rms_mm = rms;
  const double rel = std::abs(s.prev_energy - energy) / std::max(1e-12, energy);
  s.prev_energy = energy;
  if (rel < s.p.energy_change_tolerance) {
    if (s.w_rigid > s.p.w_rigid_end || s.w_smooth > s.p.w_smooth_end) {
      s.w_rigid = std::max(s.p.w_rigid_end, 0.5 * s.w_rigid);
      s.w_smooth = std::max(s.p.w_smooth_end, 0.5 * s.w_smooth);
      s.prev_energy = std::numeric_limits<double>::infinity();
    } else {
      s.done = true;
      s.result.converged = true;
      s.result.message = "energy settled at the final stiffness";
    }
  }
  if (!s.done && s.result.iterations >= s.p.max_iterations) {
    s.done = true;
    s.result.converged = false;
    s.result.message = "reached max_iterations (" + std::to_string(s.p.max_iterations) + ") before the stiffness schedule ended";
  }
  s.result.V = s.deform(s.x).cast<float>();
  s.result.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
  return !s.done;
}

DeformationGraphResult deformation_graph_register(const RegistrationTarget& target, const Mesh& source,
                                                  const DeformationGraphParams& params, const ProgressFn& progress) {
  DeformationGraphSolver s;
  if (Status st = s.init(target, source, params); !st) {
    DeformationGraphResult r;
    r.V = source.V;
    r.message = st.error().message;
    return r;
  }
  while (s.step())
    if (!report(progress, double(s.result().iterations) / std::max(1, params.max_iterations), "deformation graph")) {
      DeformationGraphResult r = s.result();
      r.converged = false;
      r.message = "cancelled";
      return r;
    }
  return s.result();
}

}  // namespace meshreel
