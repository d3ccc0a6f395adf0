// Head stabilisation (head_stabilization.h): a take with a known head motion and a known deformation is split
// back into the motion and the deformation in the model's frame.
#include "meshreel/head_stabilization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>

#include <Eigen/Geometry>

#include "meshreel/ict_sequence.h"
#include "meshreel/kabsch.h"
#include "synthetic.h"

namespace meshreel {
namespace {

double rms(const MatrixX3f& a, const MatrixX3f& b) { return std::sqrt((a - b).rowwise().squaredNorm().mean()); }

// A take with a known head motion and a known expression per frame.
struct KnownTake {
  std::vector<MatrixX3f> frames, expression;
  std::vector<Eigen::Matrix4d> poses;
  void add(const MatrixX3f& X, const Eigen::Matrix4d& T) {
    expression.push_back(X);
    poses.push_back(T);
    frames.push_back(transform_points(X, T));
  }
};

// Every frame's recovered pose (at the rest shape's centre) and model-frame shape against the truth.
void expect_recovered(const StabilizeResult& r, const MatrixX3f& rest, const std::vector<Eigen::Matrix4d>& poses,
                      const std::vector<MatrixX3f>& expression, double max_deg, double max_mm, double max_rms_mm) {
  ASSERT_EQ(r.frames.size(), poses.size());
  const Eigen::Vector3d centre = rest.cast<double>().colwise().mean().transpose();
  for (size_t k = 0; k < poses.size(); ++k) {
    const PoseError e = pose_error(r.T_frame_model[k], poses[k], centre);
    EXPECT_LT(e.rotation_deg, max_deg) << "frame " << k;
    EXPECT_LT(e.translation_mm, max_mm) << "frame " << k;
    EXPECT_LT(rms(r.frames[k], expression[k]), max_rms_mm) << "frame " << k;
  }
}

TEST(HeadStabilization, SplitsAKnownMotionFromALocalDeformation) {
  // A surface whose quarter with x > 90 mm "opens its jaw" by up to 8 mm while the whole moves rigidly.
  const Mesh rest = test::height_field(0, 120, 0, 80, 2.0);
  KnownTake take;
  for (int k = 0; k < 8; ++k) {
    MatrixX3f X = rest.V;
    for (Eigen::Index i = 0; i < X.rows(); ++i)
      if (X(i, 0) > 90) X(i, 1) -= float(k * (X(i, 0) - 90) / 30.0);  // up to 7 x 1 mm at the far edge
    take.add(X, test::make_transform(3.0 * k, -2.0 * k, 1.0 * k, Eigen::Vector3d(5.0 * k, -3, 700)));
  }
  const std::vector<MatrixX3f>& frames = take.frames;
  const std::vector<Eigen::Matrix4d>& poses = take.poses;
  auto r = stabilize_take(rest.V, frames);
  ASSERT_TRUE(r) << r.error().message;
  // The jaw's deformation fades in from 0 at x = 90 mm, so the vertices next to that line are nearly still and
  // pull the fit a little: ~0.1 deg at the widest opening (the bound is 0.5 deg and 1 mm). The
  // deformation comes back in the model's frame, the still part where it was.
  expect_recovered(*r, rest.V, take.poses, take.expression, 0.2, 0.15, 0.15);
  const Eigen::Vector3d centre = rest.V.cast<double>().colwise().mean().transpose();
  // A plain (unweighted) Kabsch fit tilts towards the jaw: the robust one is far closer.
  const RigidFit plain = fit_rigid(rest.V.cast<double>(), frames.back().cast<double>());
  const double plain_deg = pose_error(plain.T_target_source, poses.back(), centre).rotation_deg;
  EXPECT_LT(pose_error(r->T_frame_model.back(), poses.back(), centre).rotation_deg, 0.2 * plain_deg)
      << "plain Kabsch " << plain_deg << " deg";
  EXPECT_LT(r->stable_rms_mm.back(), 0.1);
  EXPECT_GT(r->stable_fraction.back(), 0.6);
  EXPECT_LT(r->stable_fraction.back(), 0.95) << "the jaw counted as stable";
}

// The ICT face part under two expressions growing frame by frame (weights wa k and wb k) while the head moves
// by pose(k). Empty without the ICT FaceKit (why_not says so); a model that does not load is a failure.
struct IctTake {
  Mesh face;
  KnownTake take;
};
std::optional<IctTake> ict_take(const char* a, double wa, const char* b, double wb, int frames,
                                const std::function<Eigen::Matrix4d(int)>& pose, std::string& why_not) {
  const std::string dir = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit";
  if (!std::filesystem::exists(dir + "/ict_expressions_f32.bin")) {
    why_not = "no ICT FaceKit in " + dir;
    return std::nullopt;
  }
  auto model = load_ict_face_model(dir);
  const int ia = model ? model->shape_index(a) : -1, ib = model ? model->shape_index(b) : -1;
  if (!model || ia < 0 || ib < 0) {
    ADD_FAILURE() << (model ? std::string("no ") + a + " or " + b + " in the ICT model" : model.error().message);
    return std::nullopt;
  }
  IctTake t;
  t.face = ict_face_part(model->neutral);
  for (int k = 0; k < frames; ++k) {
    std::vector<double> w(model->deltas.size(), 0.0);
    w[size_t(ia)] = wa * k;
    w[size_t(ib)] = wb * k;
    t.take.add(MatrixX3f(model->pose(w).topRows(t.face.V.rows())), pose(k));
  }
  return t;
}

TEST(HeadStabilization, TheIctFaceUnderARecordedLikeHeadMotion) {
  std::string why_not;
  const auto t = ict_take("jawOpen", 0.15, "mouthSmile_L", 0.2, 5, [](int k) {
    return test::make_transform(180 + 2.0 * k, 4.0 * k, -1.5 * k, Eigen::Vector3d(3.0 * k, 2, 800));
  }, why_not);
  if (!t) GTEST_SKIP() << why_not;
  auto r = stabilize_take(t->face.V, t->take.frames);
  ASSERT_TRUE(r) << r.error().message;
  // The bound for the tracked takes is 0.5 deg and 1 mm; on exact frames the fit is far inside it.
  expect_recovered(*r, t->face.V, t->take.poses, t->take.expression, 0.1, 0.2, 0.2);
}

TEST(HeadStabilization, FinerRoundsKeepOnlyWhatDidNotDeform) {
  // A cheek puff and a smile move much of the face by tenths of a millimetre, which a fit at c = 0.5 mm still
  // counts; the rounds down to 0.1 mm keep the parts that did not move at all. Measured on the moderate
  // tracking take's true frames: 0.033 -> 0.006 deg mean (tracking_bench).
  std::string why_not;
  const auto t = ict_take("cheekPuff_L", 0.13, "mouthSmile_R", 0.11, 4, [](int k) {
    return test::make_transform(180 + 1.0 * k, 2.0 * k, -1.0 * k, Eigen::Vector3d(2.0 * k, 1, 800));
  }, why_not);
  if (!t) GTEST_SKIP() << why_not;
  StabilizeParams coarse;
  coarse.fine_scale_mm = 0;  // the rounds at c = 0.5 mm only
  auto a = stabilize_take(t->face.V, t->take.frames, coarse), b = stabilize_take(t->face.V, t->take.frames);
  ASSERT_TRUE(a && b);
  const Eigen::Vector3d centre = t->face.V.cast<double>().colwise().mean().transpose();
  double deg_a = 0, deg_b = 0;
  for (size_t k = 0; k < t->take.poses.size(); ++k) {
    deg_a += pose_error(a->T_frame_model[k], t->take.poses[k], centre).rotation_deg;
    deg_b += pose_error(b->T_frame_model[k], t->take.poses[k], centre).rotation_deg;
  }
  std::printf("mean rotation error: %.4f deg at c = 0.5 mm, %.4f deg with the finer rounds\n", deg_a / 4, deg_b / 4);
  EXPECT_LT(deg_b, 0.5 * deg_a);
  expect_recovered(*b, t->face.V, t->take.poses, t->take.expression, 0.02, 0.05, 0.05);
}

TEST(HeadStabilization, BadInputIsAnError) {
  const Mesh rest = test::height_field(0, 20, 0, 20, 2.0);
  EXPECT_FALSE(stabilize_take(rest.V, {MatrixX3f(rest.V.topRows(10))}));
  MatrixX3f bad = rest.V;
  bad(3, 1) = std::nanf("");
  EXPECT_FALSE(stabilize_take(rest.V, {bad}));
  EXPECT_FALSE(stabilize_take(MatrixX3f(2, 3), {}));
  StabilizeParams p;
  p.scale_mm = 0;
  EXPECT_FALSE(stabilize_take(rest.V, {rest.V}, p));
}


// A head pose from yaw/pitch (degrees) and the centre's position (mm), about `centre`.
Eigen::Matrix4d head_pose(double yaw_deg, double pitch_deg, const Eigen::Vector3d& at, const Eigen::Vector3d& centre) {
  const double r = 3.14159265358979323846 / 180;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw_deg * r, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch_deg * r, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = at - R * centre;
  return T;
}

// Mean rotation error (deg) and the RMS second difference of the centre's path (mm per frame^2).
std::pair<double, double> track_error(const std::vector<Eigen::Matrix4d>& T, const std::vector<Eigen::Matrix4d>& truth,
                                      const Eigen::Vector3d& centre) {
  double deg = 0, acc = 0;
  for (size_t k = 0; k < T.size(); ++k) deg += pose_error(T[k], truth[k], centre).rotation_deg / double(T.size());
  const Eigen::Vector3d far = centre + Eigen::Vector3d(80, 0, 0);  // a point 80 mm off the centre (an ear)
  for (size_t k = 1; k + 1 < T.size(); ++k) {
    const auto at = [&](size_t j) { return Eigen::Vector3d(T[j].topLeftCorner<3, 3>() * far + T[j].topRightCorner<3, 1>()); };
    acc += (at(k + 1) - 2 * at(k) + at(k - 1)).squaredNorm() / double(T.size() - 2);
  }
  return {deg, std::sqrt(acc)};
}

TEST(HeadTrackSmoothing, DampsPoseNoiseOnATurningHead) {
  // 120 frames of a head yawing +-20 deg over 60 frames and drifting, each pose estimate off by 0.05 deg
  // and 0.05 mm of noise: the smoothed track is nearer the truth and its jitter is a fraction of the noise's.
  const Eigen::Vector3d c(0, 0, 800);
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 1);
  std::vector<Eigen::Matrix4d> truth, noisy;
  for (int k = 0; k < 120; ++k) {
    const double ph = 2 * 3.14159265358979323846 * k / 60.0;
    const Eigen::Vector3d at(10 * std::sin(ph), 3 * std::cos(ph), 800 + 5 * std::sin(0.5 * ph));
    truth.push_back(head_pose(20 * std::sin(ph), 4 * std::cos(ph), at, c));
    noisy.push_back(head_pose(20 * std::sin(ph) + 0.05 * n(rng), 4 * std::cos(ph) + 0.05 * n(rng),
                              at + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng)), c));
  }
  auto r = smooth_head_track(noisy, c);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->smoothed, 120);
  EXPECT_EQ(r->kept, 0);
  const auto before = track_error(noisy, truth, c), after = track_error(r->T_frame_model, truth, c);
  const auto truth_jitter = track_error(truth, truth, c).second;
  EXPECT_LT(after.first, 0.8 * before.first);
  EXPECT_LT(after.second - truth_jitter, 0.5 * (before.second - truth_jitter));
  // Sigma 0 is off: the track comes back as it went in.
  HeadTrackSmoothParams off;
  off.sigma_frames = 0;
  auto same = smooth_head_track(noisy, c, off);
  ASSERT_TRUE(same);
  for (size_t k = 0; k < noisy.size(); ++k) EXPECT_TRUE(same->T_frame_model[k].isApprox(noisy[k]));
}

