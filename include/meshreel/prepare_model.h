// Preparing a base model from a photogrammetry scan, one step at a time: the Import tab applies a step to
// the selected mesh (on the worker, with undo), `meshreel prepare` runs a list of them. Each step is one of
// the core functions (orient_model.h, crop_mesh.h, clean_mesh.h, decimate_mesh.h, hole_filling.h,
// laplacian_smooth.h); this runs it with its parameters and says what it did in one line, so the tab's log
// and the command's output read the same.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/clean_mesh.h"
#include "meshreel/crop_mesh.h"
#include "meshreel/decimate_mesh.h"
#include "meshreel/hole_filling.h"
#include "meshreel/mesh.h"
#include "meshreel/orient_model.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"

namespace meshreel {

enum class PrepareStepKind { Scale, Orient, Crop, Clean, Decimate, FillHoles, Smooth };
const char* prepare_step_name(PrepareStepKind kind);

struct PrepareStep {
  PrepareStepKind kind = PrepareStepKind::Clean;
  // Scale: the two points (mm, the mesh's current coordinates) and their true distance.
  Eigen::Vector3d scale_a_mm = Eigen::Vector3d::Zero(), scale_b_mm = Eigen::Vector3d::Zero();
  double scale_true_mm = 0.0;
  // Orient: automatic, or from the outer corners of the subject's left and right eyes and the chin.
  bool orient_auto = true;
  Eigen::Vector3d left_eye_mm = Eigen::Vector3d::Zero(), right_eye_mm = Eigen::Vector3d::Zero(),
                  chin_mm = Eigen::Vector3d::Zero();
  FaceOrientParams orient;
  CropParams crop;
  CleanParams clean;
  DecimateParams decimate;
  HoleFillParams holes;
  int smooth_iterations = 5;  // Taubin (lambda 0.5, mu -0.53), the boundary fixed
};

struct PrepareStepResult {
  std::string summary;                                      // one line: what the step did, with its figures
  std::vector<std::string> warnings;                        // e.g. a closed surface's forward is a guess
  Eigen::Matrix4d T_out_in = Eigen::Matrix4d::Identity();   // scale and orient: the motion applied
  double rotation_deg = 0.0;                                // orient: how far it turned
  // The step's own result (the one that ran).
  std::optional<ScaleResult> scale;
  std::optional<OrientResult> orient;
  std::optional<CropResult> crop;
  std::optional<CleanResult> clean;
  std::optional<DecimateResult> decimate;
  std::optional<HoleFillResult> holes;
  double seconds = 0.0;
};

// Applies one step to `mesh` in place. An Error, with the mesh unchanged, for bad parameters (coinciding
// scale points, a crop that removes everything, a budget not below the vertex count) or a mesh the step
// cannot work on (no triangles); the message says which. Progress covers the step; a cancel is an Error
// ("cancelled") and leaves the mesh unchanged.
Expected<PrepareStepResult> run_prepare_step(Mesh& mesh, const PrepareStep& step, const ProgressFn& progress = {});

}  // namespace meshreel
