// Trajectory PCA for vertex animations.
//  - M. Alexa, W. Mueller, "Representing Animations by Principal Components", Computer Graphics Forum 19(3),
//    2000: PCA of animation frames.
//  - L. Vasa, V. Skala, "Connectivity Driven Dynamic Mesh Compression" / "CODDYAC", 2007: PCA of vertex
//    trajectories (3F x V), the formulation and .3ba layout of the thesis this project follows.
//  - Z. Karni, C. Gotsman, "Compression of soft-body animation sequences", Computers & Graphics 28, 2004:
//    the KG error measure.
//  - N. Halko, P.-G. Martinsson, J. Tropp, "Finding structure with randomness", SIAM Review 53, 2011: the
//    randomized range finder used when both dimensions are large.
// Speed: the eigenproblem is solved on the smaller Gram matrix (3F x 3F or V x V), so 240 frames of 27k
// vertices decompose in about a second on one core. Above 2,400 on both sides (1,000 frames of 30k
// vertices) the randomized SVD's products with S dominate; the coefficients then come from its small
// projected matrix, and the search for the smallest component count meeting a max-error bound costs about
// two reconstructions (components_for_bound), not one per bisection step.
#include "meshreel/pca_codec.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

namespace meshreel {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Largest squared vertex error in the first `frames` frames of a residual block (3 rows per frame).
float max_squared_vertex_error(const MatrixXfR& E, Eigen::Index frames) {
  float worst = 0.0f;
  for (Eigen::Index f = 0; f < frames; ++f) {
    worst = std::max(worst, (E.row(3 * f).array().square() + E.row(3 * f + 1).array().square() +
                             E.row(3 * f + 2).array().square()).maxCoeff());
  }
  return worst;
}

// The first rows of C = EV^T * S on demand, grown geometrically (most searches stop at tens of components);
// the randomized SVD fills all of them at once from its small projected matrix.
struct LazyCoefficients {
  const MatrixXfR& EV;
  const MatrixXfR& S;
  MatrixXfR C;
  const MatrixXfR& rows(Eigen::Index k) {
    if (k > C.rows()) {
      const Eigen::Index have = C.rows(), want = std::min<Eigen::Index>(EV.cols(), std::max<Eigen::Index>(2 * k, 64));
      C.conservativeResize(want, S.cols());
      C.bottomRows(want - have).noalias() = EV.middleCols(have, want - have).transpose() * S;
    }
    return C;
  }
};

// The smallest n <= kmax whose truncation meets the bound in every frame, or -1. Frames go in blocks of 32
// (a 96-row GEMM runs near peak where a 3-row one does not); a block starts from the largest n needed so far
// and adds components one at a time to its residual, so the whole search costs about two reconstructions
// rather than one per bisection step. A block is re-checked whenever n grew after it last met the bound, so
// the answer meets it in every frame even where a frame's error is not monotone in n.
Eigen::Index components_for_bound(const MatrixXfR& D, const MatrixXfR& EV, LazyCoefficients& coeffs, const VectorXf& m,
                                  Eigen::Index kmax, double bound_mm) {
  const Eigen::Index F = D.rows() / 3, blocks = (F + 31) / 32;
  const float bound2 = float(bound_mm * bound_mm);
  std::vector<Eigen::Index> met_at(size_t(blocks), -1);
  Eigen::Index n = 0;
  MatrixXfR E;
  auto pending = [&] { return std::any_of(met_at.begin(), met_at.end(), [&](Eigen::Index k) { return k != n; }); };
  while (pending()) {
    for (Eigen::Index b = 0; b < blocks; ++b) {
      if (met_at[size_t(b)] == n) continue;
      const Eigen::Index f0 = 32 * b, nf = std::min<Eigen::Index>(32, F - f0);
      if (n > 0) E.noalias() = EV.block(3 * f0, 0, 3 * nf, n) * coeffs.rows(n).topRows(n);
      else E.setZero(3 * nf, D.cols());
      E -= D.middleRows(3 * f0, 3 * nf);
      E.colwise() += m.segment(3 * f0, 3 * nf);
      while (max_squared_vertex_error(E, nf) > bound2) {
        if (n == kmax) return -1;
        E.noalias() += EV.block(3 * f0, n, 3 * nf, 1) * coeffs.rows(n + 1).row(n);
        ++n;
      }
      met_at[size_t(b)] = n;
    }
  }
  return n;
}

}  // namespace

