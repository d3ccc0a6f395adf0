// The recorded ARKit performance (../shared/data/performances/llv-dao) and its mapping onto the ICT face.
#include "meshreel/arkit_performance.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "meshreel/ict_sequence.h"
#include "test_support.h"

namespace meshreel {
namespace {

const std::string kShared = MESHREEL_SHARED_DATA_DIR;
const std::string kDao = kShared + "/performances/llv-dao/dao_frames.csv";
const std::string kIct = kShared + "/ict-facekit";

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

TEST(ArkitPerformance, ReadsTheRecordedTake) {
  if (!std::filesystem::exists(kDao)) GTEST_SKIP() << "no recorded performance at " << kDao;
  auto p = read_arkit_csv(kDao);
  ASSERT_TRUE(p) << p.error().message;
  EXPECT_EQ(p->num_frames(), 180);
  EXPECT_EQ(p->channels.size(), 52u);  // the ARKit set; head and eye rotations are not weights
  EXPECT_TRUE(contains(p->channels, "EyeBlinkLeft"));
  EXPECT_TRUE(contains(p->channels, "TongueOut"));
  EXPECT_FALSE(contains(p->channels, "HeadYaw"));
  EXPECT_GE(p->weights.minCoeff(), 0.0);
  EXPECT_LE(p->weights.maxCoeff(), 1.0);
  // The head turns: yaw spans tenths of a radian, not degrees (the column is in radians).
  const double yaw_span = p->head_ypr_rad.col(0).maxCoeff() - p->head_ypr_rad.col(0).minCoeff();
  EXPECT_GT(yaw_span, 0.1);
  EXPECT_LT(yaw_span, 1.5);
  ASSERT_EQ(p->frame_number.size(), 180u);
  EXPECT_LT(p->frame_number.front(), p->frame_number.back());
}

TEST(ArkitPerformance, MapsOntoTheIctExpressions) {
  if (!std::filesystem::exists(kDao) || !std::filesystem::exists(kIct + "/ict_expressions.json"))
    GTEST_SKIP() << "no recorded performance or ICT FaceKit in " << kShared;
  auto p = read_arkit_csv(kDao);
  ASSERT_TRUE(p) << p.error().message;
  auto model = load_ict_face_model(kIct);
  ASSERT_TRUE(model) << model.error().message;
  ASSERT_EQ(model->shape_names.size(), 57u);
  auto d = arkit_to_ict(*p, model->shape_names);
  ASSERT_TRUE(d) << d.error().message;
  EXPECT_EQ(d->weights.rows(), 180);
  EXPECT_EQ(d->weights.cols(), 57);
  EXPECT_GE(d->weights.minCoeff(), 0.0);
  EXPECT_LE(d->weights.maxCoeff(), 1.0);
  // TongueOut has no ICT shape; the pupils and ICT's cheekRaiser no ARKit channel.
  EXPECT_TRUE(contains(d->unmapped, "TongueOut"));
  EXPECT_TRUE(contains(d->undriven, "PupilDilate_L"));
  EXPECT_EQ(d->unmapped.size(), 1u);  // TongueOut only: JawLeft and MouthLeft are directions
  // A split name drives both sides with the same weight.
  const int bl = model->shape_index("browInnerUp_L"), br = model->shape_index("browInnerUp_R");
  ASSERT_GE(bl, 0);
  EXPECT_GT(d->weights.col(bl).maxCoeff(), 0.3);
  EXPECT_EQ(d->weights.col(bl), d->weights.col(br));
  // The rest face reads as neutral: every channel's 5th percentile maps to 0.
  for (Eigen::Index s = 0; s < d->weights.cols(); ++s) {
    Eigen::VectorXd c = d->weights.col(s);
    std::sort(c.data(), c.data() + c.size());
    EXPECT_EQ(c[8], 0.0) << d->shape_names[size_t(s)];
  }
  // mouthClose never exceeds jawOpen.
  const int mc = model->shape_index("mouthClose"), jo = model->shape_index("jawOpen");
  EXPECT_TRUE((d->weights.col(mc).array() <= d->weights.col(jo).array()).all());
  // The jaw really moves in this take (JawOpen peaks near 0.78 as recorded).
  EXPECT_GT(d->weights.col(jo).maxCoeff(), 0.6);
}

TEST(ArkitPerformance, BadFilesNameTheFileAndTheProblem) {
  test_support::TempDir dir;
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir.file(name), std::ios::binary) << text;
    return dir.file(name);
  };
  auto missing = read_arkit_csv(dir.file("none.csv"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().message.find("none.csv"), std::string::npos);
  const std::string empty = write("empty.csv", "");
  auto e = read_arkit_csv(empty);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("empty.csv"), std::string::npos);
  auto ragged = read_arkit_csv(write("ragged.csv", "frame,JawOpen,HeadYaw\n1,0.5,0\n2,0.5\n"));
  ASSERT_FALSE(ragged);
  EXPECT_NE(ragged.error().message.find("line 3"), std::string::npos) << ragged.error().message;
  auto nan = read_arkit_csv(write("nan.csv", "JawOpen\nnan\n"));
  ASSERT_FALSE(nan);
  EXPECT_NE(nan.error().message.find("JawOpen"), std::string::npos) << nan.error().message;
  auto only_head = read_arkit_csv(write("head.csv", "frame,HeadYaw\n1,0.1\n"));
  ASSERT_FALSE(only_head);
  EXPECT_NE(only_head.error().message.find("no blendshape"), std::string::npos);
  auto too_long = read_arkit_csv(write("long.csv", "JawOpen\n0.1\n0.2\n0.3\n"), 60.0, 2);
  ASSERT_FALSE(too_long);
  // A file of names ICT does not know maps to nothing: an error, not a silent still take.
  auto unknown = read_arkit_csv(write("unknown.csv", "Wiggle,Waggle\n0.1,0.2\n"));
  ASSERT_TRUE(unknown) << unknown.error().message;
  EXPECT_FALSE(arkit_to_ict(*unknown, {"jawOpen", "mouthClose"}));
}

}  // namespace
}  // namespace meshreel
