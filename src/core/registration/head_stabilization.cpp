// Head stabilisation by robust Kabsch fits per frame (head_stabilization.h).
#include "meshreel/head_stabilization.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "meshreel/kabsch.h"

namespace meshreel {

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
  if (!(p.sigma_frames >= 0) || !(p.window_sigmas > 0) || !(p.max_correction_deg >= 0) ||
      !(p.max_correction_mm >= 0))
    return Error{"smooth head track: sigma_frames, window_sigmas and the correction limits must be positive"};
  if (!c.allFinite()) return Error{"smooth head track: the centre is not finite"};
  for (size_t k = 0; k < T.size(); ++k)
    if (!T[k].allFinite()) return Error{"smooth head track: frame " + std::to_string(k) + "'s pose is not finite"};
  HeadTrackSmoothResult out;
  out.T_frame_model = T;
  const int n = int(T.size());
  if (p.sigma_frames == 0 || n < 3) return out;
  const int h = std::max(1, int(std::ceil(p.window_sigmas * p.sigma_frames)));
  const double deg = 180.0 / 3.14159265358979323846;
  int smoothed = 0;
  const auto ok = [&](int k) { return valid.empty() || valid[size_t(k)] != 0; };
  for (int f = 0; f < n; ++f) {
    if (!ok(f)) continue;
    // The piece of valid frames around f, within reach.
    int lo = f, hi = f;
    while (lo > std::max(0, f - h) && ok(lo - 1)) --lo;
    while (hi < std::min(n - 1, f + h) && ok(hi + 1)) ++hi;
    if (hi - lo < 2) continue;  // fewer than three frames cannot hold a quadratic: the frame's own pose

    const Eigen::Matrix3d Rf = T[size_t(f)].topLeftCorner<3, 3>();
    // Weighted least squares of y(k) = a + b (k - f) + q (k - f)^2, per component of the rotation's tangent
    // vector at Rf and of the centre's position; the answer is a (the fit at k = f).
    Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
    Eigen::Matrix<double, 3, 6> rhs = Eigen::Matrix<double, 3, 6>::Zero();
    for (int k = lo; k <= hi; ++k) {
      const double d = k - f, w = std::exp(-0.5 * d * d / (p.sigma_frames * p.sigma_frames));
      const Eigen::Vector3d basis(1.0, d, d * d);
      const Eigen::AngleAxisd aa(Rf.transpose() * T[size_t(k)].topLeftCorner<3, 3>());
      Eigen::Matrix<double, 1, 6> y;
      y << (aa.angle() * aa.axis()).transpose(),
          (T[size_t(k)].topLeftCorner<3, 3>() * c + T[size_t(k)].topRightCorner<3, 1>()).transpose();
      N += w * basis * basis.transpose();
      rhs += w * basis * y;
    }
    const Eigen::LDLT<Eigen::Matrix3d> ldlt(N);
    if (ldlt.info() != Eigen::Success) continue;
    const Eigen::Matrix<double, 1, 6> a = ldlt.solve(rhs).row(0);
    const Eigen::Vector3d r = a.head<3>().transpose(), pc = a.tail<3>().transpose();
    const Eigen::Matrix3d R = r.norm() > 0 ? Eigen::Matrix3d(Rf * Eigen::AngleAxisd(r.norm(), r / r.norm()).toRotationMatrix())
                                           : Rf;
    const double dr = r.norm() * deg;
    const double dt = (pc - (Rf * c + T[size_t(f)].topRightCorner<3, 1>())).norm();
    if (dr > p.max_correction_deg || dt > p.max_correction_mm) {
      ++out.kept;
      continue;
    }
    Eigen::Matrix4d S = Eigen::Matrix4d::Identity();
    S.topLeftCorner<3, 3>() = R;
    S.topRightCorner<3, 1>() = pc - R * c;
    out.T_frame_model[size_t(f)] = S;
    out.mean_correction_deg += dr, out.mean_correction_mm += dt;
    ++smoothed;
    out.max_correction_deg = std::max(out.max_correction_deg, dr);
    out.max_correction_mm = std::max(out.max_correction_mm, dt);
  }
  out.smoothed = smoothed;
  if (smoothed > 0) out.mean_correction_deg /= smoothed, out.mean_correction_mm /= smoothed;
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