MatrixXfR trajectory_matrix(const Animation& animation) {
  const Eigen::Index F = Eigen::Index(animation.num_frames());
  const Eigen::Index V = F > 0 ? animation.frames[0].rows() : 0;
  MatrixXfR D(3 * F, V);
  for (Eigen::Index f = 0; f < F; ++f) {
    assert(animation.frames[size_t(f)].rows() == V);
    D.middleRows(3 * f, 3) = animation.frames[size_t(f)].transpose();
  }
  return D;
}

int64_t components_for_max_error(const MatrixXfR& D, const PcaBasis& pca, double max_error_mm) {
  assert(D.rows() == pca.mean.size() && D.cols() == pca.num_vertices());
  // Every coefficient row is there already, so S is never read.
  LazyCoefficients coeffs{pca.basis, D, pca.coeffs};
  return components_for_bound(D, pca.basis, coeffs, pca.mean, pca.num_components(), max_error_mm);
}

MatrixX3f frame_of(const MatrixXfR& D, int64_t f) { return D.middleRows(3 * f, 3).transpose(); }

MatrixXfR pca_reconstruct(const PcaBasis& pca) {
  MatrixXfR D = pca.basis * pca.coeffs;
  D.colwise() += pca.mean;
  return D;
}

namespace {

// ReconstructionError summed frame by frame, so a PCA decode can be measured block by block.
class ErrorSum {
 public:
  explicit ErrorSum(Eigen::Index frames, Eigen::Index vertices) : V_(vertices) {
    e_.max_mm_per_frame.reserve(size_t(frames));
    e_.rms_mm_per_frame.reserve(size_t(frames));
  }
  // One frame: 3 x V rows of the reference and of the approximation.
  template <class A, class B>
  void add(const A& ref3, const B& approx3) {
    const Eigen::ArrayXXd diff = (ref3 - approx3).template cast<double>().array();
    const Eigen::ArrayXd d2 = diff.square().colwise().sum().transpose();
    const double frame_sum = d2.sum();
    sum_err_ += frame_sum;
    e_.max_mm_per_frame.push_back(float(std::sqrt(d2.maxCoeff())));
    e_.rms_mm_per_frame.push_back(float(std::sqrt(frame_sum / double(std::max<Eigen::Index>(1, V_)))));
    e_.max_mm = std::max(e_.max_mm, double(e_.max_mm_per_frame.back()));
    const Eigen::MatrixXd r = ref3.template cast<double>();
    const Eigen::Vector3d centroid = r.rowwise().mean();
    sum_ref_ += (r.colwise() - centroid).squaredNorm();
  }
  ReconstructionError finish() {
    const double n = double(std::max<Eigen::Index>(1, Eigen::Index(e_.max_mm_per_frame.size()) * V_));
    e_.rms_mm = std::sqrt(sum_err_ / n);
    e_.kg_percent = sum_ref_ > 0 ? 100.0 * std::sqrt(sum_err_ / sum_ref_) : (sum_err_ > 0 ? 100.0 : 0.0);
    return std::move(e_);
  }

 private:
  Eigen::Index V_;
  ReconstructionError e_;
  double sum_err_ = 0.0, sum_ref_ = 0.0;
};

}  // namespace

ReconstructionError reconstruction_error(const MatrixXfR& D, const MatrixXfR& approx) {
  assert(D.rows() == approx.rows() && D.cols() == approx.cols());
  const Eigen::Index F = D.rows() / 3;
  ErrorSum sum(F, D.cols());
  for (Eigen::Index f = 0; f < F; ++f) sum.add(D.middleRows(3 * f, 3), approx.middleRows(3 * f, 3));
  return sum.finish();
}

