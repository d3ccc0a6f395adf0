// Head stabilisation (head_stabilization.h): a take with a known head motion and a known deformation is split
// back into the motion and the deformation in the model's frame.
#include "meshreel/head_stabilization.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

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

TEST(HeadStabilization, TheIctFaceUnderARecordedLikeHeadMotion) {
  const std::string dir = std::string(MESHREEL_SHARED_DATA_DIR) + "/ict-facekit";
  if (!std::filesystem::exists(dir + "/ict_expressions_f32.bin")) GTEST_SKIP() << "no ICT FaceKit in " << dir;
  auto model = load_ict_face_model(dir);
  ASSERT_TRUE(model) << model.error().message;
  const Mesh face = ict_face_part(model->neutral);
  const int jaw = model->shape_index("jawOpen"), smile = model->shape_index("mouthSmile_L");
  ASSERT_GE(jaw, 0);
  ASSERT_GE(smile, 0);
  KnownTake take;
  for (int k = 0; k < 5; ++k) {
    std::vector<double> w(model->deltas.size(), 0.0);
    w[size_t(jaw)] = 0.15 * k;
    w[size_t(smile)] = 0.2 * k;
    const MatrixX3f X = MatrixX3f(model->pose(w).topRows(face.V.rows()));
    take.add(X, test::make_transform(180 + 2.0 * k, 4.0 * k, -1.5 * k, Eigen::Vector3d(3.0 * k, 2, 800)));
  }
  auto r = stabilize_take(face.V, take.frames);
  ASSERT_TRUE(r) << r.error().message;
  // The bound for the tracked takes is 0.5 deg and 1 mm; on exact frames the fit is far inside it.
  expect_recovered(*r, face.V, take.poses, take.expression, 0.1, 0.2, 0.2);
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

}  // namespace
}  // namespace meshreel
