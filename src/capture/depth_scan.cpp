// Static scans (frames combined per pixel, then back-projected and meshed) and per-frame conversion.
// Noise handling follows Nguyen, Izadi, Lovell 2012 (see depth_fusion.cpp); the optional smoothing is the
// bilateral filter of Tomasi & Manduchi 1998 as used on depth by Newcombe et al. 2011 (KinectFusion).
#include "meshreel/capture/depth_scan.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "meshreel/io/mesh_io.h"
#include "meshreel/poisson.h"

namespace meshreel::capture {

namespace fs = std::filesystem;

namespace {
double since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}
// The colour of a static scan: per pixel, the mean over the frames whose depth there agrees with the combined
// depth (within 3 of the samples' deviations, and at least 1%): a frame in which something passed in front
// does not tint the scan. Empty unless every frame has registered colour of the depth image's size.
ColorImage average_color(const std::vector<DepthFrame>& frames, const DepthFusionResult& fused) {
  const int W = fused.frame.width(), H = fused.frame.height();
  for (const DepthFrame& f : frames)
    if (f.color.width != W || f.color.height != H || f.color.rgb.size() != size_t(W) * size_t(H) * 3) return {};
  ColorImage out;
  out.width = W;
  out.height = H;
  out.rgb.assign(size_t(W) * size_t(H) * 3, 0);
  for (size_t i = 0; i < size_t(W) * size_t(H); ++i) {
    const float z = fused.depth_mm[i];
    if (!(z > 0)) continue;
    const double tol = std::max(0.01 * z, 3.0 * double(fused.stddev_mm[i]));
    double sum[3] = {0, 0, 0};
    int n = 0;
    for (const DepthFrame& f : frames) {
      const double d = f.depth[i] * (1000.0 / f.depth_units_per_metre);
      if (f.depth[i] == 0 || std::abs(d - z) > tol) continue;
      for (int c = 0; c < 3; ++c) sum[c] += f.color.rgb[i * 3 + size_t(c)];
      ++n;
    }
    for (int c = 0; c < 3 && n > 0; ++c) out.rgb[i * 3 + size_t(c)] = uint8_t(std::lround(sum[c] / n));
  }
  return out;
}

}  // namespace

Expected<ScanMesh> parse_scan_mesh(const std::string& text) {
  if (text == "none" || text == "points") return ScanMesh::None;
  if (text == "grid") return ScanMesh::Grid;
  if (text == "poisson") return ScanMesh::Poisson;
  return Error{"mesh type '" + text + "': expected none, grid or poisson"};
}

Expected<Mesh> poisson_mesh(const PointCloud& cloud, int depth) {
  if (cloud.size() == 0) return Error{"poisson meshing: no points in range (check --min-depth-mm / --max-depth-mm)"};
  if (!cloud.has_normals()) return Error{"poisson meshing: the points have no normals"};
  PoissonParams params;
  params.depth = depth;
  // One view of a face: trim much harder than the library default so the surface stops near the scan's
  // rim instead of closing a balloon behind the head (on the bundled recording at depth 6: 492 mm wide
  // at 5%, 450 mm at 20%, for 247 mm of points; docs/repair.md).
  params.density_trim_quantile = 0.2;
  auto r = reconstruct_poisson(cloud, params);
  if (!r) return r.error();
  return std::move(r->mesh);
}

Expected<Mesh> mesh_depth_frame(const DepthFrame& frame, ScanMesh mesh, double min_depth_mm, double max_depth_mm,
                                const GridMeshParams& grid, int poisson_depth) {
  OrganizedPointCloud pc;
  return mesh_depth_frame(frame, mesh, min_depth_mm, max_depth_mm, grid, poisson_depth, pc);
}

Expected<Mesh> mesh_depth_frame(const DepthFrame& frame, ScanMesh mesh, double min_depth_mm, double max_depth_mm,
                                const GridMeshParams& grid, int poisson_depth, OrganizedPointCloud& pc) {
  BackProjectParams bp;
  if (min_depth_mm > 0) bp.min_depth_mm = min_depth_mm;
  if (max_depth_mm > 0) bp.max_depth_mm = max_depth_mm;
  bp.stride_px = grid.stride_px;
  back_project(frame, bp, pc);
  switch (mesh) {
    case ScanMesh::None:
      return to_point_mesh(pc.cloud);
    case ScanMesh::Grid:
      return grid_mesh(pc, grid);
    case ScanMesh::Poisson:
      return poisson_mesh(pc.cloud, poisson_depth);
  }
  return Error{"unknown mesh type"};
}

