// The texture term: where depth alone cannot see skin slide along the surface (a jaw opening, a mouth pulled
// sideways), the colour image can. The base model's texture is rendered at the current estimate into the
// depth camera, dense optical flow from that render to the observed colour image says where each rendered
// surface point is seen, and each becomes a 2D reprojection constraint on the deformation.
// After Weise, Bouaziz, Li, Pauly 2011 ("Realtime performance-based facial animation": optical flow between
// a rendering of the model and the colour image as a tracking term), Thies et al. 2016 (Face2Face: a
// photometric term), Innmann et al. 2016 (VolumeDeform: sparse colour features beside dense depth) and Fyffe
// et al. 2014 (flow against a reference appearance). Flow: DIS (Kroeger, Timofte, Dai, Van Gool 2016),
// OpenCV's video module, coarse to fine.
//
// Robust to lighting: the render is the albedo under the lighting the observation shows (second-order
// spherical harmonics of the normal, fitted to the observed grey, as Face2Face estimates its light), and both
// images are then locally normalised (grey minus its local mean, over its local standard deviation), which
// removes what the fit left of smooth shading and gain. Outside the rendered face (not its eye and mouth
// holes) the render shows the observation itself, so that the flow near the face's border matches like with
// like (fill_outside).
// Each kept pixel is weighted by the render's structure tensor: blank skin constrains nothing, an edge
// constrains across itself, a corner both ways (the aperture problem, stated as a 2 x 2 weight).
// A pixel is kept when the flow passes a forward-backward check, the render sees a surface there that is not
// at a depth edge, and the observed depth image has a reading where the flow lands.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"
#include "meshreel/virtual_color_camera.h"

