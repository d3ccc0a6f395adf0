// A registration target from one depth frame: back-projected (organized, so registration can associate
// projectively), made a target as TargetParams say (denoising, noise estimate), and keeping the frame's
// registered colour image for the deformation graph's texture term. The one way a captured frame becomes a
// target: takes, `meshreel register` on a depth image, the demo.
#pragma once

#include "meshreel/depth_frame.h"
#include "meshreel/registration_target.h"
#include "meshreel/status.h"

namespace meshreel {

Expected<RegistrationTarget> make_depth_target(const DepthFrame& frame, const BackProjectParams& back_projection = {},
                                               const TargetParams& params = {});

}  // namespace meshreel