ReconstructionError reconstruction_error(const MatrixXfR& D, const PcaBasis& pca) {
  assert(D.rows() == pca.mean.size() && D.cols() == pca.num_vertices());
  const Eigen::Index F = D.rows() / 3;
  ErrorSum sum(F, D.cols());
  MatrixXfR block;
  for (Eigen::Index f0 = 0; f0 < F; f0 += 32) {
    const Eigen::Index nf = std::min<Eigen::Index>(32, F - f0);
    block.noalias() = pca.basis.middleRows(3 * f0, 3 * nf) * pca.coeffs;
    block.colwise() += pca.mean.segment(3 * f0, 3 * nf);
    for (Eigen::Index f = 0; f < nf; ++f) sum.add(D.middleRows(3 * (f0 + f), 3), block.middleRows(3 * f, 3));
  }
  return sum.finish();
}

Expected<PcaResult> pca_compress(const Animation& animation, const PcaParams& params, const ProgressFn& progress) {
  if (animation.frames.empty()) return Error{"PCA: the animation has no frames"};
  const Eigen::Index V = animation.frames[0].rows();
  if (V == 0) return Error{"PCA: the animation has no vertices"};
  for (size_t f = 0; f < animation.frames.size(); ++f) {
    if (animation.frames[f].rows() != V) {
      return Error{"PCA: frame " + std::to_string(f) + " has " + std::to_string(animation.frames[f].rows()) +
                   " vertices, frame 0 has " + std::to_string(V)};
    }
  }
  return pca_compress_matrix(trajectory_matrix(animation), params, progress);
}

