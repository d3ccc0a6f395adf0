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
// vertices decompose in about a second on one core; the rest is matrix products.
#include "meshreel/pca_codec.h"

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <chrono>
#include <cmath>
#include <random>

namespace meshreel {

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// Largest vertex error of EV[:, :n] * C[:n] + m against D, frame by frame (no 3F x V temporary).
double max_error_mm(const MatrixXfR& D, const MatrixXfR& EV, const MatrixXfR& C, const VectorXf& m, int n) {
  // 32 frames per product: a 96-row GEMM runs near peak where a 3-row one does not.
  const Eigen::Index F = D.rows() / 3, V = D.cols();
  double worst = 0.0;
  MatrixXfR block;
  for (Eigen::Index f0 = 0; f0 < F; f0 += 32) {
    const Eigen::Index nf = std::min<Eigen::Index>(32, F - f0);
    if (n > 0) block.noalias() = EV.block(3 * f0, 0, 3 * nf, n) * C.topRows(n);
    else block.setZero(3 * nf, V);
    block -= D.middleRows(3 * f0, 3 * nf);
    block.colwise() += m.segment(3 * f0, 3 * nf);
    for (Eigen::Index f = 0; f < nf; ++f) {
      const float e = (block.row(3 * f).array().square() + block.row(3 * f + 1).array().square() +
                       block.row(3 * f + 2).array().square()).maxCoeff();
      worst = std::max(worst, double(e));
    }
  }
  return std::sqrt(worst);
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

MatrixX3f frame_of(const MatrixXfR& D, int64_t f) { return D.middleRows(3 * f, 3).transpose(); }

MatrixXfR pca_reconstruct(const PcaBasis& pca) {
  MatrixXfR D = pca.basis * pca.coeffs;
  D.colwise() += pca.mean;
  return D;
}

ReconstructionError reconstruction_error(const MatrixXfR& D, const MatrixXfR& approx) {
  assert(D.rows() == approx.rows() && D.cols() == approx.cols());
  ReconstructionError e;
  const Eigen::Index F = D.rows() / 3, V = D.cols();
  e.max_mm_per_frame.resize(size_t(F));
  e.rms_mm_per_frame.resize(size_t(F));
  double sum_err = 0.0, sum_ref = 0.0;
  for (Eigen::Index f = 0; f < F; ++f) {
    const Eigen::ArrayXXd diff = (D.middleRows(3 * f, 3) - approx.middleRows(3 * f, 3)).cast<double>().array();
    const Eigen::ArrayXd d2 = diff.square().colwise().sum().transpose();
    const double frame_sum = d2.sum();
    sum_err += frame_sum;
    e.max_mm_per_frame[size_t(f)] = float(std::sqrt(d2.maxCoeff()));
    e.rms_mm_per_frame[size_t(f)] = float(std::sqrt(frame_sum / double(std::max<Eigen::Index>(1, V))));
    e.max_mm = std::max(e.max_mm, double(e.max_mm_per_frame[size_t(f)]));
    const Eigen::MatrixXd ref = D.middleRows(3 * f, 3).cast<double>();
    const Eigen::Vector3d centroid = ref.rowwise().mean();
    sum_ref += (ref.colwise() - centroid).squaredNorm();
  }
  e.rms_mm = std::sqrt(sum_err / double(std::max<Eigen::Index>(1, F * V)));
  e.kg_percent = sum_ref > 0 ? 100.0 * std::sqrt(sum_err / sum_ref) : (sum_err > 0 ? 100.0 : 0.0);
  return e;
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
    for (int it = 0; it < 2; ++it) {
      Eigen::HouseholderQR<Eigen::MatrixXf> qr(Y);
      Eigen::MatrixXf Q = qr.householderQ() * Eigen::MatrixXf::Identity(R, r);
      Eigen::MatrixXf Z = S.transpose() * Q;
      Y = S * Z;
      if (!report(progress, 0.1 + 0.15 * (it + 1), "randomized SVD")) return Error{"PCA: cancelled"};
    }
    Eigen::HouseholderQR<Eigen::MatrixXf> qr(Y);
    Eigen::MatrixXd Q = (qr.householderQ() * Eigen::MatrixXf::Identity(R, r)).cast<double>();
    Eigen::MatrixXf B = Q.cast<float>().transpose() * S;  // r x V
    Eigen::MatrixXf Gb = B * B.transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Gb.cast<double>());
    EV.resize(R, r);
    for (Eigen::Index j = 0; j < r; ++j) {
      const Eigen::Index i = r - 1 - j;
      lambda.push_back(std::max(0.0, es.eigenvalues()(i)));
      EV.col(j) = (Q * es.eigenvectors().col(i)).cast<float>();
    }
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
      // Coefficients only for as many components as the search has reached (most answers are small).
      MatrixXfR Cfull;
      auto ok = [&](Eigen::Index k) {
        if (k > Cfull.rows()) {
          const Eigen::Index rows = std::min<Eigen::Index>(kmax, std::max<Eigen::Index>(2 * k, 64));
          Cfull = EV.leftCols(rows).transpose() * S;
        }
        return max_error_mm(D, EV, Cfull, m, int(k)) <= params.max_error_mm;
      };
      // Gallop up from small counts (the usual answer is tens of components), then bisect.
      Eigen::Index lo = 0, hi = std::min<Eigen::Index>(8, kmax);
      bool met = ok(lo);
      if (met) hi = 0;
      while (!met) {
        if (ok(hi)) {
          met = true;
          break;
        }
        if (hi == kmax) break;
        lo = hi;
        hi = std::min<Eigen::Index>(hi * 2, kmax);
        if (!report(progress, 0.6 + 0.3 * double(hi) / double(kmax), "search components")) return Error{"PCA: cancelled"};
      }
      if (!met) {
        n_max = kmax;
        result.bound_met = false;
      } else {
        while (hi - lo > 1) {
          const Eigen::Index mid = (lo + hi) / 2;
          if (ok(mid)) hi = mid;
          else lo = mid;
        }
        n_max = hi;
      }
    }
    n = std::max(n_kg, n_max);
  }
  result.pca.mean = m;
  result.pca.basis = EV.leftCols(n);
  result.pca.coeffs = result.pca.basis.transpose() * S;
  result.eigenvalues = lambda;
  if (!report(progress, 0.95, "measure error")) return Error{"PCA: cancelled"};
  result.error = reconstruction_error(D, pca_reconstruct(result.pca));
  result.seconds = seconds_since(t0);
  report(progress, 1.0, "done");
  return result;
}

}  // namespace meshreel
