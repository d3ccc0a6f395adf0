// The texture term (texture_term.h) on a textured plane whose texture slid sideways: depth sees nothing move,
// colour does. The graph must follow the slide with the term and stay without it.
#include "meshreel/texture_term.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <random>

#include "meshreel/deformation_graph.h"
#include "meshreel/registration_target.h"
#include "meshreel/virtual_color_camera.h"
#include "meshreel/virtual_depth_camera.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace meshreel {
namespace {

constexpr double kSide = 240.0, kDepth = 600.0;
constexpr int kGrid = 41;

// A plane facing the camera (camera frame), UVs over it, its texture a field of soft blobs (seeded).
Mesh textured_plane(const std::string& texture_path) {
  Mesh m;
  m.V.resize(kGrid * kGrid, 3);
  m.UV.resize(kGrid * kGrid, 2);
  for (int j = 0; j < kGrid; ++j)
    for (int i = 0; i < kGrid; ++i) {
      const double s = double(i) / (kGrid - 1), t = double(j) / (kGrid - 1);
      m.V.row(j * kGrid + i) << float((s - 0.5) * kSide), float((t - 0.5) * kSide), float(kDepth);
      m.UV.row(j * kGrid + i) << float(s), float(1.0 - t);
    }
  m.F.resize(2 * (kGrid - 1) * (kGrid - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < kGrid; ++j)
    for (int i = 0; i + 1 < kGrid; ++i) {
      const int a = j * kGrid + i, b = a + 1, c = a + kGrid, d = c + 1;
      m.F.row(f++) << a, d, b;
      m.F.row(f++) << a, c, d;
    }
  m.FUV = m.F;
  m.material.texture_path = texture_path;
  return m;
}

std::string blob_texture() {
  // Per process: ctest runs the tests of this file side by side.
  const std::string path =
      (std::filesystem::temp_directory_path() / ("meshreel_texture_term_blobs_" + std::to_string(::getpid()) + ".png")).string();
  constexpr int N = 192;
  std::vector<float> I(N * N, 0.55f);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> pos(0, N), amp(-0.25f, 0.25f), sig(2.0f, 5.0f);
  for (int k = 0; k < 220; ++k) {
    const float cx = pos(rng), cy = pos(rng), a = amp(rng), s = sig(rng);
    for (int y = std::max(0, int(cy - 3 * s)); y < std::min(N, int(cy + 3 * s) + 1); ++y)
      for (int x = std::max(0, int(cx - 3 * s)); x < std::min(N, int(cx + 3 * s) + 1); ++x)
        I[size_t(y * N + x)] += a * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * s * s));
  }
  ColorImage t;
  t.width = t.height = N;
  for (float v : I) {
    const auto c = uint8_t(std::clamp(v, 0.0f, 1.0f) * 255);
    t.rgb.insert(t.rgb.end(), {c, uint8_t(c * 0.8), uint8_t(c * 0.7)});
  }
  EXPECT_TRUE(write_color_image(path, t).ok());
  return path;
}

struct SlideResult {
  Eigen::Vector3d mean_motion;  // of the interior vertices
  int64_t constraints = 0;
};

// The camera both tests see the plane with, and its depth image of the plane (Kinect noise, seed 3).
const CameraIntrinsics kPlaneCamera{320, 240, 262.5, 262.5, 159.5, 119.5};
VirtualDepthResult plane_depth(const Mesh& plane) {
  VirtualDepthCameraParams dp;
  dp.intrinsics = kPlaneCamera;
  dp.min_range_mm = 100;
  dp.seed = 3;
  return render_depth(plane.V, plane.F, Eigen::Isometry3d::Identity(), dp);
}

