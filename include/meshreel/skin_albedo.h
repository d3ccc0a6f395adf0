// A procedural, physically scaled skin albedo baked into a head mesh's UV space: for models that come without
// one (ICT-FaceKit Light ships no albedo), so the virtual colour camera has skin to show and the texture
// term has texture to follow. Every feature is placed and sized in millimetres on the surface, not in UV
// space, so it keeps its size whatever the UV layout stretches:
//   - a skin tone with low-contrast blotches 10-30 mm across (three octaves of 3D value noise);
//   - lips: the vermilion around the mouth opening (upper and lower heights of their own), redder and darker,
//     with a soft, slightly darker border;
//   - brows: an arched band above each eye opening, hair-dark, thinning to its ends, with strands along it;
//   - the lash line: a dark rim along each eye opening;
//   - freckles, as a density (default none).
// The mouth and eyes are found as the face's holes: of the boundary loops of the face part (faces whose
// corners are all among the first face_vertices), the longest is the outer border; of the rest, the lowest
// (by centroid, along the model's up axis +y) is the mouth and the two highest are the eyes.
// Deterministic for a seed. Colours are sRGB reflectances in [0, 1].
#pragma once

#include <cstdint>
#include <string>

#include <Eigen/Core>

#include "meshreel/depth_frame.h"
#include "meshreel/mesh.h"
#include "meshreel/status.h"

namespace meshreel {

struct SkinAlbedoParams {
  int resolution_px = 1024;                       // square texture over UV [0, 1]^2
  int64_t face_vertices = 0;                      // vertices of the face part (0: all)
  uint64_t seed = 1;
  Eigen::Vector3f skin_srgb = Eigen::Vector3f(0.80f, 0.60f, 0.50f);
  double blotch_contrast = 0.05;                  // relative luminance change of the blotches (+-)
  double blotch_redness = 0.03;                   // and their shift towards red
  double blotch_min_mm = 10.0, blotch_max_mm = 30.0;
  Eigen::Vector3f lip_srgb = Eigen::Vector3f(0.66f, 0.36f, 0.35f);
  double upper_lip_mm = 7.0, lower_lip_mm = 9.0;  // vermilion height from the mouth opening
  double lip_edge_mm = 1.2;                       // softness of its border
  Eigen::Vector3f brow_srgb = Eigen::Vector3f(0.20f, 0.14f, 0.10f);
  double brow_above_eye_mm = 15.0, brow_thickness_mm = 7.0, brow_density = 0.75;
  Eigen::Vector3f lash_srgb = Eigen::Vector3f(0.10f, 0.07f, 0.06f);
  double lash_width_mm = 1.4;
  double freckles_per_cm2 = 0.0;
};

struct SkinAlbedoResult {
  ColorImage image;
  int64_t texels_covered = 0;  // texels some face or head triangle maps to
  int holes_found = 0;         // boundary loops of the face part
  Eigen::Vector3d mouth_centre_mm = Eigen::Vector3d::Zero(), eye_centres_mm[2];
  std::string message;
};

// `mesh` in millimetres (V), with UVs; triangles whose UVs leave [0, 1]^2 (other UV tiles) are not baked.
Expected<SkinAlbedoResult> bake_skin_albedo(const Mesh& mesh, const SkinAlbedoParams& params = {});

}  // namespace meshreel
