// Loading and saving vertex animations (one topology, F frames of positions):
//  - a folder or a glob ("frames/face_*.obj") of OBJ frames, sorted by name in natural order (frame_2 before
//    frame_10): positions from every file, triangles, UVs and material from the first. A frame whose vertex
//    count differs from the first is an error naming that file. meshreel track writes such a folder.
//  - Blender point caches (.pc2: "POINTCACHE2\0", int32 version, int32 points, float start frame, float
//    sample rate, int32 samples, then samples x points x float32 xyz) with a topology OBJ.
//  - glTF 2.0 animations (morph target weights, skins, node transforms), sampled at a chosen frame rate.
// Positions come back in millimetres; the file unit is guessed from the first frame's size unless given.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "meshreel/animation.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"
#include "meshreel/units.h"

namespace meshreel {

enum class AnimationSource { ObjFrames, Pc2, Gltf };

struct AnimationLoadParams {
  std::optional<Unit> units;    // the files' unit; guessed from the first frame's bounding box when empty
  std::string topology_path;    // OBJ (or any mesh) giving triangles and UVs: required for .pc2
  double fps = 30.0;            // glTF: sampling rate; OBJ frames and PC2: the rate stored in the result
  int gltf_animation = 0;       // which glTF animation clip to sample
  int64_t max_frames = 100000;  // refuse inputs with more frames (a wrong glob should not fill memory)
};

struct LoadedAnimation {
  Animation animation;              // in millimetres
  AnimationSource source = AnimationSource::ObjFrames;
  Unit file_unit = Unit::Millimetre;
  bool unit_was_guessed = false;
  std::vector<std::string> files;   // OBJ frames in the order used (empty for PC2 and glTF)
  std::string clip_name;            // glTF animation name
  bool depth_camera_frame = false;  // OBJ frames whose first file says they are in a depth camera's frame
                                    // (kDepthCameraFrameMarker: unstabilised `meshreel track` output)
};

// `input` is a folder of .obj files, a glob of them, a .pc2 file (with params.topology_path) or a .gltf/.glb.
Expected<LoadedAnimation> load_animation(const std::string& input, const AnimationLoadParams& params = {},
                                         const ProgressFn& progress = {});

// Natural-order comparison of names: digit runs compare as numbers ("f2" < "f10"), the rest byte-wise.
bool natural_less(const std::string& a, const std::string& b);

// Files matching a glob pattern in its last path component (`*`, `?`, `[...]`), naturally sorted; a folder
// gives its *.obj files.
Expected<std::vector<std::string>> list_frame_files(const std::string& folder_or_glob);

// The animation's frames as PC2, in `units` (positions are divided by mm_per_unit).
Status write_pc2(const std::string& path, const Animation& animation, Unit units = Unit::Millimetre);

// Reads a PC2 cache's frames (file units, no conversion): samples x points.
Expected<std::vector<MatrixX3f>> read_pc2_frames(const std::string& path, double* sample_rate = nullptr);

// Writes frame_00000.obj ... into `folder` (created), each with the topology's triangles and UVs.
Status write_obj_frames(const std::string& folder, const Animation& animation, Unit units = Unit::Millimetre,
                        const ProgressFn& progress = {});

}  // namespace meshreel
