// What every registration method registers onto: a target point set in millimetres with unit normals, which of
// its points lie on the boundary of the measured region, an optional organized (depth-image) layout for
// projective association, and a nearest-neighbour index built once and shared by all methods and frames.
// Also the correspondence settings that all methods share (search and rejection of unreliable pairs).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"
#include "meshreel/point_cloud.h"
#include "meshreel/status.h"

namespace meshreel {

namespace detail {
class NnIndex;
}

struct RegistrationTarget {
  PointCloud cloud;               // P #P x 3 (mm), N #P x 3 unit normals (always present)
  std::vector<uint8_t> boundary;  // #P, 1 on the boundary of the measured surface (empty: unknown)
  // Organized targets (from a depth image) also allow projective association.
  bool organized = false;
  CameraIntrinsics intrinsics;
  std::vector<int32_t> point_at_pixel;  // width * height, -1 where no point
  std::shared_ptr<const detail::NnIndex> index;
  double largest_extent_mm = 0.0;
  // What the denoising learnt about the measurement (empty when the target was not denoised): each point as
  // measured, and an estimate of the measurement noise's variance there (mm^2, along the normal; NaN where
  // no fit was made): one point's own, rough; sums over a region are what it is for. The deformation graph's
  // evidence test compares a fit's misfit to the measured points with this noise (deformation_graph.h).
  MatrixX3f raw_P;
  std::vector<float> noise_var_mm2;
  // The colour image registered to the organized depth image (same size and intrinsics), or empty: what the
  // deformation graph's texture term matches the source's texture against.
  ColorImage color;

  int64_t size() const { return cloud.size(); }
  bool has_color() const {
    return organized && !color.empty() && color.width == intrinsics.width && color.height == intrinsics.height &&
           point_at_pixel.size() == size_t(intrinsics.width) * size_t(intrinsics.height);
  }
  bool has_noise_model() const {
    return raw_P.rows() == cloud.P.rows() && noise_var_mm2.size() == static_cast<size_t>(cloud.P.rows());
  }
};

struct TargetParams {
  int normal_neighbours = 12;          // for PCA normals (estimate_normals) when the input has none
  bool detect_boundary = true;         // for unorganized clouds: angular-gap test on the k neighbours
  int boundary_neighbours = 16;
  double boundary_gap_deg = 90.0;      // a point whose neighbours leave a gap wider than this is on the boundary
  // Normals of an unorganized cloud are oriented towards this point (a scan's viewpoint); NaN: away from the
  // centroid.
  Eigen::Vector3d viewpoint_mm = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  // Depth noise removal before registration (moving least squares: each point is projected onto a quadric
  // fitted to its neighbours within the radius, and takes the quadric's normal). A raw Kinect-class frame has
  // ~1.5 mm of axial noise at 0.8 m and normals from neighbouring pixels that scatter by tens of degrees;
  // fitting a deformation to that fits the noise. Negative: automatic, which for a depth-image target means
  // denoise_radius_auto_mm and for other targets means off; 0: off.
  double denoise_radius_mm = -1.0;
  // A radius on the surface, not in pixels: the quadric's bias on a face's curvature grows with the radius in
  // mm whatever the resolution. The face benchmark (640 x 480 at 0.8 m) measured 4.6 / 7.6 / 10.7 mm (3 / 5 /
  // 7 px there): 1.07 / 0.98 / 1.06 mm graph RMS. The old default, 5 px at the median depth, was 12.4 mm on
  // the demo's 320 x 240 frames at 0.65 m, and biased the rigid fit there by about 1 mm on the still face
  // (rigid-only tracking 0.90-1.29 mm from the truth; 0.39-0.71 at 7.4 mm, docs/registration.md).
  double denoise_radius_auto_mm = 7.5;
};

// Points with a non-finite coordinate are dropped. Fewer than 3 finite points is an error.
Expected<RegistrationTarget> make_target(const PointCloud& cloud, const TargetParams& params = {});
// Normals from the faces, boundary from edges used by one face (a point set gets PCA normals).
Expected<RegistrationTarget> make_target(const Mesh& mesh, const TargetParams& params = {});
// Keeps the depth image layout for projective association; boundary from holes and depth jumps.
Expected<RegistrationTarget> make_target(const OrganizedPointCloud& organized, const TargetParams& params = {});

// Moving-least-squares projection of every point with >= 10 neighbours within radius_mm onto a weighted quadric
// height field (Gaussian weights, sigma = radius / 2; after Alexa et al., "Computing and rendering point set
// surfaces", 2003, with the polynomial fit of Levin 2003). N (#P x 3, or empty) gives the orientation and
// receives the fitted normals. noise_var_mm2 (optional) receives per point an unbiased one-point estimate of
// the noise variance along the normal (its own residual squared over that residual's variance factor under
// the fit), NaN where no quadric was fitted. Returns how many points moved.
int64_t denoise_surface_points(MatrixX3f& P, MatrixX3f& N, double radius_mm,
                               std::vector<float>* noise_var_mm2 = nullptr);
// 1 for vertices on an edge used by exactly one triangle.
std::vector<uint8_t> mesh_boundary_vertices(const MatrixX3i& F, int64_t num_vertices);

enum class CorrespondenceSearch {
  KdTree,      // closest target point (Besl & McKay 1992)
  BruteForce,  // the same by exhaustive search: slow, for checking the tree
  Projective,  // project into the target's depth image (KinectFusion); needs an organized target
};

// How source points are paired with target points and which pairs are rejected as unreliable.
struct CorrespondenceParams {
  CorrespondenceSearch search = CorrespondenceSearch::KdTree;
  double max_correspondence_dist_mm = 0.0;  // fixed cap on the pair distance; 0: none
  // Adaptive cap from the distance distribution: median + sigma * 1.4826 * MAD; 0: off.
  double adaptive_rejection_sigma = 3.0;
  double min_rejection_dist_mm = 1.0;       // the adaptive cap never drops below this
  double max_normal_angle_deg = 60.0;       // pairs whose normals differ more are rejected; >= 180: off
  bool reject_target_boundary = true;       // pairs landing on a target boundary point are rejected
  int projective_window_px = 2;             // projective search looks in a (2w+1)^2 window for the closest
};

}  // namespace meshreel
