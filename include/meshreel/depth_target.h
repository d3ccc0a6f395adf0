// A registration target from one depth frame: back-projected (organized, so registration can associate
// projectively), made a target as TargetParams say (denoising, noise estimate), and keeping the frame's
// registered colour image for the deformation graph's texture term. The one way a captured frame becomes a
// target: takes, `meshreel register` on a depth image, the demo.
#pragma once

#include <optional>

#include "meshreel/depth_frame.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"

namespace meshreel {

// Where the subject ends in depth: a face seen with a wall or a room behind it. The readings within
// [min_depth_mm, max_depth_mm] are binned by depth (5 mm); from the nearest surface holding at least
// min_subject_share of them, the first run of near-empty bins (each under 0.02 % of the readings, which
// flying pixels at a silhouette stay below) at least gap_mm deep ends the subject, and the depth where the
// bins fill again is returned: from there on is background. Empty where no such gap exists (the subject
// reaches the far limit, or the frame holds nothing) or gap_mm <= 0.
std::optional<double> subject_far_depth_mm(const DepthFrame& frame, double min_depth_mm, double max_depth_mm,
                                           double gap_mm, double min_subject_share = 0.01);

Expected<RegistrationTarget> make_depth_target(const DepthFrame& frame, const BackProjectParams& back_projection = {},
                                               const TargetParams& params = {});

}  // namespace meshreel