SlideResult register_slid(double slide_mm, double w_texture, bool evidence_test = false) {
  const Mesh plane = textured_plane(blob_texture());
  auto albedo = load_albedo(plane);
  EXPECT_TRUE(albedo.ok());
  const CameraIntrinsics& K = kPlaneCamera;
  const VirtualDepthResult depth = plane_depth(plane);
  // The skin slid: the same surface, its texture moved slide_mm along x, seen under a light from the side.
  MatrixX3f slid = plane.V;
  slid.col(0).array() += float(slide_mm);
  VirtualColorCameraParams cp;
  cp.intrinsics = K;
  cp.light_direction_camera = Eigen::Vector3d(0.5, -0.3, -0.8).normalized();
  const VirtualColorResult color = render_color(plane, *albedo, slid, Eigen::Isometry3d::Identity(), cp);
  DepthFrame frame = depth.frame;
  frame.color = color.image;
  auto target = make_target(back_project(frame));
  EXPECT_TRUE(target.ok());
  target->color = frame.color;
  DeformationGraphParams gp;
  gp.texture.w_texture = w_texture;
  if (!evidence_test) gp.evidence_z_start = gp.evidence_z_full = 0;
  const DeformationGraphResult r = deformation_graph_register(*target, plane, gp);
  SlideResult out;
  out.constraints = r.texture_constraints;
  int n = 0;
  out.mean_motion.setZero();
  for (Eigen::Index i = 0; i < plane.V.rows(); ++i) {
    if (std::abs(plane.V(i, 0)) > 60 || std::abs(plane.V(i, 1)) > 60) continue;
    out.mean_motion += (r.V.row(i) - plane.V.row(i)).cast<double>().transpose();
    ++n;
  }
  out.mean_motion /= std::max(1, n);
  return out;
}

