// Internal: samples one glTF animation clip into frames (file units; load_animation converts).
#pragma once

#include "meshreel/animation_io.h"

namespace meshreel {

Expected<LoadedAnimation> sample_gltf_animation(const std::string& path, const AnimationLoadParams& params,
                                                const ProgressFn& progress);

}  // namespace meshreel