TEST(HeadTrackSmoothing, KeepsASteadilyAcceleratingTurnAndTheEnds) {
  // A yaw growing as a quadratic in time (and a translation that does too) is what the local fit models:
  // every frame, the two ends included, comes back unchanged.
  const Eigen::Vector3d c(0, 0, 800);
  std::vector<Eigen::Matrix4d> track;
  for (int k = 0; k < 30; ++k)
    track.push_back(head_pose(0.02 * k * k, 0.1 * k, Eigen::Vector3d(0.3 * k, 0.01 * k * k, 800), c));
  auto r = smooth_head_track(track, c);
  ASSERT_TRUE(r);
  for (size_t k = 0; k < track.size(); ++k) {
    const PoseError e = pose_error(r->T_frame_model[k], track[k], c);
    EXPECT_LT(e.rotation_deg, 0.01) << "frame " << k;
    EXPECT_LT(e.translation_mm, 0.01) << "frame " << k;
  }
}

TEST(HeadTrackSmoothing, FailedFramesAndCutsKeepTheirPoses) {
  const Eigen::Vector3d c(0, 0, 800);
  std::vector<Eigen::Matrix4d> track;
  for (int k = 0; k < 20; ++k) track.push_back(head_pose(k < 10 ? 0.0 : 15.0, 0, Eigen::Vector3d(0, 0, 800), c));
  // A cut of 15 deg between frames 9 and 10: the frames beside it would move by degrees, so they keep theirs.
  auto r = smooth_head_track(track, c);
  ASSERT_TRUE(r);
  EXPECT_GT(r->kept, 0);
  for (size_t k = 0; k < track.size(); ++k)
    EXPECT_LT(pose_error(r->T_frame_model[k], track[k], c).rotation_deg, 2.0) << "frame " << k;
  // A failed frame (its pose is the last good shape's, not a measurement) is neither used nor changed.
  std::vector<Eigen::Matrix4d> t2(10, head_pose(0, 0, Eigen::Vector3d(0, 0, 800), c));
  t2[5] = head_pose(1.0, 0, Eigen::Vector3d(0, 0, 800), c);
  std::vector<uint8_t> valid(10, 1);
  valid[5] = 0;
  auto r2 = smooth_head_track(t2, c, {}, valid);
  ASSERT_TRUE(r2);
  EXPECT_TRUE(r2->T_frame_model[5].isApprox(t2[5]));
  for (int k : {3, 4, 6, 7}) EXPECT_LT(pose_error(r2->T_frame_model[size_t(k)], t2[0], c).rotation_deg, 1e-6) << k;
}