Expected<StaticScanResult> static_scan(DepthSource& source, const StaticScanParams& params, const ProgressFn& progress) {
  if (params.frames < 1) return Error{"static scan: --frames must be at least 1"};
  StaticScanResult r;
  std::vector<DepthFrame> frames;
  frames.reserve(static_cast<size_t>(params.frames));
  auto t0 = std::chrono::steady_clock::now();
  while (static_cast<int>(frames.size()) < params.frames) {
    auto f = source.next_frame(params.frame_timeout_ms);
    if (!f) return f.error();
    if (!f->has_value()) break;  // a recording or folder with fewer frames
    frames.push_back(std::move(**f));
    if (!report(progress, 0.8 * static_cast<double>(frames.size()) / params.frames, "reading frames"))
      return Error{"static scan cancelled"};
  }
  r.seconds_read = since(t0);
  r.frames_read = static_cast<int>(frames.size());
  if (frames.empty()) return Error{source.info().description + ": gave no frames"};
  if (frames.size() > 1 && frames.back().timestamp_s > frames.front().timestamp_s)
    r.source_fps = static_cast<double>(frames.size() - 1) / (frames.back().timestamp_s - frames.front().timestamp_s);

  t0 = std::chrono::steady_clock::now();
  DepthFusionParams fp = params.fusion;
  fp.min_depth_mm = params.min_depth_mm;
  fp.max_depth_mm = params.max_depth_mm;
  fp.min_valid_samples = std::min(fp.min_valid_samples, static_cast<int>(frames.size()));
  auto fused = fuse_depth_frames(frames, fp);
  if (!fused) return fused.error();
  r.fusion = std::move(fused.value());
  DepthFrame combined = r.fusion.frame;
  if (params.smooth) combined = bilateral_filter_depth(combined, params.bilateral);
  combined.color = average_color(frames, r.fusion);
  r.seconds_combine = since(t0);
  report(progress, 0.9, "meshing");

  t0 = std::chrono::steady_clock::now();
  auto m = mesh_depth_frame(combined, params.mesh, params.min_depth_mm, params.max_depth_mm, params.grid,
                            params.poisson_depth);
  if (!m) return m.error();
  r.mesh = std::move(m.value());
  r.points = r.mesh.V.rows();
  r.seconds_mesh = since(t0);
  report(progress, 1.0, "done");
  return r;
}

Expected<ConvertFramesResult> convert_frames(DepthSource& source, const std::string& out_dir,
                                             const ConvertFramesParams& params, const ProgressFn& progress) {
  if (params.format != "ply" && params.format != "obj") return Error{"format '" + params.format + "': expected obj or ply"};
  if (params.mesh == ScanMesh::Poisson) return Error{"frames: --mesh must be none or grid"};
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return Error{out_dir + ": cannot create: " + ec.message()};
  ConvertFramesResult r;
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t total = source.info().frame_count.value_or(params.max_frames);
  OrganizedPointCloud scratch;  // one back-projection buffer for every frame
  while (params.max_frames <= 0 || r.frames < params.max_frames) {
    auto f = source.next_frame(params.frame_timeout_ms);
    if (!f) return f.error();
    if (!f->has_value()) break;
    auto m = mesh_depth_frame(**f, params.mesh, params.min_depth_mm, params.max_depth_mm, {}, 8, scratch);
    if (!m) return m.error();
    char name[64];
    std::snprintf(name, sizeof(name), "frame_%05lld.%s", static_cast<long long>(r.frames), params.format.c_str());
    const std::string path = (fs::path(out_dir) / name).string();
    WriteMeshParams wm;
    wm.depth_camera_frame = true;  // the sensor's frame, said in the header so viewers can turn it upright
    if (Status st = write_mesh(path, *m, wm); !st) return st.error();
    r.files.push_back(path);
    r.points_total += m->V.rows();
    ++r.frames;
    if (total > 0 && !report(progress, static_cast<double>(r.frames) / static_cast<double>(total), "writing frames"))
      return Error{"frames cancelled"};
  }
  r.seconds = since(t0);
  return r;
}

}  // namespace meshreel::capture
