// Multi-view merging: three virtual Kinect views of the ICT head (turned -35, 0 and +35 deg, 700 mm away,
// with sensor noise) merged from coarse starts must come back at their true relative poses, cover more of the
// head than any one view and thin the duplicates where views overlap; bad scans are reported and left out.
#include "meshreel/merge_scans.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>

#include "meshreel/io/mesh_io.h"
#include "meshreel/kdtree.h"
#include "meshreel/registration_io.h"
#include "meshreel/virtual_depth_camera.h"
#include "synthetic.h"

namespace meshreel {
namespace {

using test::rotation_error_deg;
using test::transform_points;

constexpr int kHeadVertices = 11248;  // ICT face, head and neck (0..11247); the rest is inside the head

Eigen::Matrix4d about(const Eigen::Vector3d& axis, double deg) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(deg * M_PI / 180.0, axis.normalized()).toRotationMatrix();
  return T;
}

Eigen::Matrix4d shift(const Eigen::Vector3d& t) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topRightCorner<3, 1>() = t;
  return T;
}

// The head seen from 700 mm, turned by yaw_deg about its vertical axis (model y) through its centroid: model
// (y up, facing +z) to camera (y down, z forward).
Eigen::Matrix4d camera_pose(const Eigen::Vector3d& centroid, double yaw_deg) {
  return shift({0, 0, 700}) * about(Eigen::Vector3d::UnitX(), 180) *
         about(Eigen::Vector3d::UnitY(), yaw_deg) * shift(-centroid);
}

struct Views {
  Mesh head;  // mm, model frame
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  std::vector<double> yaw_deg;
  std::vector<Eigen::Matrix4d> T_camera_model;
  std::vector<PointCloud> scans;  // camera frames
};

// The points a noisy virtual Kinect at T_camera_model sees of the head, in its camera frame.
PointCloud render_view(const Views& v, const Eigen::Matrix4d& T_camera_model, uint64_t seed) {
  VirtualDepthCameraParams cp;
  cp.seed = seed;
  return back_project(render_depth(v.head.V, v.head.F, Eigen::Isometry3d(T_camera_model), cp).frame).cloud;
}

const Views* views() {
  static const Views* v = [] {
    auto* out = new Views;
    // The bundled sample beside the sources (tests/data is MESHREEL_TEST_DATA_DIR).
    const std::string path = std::string(MESHREEL_TEST_DATA_DIR) + "/../../data/ict-face/ict_neutral.obj";
    ReadMeshParams rp;
    rp.units = Unit::Centimetre;
    auto m = read_mesh(path, rp);
    if (!m) {
      ADD_FAILURE() << m.error().message;
      return out;
    }
    out->head = std::move(m->mesh);
    out->centroid = out->head.V.topRows(kHeadVertices).cast<double>().colwise().mean().transpose();
    out->yaw_deg = {0, -35, 35};
    for (size_t k = 0; k < out->yaw_deg.size(); ++k) {
      out->T_camera_model.push_back(camera_pose(out->centroid, out->yaw_deg[k]));
      out->scans.push_back(render_view(*out, out->T_camera_model.back(), 40 + k));
    }
    return out;
  }();
  return v;
}

// T_merged_scan of view k when view 0 fixes the merged frame.
Eigen::Matrix4d truth(const Views& v, size_t k) {
  return v.T_camera_model[0] * v.T_camera_model[k].inverse();
}

// Translation error where it matters, at the head (the camera origin is 700 mm away, where 0.1 deg is 1.2
// mm).
double head_error_mm(const Views& v, const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  const Eigen::Vector3d c = (v.T_camera_model[0] * v.centroid.homogeneous()).head<3>();
  const Eigen::Matrix4d D = A * B.inverse();
  return (D.topLeftCorner<3, 3>() * c + D.topRightCorner<3, 1>() - c).norm();
}

// Fraction of the head's surface vertices (in view 0's frame) within 3 mm of a point of P.
double coverage(const Views& v, const MatrixX3f& P) {
  const MatrixX3f H = transform_points(v.head.V.topRows(kHeadVertices), v.T_camera_model[0]);
  const KdTree tree(P);
  int64_t near = 0;
  for (Eigen::Index i = 0; i < H.rows(); ++i)
    near += tree.nearest(H.row(i).transpose()).squared_distance_mm2 <= 9.0f;
  return double(near) / double(H.rows());
}

