// Putting a photogrammetry scan into the base model's frame: millimetres from one known measurement, and
// the face looking along +z with +y up and +x towards the subject's left (the bundled sample's frame; seen
// from the front, the subject's left eye is on the viewer's right). Each function returns the transform
// T_out_in (4 x 4, mm) without touching the mesh, so that a UI can preview and undo it; transform_mesh
// applies one.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "meshreel/mesh.h"
#include "meshreel/status.h"

namespace meshreel {

struct ScaleResult {
  Eigen::Matrix4d T_out_in = Eigen::Matrix4d::Identity();  // uniform scaling about the origin
  double factor = 1.0;
  double measured_distance_mm = 0.0;  // between the two points before scaling
};

// The scaling that makes |a - b| equal true_distance_mm. An Error when the points coincide (or are not
// finite) or the distance is not positive.
Expected<ScaleResult> scale_from_points(const Eigen::Vector3d& a_mm, const Eigen::Vector3d& b_mm,
                                        double true_distance_mm);

struct OrientResult {
  Eigen::Matrix4d T_out_in = Eigen::Matrix4d::Identity();  // a rotation about `pivot_mm`, which stays put
  Eigen::Vector3d pivot_mm = Eigen::Vector3d::Zero();
  // Automatic only (0 from landmarks):
  double symmetry_error_mm = 0.0;  // mean distance from the mirrored surface to the surface (trimmed)
  double forward_confidence = 0.0; // in [0, 1]: 1 - (the next most protruding feature's protrusion) / the nose
                                   // tip's (0.5+ on real heads); without a face profile, |mean normal| / area
                                   // (0.3+ for an open face scan, below 0.05 for a closed one)
  double forward_tip_contrast = 0.0;  // without a face profile, for a closed surface: |back - front| /
                                      // (back + front) area near the ends of the axis of least spread
  double up_confidence = 0.0;      // in [0, 1]: 1 - (tip to subnasale) / (tip to nasion), about 0.5 on real faces;
                                   // without a face profile, |correlation| of width and height
  int symmetry_iterations = 0;
  bool face_profile_found = false;  // up and forward came from the nose tip, nasion and chin below
  Eigen::Vector3d nose_tip_mm = Eigen::Vector3d::Zero();  // in the input's coordinates, as found
  Eigen::Vector3d nasion_mm = Eigen::Vector3d::Zero();    // on the symmetry plane's profile
  Eigen::Vector3d chin_mm = Eigen::Vector3d::Zero();
};

// From three points on the face: the outer corners of the subject's left and right eyes and the chin. x
// runs from the right eye to the left, y from the chin to the eyes' midpoint (made orthogonal to x), z = x
// cross y; the eyes' midpoint is the pivot. An Error when two points coincide or the three are collinear.
Expected<OrientResult> orient_from_landmarks(const Eigen::Vector3d& left_eye_mm, const Eigen::Vector3d& right_eye_mm,
                                             const Eigen::Vector3d& chin_mm);

struct FaceOrientParams {
  int max_samples = 20000;          // vertices the symmetry and nose searches use (evenly strided); cost is linear
  int symmetry_iterations = 15;     // mirror ICP refinements of the best candidate plane
  double trim_fraction = 0.2;       // the worst mirrored matches ignored per refinement (unmatched hair, crop)
  double face_radius_fraction = 0.3; // without a face profile: the face around the nose tip that decides up
  bool largest_part_only = true;     // orient by one connected part (the head), not by floaters or a piece of
                                     // floor (orient runs before crop and clean): of the parts with a fifth of
                                     // the largest's surface or more (4 at most), the one whose face profile is
                                     // found with the highest forward confidence, else the largest
  // "The size" below is the surface's largest extent along its principal axes (about 340 mm for a head with
  // its neck, more with shoulders).
  double nose_radius_fraction = 0.045;  // the nose tip's protrusion is measured beyond 2/3, 1 and 4/3 of this
                                        // share of the size (about 15 mm on a head and neck)
  double plane_band_fraction = 0.02;    // how far from the symmetry plane the nose tip may lie, as a share of it
  double pocket_fraction = 0.003;       // a pocket under the profile's hull shallower than this share is none
  double dip_fraction = 0.01;           // nor does a shallower dip decide up (the subnasale's is 0.02-0.03)
  double surface_smoothing_fraction = 0.02;   // each profile point is first moved onto the plane fitted to the
                                              // surface within this share of the size (scanner noise)
  double profile_smoothing_fraction = 0.003;  // the profile is smoothed along its length by a Gaussian this wide
  double chin_reach = 2.5;              // the chin is sought within this many tip-to-nasion distances of the
                                        // tip (1.7 on both real heads; a bust's chest is 5 away)
};

// From the shape alone, for a head scan with or without neck and shoulders, closed or open (a face mask):
//  1. Left-right: the mirror-symmetry plane. Candidate normals (the area-weighted principal axes and 64
//     directions over the sphere) are scored by how well the mirrored surface lands on the surface, a
//     pattern search narrows the best two, mirror ICP refines the winner.
//  2. The nose tip: the point on the plane that stands out furthest, along some direction in the plane,
//     from the surface more than a radius away from it (radii about 15 mm on a head and neck).
//  3. The profile, the surface cut by the plane (each point moved onto the surface's local plane fit, so that
//     scanner noise and the triangle density do not matter): the nasion is the deepest point under the convex hull's edge
//     from the tip towards the forehead, the chin the point that the line from the tip down to it (the
//     E-line) touches. The nasion's side is the one whose first dip from the tip is farther (the nasion is
//     40-50 mm from it, the subnasale below it 15-25 mm).
//  4. Up is the soft-tissue facial line from the chin to the nasion, which is vertical when the head is
//     level (Frankfurt plane horizontal); forward is its normal in the plane on the nose's side.
// Only the face decides up and forward, so shoulders, a chest or a cut neck do not tilt the result: the ICT
// FaceKit head (with neck) comes out within 1.2 degrees of its frame, the Lee Perry-Smith bust within 1.7 of
// the frame measured on it by hand (tests/core/prepare/prepare_model_test.cpp). Where no nose tip,
// nasion and chin are found (face_profile_found false), forward is the mean normal in the plane (or the axis
// of least spread of a closed surface) and up the direction in which the surface around the nose widens.
// The pivot is the centroid projected onto the plane. An Error for a mesh with fewer than 3 faces or no area.
Expected<OrientResult> orient_automatically(const Mesh& mesh, const FaceOrientParams& params = {});

// Moves V by T (an affine map; normals by its inverse transpose, renormalised).
void transform_mesh(Mesh& mesh, const Eigen::Matrix4d& T);

}  // namespace meshreel
