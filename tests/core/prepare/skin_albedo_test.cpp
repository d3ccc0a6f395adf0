// The procedural skin albedo (skin_albedo.h) on the bundled ICT face: its features land where the face's
// holes say, in their colours, and the bake is deterministic for a seed.
#include "meshreel/skin_albedo.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "meshreel/io/mesh_io.h"

namespace meshreel {
namespace {

const std::string kIct = std::string(MESHREEL_TEST_DATA_DIR) + "/../../data/ict-face/ict_neutral.obj";

double luminance(const ColorImage& im, double u, double v) {
  const int x = std::clamp(int(u * im.width), 0, im.width - 1), y = std::clamp(int((1 - v) * im.height), 0, im.height - 1);
  const uint8_t* p = im.rgb.data() + (size_t(y) * size_t(im.width) + size_t(x)) * 3;
  return 0.299 * p[0] + 0.587 * p[1] + 0.114 * p[2];
}

TEST(SkinAlbedo, FeaturesFollowTheFacesHolesAndTheSeed) {
  if (!std::filesystem::exists(kIct)) GTEST_SKIP() << "bundled ICT face absent: " << kIct;
  ReadMeshParams rp;
  rp.units = Unit::Centimetre;
  auto m = read_mesh(kIct, rp);
  ASSERT_TRUE(m.ok()) << m.error().message;
  SkinAlbedoParams p;
  p.resolution_px = 256;
  p.face_vertices = 9409;
  auto a = bake_skin_albedo(m->mesh, p);
  ASSERT_TRUE(a.ok()) << a.error().message;
  EXPECT_GE(a->holes_found, 4);
  // Mouth below, eyes above, either side of the middle (ICT: y up, mm).
  EXPECT_LT(a->mouth_centre_mm.y() + 40, a->eye_centres_mm[0].y());
  EXPECT_LT(a->eye_centres_mm[0].x() * a->eye_centres_mm[1].x(), 0.0);
  EXPECT_GT(a->texels_covered, 256 * 256 / 2);
  // Colours where the features are: the texture's lips are redder than its cheeks, its brows darker. The UVs of
  // a lip, a brow and a cheek vertex, found by position (closest vertex to points relative to the holes).
  auto uv_near = [&](const Eigen::Vector3d& q) {
    Eigen::Index best = 0;
    double bd = 1e30;
    for (Eigen::Index i = 0; i < 9409; ++i) {
      const double d = (m->mesh.V.row(i).cast<double>().transpose() - q).squaredNorm();
      if (d < bd) bd = d, best = i;
    }
    for (Eigen::Index f = 0; f < m->mesh.F.rows(); ++f)
      for (int k = 0; k < 3; ++k)
        if (m->mesh.F(f, k) == best) return Eigen::Vector2d(m->mesh.UV.row(m->mesh.FUV(f, k)).cast<double>());
    return Eigen::Vector2d(0.5, 0.5);
  };
  const Eigen::Vector3d mouth = a->mouth_centre_mm, eye = a->eye_centres_mm[0];
  const Eigen::Vector2d lip = uv_near(mouth + Eigen::Vector3d(0, 4, 3)), cheek = uv_near(mouth + Eigen::Vector3d(35, 20, -10));
  // The brow's middle: the front-most vertex 16.5 mm above the eye's centre (the arch's default height there).
  Eigen::Vector3d brow_point = eye;
  double front = -1e30;
  for (Eigen::Index i = 0; i < 9409; ++i) {
    const Eigen::Vector3d v = m->mesh.V.row(i).cast<double>().transpose();
    if (std::abs(v.x() - eye.x()) < 4 && std::abs(v.y() - eye.y() - 16.5) < 1.5 && v.z() > front) front = v.z(), brow_point = v;
  }
  const Eigen::Vector2d brow = uv_near(brow_point);
  auto red = [&](const Eigen::Vector2d& uv) {
    const int x = std::clamp(int(uv.x() * 256), 0, 255), y = std::clamp(int((1 - uv.y()) * 256), 0, 255);
    const uint8_t* q = a->image.rgb.data() + (size_t(y) * 256 + size_t(x)) * 3;
    return double(q[0]) / std::max(1.0, double(q[1]));
  };
  EXPECT_GT(red(lip), red(cheek) + 0.2) << "lips redder than the cheek";
  EXPECT_LT(luminance(a->image, brow.x(), brow.y()), luminance(a->image, cheek.x(), cheek.y()) - 30) << "brows darker";
  // Deterministic for a seed, different for another.
  auto again = bake_skin_albedo(m->mesh, p);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(again->image.rgb, a->image.rgb);
  p.seed = 2;
  auto other = bake_skin_albedo(m->mesh, p);
  ASSERT_TRUE(other.ok());
  EXPECT_NE(other->image.rgb, a->image.rgb);
  // A mesh without holes to find the features by is refused with the reason.
  p.face_vertices = 0;
  Mesh closed = m->mesh;
  closed.F.conservativeResize(2, 3);
  EXPECT_FALSE(bake_skin_albedo(closed, p).ok());
}

}  // namespace
}  // namespace meshreel