// Points with a point of another scan within 1 mm: what an unthinned overlap is full of.
int64_t cross_scan_neighbours(const MatrixX3f& P, const std::vector<int32_t>& scan) {
  const KdTree tree(P);
  std::vector<Neighbor> nb;
  int64_t n = 0;
  for (Eigen::Index i = 0; i < P.rows(); ++i) {
    tree.radius(P.row(i).transpose(), 1.0f, nb, false);
    for (const Neighbor& b : nb)
      if (scan[size_t(b.index)] != scan[size_t(i)]) {
        ++n;
        break;
      }
  }
  return n;
}

// A pose T_merged_scan off by 5 deg about a tilted axis through the head and by 10 mm.
Eigen::Matrix4d perturbed(const Views& v, const Eigen::Matrix4d& T, const Eigen::Vector3d& axis,
                          const Eigen::Vector3d& direction) {
  const Eigen::Vector3d c = (v.T_camera_model[0] * v.centroid.homogeneous()).head<3>();
  return shift(direction.normalized() * 10.0) * shift(c) * about(axis, 5.0) * shift(-c) * T;
}

// Known view angles off by 5 deg and 10 mm.
std::vector<std::optional<Eigen::Matrix4d>> coarse_starts(const Views& v) {
  std::vector<std::optional<Eigen::Matrix4d>> init(v.scans.size());
  const Eigen::Vector3d axes[] = {{0.3, 1, 0.2}, {-0.5, 1, 0.4}, {1, 0.4, -0.3}};
  const Eigen::Vector3d shifts[] = {{6, -8, 0}, {-7, 0, 7}, {0, 6, -8}};
  for (size_t k = 1; k < v.scans.size(); ++k) init[k] = perturbed(v, truth(v, k), axes[k], shifts[k]);
  return init;
}

TEST(MergeScans, ThreeHeadViewsFromCoarseStarts) {
  const Views& v = *views();
  ASSERT_EQ(v.scans.size(), 3u);
  MergeScansParams p;
  p.init_T_merged_scan = coarse_starts(v);
  auto r = merge_scans(v.scans, p);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(r->success) << r->message;
  EXPECT_EQ(r->reference_scan, 0);
  int64_t concatenated = 0;
  for (size_t k = 0; k < v.scans.size(); ++k) {
    const MergedScanReport& s = r->scans[k];
    EXPECT_TRUE(s.merged) << "scan " << k << ": " << s.message;
    const double start_deg = rotation_error_deg(s.init_T_merged_scan, truth(v, k));
    const double deg = rotation_error_deg(s.T_merged_scan, truth(v, k));
    const double mm = head_error_mm(v, s.T_merged_scan, truth(v, k));
    std::printf(
        "scan %zu (yaw %+.0f): start %.2f deg / %.2f mm, merged %.3f deg / %.3f mm, RMS %.2f mm, "
        "overlap %.1f%%, inliers %.1f%%, %d it, %lld of %lld points kept\n",
        k, v.yaw_deg[k], start_deg, head_error_mm(v, s.init_T_merged_scan, truth(v, k)), deg, mm, s.rms_mm,
        100 * s.overlap_fraction, 100 * s.inlier_fraction, s.iterations, (long long)s.points_kept,
        (long long)s.points_in);
    EXPECT_LT(deg, 1.0) << "scan " << k;
    EXPECT_LT(mm, 2.0) << "scan " << k;
    EXPECT_GT(s.points_kept, 0);
    concatenated += s.points_in;
  }
  // Coverage: the merged cloud against each view alone (at its true pose).
  const double merged_cov = coverage(v, r->merged.P);
  double best_single = 0;
  for (size_t k = 0; k < v.scans.size(); ++k) {
    const double c = coverage(v, transform_points(v.scans[k].P, truth(v, k)));
    std::printf("view %zu alone covers %.1f%% of the head's surface vertices\n", k, 100 * c);
    best_single = std::max(best_single, c);
  }
  std::printf("merged: %lld points from %lld, covers %.1f%%\n", (long long)r->merged.size(),
              (long long)concatenated, 100 * merged_cov);
  EXPECT_GT(merged_cov, best_single + 0.10);

  // Duplicates: the plain concatenation at the recovered poses against the merged cloud.
  MatrixX3f all(concatenated, 3);
  std::vector<int32_t> scan_of;
  Eigen::Index row = 0;
  for (size_t k = 0; k < v.scans.size(); ++k) {
    all.middleRows(row, v.scans[k].size()) = transform_points(v.scans[k].P, r->scans[k].T_merged_scan);
    row += v.scans[k].size();
    scan_of.insert(scan_of.end(), size_t(v.scans[k].size()), int32_t(k));
  }
  const int64_t dup_before = cross_scan_neighbours(all, scan_of);
  const int64_t dup_after = cross_scan_neighbours(r->merged.P, r->scan_of_point);
  std::printf(
      "points with another view's point within 1 mm: %lld concatenated, %lld merged; %lld duplicates "
      "removed\n",
      (long long)dup_before, (long long)dup_after, (long long)r->duplicates_removed);
  EXPECT_LT(r->merged.size(), concatenated * 8 / 10);
  EXPECT_LT(dup_after, dup_before / 4);
  ASSERT_EQ(r->scan_of_point.size(), size_t(r->merged.size()));
  ASSERT_TRUE(r->merged.has_normals());
}

