// Head stabilisation by robust Kabsch fits per frame (head_stabilization.h).
#include "meshreel/head_stabilization.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "meshreel/kabsch.h"

namespace meshreel {

namespace {

// The local quadratic fit (LOESS, Cleveland 1979) at frame f of the frames lo..hi, Gaussian-weighted in frames,
// as weights: the fit's value at f is sum_k a[k - lo] y(k) (the fit is linear in the y). without_f: frame f
// itself weighs nothing (the leave-one-out cross-validation's prediction of f). Empty where fewer than three
// frames or a singular system cannot hold a quadratic.
std::vector<double> loess_weights(int lo, int hi, int f, double sigma, bool without_f = false) {
  if (hi - lo + 1 - int(without_f) < 3) return {};
  const auto weight = [&](int k) {
    const double d = k - f;
    return without_f && k == f ? 0.0 : std::exp(-0.5 * d * d / (sigma * sigma));
  };
  Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
  for (int k = lo; k <= hi; ++k) {
    const double d = k - f, w = weight(k);
    const Eigen::Vector3d b(1.0, d, d * d);
    N += w * b * b.transpose();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(N);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return {};
  // a_k = w_k e0^T N^-1 b_k.
  const Eigen::Vector3d r = ldlt.solve(Eigen::Vector3d::UnitX());
  std::vector<double> a(size_t(hi - lo + 1));
  for (int k = lo; k <= hi; ++k) {
    const double d = k - f, w = weight(k);
    a[size_t(k - lo)] = w * r.dot(Eigen::Vector3d(1.0, d, d * d));
  }
  return a;
}

// The piece of valid frames around f, within h frames each side.
template <class Ok>
std::pair<int, int> valid_window(int f, int h, int n, const Ok& ok) {
  int lo = f, hi = f;
  while (lo > std::max(0, f - h) && ok(lo - 1)) --lo;
  while (hi < std::min(n - 1, f + h) && ok(hi + 1)) ++hi;
  return {lo, hi};
}

// The automatic width: the candidate whose pass(sigma, nullptr) (leave-one-out cross-validation error) is
// lowest, each score kept in cv; 0 where none could be scored (too few frames).
template <class Pass>
double choose_sigma(const std::vector<double>& candidates, const Pass& pass, std::vector<std::pair<double, double>>& cv) {
  double best = std::numeric_limits<double>::infinity(), chosen = 0;
  for (double sigma : candidates) {
    if (!(sigma > 0)) continue;
    const double e = pass(sigma, nullptr);
    cv.push_back({sigma, e});
    if (e < best) best = e, chosen = sigma;
  }
  return chosen;
}

}  // namespace

HeadStabilizer::HeadStabilizer(MatrixX3f rest, StabilizeParams params)
    : rest_(rest.cast<double>()), params_(params) {}

Expected<StabilizedFrame> HeadStabilizer::add(const MatrixX3f& frame) {
  const MatrixX3d& P = rest_;
  const Eigen::Index n = P.rows();
  const std::string which = "stabilise: frame " + std::to_string(count_++);
  if (n < 3) return Error{"stabilise: the base model needs 3 or more vertices"};
  if (!(params_.scale_mm > 0)) return Error{"stabilise: scale_mm must be positive"};
  if (frame.rows() != n)
    return Error{which + " has " + std::to_string(frame.rows()) + " vertices, the base model " + std::to_string(n)};
  if (!frame.allFinite()) return Error{which + " has non-finite vertices"};
  const MatrixX3d Q = frame.cast<double>();
  // Start: the previous frame's pose (its stable set is this frame's best guess), the first frame from the
  // plain fit over every vertex.
  Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
  Eigen::Matrix4d T = have_prev_ ? prev_ : fit_rigid(P, Q, w).T_target_source;
  // Graduated: the first round uses 8 c (robust to a poor start), each next round half that, down to c.
  double c = params_.scale_mm * 16.0;
  for (int it = 0; it < std::max(1, params_.iterations); ++it) {
    c = std::max(params_.scale_mm, 0.5 * c);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = T.topRightCorner<3, 1>();
    for (Eigen::Index i = 0; i < n; ++i) {
      const double r2 = (R * P.row(i).transpose() + t - Q.row(i).transpose()).squaredNorm();
      w[i] = std::exp(-r2 / (c * c));
    }
    const RigidFit fit = fit_rigid(P, Q, w);
    if (!fit.valid) break;
    T = fit.T_target_source;
  }
  // The finer rounds: each from the last accepted pose, kept only while enough of the face stays in.
  for (double cf = params_.scale_mm; params_.fine_scale_mm > 0 && cf > params_.fine_scale_mm;) {
    cf = std::max(params_.fine_scale_mm, 0.5 * cf);
    const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
    const Eigen::Vector3d t = T.topRightCorner<3, 1>();
    Eigen::VectorXd wf(n);
    for (Eigen::Index i = 0; i < n; ++i)
      wf[i] = std::exp(-(R * P.row(i).transpose() + t - Q.row(i).transpose()).squaredNorm() / (cf * cf));
    if (wf.sum() < params_.min_fine_fraction * double(n)) break;
    const RigidFit fit = fit_rigid(P, Q, wf);
    if (!fit.valid) break;
    T = fit.T_target_source;
    w = wf;
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const Eigen::Vector3d t = T.topRightCorner<3, 1>();
  double acc = 0, wsum = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    acc += w[i] * (R * P.row(i).transpose() + t - Q.row(i).transpose()).squaredNorm();
    wsum += w[i];
  }
  StabilizedFrame out;
  out.T_frame_model = T;
  const Eigen::Matrix4d Ti = T.inverse();
  const Eigen::Matrix3f Ri = Ti.topLeftCorner<3, 3>().cast<float>();
  const Eigen::RowVector3f ti = Ti.topRightCorner<3, 1>().cast<float>().transpose();
  out.V = (frame * Ri.transpose()).rowwise() + ti;
  out.stable_rms_mm = wsum > 0 ? std::sqrt(acc / wsum) : 0.0;
  out.stable_fraction = wsum / double(n);
  prev_ = T;
  have_prev_ = true;
  return out;
}

Expected<StabilizeResult> stabilize_take(const MatrixX3f& rest, const std::vector<MatrixX3f>& frames,
                                         const StabilizeParams& params) {
  if (rest.rows() < 3) return Error{"stabilise: the base model needs 3 or more vertices"};
  if (!(params.scale_mm > 0)) return Error{"stabilise: scale_mm must be positive"};
  HeadStabilizer st(rest, params);
  StabilizeResult out;
  for (const MatrixX3f& f : frames) {
    auto r = st.add(f);
    if (!r) return r.error();
    out.T_frame_model.push_back(r->T_frame_model);
    out.frames.push_back(std::move(r->V));
    out.stable_rms_mm.push_back(r->stable_rms_mm);
    out.stable_fraction.push_back(r->stable_fraction);
  }
  return out;
}

Expected<HeadTrackSmoothResult> smooth_head_track(const std::vector<Eigen::Matrix4d>& T,
                                                  const Eigen::Vector3d& c, const HeadTrackSmoothParams& p,
                                                  const std::vector<uint8_t>& valid) {
  if (!valid.empty() && valid.size() != T.size())
    return Error{"smooth head track: " + std::to_string(valid.size()) + " validity flags for " +
                 std::to_string(T.size()) + " poses"};
  if (!(p.sigma_frames >= 0 || p.sigma_frames == -1) || !(p.window_sigmas > 0) || !(p.max_correction_deg >= 0) ||
      !(p.max_correction_mm >= 0) || !(p.cv_radius_mm >= 0))
    return Error{"smooth head track: sigma_frames (-1: automatic), window_sigmas, cv_radius_mm and the correction "
                 "limits must be positive"};
  if (!c.allFinite()) return Error{"smooth head track: the centre is not finite"};
  for (size_t k = 0; k < T.size(); ++k)
    if (!T[k].allFinite()) return Error{"smooth head track: frame " + std::to_string(k) + "'s pose is not finite"};
  const int n = int(T.size());
  const auto ok = [&](int k) { return valid.empty() || valid[size_t(k)] != 0; };
  const double deg = 180.0 / 3.14159265358979323846;
  // One pass at one sigma: the smoothed track (into res), or (res null) the leave-one-out cross-validation
  // score, what the automatic choice compares: the RMS error of predicting each frame's pose by the fit of the
  // poses around it without its own, the rotation counted as the motion of a point p.cv_radius_mm from the
  // centre.
  const auto pass = [&](double sigma, HeadTrackSmoothResult* res) {
    const int h = std::max(1, int(std::ceil(p.window_sigmas * sigma)));
    double cv = 0;
    int cv_n = 0, smoothed = 0;
    for (int f = 0; f < n; ++f) {
      if (!ok(f)) continue;
      const auto [lo, hi] = valid_window(f, h, n, ok);
      const Eigen::Matrix3d Rf = T[size_t(f)].topLeftCorner<3, 3>();
      const Eigen::Vector3d cf = Rf * c + T[size_t(f)].topRightCorner<3, 1>();
      // Each component of the rotation's tangent vector at Rf and of the centre's position, fitted alone
      // (frame f's own rotation is 0 there). Scoring (no result wanted): the fit without frame f.
      const std::vector<double> wts = loess_weights(lo, hi, f, sigma, !res);
      if (wts.empty()) continue;  // fewer than three frames cannot hold a quadratic: the frame's own pose
      Eigen::Matrix<double, 1, 6> a = Eigen::Matrix<double, 1, 6>::Zero();
      for (int k = lo; k <= hi; ++k) {
        const Eigen::AngleAxisd aa(Rf.transpose() * T[size_t(k)].topLeftCorner<3, 3>());
        Eigen::Matrix<double, 1, 6> y;
        y << (aa.angle() * aa.axis()).transpose(),
            (T[size_t(k)].topLeftCorner<3, 3>() * c + T[size_t(k)].topRightCorner<3, 1>()).transpose();
        a += wts[size_t(k - lo)] * y;
      }
      const Eigen::Vector3d r = a.head<3>().transpose(), pc = a.tail<3>().transpose();
      if (!res) {
        cv += (p.cv_radius_mm * r).squaredNorm() + (pc - cf).squaredNorm();
        ++cv_n;
        continue;
      }
      const Eigen::Matrix3d R =
          r.norm() > 0 ? Eigen::Matrix3d(Rf * Eigen::AngleAxisd(r.norm(), r / r.norm()).toRotationMatrix()) : Rf;
      const double dr = r.norm() * deg;
      const double dt = (pc - cf).norm();
      if (dr > p.max_correction_deg || dt > p.max_correction_mm) {
        ++res->kept;
        continue;
      }
      Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
      S.topLeftCorner<3, 3>() = R;
      S.topRightCorner<3, 1>() = pc - R * c;
      res->T_frame_model[size_t(f)] = S;
      res->mean_correction_deg += dr, res->mean_correction_mm += dt;
      ++smoothed;
      res->max_correction_deg = std::max(res->max_correction_deg, dr);
      res->max_correction_mm = std::max(res->max_correction_mm, dt);
    }
    if (res) {
      res->smoothed = smoothed;
      if (smoothed > 0) res->mean_correction_deg /= smoothed, res->mean_correction_mm /= smoothed;
    }
    return cv_n > 0 ? std::sqrt(cv / cv_n) : std::numeric_limits<double>::infinity();
  };
  HeadTrackSmoothResult out;
  out.T_frame_model = T;
  if (p.sigma_frames == 0 || n < 3) return out;
  out.sigma_frames = p.sigma_frames;
  if (p.sigma_frames < 0) out.sigma_frames = choose_sigma(p.auto_sigmas_frames, pass, out.cv_mm);
  if (out.sigma_frames > 0) pass(out.sigma_frames, &out);
  return out;
}

Expected<ExpressionSmoothResult> smooth_expression(const std::vector<MatrixX3f>& frames,
                                                   const ExpressionSmoothParams& p, const std::vector<uint8_t>& valid) {
  if (!valid.empty() && valid.size() != frames.size())
    return Error{"smooth expression: " + std::to_string(valid.size()) + " validity flags for " +
                 std::to_string(frames.size()) + " frames"};
  if (!(p.sigma_frames >= 0 || p.sigma_frames == -1) || !(p.window_sigmas > 0))
    return Error{"smooth expression: sigma_frames (-1: automatic) and window_sigmas must be positive"};
  const int n = int(frames.size());
  const auto ok = [&](int k) { return valid.empty() || valid[size_t(k)] != 0; };
  Eigen::Index nv = -1;
  for (int k = 0; k < n; ++k) {
    if (!ok(k)) continue;
    if (nv < 0) nv = frames[size_t(k)].rows();
    if (frames[size_t(k)].rows() != nv)
      return Error{"smooth expression: frame " + std::to_string(k) + " has " + std::to_string(frames[size_t(k)].rows()) +
                   " vertices, the first " + std::to_string(nv)};
    if (!frames[size_t(k)].allFinite()) return Error{"smooth expression: frame " + std::to_string(k) + " is not finite"};
  }
  // One pass at one sigma: the smoothed frames (into res), or (res null) the leave-one-out cross-validation
  // score, what the automatic choice compares: the RMS over vertices and frames of each frame's error when
  // predicted by the fit of the frames around it without itself. Leaving out its neighbours too (for the
  // tracker's noise, which the temporal term correlates from frame to frame) chose narrower widths still on
  // the moderate take (tracking_bench, 2026-12-24), and a width per vertex gained 0.001 mm there and on the
  // strong take: one width per take.
  // An expression's onset is a kink in its vertices' paths (a jaw that opens within 3 frames after holding
  // still), which no quadratic follows: the centred fit pulls the still frame beside it towards the motion.
  // Where a vertex's centred fit leaves a misfit over its window above kink_ratio times that vertex's noise,
  // and the one-sided fit (the frames up to f, or from f) with the smaller misfit puts f's value further from
  // the centred one than their noise explains, the one-sided value replaces it.
  // The one-sided value's share: none where the two values lie within 3 sigma of their noise, all of it from
  // 6 sigma, a linear share between, so that neighbouring vertices either side of the threshold do not part
  // (a hard switch made the turning take's first 100 frames shake 1.17x the truth's as played).
  constexpr double kKinkZStart = 3.0, kKinkZFull = 6.0;
  struct Window {
    int lo = 0, hi = -1;
    std::vector<double> w;
    Eigen::Matrix3d Ninv = Eigen::Matrix3d::Zero();
    double dof = 0;  // the misfit's expected sum over the window is dof * sigma^2 per coordinate
    double var = 0;  // the value at f has variance var * sigma^2 per coordinate
    bool ok = false;
  };
  const auto window = [&](int lo, int hi, int f, double sigma) {
    Window W;
    W.lo = lo, W.hi = hi;
    if (hi - lo + 1 < 4) return W;  // a quadratic through 3 frames leaves no misfit to compare
    Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
    for (int k = lo; k <= hi; ++k) {
      const double d = k - f, w = std::exp(-0.5 * d * d / (sigma * sigma));
      W.w.push_back(w);
      const Eigen::Vector3d b(1.0, d, d * d);
      N += w * b * b.transpose();
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(N);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-9)) return W;
    W.Ninv = ldlt.solve(Eigen::Matrix3d::Identity());
    for (int k = lo; k <= hi; ++k) {
      const double d = k - f, w = W.w[size_t(k - lo)];
      const Eigen::Vector3d b(1.0, d, d * d);
      W.dof += w - w * w * b.dot(W.Ninv * b);
      const double a = w * W.Ninv.row(0).dot(b);
      W.var += a * a;
    }
    W.ok = W.dof > 1e-6;
    return W;
  };
  // Vertex v's fit over a window: its value at f and its misfit per coordinate (an estimate of sigma^2).
  const auto fit = [&](const Window& W, int f, Eigen::Index v, Eigen::RowVector3d& value) {
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // sum w b y^T
    for (int k = W.lo; k <= W.hi; ++k) {
      const double d = k - f;
      S += W.w[size_t(k - W.lo)] * Eigen::Vector3d(1.0, d, d * d) * frames[size_t(k)].row(v).cast<double>();
    }
    const Eigen::Matrix3d C = W.Ninv * S;
    double rss = 0;
    for (int k = W.lo; k <= W.hi; ++k) {
      const double d = k - f;
      rss += W.w[size_t(k - W.lo)] *
             (frames[size_t(k)].row(v).cast<double>() - Eigen::RowVector3d(1.0, d, d * d) * C).squaredNorm();
    }
    value = C.row(0);
    return rss / (3.0 * W.dof);
  };
  const auto pass = [&](double sigma, ExpressionSmoothResult* res) {
    const int h = std::max(1, int(std::ceil(p.window_sigmas * sigma)));
    double acc = 0, cv = 0;
    int64_t count = 0, cv_n = 0;
    // Each vertex's noise: the 25th percentile of its centred fit's misfit over (up to 64 of) the take's
    // frames, low enough that the frames whose windows hold an onset (most of the bundled recording's, with
    // six onsets in 29 frames) do not raise it; a median kept half the smear there. Per vertex, because the
    // noise differs: the parts the evidence test held barely move, the parts the graph follows carry its noise
    // (with one noise per take the moderate take lost 0.006 mm as played, docs/registration.md).
    std::vector<float> typical;
    if (res && p.kink_ratio > 0) {
      const int step = std::max(1, (n + 63) / 64);
      std::vector<std::vector<float>> m(static_cast<size_t>(nv));
      for (int f = 0; f < n; f += step) {
        if (!ok(f)) continue;
        const auto [lo, hi] = valid_window(f, h, n, ok);
        const Window W = window(lo, hi, f, sigma);
        if (!W.ok) continue;
        Eigen::RowVector3d value;
        for (Eigen::Index v = 0; v < nv; ++v) m[size_t(v)].push_back(float(fit(W, f, v, value)));
      }
      typical.assign(static_cast<size_t>(nv), 0.0f);
      for (Eigen::Index v = 0; v < nv; ++v) {
        std::vector<float>& x = m[size_t(v)];
        if (x.size() < 3) continue;  // too few frames to tell a kink from the noise
        std::nth_element(x.begin(), x.begin() + std::ptrdiff_t(x.size() / 4), x.end());
        typical[size_t(v)] = x[x.size() / 4];
      }
    }
    for (int f = 0; f < n; ++f) {
      if (!ok(f)) continue;
      const auto [lo, hi] = valid_window(f, h, n, ok);
      // Scoring (no result wanted): the fit without frame f, its error against frame f.
      const std::vector<double> a = loess_weights(lo, hi, f, sigma, !res);
      if (a.empty()) continue;
      MatrixX3d y = MatrixX3d::Zero(nv, 3);
      for (int k = lo; k <= hi; ++k) y += a[size_t(k - lo)] * frames[size_t(k)].cast<double>();
      if (res && !typical.empty()) {
        const Window C = window(lo, hi, f, sigma), L = window(lo, f, f, sigma), R = window(f, hi, f, sigma);
        // Each side's prediction of f without f (the glitch test below).
        const std::vector<double> left_loo = loess_weights(lo, f, f, sigma, true);
        const std::vector<double> right_loo = loess_weights(f, hi, f, sigma, true);
        if (C.ok && (L.ok || R.ok)) {
          for (Eigen::Index v = 0; v < nv; ++v) {
            Eigen::RowVector3d centred, left, right;
            const double noise = typical[size_t(v)];
            if (!(noise > 0)) continue;
            const double mc = fit(C, f, v, centred);
            if (!(mc > p.kink_ratio * noise)) continue;
            const double ml = L.ok ? fit(L, f, v, left) : std::numeric_limits<double>::infinity();
            const double mr = R.ok ? fit(R, f, v, right) : std::numeric_limits<double>::infinity();
            if (std::min(ml, mr) >= mc) continue;
            // Only where the centred value lies outside what the one-sided one's noise explains (3 sigma):
            // beside an onset, a window that holds it misfits while its value at f is still right.
            const Window& S = ml <= mr ? L : R;
            const Eigen::RowVector3d& side = ml <= mr ? left : right;
            const double z = (centred - side).norm() / std::sqrt(3.0 * noise * (S.var + C.var));
            if (z <= kKinkZStart) continue;
            // A kink, not a glitch: frame f belongs to its side's smooth piece, so that side's fit without f
            // predicts it within the noise. A glitch (a frame the tracker got wrong, out and back) agrees
            // with neither side and is what the centred fit rightly smooths away.
            const std::vector<double>& loo = ml <= mr ? left_loo : right_loo;
            const int loo_lo = ml <= mr ? lo : f;
            if (loo.empty()) continue;
            Eigen::RowVector3d pred = Eigen::RowVector3d::Zero();
            double loo2 = 0;
            for (int k = 0; k < int(loo.size()); ++k) {
              pred += loo[size_t(k)] * frames[size_t(loo_lo + k)].row(v).cast<double>();
              loo2 += loo[size_t(k)] * loo[size_t(k)];
            }
            if ((pred - frames[size_t(f)].row(v).cast<double>()).squaredNorm() > 9.0 * 3.0 * noise * (1.0 + loo2)) continue;
            const double share = std::min(1.0, (z - kKinkZStart) / (kKinkZFull - kKinkZStart));
            y.row(v) = centred + share * (side - centred);
            ++res->one_sided;
          }
        }
      }
      const MatrixX3d d = y - frames[size_t(f)].cast<double>();
      if (!res) {
        cv += d.squaredNorm();
        cv_n += nv;
        continue;
      }
      const Eigen::VectorXd moved = d.rowwise().norm();
      acc += moved.squaredNorm();
      count += nv;
      res->max_correction_mm = std::max(res->max_correction_mm, moved.size() ? moved.maxCoeff() : 0.0);
      res->frames[size_t(f)] = y.cast<float>();
      ++res->smoothed;
    }
    if (res) res->rms_correction_mm = count ? std::sqrt(acc / double(count)) : 0.0;
    return cv_n > 0 ? std::sqrt(cv / double(cv_n)) : std::numeric_limits<double>::infinity();
  };
  ExpressionSmoothResult out;
  out.frames = frames;
  if (p.sigma_frames == 0 || n < 3 || nv <= 0) return out;
  out.sigma_frames = p.sigma_frames;
  if (p.sigma_frames < 0) out.sigma_frames = choose_sigma(p.auto_sigmas_frames, pass, out.cv_mm);
  if (out.sigma_frames > 0) pass(out.sigma_frames, &out);
  return out;
}

PoseError pose_error(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B, const Eigen::Vector3d& at_mm) {
  PoseError e;
  const Eigen::Matrix3d dR = A.topLeftCorner<3, 3>() * B.topLeftCorner<3, 3>().transpose();
  e.rotation_deg = Eigen::AngleAxisd(dR).angle() * 180.0 / 3.14159265358979323846;
  const Eigen::Vector3d a = A.topLeftCorner<3, 3>() * at_mm + A.topRightCorner<3, 1>();
  const Eigen::Vector3d b = B.topLeftCorner<3, 3>() * at_mm + B.topRightCorner<3, 1>();
  e.translation_mm = (a - b).norm();
  return e;
}

}  // namespace meshreel