Expected<PcaResult> pca_compress_matrix(const MatrixXfR& D, const PcaParams& params, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Index R = D.rows(), V = D.cols();
  if (R == 0 || V == 0 || R % 3 != 0) return Error{"PCA: empty trajectory matrix"};
  if (!D.allFinite()) return Error{"PCA: positions contain NaN or infinity"};
  if (params.components < 0 || params.max_error_mm < 0 || params.kg_percent < 0) {
    return Error{"PCA: components and error bounds must not be negative"};
  }
  if (params.components == 0 && params.max_error_mm == 0 && params.kg_percent == 0) {
    return Error{"PCA: give a component count, a maximum error in mm or a KG error in percent"};
  }
  PcaResult result;
  VectorXf m = (D.cast<double>().rowwise().sum() / double(V)).cast<float>();
  MatrixXfR S = D;
  S.colwise() -= m;
  const double total = S.cast<double>().squaredNorm();
  if (!report(progress, 0.05, "Gram matrix")) return Error{"PCA: cancelled"};

  const Eigen::Index small = std::min(R, V);
  MatrixXfR EV;  // R x k, columns by descending eigenvalue
  LazyCoefficients coeffs{EV, S, MatrixXfR()};
  std::vector<double> lambda;
  if (small <= params.max_gram_size) {
    const bool temporal = R <= V;
    Eigen::MatrixXf Gf(small, small);
    if (temporal) {
      Gf.setZero();
      Gf.selfadjointView<Eigen::Lower>().rankUpdate(S);
    } else {
      Gf.setZero();
      Gf.selfadjointView<Eigen::Lower>().rankUpdate(S.transpose());
    }
    Eigen::MatrixXd G = Gf.selfadjointView<Eigen::Lower>().toDenseMatrix().cast<double>();
    if (!report(progress, 0.4, "eigenvectors")) return Error{"PCA: cancelled"};
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(G);
    if (es.info() != Eigen::Success) return Error{"PCA: eigendecomposition failed"};
    const Eigen::VectorXd& ev = es.eigenvalues();
    Eigen::Index k = small;
    if (!temporal) {
      // Only directions with a non-negligible singular value can be lifted back into trajectory space.
      k = 0;
      for (Eigen::Index i = small - 1; i >= 0 && ev(i) > 1e-10 * std::max(1e-30, ev(small - 1)); --i) ++k;
    }
    EV.resize(R, k);
    for (Eigen::Index j = 0; j < k; ++j) {
      const Eigen::Index i = small - 1 - j;
      lambda.push_back(std::max(0.0, ev(i)));
      if (temporal) {
        EV.col(j) = es.eigenvectors().col(i).cast<float>();
      } else {
        Eigen::VectorXd u = (S.cast<double>() * es.eigenvectors().col(i));
        u /= std::max(1e-300, u.norm());
        EV.col(j) = u.cast<float>();
      }
    }
  } else {
    result.randomized = true;
    const Eigen::Index r = std::min<Eigen::Index>(small, std::max(params.components, params.randomized_rank) + 10);
    std::mt19937 rng(12345);
    std::normal_distribution<float> nd;
    Eigen::MatrixXf Omega(V, r);
    for (Eigen::Index i = 0; i < Omega.size(); ++i) Omega.data()[i] = nd(rng);
    Eigen::MatrixXf Y = S * Omega;
    const int iterations = std::max(0, params.randomized_power_iterations);
    for (int it = 0; it < iterations; ++it) {
      Eigen::HouseholderQR<Eigen::MatrixXf> qr(Y);
      Eigen::MatrixXf Q = qr.householderQ() * Eigen::MatrixXf::Identity(R, r);
      Eigen::MatrixXf Z = S.transpose() * Q;
      Y = S * Z;
      if (!report(progress, 0.1 + 0.3 * (it + 1) / iterations, "randomized SVD")) return Error{"PCA: cancelled"};
    }
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(Y);
    Eigen::MatrixXd Q = (qr.householderQ() * Eigen::MatrixXf::Identity(R, r)).cast<double>();
    Eigen::MatrixXf B = Q.cast<float>().transpose() * S;  // r x V
    Eigen::MatrixXf Gb = B * B.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Gb.cast<double>());
    const Eigen::MatrixXd W = es.eigenvectors().rowwise().reverse();  // r x r, by descending eigenvalue
    for (Eigen::Index j = 0; j < r; ++j) lambda.push_back(std::max(0.0, es.eigenvalues()(r - 1 - j)));
    EV = (Q * W).cast<float>();
    // C = EV^T * S = W^T * Q^T * S = W^T * B: all coefficients for an r x r by r x V product, instead of
    // another pass over S.
    coeffs.C = W.transpose().cast<float>() * B;
  }
  if (!report(progress, 0.6, "choose components")) return Error{"PCA: cancelled"};

  Eigen::Index kmax = EV.cols();
  if (params.max_components > 0) kmax = std::min<Eigen::Index>(kmax, params.max_components);
  Eigen::Index n = 0;
  if (params.components > 0) {
    n = std::min<Eigen::Index>(params.components, kmax);
    result.bound_met = n == params.components;
  } else {
    Eigen::Index n_kg = 0, n_max = 0;
    if (params.kg_percent > 0) {
      double kept = 0.0;
      n_kg = kmax;
      result.bound_met = false;
      for (Eigen::Index i = 0; i <= kmax; ++i) {
        const double tail = std::max(0.0, total - kept);
        if (100.0 * std::sqrt(tail / std::max(1e-300, total)) <= params.kg_percent) {
          n_kg = i;
          result.bound_met = true;
          break;
        }
        if (i < kmax) kept += lambda[size_t(i)];
      }
    }
    if (params.max_error_mm > 0) {
      const Eigen::Index k = components_for_bound(D, EV, coeffs, m, kmax, params.max_error_mm);
      if (!report(progress, 0.9, "search components")) return Error{"PCA: cancelled"};
      n_max = k >= 0 ? k : kmax;
      if (k < 0) result.bound_met = false;
    }
    n = std::max(n_kg, n_max);
  }
  result.pca.mean = m;
  result.pca.basis = EV.leftCols(n);
  result.pca.coeffs = n > 0 ? MatrixXfR(coeffs.rows(n).topRows(n)) : MatrixXfR(0, V);
  result.eigenvalues = lambda;
  if (!report(progress, 0.95, "measure error")) return Error{"PCA: cancelled"};
  result.error = reconstruction_error(D, result.pca);
  result.seconds = seconds_since(t0);
  report(progress, 1.0, "done");
  return result;
}

}  // namespace meshreel