TEST(HeadTrackSmoothing, BadInputIsAnError) {
  const Eigen::Vector3d c(0, 0, 800);
  std::vector<Eigen::Matrix4d> track(5, Eigen::Matrix4d::Identity());
  EXPECT_FALSE(smooth_head_track(track, c, {}, std::vector<uint8_t>(4, 1)));
  HeadTrackSmoothParams p;
  p.sigma_frames = -2;  // -1 is automatic; other negative widths are not widths
  EXPECT_FALSE(smooth_head_track(track, c, p));
  track[2](0, 3) = std::nan("");
  auto r = smooth_head_track(track, c);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("frame 2"), std::string::npos) << r.error().message;
}

TEST(HeadTrackSmoothing, TheAutomaticWidthFollowsHowFastTheHeadMoves) {
  // The same pose noise on a slow turn (a 120-frame period) and a fast shake (a 10-frame period): the
  // cross-validation takes a wider window for the slow one, and on each the automatic track is no further
  // from the truth than the narrowest fixed width's.
  const Eigen::Vector3d c(0, 0, 800);
  const auto run = [&](double period, std::vector<Eigen::Matrix4d>& truth, std::vector<Eigen::Matrix4d>& noisy) {
    std::mt19937 rng(11);
    std::normal_distribution<double> n(0, 1);
    for (int k = 0; k < 120; ++k) {
      const double ph = 2 * 3.14159265358979323846 * k / period;
      const Eigen::Vector3d at(5 * std::sin(ph), 0, 800);
      truth.push_back(head_pose(10 * std::sin(ph), 0, at, c));
      noisy.push_back(head_pose(10 * std::sin(ph) + 0.05 * n(rng), 0.05 * n(rng),
                                at + 0.05 * Eigen::Vector3d(n(rng), n(rng), n(rng)), c));
    }
  };
  std::vector<Eigen::Matrix4d> slow_truth, slow, fast_truth, fast;
  run(120, slow_truth, slow);
  run(10, fast_truth, fast);
  auto a = smooth_head_track(slow, c), b = smooth_head_track(fast, c);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->cv_mm.size(), 4u);
  EXPECT_GT(a->sigma_frames, b->sigma_frames) << "slow " << a->sigma_frames << ", fast " << b->sigma_frames;
  HeadTrackSmoothParams one;
  one.sigma_frames = 1;
  auto a1 = smooth_head_track(slow, c, one), b1 = smooth_head_track(fast, c, one);
  ASSERT_TRUE(a1 && b1);
  EXPECT_LE(track_error(a->T_frame_model, slow_truth, c).first, track_error(a1->T_frame_model, slow_truth, c).first);
  EXPECT_LE(track_error(b->T_frame_model, fast_truth, c).first, 1.001 * track_error(b1->T_frame_model, fast_truth, c).first);
}