namespace meshreel {

struct TextureTermResult;

struct TextureTermParams {
  // Weight beside the point and plane terms (0: off). With perfect correspondences (the oracle below) 1 is
  // best; with DIS flow the flow's noise on the bundled face's little-textured skin costs the still parts more
  // as the weight grows. Before fill_outside the neck's border bias capped it at 0.05 (24 frames of the sliding
  // take: 1 gave 1.79 mm mean visible RMS, 0.1 1.20, 0.05 1.19, 0.03 1.24, depth alone 1.78); with it and
  // full-resolution flow 0.1 gave 0.983 mm; 0.2 (half-resolution flow) 1.040 but eyes and brows 0.50 mm
  // against 0.28 depth alone (docs/registration.md).
  double w_texture = 0.1;
  double forward_backward_px = 0.75;     // a pixel whose flow does not come back within this is dropped
  double depth_edge_mm = 8.0;            // rendered depth jump to a neighbour that makes a pixel an edge
  double normalise_sigma_px = 6.0;       // local mean / deviation window (Gaussian sigma) of the normalisation
  double normalise_floor = 0.005;        // grey (0..1): local deviations under this are not amplified
  double tensor_sigma_px = 2.0;          // integration window of the structure tensor
  double gradient_noise = 0.02;          // grey (0..1) per pixel: gradients of this size weigh 1/2
  // Kept pixels lie this far inside the rendered surface (mm at the face's median depth, at least 1 px).
  // Near the face part's outer border the flow still errs a little despite fill_outside, most on the forehead
  // and temples: on the sliding take (1.5 mm a pixel) 3 px gave eyes and brows 0.39 mm against 0.28 depth
  // only; 5 px (7.5 mm) 0.35 and the mean 0.850 against 0.867; 7 px 0.32, but the lips lost their
  // contour's constraints (1.96 against 1.85). Keeping pixels away from the eye and mouth holes alone did
  // not help (0.40). In mm, because the bundled recording (2.5 mm a pixel) wanted 3 px: 5 px took its mean
  // truth error from 3.08 to 4.30 mm.
  double inset_mm = 7.5;
  int stride_px = 2;                     // every stride-th pixel in x and y becomes a constraint
  int margin_px = 12;                    // crop around the rendered face (the flow runs on the crop only)
  double max_flow_px = 40.0;             // longer flows are taken for mismatches
  // Around the face the render shows nothing where the observation shows neck, shoulders and background:
  // every DIS patch across that border matched the render's blank against them, and the flow on the neck of
  // the sliding take was off by (-0.30, +1.15) px median 1.17 px where it truly moved 0.7 px, costing the
  // still parts 1.15 mm against 0.37 depth alone. The observation pasted into the render there (it is what
  // the render would show) brought it to (-0.03, +0.11) px, median 0.18 (tracking_bench --flow-diag).
  bool fill_outside = true;
  // DIS's finest pyramid level (0: full resolution; 1, half, OpenCV's medium preset). On the sliding take's
  // lossless colour at 640 x 480 full resolution is better (64 tracked frames: 0.866 mm mean against 0.931
  // at half; 32 single frames from neutral: 0.933 against 1.017); on the bundled recording, whose colour the
  // OpenNI recorder stored as JPEG at 320 x 240, it matched the codec's 8 x 8 blocks, and the demo's mean
  // truth error was 4.15 mm against 3.15 at half (5.06 depth only): hence block_artifact_ratio below.
  int flow_finest_scale = 0;
  // In the deformation graph's stiffer stages (before its final stiffness) the finest level is at least this:
  // there the flow only has to say where the skin went, and half resolution costs a quarter.
  int flow_finest_scale_stiff = 1;
  // Colour stored as JPEG shows the codec's 8 x 8 blocks, and full-resolution DIS matches them. Where the
  // observed image's steps across block borders stand this many times above its steps elsewhere (the
  // blockiness of Wang, Bovik, Evans 2000), the finest level is at least 1 (0: never). Measured over the
  // frame: 0.99-1.01 on the virtual camera's lossless colour, 1.73-1.74 on the bundled recording, 1.67 on a
  // textured plane through OpenCV's JPEG at quality 90.
  double block_artifact_ratio = 1.2;
  // The flow's own error where nothing moved (px): the deformation graph's evidence test weighs the rigid
  // answer's texture misfit against it, as it weighs the depth misfit against the depth noise.
  double flow_sigma_px = 0.5;
  // The aperture oracle (benchmarks only): when set, the flow is not computed; each kept pixel's target is
  // where this says the surface point it sees (source triangle, barycentric corners 1 and 2) truly is in the
  // observed image (nothing: occluded). With the structure-tensor weights kept, it measures the ceiling of
  // the term: what perfect flow would reach, given what the texture can constrain.
  std::function<std::optional<Eigen::Vector2d>(int32_t triangle, const Eigen::Vector2f& bary)> oracle;
  // Diagnostics (benchmarks only): when set, called with every result before it is returned (tracking_bench
  // --flow-diag compares each constraint's target with the oracle's truth).
  std::function<void(const TextureTermResult&)> inspect;
};

// One kept pixel: the surface point it saw (a rest-shape point of triangle `triangle` at barycentric `bary`,
// moved with the deformation of its nearest corner `vertex`), the pixel the flow says it is seen at in the
// observed image, and the 2 x 2 weight (the normalised structure tensor, times w_texture).
struct TextureConstraint {
  int32_t vertex = -1;
  int32_t triangle = -1;
  Eigen::Vector2f bary = Eigen::Vector2f::Zero();  // corners 1 and 2 (corner 0: 1 - both)
  Eigen::Vector2d target_px = Eigen::Vector2d::Zero();
  Eigen::Vector2d source_px = Eigen::Vector2d::Zero();  // the render's pixel it came from (target - flow)
  float border_px = 0;  // its distance to the nearest pixel the render does not cover
  Eigen::Matrix2d weight = Eigen::Matrix2d::Zero();
};

struct TextureTermResult {
  std::vector<TextureConstraint> constraints;
  int64_t pixels_rendered = 0;   // surface pixels in the render
  int64_t pixels_checked = 0;    // of those, sampled (stride)
  int64_t pixels_kept = 0;       // passed every check
  double median_flow_px = 0.0;   // of the kept pixels
  double block_ratio = 0.0;      // the observation's blockiness (1: none; see block_artifact_ratio)
  int finest_scale = 0;          // the flow's finest pyramid level, as used
  int inset_px = 0;              // inset_mm in pixels, as used
  double seconds = 0.0;
};

// The constraints for the mesh with vertex positions V (camera frame, mm) against `observed` (registered to
// the depth image `observed_depth` points: point_at_pixel, width * height, -1 where none).
TextureTermResult texture_constraints(const Mesh& mesh, const AlbedoSource& albedo, const MatrixX3d& V,
                                      const ColorImage& observed, const std::vector<int32_t>& observed_point_at_pixel,
                                      const CameraIntrinsics& intrinsics, const TextureTermParams& params = {});

// Blockiness of a grey image whose pixel (0, 0) is at (u0, v0) of a frame coded in 8 x 8 blocks from its
// origin: the mean absolute step between neighbours (each clipped at 5 grey levels, so that the image's
// own edges do not decide it) across block borders over the mean step elsewhere, both directions (after
// Wang, Bovik, Evans, "Blind measurement of blocking artifacts in images", ICIP 2000). About 1 for an
// uncompressed image; 0 when the image is too small to tell.
double block_artifact_ratio(const float* grey, int width, int height, int u0, int v0);

// A constraint's 2D residual in mm at the point's depth, and its Jacobian with respect to the point (camera
// frame): e = (z / fx) (project(p) - target), J = d e / d p.
void texture_residual(const Eigen::Vector3d& p, const Eigen::Vector2d& target_px, const CameraIntrinsics& intrinsics,
                      Eigen::Vector2d& e, Eigen::Matrix<double, 2, 3>& J);

}  // namespace meshreel
