// Head stabilisation: a tracked take, every frame in the base model's topology but in the camera's frame, is
// split into the head's rigid pose per frame and the face's deformation in the model's own frame.
//
// The pose of frame k is the rigid motion T_k that best maps the model's rest shape onto the frame over the
// vertices that did not deform: a robust (iteratively reweighted) Kabsch fit (Kabsch 1976; the weights after
// Holland & Welsch 1977, Welsch's function w = exp(-(r / c)^2), with c narrowing from 8 c to c over the
// rounds so that a poor start does not lock in), so the jaw, lips and brows, which move
// by millimetres against the forehead, nose bridge and temples, fall out of the fit on their own without a
// list of regions (the base model may be any face). Finer rounds follow, c halving down to 0.1 mm while at
// least a fifth of the face stays in: an expression moves much of a face by tenths of a millimetre (a cheek
// puff), which c = 0.5 mm still counts, while what a tracker held did not move at all (the moderate take's
// true frames: 0.033 deg mean pose error at 0.5 mm, 0.006 deg with the finer rounds; alone, at 0.1 mm from
// the start, the fit locked onto wrong parts on the recorded performance, 4.9 deg). The stabilised frame is
// T_k^-1 applied to the frame.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "meshreel/status.h"
#include "meshreel/types.h"

namespace meshreel {

struct StabilizeParams {
  int iterations = 12;             // reweighting rounds per frame
  double scale_mm = 0.5;           // c: a vertex off the rigid fit by c weighs e^-1, by 2c e^-4
  // Then c goes on halving down to fine_scale_mm while the weights still add up to min_fine_fraction of the
  // vertices (the parts that did not deform at all: what a tracker held), and the fit keeps the last such round.
  double fine_scale_mm = 0.1;
  double min_fine_fraction = 0.2;
  // Frame k's fit starts from frame k-1's pose (a face deforms smoothly), the first frame's from the fit
  // over all vertices.
};

struct StabilizeResult {
  std::vector<Eigen::Matrix4d> T_frame_model;  // per frame: model (rest) frame to the frame's frame, mm
  std::vector<MatrixX3f> frames;               // per frame, in the model frame (T^-1 applied), mm
  std::vector<double> stable_rms_mm;           // per frame: weighted RMS residual of the fit (the stable part)
  std::vector<double> stable_fraction;         // per frame: sum of weights / vertices (how much counted)
};

// One frame's split.
struct StabilizedFrame {
  Eigen::Matrix4d T_frame_model = Eigen::Matrix4d::Identity();
  MatrixX3f V;                     // in the model frame
  double stable_rms_mm = 0, stable_fraction = 0;
};

// Frame by frame, as a take is tracked (each frame starts from the last one's pose).
class HeadStabilizer {
 public:
  HeadStabilizer(MatrixX3f rest, StabilizeParams params = {});
  // Errors: a frame with another vertex count or non-finite vertices, a bad scale, fewer than 3 vertices.
  Expected<StabilizedFrame> add(const MatrixX3f& frame);
  // Forgets the last pose (the next frame starts from the fit over all vertices), e.g. after a failed frame.
  void reset() { have_prev_ = false; }