// A face of n vertices whose expression rises and falls once (a Gaussian bump in time peaking at frame 30,
// `width` frames wide, up to 3 mm per vertex), and the same with 0.1 mm of noise per coordinate and frame.
void expression_take(int frames, double width, std::vector<MatrixX3f>& truth, std::vector<MatrixX3f>& noisy) {
  std::mt19937 rng(5);
  std::normal_distribution<double> n(0, 1);
  std::uniform_real_distribution<double> u(-1, 1);
  const int nv = 300;
  MatrixX3f rest(nv, 3), dir(nv, 3);
  for (int i = 0; i < nv; ++i) {
    rest.row(i) << float(50 * u(rng)), float(50 * u(rng)), float(10 * u(rng));
    dir.row(i) << float(3 * u(rng)), float(3 * u(rng)), float(3 * u(rng));
  }
  for (int k = 0; k < frames; ++k) {
    const double b = std::exp(-0.5 * (k - 30) * (k - 30) / (width * width));
    MatrixX3f V = rest + float(b) * dir;
    truth.push_back(V);
    for (int i = 0; i < nv; ++i)
      for (int j = 0; j < 3; ++j) V(i, j) += float(0.1 * n(rng));
    noisy.push_back(V);
  }
}

double take_rms(const std::vector<MatrixX3f>& a, const std::vector<MatrixX3f>& b) {
  double s = 0;
  int64_t n = 0;
  for (size_t k = 0; k < a.size(); ++k) s += (a[k] - b[k]).rowwise().squaredNorm().sum(), n += a[k].rows();
  return std::sqrt(s / double(n));
}