TEST(MergeScans, ThreeHeadViewsWithoutStarts) {
  const Views& v = *views();
  auto r = merge_scans(v.scans);
  ASSERT_TRUE(r) << r.error().message;
  for (size_t k = 1; k < v.scans.size(); ++k) {
    const MergedScanReport& s = r->scans[k];
    const double deg = rotation_error_deg(s.T_merged_scan, truth(v, k));
    const double mm = head_error_mm(v, s.T_merged_scan, truth(v, k));
    std::printf("automatic start, scan %zu (yaw %+.0f): %s from %s, %.3f deg / %.3f mm, overlap %.1f%%\n", k,
                v.yaw_deg[k], s.message.c_str(), s.start.c_str(), deg, mm, 100 * s.overlap_fraction);
    EXPECT_TRUE(s.merged) << s.message;
    EXPECT_LT(deg, 1.0) << "scan " << k;
    EXPECT_LT(mm, 2.0) << "scan " << k;
  }
}

TEST(MergeScans, ScanThatOverlapsOnlyALaterOneIsTriedAgain) {
  const Views& v = *views();
  // Turned 90 deg, the profile shares a third of its points with the front view, more with the +35 deg view
  // after it; asking for 40% overlap makes it fail against the front view alone.
  const Eigen::Matrix4d T_side = camera_pose(v.centroid, 90);
  const PointCloud side = render_view(v, T_side, 91);
  MergeScansParams p;
  p.min_overlap_fraction = 0.4;
  const Eigen::Matrix4d side_truth = v.T_camera_model[0] * T_side.inverse();
  p.init_T_merged_scan = {std::nullopt, perturbed(v, side_truth, {0.2, 1, 0.3}, {0, 7, 7}), coarse_starts(v)[2]};
  auto r = merge_scans({v.scans[0], side, v.scans[2]}, p);
  ASSERT_TRUE(r) << r.error().message;
  const MergedScanReport& s = r->scans[1];
  std::printf("profile: %s after %d attempts, %.3f deg / %.3f mm, overlap %.1f%%\n", s.message.c_str(),
              s.attempts, rotation_error_deg(s.T_merged_scan, side_truth),
              head_error_mm(v, s.T_merged_scan, side_truth), 100 * s.overlap_fraction);
  EXPECT_TRUE(s.merged) << s.message;
  EXPECT_EQ(s.attempts, 2);
  EXPECT_LT(rotation_error_deg(s.T_merged_scan, side_truth), 1.0);
  EXPECT_LT(head_error_mm(v, s.T_merged_scan, side_truth), 2.0);
}

