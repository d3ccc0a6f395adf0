// The virtual sensor's truth (true_vertices), which `meshreel demo` measures tracking against: it must be in
// the camera frame that back_project gives a depth image's points, and say which vertices the camera sees.
#include "virtual_driver/virtual_sensor.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <vector>

#include "meshreel/depth_frame.h"

namespace meshreel::capture {
namespace {

const std::string kSpec = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_face_sensor.vsensor";

// The bundled sensor with the neutral face held still (its expressions need ../shared/data).
VirtualSensor still_face() {
  auto spec = read_virtual_sensor_spec(kSpec);
  EXPECT_TRUE(spec.ok()) << (spec ? "" : spec.error().message);
  spec->blendshapes.clear();
  spec->shapes.clear();
  auto vs = VirtualSensor::load(*spec);
  EXPECT_TRUE(vs.ok()) << (vs ? "" : vs.error().message);
  return std::move(vs.value());
}

TEST(VirtualSensor, TrueVerticesLieOnTheBackProjectedDepth) {
  const VirtualSensor sensor = still_face();
  const VirtualSensorTruth truth = sensor.true_vertices(3);
  ASSERT_EQ(truth.V_camera_mm.rows(), 26719);  // the face's own vertices; the wall's corners are left out
  ASSERT_EQ(truth.visible.size(), 26719u);
  const auto seen = std::count(truth.visible.begin(), truth.visible.end(), uint8_t(1));
  EXPECT_GT(seen, 5000);
  EXPECT_LT(seen, 26719 / 2);  // the back of the head is hidden

  // Noise-free depth of the same frame, back-projected: a visible vertex lies near its pixel's point, off by
  // where in the pixel it falls (median 1.2 mm here, the pixels being 2.5 mm wide at 650 mm); in a mirrored
  // frame, or one shifted by a pixel, it would not.
  VirtualSensorSpec exact = sensor.spec();
  exact.blendshapes.clear();
  exact.shapes.clear();
  exact.noise = false;
  auto noiseless = VirtualSensor::load(exact);
  ASSERT_TRUE(noiseless.ok());
  auto frame = noiseless->frame(3);
  ASSERT_TRUE(frame.ok());
  const OrganizedPointCloud cloud = back_project(*frame);
  const CameraIntrinsics& K = frame->intrinsics;
  std::vector<double> gaps;
  for (Eigen::Index v = 0; v < truth.V_camera_mm.rows(); ++v) {
    if (!truth.visible[static_cast<size_t>(v)]) continue;
    const Eigen::Vector3f p = truth.V_camera_mm.row(v).transpose();
    const int u = int(std::lround(K.fx * p.x() / p.z() + K.cx)),
              w = int(std::lround(K.fy * p.y() / p.z() + K.cy));
    ASSERT_TRUE(u >= 0 && w >= 0 && u < K.width && w < K.height) << "vertex " << v << " outside the image";
    const int32_t q = cloud.point_at_pixel[static_cast<size_t>(w) * K.width + u];
    if (q < 0) continue;
    gaps.push_back((cloud.cloud.P.row(q).transpose() - p).norm());
  }
  ASSERT_GT(gaps.size(), size_t(seen) / 2);
  std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
  EXPECT_LT(gaps[gaps.size() / 2], 2.0);
}

TEST(VirtualSensor, TrueVerticesFollowTheExpressions) {
  auto spec = read_virtual_sensor_spec(kSpec);
  ASSERT_TRUE(spec.ok());
  if (!std::filesystem::exists(spec->blendshapes)) GTEST_SKIP() << spec->blendshapes << " is not there";
  auto sensor = VirtualSensor::load(*spec);
  ASSERT_TRUE(sensor.ok()) << sensor.error().message;
  // Frames 0-9 hold the neutral face; 12 is jawOpen at full weight (hold 10, then 3 frames to the key).
  const VirtualSensorTruth neutral = sensor->true_vertices(0), still = sensor->true_vertices(9),
                           open = sensor->true_vertices(12);
  EXPECT_EQ((still.V_camera_mm - neutral.V_camera_mm).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_GT((open.V_camera_mm - neutral.V_camera_mm).rowwise().norm().maxCoeff(), 10.0f);
}

}  // namespace
}  // namespace meshreel::capture