double take_jitter(const std::vector<MatrixX3f>& a) {
  double s = 0;
  int64_t n = 0;
  for (size_t k = 1; k + 1 < a.size(); ++k) s += (a[k + 1] - 2 * a[k] + a[k - 1]).rowwise().squaredNorm().sum(), n += a[k].rows();
  return std::sqrt(s / double(n));
}

TEST(ExpressionSmoothing, DampsNoiseAndKeepsTheExpression) {
  // An expression over ~16 frames under sensor-like noise: the automatic width brings the frames nearer the
  // true expression and takes most of the jitter out, without flattening the peak.
  std::vector<MatrixX3f> truth, noisy;
  expression_take(60, 4.0, truth, noisy);
  auto r = smooth_expression(noisy);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_GT(r->sigma_frames, 0);
  EXPECT_EQ(r->smoothed, 60);
  EXPECT_LT(take_rms(r->frames, truth), 0.6 * take_rms(noisy, truth));
  EXPECT_LT(take_jitter(r->frames), 0.3 * take_jitter(noisy)) << "truth's " << take_jitter(truth);
  const double peak = (truth[30] - truth[0]).rowwise().norm().mean();
  const double kept = (r->frames[30] - r->frames[0]).rowwise().norm().mean();
  EXPECT_GT(kept, 0.95 * peak) << "the peak was flattened";
  // A path that is a quadratic in time is what the local fit models: it comes back as it went in, the ends too.
  std::vector<MatrixX3f> quad;
  for (int k = 0; k < 20; ++k) quad.push_back(truth[0] + float(0.01 * k * k - 0.1 * k) * (truth[30] - truth[0]));
  ExpressionSmoothParams wide;
  wide.sigma_frames = 3;
  auto q = smooth_expression(quad, wide);
  ASSERT_TRUE(q);
  EXPECT_LT(take_rms(q->frames, quad), 1e-4);
  // Sigma 0 is off.
  ExpressionSmoothParams off;
  off.sigma_frames = 0;
  auto same = smooth_expression(noisy, off);
  ASSERT_TRUE(same);
  EXPECT_EQ(same->smoothed, 0);
  EXPECT_EQ(take_rms(same->frames, noisy), 0.0);
}