TEST(MergeScans, RealBunnyScansFromAutomaticStarts) {
  // Two real Cyberware range scans 34 deg apart (laser: no depth noise to smooth; where the sensor was in their
  // frame is not known, so no view weighting).
  const std::string dir = std::string(MESHREEL_SHARED_DATA_DIR) + "/stanford-bunny";
  if (!std::filesystem::exists(dir + "/bun045.ply")) GTEST_SKIP() << "real data absent: " << dir;
  ReadMeshParams rp;
  rp.units = Unit::Metre;
  auto a = read_mesh(dir + "/bun000.ply", rp), b = read_mesh(dir + "/bun045.ply", rp);
  auto gt = read_transform(dir + "/T_bun000_from_bun045.txt");
  ASSERT_TRUE(a && b && gt);
  const Eigen::Matrix4d T_true = transform_to_mm(*gt, 1000, 1000);
  MergeScansParams p;
  p.target.denoise_radius_mm = 0;
  p.weight_by_view_angle = false;
  p.duplicate_radius_mm = 1.0;  // about twice the scans' sample spacing
  auto r = merge_scans({to_point_cloud(a->mesh), to_point_cloud(b->mesh)}, p);
  ASSERT_TRUE(r) << r.error().message;
  const MergedScanReport& s = r->scans[1];
  const Eigen::Vector3d c = a->mesh.V.cast<double>().colwise().mean().transpose();
  const Eigen::Matrix4d D = s.T_merged_scan * T_true.inverse();
  const double deg = rotation_error_deg(s.T_merged_scan, T_true);
  const double mm = (D.topLeftCorner<3, 3>() * c + D.topRightCorner<3, 1>() - c).norm();
  std::printf("bunny: %s from %s, %.3f deg / %.3f mm, RMS %.2f mm, overlap %.1f%%, %lld + %lld -> %lld points\n",
              s.message.c_str(), s.start.c_str(), deg, mm, s.rms_mm, 100 * s.overlap_fraction,
              (long long)r->scans[0].points_in, (long long)s.points_in, (long long)r->merged.size());
  EXPECT_TRUE(s.merged) << s.message;
  EXPECT_LT(deg, 1.0);
  EXPECT_LT(mm, 2.0);
  EXPECT_LT(r->merged.size(), r->scans[0].points_in + s.points_in);
}

TEST(MergeScans, FewerThanTwoScansIsAnError) {
  const Views& v = *views();
  auto r = merge_scans({v.scans[0]});
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("at least 2 scans"), std::string::npos) << r.error().message;
  MergeScansParams p;
  p.init_T_merged_scan.resize(3);
  auto bad = merge_scans({v.scans[0], v.scans[1]}, p);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("3 entries for 2 scans"), std::string::npos) << bad.error().message;
}

TEST(MergeScans, EmptyScanIsReportedAndLeftOut) {
  const Views& v = *views();
  MergeScansParams p;
  const auto starts = coarse_starts(v);
  p.init_T_merged_scan = {starts[0], std::nullopt, starts[1]};
  auto r = merge_scans({v.scans[0], PointCloud{}, v.scans[1]}, p);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_TRUE(r->success) << r->message;
  EXPECT_FALSE(r->scans[1].merged);
  EXPECT_NE(r->scans[1].message.find("empty"), std::string::npos) << r->scans[1].message;
  EXPECT_EQ(r->scans[1].points_kept, 0);
  EXPECT_TRUE(r->scans[2].merged) << r->scans[2].message;
  for (int32_t s : r->scan_of_point) EXPECT_NE(s, 1);

  // An empty first scan: the next one becomes the reference.
  p.init_T_merged_scan = {std::nullopt, std::nullopt, starts[1]};
  auto r2 = merge_scans({PointCloud{}, v.scans[0], v.scans[1]}, p);
  ASSERT_TRUE(r2);
  EXPECT_EQ(r2->reference_scan, 1);
}

TEST(MergeScans, ScanThatDoesNotOverlapIsReportedAndLeftOut) {
  const Views& v = *views();
  // The back of the head, at its true pose, against the front view: they meet only at grazing silhouettes.
  const Eigen::Matrix4d T_back = camera_pose(v.centroid, 180);
  const PointCloud back = render_view(v, T_back, 77);
  // And the side view pushed 300 mm away: nothing of the merged cloud within reach.
  MergeScansParams p;
  const auto starts = coarse_starts(v);
  p.init_T_merged_scan = {std::nullopt, Eigen::Matrix4d(v.T_camera_model[0] * T_back.inverse()),
                          Eigen::Matrix4d(shift({300, 0, 0}) * *starts[1])};
  auto r = merge_scans({v.scans[0], back, v.scans[1]}, p);
  ASSERT_TRUE(r) << r.error().message;
  for (size_t k = 1; k < 3; ++k) {
    const MergedScanReport& s = r->scans[k];
    std::printf("scan %zu: %s (overlap %.1f%%, RMS %.2f mm, %d attempts)\n", k, s.message.c_str(),
                100 * s.overlap_fraction, s.rms_mm, s.attempts);
    EXPECT_FALSE(s.merged);
    EXPECT_NE(s.message.find("not registered"), std::string::npos) << s.message;
    EXPECT_EQ(s.points_kept, 0);
  }
  EXPECT_FALSE(r->success);  // only the reference is in
  EXPECT_EQ(r->merged.size(), r->scans[0].points_kept);
}

}  // namespace
}  // namespace meshreel
