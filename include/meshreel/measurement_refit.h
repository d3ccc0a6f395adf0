// Refining a rigid pose against the sensor's own measurements: the maximum-likelihood pose under a depth
// camera's noise model.
//
// ICP pairs each source vertex with its closest point of the (denoised) target and measures the residual along
// the target's normal. On a noisy depth frame that leaves the pose about three times as far from the truth as
// the noise allows: the denoised points carry the quadric's bias and correlated residual, the target's normals
// their scatter, and every pair counts the same whether the sensor saw it face on or at a grazing angle.
// Here the roles are turned round, as the noise model asks: the source is exact and the measurements are
// noisy. Every measured point q_i (RegistrationTarget::raw_P, as the sensor gave it) is paired with the
// closest point on the source's triangles, and its residual along that triangle's normal n_i is weighted by
// the noise the sensor puts there: axial noise sigma_z(z) along the viewing ray r_i (Nguyen, Izadi and Lovell,
// "Modeling Kinect sensor noise for improved 3D reconstruction and tracking", 3DIMPVT 2012) projects onto the
// normal as sigma_i = sigma_z(z_i) |n_i . r_i|. Gauss-Newton on the pose with a Huber kernel (Huber 1964) on
// r_i / (s sigma_i), s the noise's scale estimated from the residuals each iteration (the model gives the
// shape of the noise, the data its size), so a sensor noisier or cleaner than the model is weighed the same.
//
// Measured on virtual Kinect frames of the neutral ICT face at 800 mm (640 x 480, three poses x three noise
// draws; docs/registration.md): the rigid stage 0.084 mm mean / 0.131 worst visible RMS from the truth,
// refined 0.054 / 0.075. The closest point on the triangles matters (the closest vertex's tangent plane
// stands off a curved face between vertices: 0.074 / 0.101) and so does the weight (uniform: 0.060 / 0.115;
// sigma_z alone, without the projection onto the normal: 0.081 / 0.141).
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "meshreel/mesh.h"
#include "meshreel/registration_target.h"
#include "meshreel/types.h"

namespace meshreel {

struct MeasurementRefitParams {
  // From a converged ICP it settles in about three iterations; after that the pairs change by a point or two
  // and the pose by thousandths of a millimetre.
  int max_iterations = 8;
  // Stop when an update moves the pose by less than this (rotation in radians times the source's radius,
  // plus translation).
  double tolerance_mm = 1e-3;
  // Huber threshold, in units of each pair's own sigma (s sigma_i).
  double huber_k = 2.0;
  // Pairs further than median + this x 1.4826 MAD of the pair distances are dropped (as ICP's adaptive cap),
  // never nearer than min_gate_mm: what lies beyond is not the source (hair, a hand, the wall).
  double gate_sigma = 3.0;
  double min_gate_mm = 1.0;
  // A refinement, not a search: pairs further apart than this are never used, so a start far from the
  // measurements is reported (too few pairs) instead of dragged in.
  double max_pair_dist_mm = 10.0;
  // Pairs seen at more than acos(this) from the surface normal are dropped: the sensor's dropouts and flying
  // pixels gather there, and a tiny sigma_i would give them a huge weight.
  double min_incidence_cos = 0.2;
  // The shape of the axial noise over depth (Nguyen et al. 2012 for Kinect v1): sigma_z = base + quadratic *
  // (z_m - 0.4)^2, z in metres. Only its relative change over the frame matters; the scale is estimated.
  double axial_sigma_base_mm = 1.2;
  double axial_sigma_quadratic_mm = 1.9;
  int min_pairs = 100;  // fewer usable pairs than this: the start pose is kept (converged = false)
  // A motion whose information is below this share of the best-determined one's (rotations measured at the
  // source's radius) is not determined by the measurements (sliding on a plane) and keeps the start's value.
  double min_eigenvalue_ratio = 1e-6;
};

struct MeasurementRefitResult {
  Eigen::Matrix4d T_target_source = Eigen::Matrix4d::Identity();  // the refined pose (the start where it failed)
  bool converged = false;
  int iterations = 0;
  int64_t pairs = 0;             // pairs used in the last iteration
  double noise_scale = 0.0;      // s: the measured noise over the model's (1 where the model is exact)
  double rms_mm = 0.0;           // RMS residual along the normals, last iteration
  double moved_mm = 0.0;         // RMS displacement of the source's vertices from the start pose to the result
  int free_directions = 0;       // motions (of 6) the measurements did not determine, kept at the start's
  std::string message;
};

// `source` in its own frame, `T_target_source` the start (a converged ICP; rotation and translation only). A
// target without raw measurements (RegistrationTarget::has_noise_model) is refined on its points as they are. The viewing rays
// start at the camera's centre, the origin of an organized target's frame; an unorganized target has no rays,
// and every pair gets the same sigma. `vertex_weight` (optional, #V, 0..1) scales the pairs that land next to
// each vertex: e.g. how sure a caller is that a part did not deform.
MeasurementRefitResult refine_pose_on_measurements(const RegistrationTarget& target, const Mesh& source,
                                                   const Eigen::Matrix4d& T_target_source,
                                                   const MeasurementRefitParams& params = {},
                                                   const Eigen::VectorXf* vertex_weight = nullptr);

// The closest point to p on triangle (a, b, c) (Ericson, "Real-Time Collision Detection", 2005, 5.1.5).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);

}  // namespace meshreel