TEST(ExpressionSmoothing, TheAutomaticWidthFollowsHowFastTheFaceMoves) {
  // The same noise on a slow expression (~30 frames) and a quick one (~4 frames, a blink): the quick one gets
  // the narrower window, and on it the automatic choice is no worse than the narrowest width.
  std::vector<MatrixX3f> slow_truth, slow, quick_truth, quick;
  expression_take(60, 8.0, slow_truth, slow);
  expression_take(60, 1.0, quick_truth, quick);
  auto a = smooth_expression(slow), b = smooth_expression(quick);
  ASSERT_TRUE(a && b);
  EXPECT_EQ(a->cv_mm.size(), 4u);
  EXPECT_GT(a->sigma_frames, b->sigma_frames) << "slow " << a->sigma_frames << ", quick " << b->sigma_frames;
  ExpressionSmoothParams one;
  one.sigma_frames = 1;
  auto b1 = smooth_expression(quick, one);
  ASSERT_TRUE(b1);
  EXPECT_LE(take_rms(b->frames, quick_truth), 1.001 * take_rms(b1->frames, quick_truth));
}

TEST(ExpressionSmoothing, AnOnsetStaysWhereItIs) {
  // The bundled recording's jaw: the face holds still for 20 frames, opens within 3 and stays open, under
  // the same noise. A centred quadratic pulls the last still frames towards the opening and the first open
  // ones back; the one-sided fit (kink_ratio, track --keep-onsets) keeps the onset where it is and smooths
  // the rest as before.
  std::vector<MatrixX3f> truth, noisy, unused;
  expression_take(40, 4.0, truth, unused);
  std::mt19937 rng(9);
  std::normal_distribution<double> n(0, 1);
  const MatrixX3f rest = truth[0], dir = (truth[30] - truth[0]) * 3.0f;
  truth.clear();
  for (int k = 0; k < 40; ++k) {
    const double b = std::clamp((k - 20) / 3.0, 0.0, 1.0);
    MatrixX3f V = rest + float(b) * dir;
    truth.push_back(V);
    for (Eigen::Index i = 0; i < V.rows(); ++i)
      for (int j = 0; j < 3; ++j) V(i, j) += float(0.1 * n(rng));
    noisy.push_back(V);
  }
  ExpressionSmoothParams p;
  p.sigma_frames = 1.5;
  ExpressionSmoothParams centred = p;
  EXPECT_EQ(centred.kink_ratio, 0.0) << "off by default (docs/registration.md, \"Keeping the onsets\")";
  p.kink_ratio = 4;  // what meshreel track --keep-onsets sets
  auto kept = smooth_expression(noisy, p), pulled = smooth_expression(noisy, centred);
  ASSERT_TRUE(kept && pulled);
  EXPECT_GT(kept->one_sided, 0);
  EXPECT_EQ(pulled->one_sided, 0);
  // The kinks, frames 20 (the last still one) and 23 (the first fully open one), measured 0.35 mm from the
  // truth against 0.90 centred and 0.17 not smoothed (the one-sided value's share ramps in, and vertices whose
  // side does not predict the frame keep the centred one); the frames around them as the centred fit leaves
  // them (its value there lies within the one-sided fit's noise).
  for (int k = 16; k < 28; ++k) {
    const double e_kept = take_rms({kept->frames[size_t(k)]}, {truth[size_t(k)]});
    const double e_pulled = take_rms({pulled->frames[size_t(k)]}, {truth[size_t(k)]});
    const double e_raw = take_rms({noisy[size_t(k)]}, {truth[size_t(k)]});
    if (k == 20 || k == 23) {
      EXPECT_LT(e_kept, 0.5 * e_pulled) << "frame " << k;
      EXPECT_LT(e_kept, 2.5 * e_raw) << "frame " << k;
    } else {
      EXPECT_LT(e_kept, 1.02 * e_pulled) << "frame " << k;
    }
  }
  // Away from the onset it smooths as before: the still and the open stretches' noise is damped alike.
  std::vector<MatrixX3f> a(kept->frames.begin(), kept->frames.begin() + 15), b(pulled->frames.begin(), pulled->frames.begin() + 15),
      t(truth.begin(), truth.begin() + 15), raw(noisy.begin(), noisy.begin() + 15);
  EXPECT_LT(take_rms(a, t), 1.05 * take_rms(b, t));
  EXPECT_LT(take_rms(a, t), 0.7 * take_rms(raw, t));
  // The whole take: nearer the truth than the centred fit.
  EXPECT_LT(take_rms(kept->frames, truth), take_rms(pulled->frames, truth));
}

