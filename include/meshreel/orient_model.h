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
  double forward_confidence = 0.0; // |mean normal| / area in [0, 1]: 0.3+ for an open face scan; below 0.05
                                   // (a closed head) forward is the in-plane axis of least spread, its sign
                                   // towards the end with less surface near it (the nose tip)
  double forward_tip_contrast = 0.0;  // that fallback's |back - front| / (back + front) area near the ends
  double up_confidence = 0.0;      // |correlation| of width and height in [0, 1] (faces are wider at the top)
  int symmetry_iterations = 0;
};

// From three points on the face: the outer corners of the subject's left and right eyes and the chin. x
// runs from the right eye to the left, y from the chin to the eyes' midpoint (made orthogonal to x), z = x
// cross y; the eyes' midpoint is the pivot. An Error when two points coincide or the three are collinear.
Expected<OrientResult> orient_from_landmarks(const Eigen::Vector3d& left_eye_mm, const Eigen::Vector3d& right_eye_mm,
                                             const Eigen::Vector3d& chin_mm);

struct FaceOrientParams {
  int max_samples = 20000;          // vertices used for the symmetry search (evenly strided); cost is linear
  int symmetry_iterations = 15;     // refinements of the mirror plane after the best principal axis
  double trim_fraction = 0.2;       // the worst mirrored matches ignored per refinement (unmatched hair, crop)
  double face_radius_fraction = 0.3; // the face around the nose tip that decides up, as a share of the size
};

// From the shape alone: the principal axes of the surface (area-weighted), the one whose mirror plane maps
// the surface best onto itself taken as left-right and the plane refined by mirror ICP (pairs p and the
// nearest point to p's reflection; the plane is fitted to their midpoints and differences); forward is the
// mean surface normal projected into the plane (a face scan is open at the back; a closed one falls back
// as forward_confidence says); up is the in-plane direction in which the face around the nose tip widens
// (temples above the chin, the head above the neck). The pivot is the centroid projected onto
// the plane. An Error for a mesh with fewer than 3 faces or no area.
Expected<OrientResult> orient_automatically(const Mesh& mesh, const FaceOrientParams& params = {});

// Moves V by T (an affine map; normals by its inverse transpose, renormalised).
void transform_mesh(Mesh& mesh, const Eigen::Matrix4d& T);

}  // namespace meshreel
