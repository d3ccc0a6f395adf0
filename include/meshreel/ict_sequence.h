// A synthetic facial performance from the ICT FaceKit expressions (../shared/data/ict-facekit): the neutral
// head plus smoothly varying random expression weights and a slight rigid head motion. Shared by the
// compression tests and benchmarks so that both measure the same sequence.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "meshreel/animation.h"
#include "meshreel/status.h"

namespace meshreel {

// The ICT FaceKit linear face model: the neutral head and one delta per expression, in millimetres.
struct IctFaceModel {
  Mesh neutral;                         // the whole head (face, head and neck, mouth, eyes, teeth ...), mm
  std::vector<std::string> shape_names; // from ict_expressions.json ("browDown_L" ...); "shape_K" without it
  std::vector<MatrixX3f> deltas;        // per shape: shape - neutral, mm
  // Index of a shape by name; -1 when the model has none.
  int shape_index(const std::string& name) const;
  // neutral + sum_k weights[k] deltas[k] (weights may be shorter than the shape list: the rest count as 0).
  MatrixX3f pose(const std::vector<double>& weights) const;
};

// The face part of the ICT topology (vertices 0-9408, the faces among them): what a base model of a face is.
inline constexpr int kIctFaceVertices = 9409;

// Reads generic_neutral_mesh.obj (cm), ict_expressions_f32.bin (absolute shapes, cm) and, when present,
// ict_expressions.json (the shape names) from `ict_dir`. Errors name the file.
Expected<IctFaceModel> load_ict_face_model(const std::string& ict_dir);
// The face part of a pose of the whole head (rows 0 .. kIctFaceVertices - 1) and the triangles among them.
Mesh ict_face_part(const Mesh& head);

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