TEST(ExpressionSmoothing, FailedFramesSplitTheTakeAndBadInputIsAnError) {
  std::vector<MatrixX3f> truth, noisy;
  expression_take(30, 4.0, truth, noisy);
  std::vector<uint8_t> valid(30, 1);
  valid[10] = 0;
  noisy[10] = noisy[9];  // a failed frame holds the last good shape
  ExpressionSmoothParams p;
  p.sigma_frames = 1.5;
  auto r = smooth_expression(noisy, p, valid);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(take_rms({r->frames[10]}, {noisy[10]}), 0.0) << "a failed frame is not a measurement to change";
  EXPECT_EQ(r->smoothed, 29);
  // Frame 9's window ends at the failed frame: it is fitted from 0..9 alone, so frame 10's copy of it does not
  // pull it (the same as the take cut there).
  std::vector<MatrixX3f> head(noisy.begin(), noisy.begin() + 10);
  auto cut = smooth_expression(head, p);
  ASSERT_TRUE(cut);
  EXPECT_LT(take_rms({r->frames[9]}, {cut->frames[9]}), 1e-5);
  EXPECT_FALSE(smooth_expression(noisy, p, std::vector<uint8_t>(29, 1)));
  p.sigma_frames = -3;
  EXPECT_FALSE(smooth_expression(noisy, p));
  p.sigma_frames = 1;
  auto other = noisy;
  other[4] = MatrixX3f::Zero(7, 3);
  auto e = smooth_expression(other, p);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("frame 4"), std::string::npos) << e.error().message;
  other = noisy;
  other[6](2, 1) = std::nanf("");
  e = smooth_expression(other, p);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("frame 6"), std::string::npos) << e.error().message;
}

}  // namespace
}  // namespace meshreel
