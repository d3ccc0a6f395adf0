// A recorded facial performance as ARKit blendshape weights (Apple ARKit's 52 ARFaceAnchor.BlendShapeLocation
// channels, as iPhone face-tracking apps such as Live Link Face record them), and its mapping onto the ICT
// FaceKit expressions, so that a real performance's timing and co-activation can drive the ICT face as a
// benchmark take with known truth.
//
// The CSV (one header row, then one row per frame): optional `frame` / `subframe` columns, the 52 weights by
// their ARKit names in UpperCamelCase (`EyeBlinkLeft` ... `TongueOut`), and `HeadYaw`, `HeadPitch`, `HeadRoll`
// in radians (eye rotations may follow and are kept as channels).
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/status.h"

namespace meshreel {

struct ArkitPerformance {
  std::string path;
  double fps = 60.0;
  std::vector<std::string> channels;  // the weight columns, in file order
  Eigen::MatrixXd weights;            // frames x channels, as recorded
  Eigen::MatrixX3d head_ypr_rad;      // frames x (yaw, pitch, roll); zero when the file has no head columns
  std::vector<double> frame_number;   // the `frame` column (timecode frames), empty without it
  int64_t num_frames() const { return weights.rows(); }
};

// Reads the CSV. Errors (naming the file): unreadable, no header, a row with the wrong column count or a
// non-numeric or non-finite value, no weight columns, more than max_frames rows.
Expected<ArkitPerformance> read_arkit_csv(const std::string& path, double fps = 60.0, int64_t max_frames = 1000000);

struct IctDriveParams {
  // The performer's rest face reads as non-zero weights (an ARKit tracker never reports exactly 0 for some
  // channels): each channel is taken relative to this percentile over the take, w' = (w - p) / (1 - p), so
  // the rest face drives the neutral model. 0: the weights as recorded.
  double rest_percentile = 5.0;
  // ICT's mouthClose closes the lips against an open jaw; without the jaw it pushes the lips ~40 mm through
  // each other. Keeping it at most jawOpen makes it mean what ARKit's channel means.
  bool mouth_close_at_most_jaw_open = true;
};

struct IctDrive {
  std::vector<std::string> shape_names;  // the ICT shapes, in the model's order
  Eigen::MatrixXd weights;               // frames x shapes, in [0, 1]
  std::vector<std::string> unmapped;     // ARKit channels no ICT shape takes (TongueOut, eye rotations ...)
  std::vector<std::string> undriven;     // ICT shapes no channel drives (PupilDilate_L ...)
};

// The ARKit name `MouthSmileLeft` drives ICT `mouthSmile_L` (first letter lower case, Left/Right -> _L/_R); a
// name ICT splits into sides (`BrowInnerUp`, `CheekPuff`) drives both `_L` and `_R`; a
// direction keeps its name (`JawLeft` -> `jawLeft`). Errors: no channel maps.
Expected<IctDrive> arkit_to_ict(const ArkitPerformance& performance, const std::vector<std::string>& ict_shape_names,
                                const IctDriveParams& params = {});

}  // namespace meshreel