TEST(TextureTerm, ResidualIsTheMissInMillimetresAtThePointsDepth) {
  const CameraIntrinsics K{320, 240, 262.5, 262.5, 159.5, 119.5};
  const Eigen::Vector3d p(10, -5, 600);
  const Eigen::Vector2d at(K.fx * p.x() / p.z() + K.cx, K.fy * p.y() / p.z() + K.cy);
  Eigen::Vector2d e;
  Eigen::Matrix<double, 2, 3> J;
  texture_residual(p, at, K, e, J);
  EXPECT_NEAR(e.norm(), 0.0, 1e-9);
  // One pixel off at 600 mm with fx 262.5: 600 / 262.5 = 2.286 mm.
  texture_residual(p, at + Eigen::Vector2d(1, 0), K, e, J);
  EXPECT_NEAR(e.x(), -600.0 / 262.5, 1e-9);
  EXPECT_NEAR(e.y(), 0.0, 1e-9);
  // Linear in p: J is the derivative everywhere.
  Eigen::Vector2d e2;
  texture_residual(p + Eigen::Vector3d(1, 2, 3), at + Eigen::Vector2d(1, 0), K, e2, J);
  EXPECT_NEAR((e2 - e - J * Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-9);
}

TEST(TextureTerm, GraphFollowsTextureThatSlidAlongAFlatSurface) {
  const SlideResult with = register_slid(6.0, 1.0);
  const SlideResult without = register_slid(6.0, 0.0);
  std::printf("slide 6 mm: with the texture term %.2f %.2f %.2f mm (%lld constraints), depth only %.2f %.2f %.2f mm\n",
              with.mean_motion.x(), with.mean_motion.y(), with.mean_motion.z(), static_cast<long long>(with.constraints),
              without.mean_motion.x(), without.mean_motion.y(), without.mean_motion.z());
  EXPECT_GT(with.constraints, 1000);
  EXPECT_NEAR(with.mean_motion.x(), 6.0, 1.0);
  EXPECT_NEAR(with.mean_motion.y(), 0.0, 0.5);
  EXPECT_NEAR(with.mean_motion.z(), 0.0, 0.5);
  EXPECT_EQ(without.constraints, 0);
  EXPECT_NEAR(without.mean_motion.x(), 0.0, 0.5) << "depth alone cannot see a slide along a plane";
}

// The evidence test holds nodes whose scan the rigid answer explains; a slide leaves depth explained, so the
// texture's misfit must count as evidence too, and must not free the graph where nothing slid.
TEST(TextureTerm, EvidenceTestCountsTheTextureMisfit) {
  const SlideResult slid = register_slid(6.0, 1.0, true);
  const SlideResult still = register_slid(0.0, 1.0, true);
  std::printf("evidence test on: slide 6 mm -> %.2f mm, no slide -> %.3f %.3f %.3f mm\n", slid.mean_motion.x(),
              still.mean_motion.x(), still.mean_motion.y(), still.mean_motion.z());
  EXPECT_NEAR(slid.mean_motion.x(), 6.0, 1.0);
  EXPECT_LT(still.mean_motion.norm(), 0.2);
}

// The render covers only the base model; the observation goes on past its border (a face's neck into the
// shoulders). Nothing moved, so the flow must be zero up to the border: with the render blank outside, DIS
// matched that blank against what the observation shows there (the sliding take's neck: 1.2 px off).
struct BorderFlow {
  double near_border_px = 0, inside_px = 0;  // median |flow| within 10 px of the border, and further in
  int64_t near_border = 0;
};

BorderFlow still_border_flow(bool fill_outside) {
  const Mesh plane = textured_plane(blob_texture());
  auto albedo = load_albedo(plane);
  EXPECT_TRUE(albedo.ok());
  // The base model: the plane's middle (|x|, |y| < 60 mm), the same UVs.
  Mesh part = plane;
  std::vector<Eigen::Vector3i> faces;
  for (Eigen::Index f = 0; f < plane.F.rows(); ++f) {
    bool in = true;
    for (int k = 0; k < 3; ++k)
      in = in && std::abs(plane.V(plane.F(f, k), 0)) <= 60.01f && std::abs(plane.V(plane.F(f, k), 1)) <= 60.01f;
    if (in) faces.push_back(plane.F.row(f).transpose());
  }
  part.F.resize(Eigen::Index(faces.size()), 3);
  for (size_t i = 0; i < faces.size(); ++i) part.F.row(Eigen::Index(i)) = faces[i].transpose();
  part.FUV = part.F;
  const CameraIntrinsics& K = kPlaneCamera;
  const VirtualDepthResult depth = plane_depth(plane);
  VirtualColorCameraParams cp;
  cp.intrinsics = K;
  cp.light_direction_camera = Eigen::Vector3d(0.5, -0.3, -0.8).normalized();
  const VirtualColorResult color = render_color(plane, *albedo, plane.V, Eigen::Isometry3d::Identity(), cp);
  auto target = make_target(back_project(depth.frame));
  EXPECT_TRUE(target.ok());
  TextureTermParams tp;
  tp.w_texture = 1.0;
  tp.fill_outside = fill_outside;
  const TextureTermResult r =
      texture_constraints(part, *albedo, part.V.cast<double>(), color.image, target->point_at_pixel, K, tp);
  // The part spans +-60 mm at 600 mm: +-26.25 px about the principal point.
  const double half = 60.0 * K.fx / kDepth;
  std::vector<double> near, inside;
  for (const TextureConstraint& c : r.constraints) {
    const double to_border = half - std::max(std::abs(c.source_px.x() - K.cx), std::abs(c.source_px.y() - K.cy));
    (to_border < 10 ? near : inside).push_back((c.target_px - c.source_px).norm());
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
    return v[v.size() / 2];
  };
  BorderFlow out;
  out.near_border_px = median(near);
  out.inside_px = median(inside);
  out.near_border = int64_t(near.size());
  return out;
}

TEST(TextureTerm, StillSurfaceFlowsZeroUpToTheRenderBorder) {
  const BorderFlow filled = still_border_flow(true), blank = still_border_flow(false);
  std::printf("median |flow| within 10 px of the render's border: %.3f px pasted, %.3f px blank (%lld pixels); "
              "inside %.3f / %.3f px\n",
              filled.near_border_px, blank.near_border_px, static_cast<long long>(filled.near_border), filled.inside_px,
              blank.inside_px);
  EXPECT_GT(filled.near_border, 100);
  // Measured: 0.043 px pasted, 0.124 px blank, 0.025 inside either way.
  EXPECT_LT(filled.near_border_px, 0.08);
  EXPECT_LT(filled.inside_px, 0.08);
}


// JPEG's 8 x 8 blocks are seen, and the flow then stays at half resolution (full resolution matched the
// blocks of the bundled recording); lossless colour keeps full resolution.
TEST(TextureTerm, JpegBlocksKeepTheFlowAtHalfResolution) {
  const Mesh plane = textured_plane(blob_texture());
  auto albedo = load_albedo(plane);
  ASSERT_TRUE(albedo.ok());
  const VirtualDepthResult depth = plane_depth(plane);
  VirtualColorCameraParams cp;
  cp.intrinsics = kPlaneCamera;
  const ColorImage lossless = render_color(plane, *albedo, plane.V, Eigen::Isometry3d::Identity(), cp).image;
  // Through the codec: OpenCV's JPEG at quality 90 (RGB in, RGB out).
  cv::Mat rgb(lossless.height, lossless.width, CV_8UC3, const_cast<uint8_t*>(lossless.rgb.data())), bgr, back;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> bytes;
  ASSERT_TRUE(cv::imencode(".jpg", bgr, bytes, {cv::IMWRITE_JPEG_QUALITY, 90}));
  cv::cvtColor(cv::imdecode(bytes, cv::IMREAD_COLOR), back, cv::COLOR_BGR2RGB);
  ColorImage jpeg = lossless;
  std::copy(back.data, back.data + jpeg.rgb.size(), jpeg.rgb.begin());

  auto grey_of = [](const ColorImage& c) {
    std::vector<float> g(size_t(c.width) * size_t(c.height));
    for (size_t i = 0; i < g.size(); ++i) g[i] = (0.299f * c.rgb[3 * i] + 0.587f * c.rgb[3 * i + 1] + 0.114f * c.rgb[3 * i + 2]) / 255;
    return g;
  };
  const TextureTermParams tp;
  const double r_lossless = block_artifact_ratio(grey_of(lossless).data(), lossless.width, lossless.height, 0, 0);
  const double r_jpeg = block_artifact_ratio(grey_of(jpeg).data(), jpeg.width, jpeg.height, 0, 0);
  EXPECT_LT(r_lossless, tp.block_artifact_ratio);
  EXPECT_GT(r_jpeg, tp.block_artifact_ratio);
  std::printf("blockiness: lossless %.3f, JPEG quality 90 %.3f\n", r_lossless, r_jpeg);
  // Shifted off the block grid the same image shows no blocks.
  EXPECT_LT(block_artifact_ratio(grey_of(jpeg).data(), jpeg.width, jpeg.height, 4, 4), tp.block_artifact_ratio);
  EXPECT_EQ(block_artifact_ratio(grey_of(jpeg).data(), 8, 8, 0, 0), 0.0);  // too small to tell

  ASSERT_EQ(tp.flow_finest_scale, 0);
  auto target = make_target(back_project(depth.frame));
  ASSERT_TRUE(target.ok());
  for (const auto& [image, finest] : {std::pair<const ColorImage*, int>{&lossless, 0}, {&jpeg, 1}}) {
    const TextureTermResult r = texture_constraints(plane, *albedo, plane.V.cast<double>(), *image,
                                                    target->point_at_pixel, kPlaneCamera, tp);
    EXPECT_EQ(r.finest_scale, finest) << "blockiness " << r.block_ratio;
    std::printf("blockiness %.3f: finest flow level %d, %lld constraints\n", r.block_ratio, r.finest_scale,
                static_cast<long long>(r.pixels_kept));
    EXPECT_GT(r.pixels_kept, 100);
  }
}

}  // namespace
}  // namespace meshreel