 private:
  MatrixX3d rest_;
  StabilizeParams params_;
  Eigen::Matrix4d prev_ = Eigen::Matrix4d::Identity();
  bool have_prev_ = false;
  int64_t count_ = 0;
};

// rest: the base model's vertices in its own frame; frames: #V x 3 each, same topology. Frames with another
// vertex count are an error naming the frame.
Expected<StabilizeResult> stabilize_take(const MatrixX3f& rest, const std::vector<MatrixX3f>& frames,
                                         const StabilizeParams& params = {});

// Smoothing the head track. A head is a rigid body with inertia: at 30-60 fps its pose changes smoothly, while
// each frame's estimate carries the sensor's noise (on a still take the head track shakes by a few hundredths
// of a degree per frame, which is most of a tracked take's jitter; docs/registration.md). Each pose is
// replaced by a local quadratic fit (LOESS: Cleveland 1979) of the poses around it, Gaussian-weighted in
// frames: unbiased for a head that turns at a steady or steadily changing rate, and at the take's ends.
// Rotations are fitted in the tangent space at the frame's own rotation, translations as the path of the
// model's centre. The expression (the stabilised frames) is not touched: re-posed frames are the smoothed
// pose applied to them. By default the width is chosen per take: a slow turn takes a wide window, a head
// that moves fast a narrow one (docs/registration.md: 3 frames on the 300-frame turning take, 1-1.5 on the
// 20-frame takes).
struct HeadTrackSmoothParams {
  // Gaussian weight's width; 0 turns smoothing off; -1: automatic, the one of auto_sigmas_frames with the
  // lowest leave-one-out cross-validation error (each frame's pose predicted from the frames around it).
  double sigma_frames = -1.0;
  std::vector<double> auto_sigmas_frames = {1.0, 1.5, 2.0, 3.0};
  double cv_radius_mm = 100.0;     // the cross-validation counts a rotation as the motion at this distance
  double window_sigmas = 3.0;      // the window reaches this many sigmas each side
  double max_correction_deg = 2.0; // a smoothed pose further than this from the frame's own keeps its own
  double max_correction_mm = 5.0;  //   (a jump the track should keep: a failed frame's neighbour, a cut)
};

struct HeadTrackSmoothResult {
  std::vector<Eigen::Matrix4d> T_frame_model;  // smoothed, per frame
  double mean_correction_deg = 0, max_correction_deg = 0;  // smoothed against each frame's own pose
  double mean_correction_mm = 0, max_correction_mm = 0;    //   (at the model's centre)
  int smoothed = 0;                                         // frames whose pose was replaced
  int kept = 0;                                             // frames whose own pose was kept (too far)
  double sigma_frames = 0;                                  // what was used (the automatic choice)
  std::vector<std::pair<double, double>> cv_mm;             // automatic: (sigma, cross-validation RMS, mm)
};

// centre_mm: the point whose path is fitted (the base model's centroid, so the translation is that of the
// head, not of the camera's origin). valid: per frame, 0 for a frame whose pose is not a measurement (a failed
// frame holding the last good shape); such frames keep their pose, are not used, and split the track into
// pieces smoothed apart (empty: all valid). Errors: a non-finite pose, negative parameters, a mask of
// another length.
Expected<HeadTrackSmoothResult> smooth_head_track(const std::vector<Eigen::Matrix4d>& T_frame_model,
                                                  const Eigen::Vector3d& centre_mm,
                                                  const HeadTrackSmoothParams& params = {},
                                                  const std::vector<uint8_t>& valid = {});

// Smoothing the expression: each vertex's path through the stabilised frames (the model's frame, where only
// the face's deformation is left) replaced by a local quadratic fit of the frames around it, Gaussian-weighted
// in frames (the same LOESS as the head track's): what the sensor's noise makes every tracked vertex do from
// frame to frame is damped, while an expression that rises and falls over many frames keeps its path.
struct ExpressionSmoothParams {
  // Gaussian weight's width; 0 turns smoothing off; -1: automatic, as the head track's (the cross-validation
  // over every vertex of every frame).
  double sigma_frames = -1.0;
  std::vector<double> auto_sigmas_frames = {1.0, 1.5, 2.0, 3.0};
  double window_sigmas = 3.0;      // the window reaches this many sigmas each side
  // Keeping onsets (a kink in a vertex's path, a jaw that opens within 3 frames): where the centred fit's
  // misfit over its window exceeds this many times the vertex's noise (the 25th percentile of that misfit over
  // the take), and the one-sided fit with the smaller misfit predicts the frame and puts it beyond 3 sigma of
  // the centred value, that value moves towards it (all the way from 6 sigma). 0: always centred, the
  // default: it sharpens the bundled recording's onsets (0.92 -> 0.90 mm as played) but makes the recorded
  // performance's stabilised v1 file 0.87x the unstabilised one instead of 0.60x (docs/registration.md, "Keeping
  // the onsets"); `meshreel track --keep-onsets` sets 4.
  double kink_ratio = 0.0;
};

struct ExpressionSmoothResult {
  std::vector<MatrixX3f> frames;   // smoothed (frames marked not valid: as given)
  double sigma_frames = 0;         // what was used
  int smoothed = 0;                // frames replaced
  double rms_correction_mm = 0, max_correction_mm = 0;  // smoothed against each frame's own vertices
  int64_t one_sided = 0;                                // vertex-frames fitted one-sided (kink_ratio)
  std::vector<std::pair<double, double>> cv_mm;         // automatic: (sigma, cross-validation RMS, mm)
};

// valid: as smooth_head_track's (a failed frame holds the last good shape and splits the take). Errors: frames
// of different vertex counts, non-finite vertices, negative parameters, a mask of another length.
Expected<ExpressionSmoothResult> smooth_expression(const std::vector<MatrixX3f>& frames,
                                                   const ExpressionSmoothParams& params = {},
                                                   const std::vector<uint8_t>& valid = {});

// The rigid motion error between two poses: rotation angle (degrees) and the translation of `at_mm` (mm).
struct PoseError {
  double rotation_deg = 0, translation_mm = 0;
};
PoseError pose_error(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B, const Eigen::Vector3d& at_mm);

}  // namespace meshreel
