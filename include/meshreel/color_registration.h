// Colour registered to depth: for each depth pixel, the colour the colour camera saw at the same surface point,
// so that pixel (u, v) of both images sees one point (what DepthFrame::color promises). What a sensor without
// hardware registration (OpenNI2's IMAGE_REGISTRATION_DEPTH_TO_COLOR) needs, given the colour camera's
// intrinsics and its pose relative to the depth camera; with registration on, the same call only resamples a
// colour image of another resolution onto the depth grid (identity pose).
//
// Each depth reading is back-projected (depth intrinsics), moved into the colour camera (T_color_depth),
// projected (colour intrinsics) and the colour image sampled bilinearly there. A point the colour camera sees
// behind a nearer surface (a z-buffer of the projected depth, in the colour image) takes no colour: the
// parallax between the two cameras hides it, and the nearer surface's colour would be wrong for it. This is
// the standard reprojection of RGB-D calibration (e.g. Herrera, Kannala, Heikkila, "Joint depth and color
// camera calibration with distortion correction", PAMI 2012, whose model without distortion this is).
#pragma once

#include <cstdint>

#include <Eigen/Geometry>

#include "meshreel/depth_frame.h"
#include "meshreel/status.h"

namespace meshreel {

struct ColorRegistrationParams {
  CameraIntrinsics color_intrinsics;  // of the colour image (its width and height must match it)
  // Depth camera frame to colour camera frame, millimetres (x right, y down, z forward in both).
  Eigen::Isometry3d color_from_depth_mm = Eigen::Isometry3d::Identity();
  // A point further than this behind the nearest point projected to the same colour pixel is occluded there.
  double occlusion_tolerance_mm = 10.0;
};

struct ColorRegistrationResult {
  ColorImage image;            // the depth image's size; black where no colour
  int64_t pixels_colored = 0;  // depth readings that took a colour
  int64_t pixels_occluded = 0; // hidden from the colour camera behind a nearer surface
  int64_t pixels_outside = 0;  // projected outside the colour image (or behind the colour camera)
};

// Errors (naming `what`): a colour image whose size is not the intrinsics', or empty input.
Expected<ColorRegistrationResult> register_color_to_depth(const DepthFrame& depth, const ColorImage& color,
                                                          const ColorRegistrationParams& params,
                                                          const std::string& what = "colour image");

// The intrinsics of a pinhole image scaled to another resolution (same field of view): what a colour image
// of another size has when its camera is the depth camera (pixel centres at integers, so c' = (c + 0.5) s - 0.5).
CameraIntrinsics scale_intrinsics(const CameraIntrinsics& K, int width, int height);

}  // namespace meshreel
