// A synthetic facial performance from the ICT FaceKit expressions (../shared/data/ict-facekit): the neutral
// head plus smoothly varying random expression weights and a slight rigid head motion. Shared by the
// compression tests and benchmarks so that both measure the same sequence.
#pragma once

#include <cstdint>
#include <string>

#include "meshreel/animation.h"
#include "meshreel/status.h"

namespace meshreel {

struct IctSequenceParams {
  int frames = 240;
  double fps = 30.0;
  uint32_t seed = 1;
  double key_spacing_frames = 12.0;   // a new random weight per expression every this many frames
  double active_probability = 0.35;   // chance that a key is non-zero
  double head_rotation_deg = 3.0;     // amplitude of the slow head rotation (about x and y)
  double head_translation_mm = 4.0;   // amplitude of the slow head translation
};

// Reads generic_neutral_mesh.obj (cm) and ict_expressions_f32.bin (57 absolute expression shapes, cm) from
// `ict_dir`; positions in mm. The expression file holds absolute positions: deltas are shape - neutral.
Expected<Animation> make_ict_sequence(const std::string& ict_dir, const IctSequenceParams& params = {});

}  // namespace meshreel
