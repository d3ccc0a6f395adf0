// Static scanning (N frames of a still subject combined into one point cloud or grid mesh) and dynamic
// conversion (one point cloud or mesh per frame of a recording or image folder), over any DepthSource.
#pragma once

#include <string>

#include "meshreel/capture/depth_source.h"
#include "meshreel/depth_bilateral_filter.h"
#include "meshreel/depth_fusion.h"
#include "meshreel/depth_mesh.h"
#include "meshreel/mesh.h"
#include "meshreel/progress.h"

namespace meshreel::capture {

enum class ScanMesh { None, Grid, Poisson };
Expected<ScanMesh> parse_scan_mesh(const std::string& text);  // none | grid | poisson

struct StaticScanParams {
  int frames = 30;              // frames to combine
  double min_depth_mm = 0.0;    // 0: no limit
  double max_depth_mm = 0.0;
  ScanMesh mesh = ScanMesh::Grid;
  DepthFusionParams fusion;     // its depth limits are overwritten by the two above
  bool smooth = false;          // bilateral filter on the combined depth
  DepthBilateralParams bilateral;
  GridMeshParams grid;
  int poisson_depth = 8;        // octree depth when mesh is Poisson (2..12; 8 resolves ~1.5 mm on a head)
  int frame_timeout_ms = 2000;
};

struct StaticScanResult {
  Mesh mesh;                    // points (no faces) with normals, or the grid / Poisson mesh
  DepthFusionResult fusion;
  int64_t points = 0;
  int frames_read = 0;
  double seconds_read = 0, seconds_combine = 0, seconds_mesh = 0;
  double source_fps = 0;        // the rate frames arrived at (live sources)
};

Expected<StaticScanResult> static_scan(DepthSource& source, const StaticScanParams& params,
                                       const ProgressFn& progress = {});

// Points, grid or Poisson mesh of one (possibly combined) frame.
Expected<Mesh> mesh_depth_frame(const DepthFrame& frame, ScanMesh mesh, double min_depth_mm, double max_depth_mm,
                                const GridMeshParams& grid = {}, int poisson_depth = 8);
// The same, back-projecting into `scratch`, whose buffers a per-frame loop reuses from frame to frame.
Expected<Mesh> mesh_depth_frame(const DepthFrame& frame, ScanMesh mesh, double min_depth_mm, double max_depth_mm,
                                const GridMeshParams& grid, int poisson_depth, OrganizedPointCloud& scratch);

// Screened Poisson surface of one scan's oriented points (meshreel_reconstruct, Open3D), trimmed at 20% lowest
// sample density so the surface ends at the scan's rim.
Expected<Mesh> poisson_mesh(const PointCloud& cloud, int depth = 8);

struct ConvertFramesParams {
  std::string format = "ply";   // ply | obj
  ScanMesh mesh = ScanMesh::None;  // none | grid
  double min_depth_mm = 0.0, max_depth_mm = 0.0;
  int max_frames = 0;           // 0: all
  int frame_timeout_ms = 2000;
};
struct ConvertFramesResult {
  int64_t frames = 0;
  int64_t points_total = 0;
  std::vector<std::string> files;
  double seconds = 0;
};
// Writes out_dir/frame_00000.<format>, ... one per frame of the source.
Expected<ConvertFramesResult> convert_frames(DepthSource& source, const std::string& out_dir,
                                             const ConvertFramesParams& params, const ProgressFn& progress = {});

}  // namespace meshreel::capture
