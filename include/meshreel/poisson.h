// Screened Poisson surface reconstruction from oriented points (Kazhdan & Hoppe 2013), with trimming of
// the low-density regions where the implicit surface is extrapolated rather than supported by data.
//
// The solver is Kazhdan's PoissonRecon as vendored by Open3D 0.16 (Debian's libopen3d-dev), chosen over
// CGAL's Poisson_reconstruction_function by speed and quality (docs/benchmarks-repair.md). It lives in the
// meshreel_reconstruct target so that meshreel_core stays small; when MeshReel is built without Open3D,
// reconstruct_poisson returns an error saying so.
#pragma once

#include <cstdint>

#include "meshreel/mesh.h"
#include "meshreel/point_cloud.h"
#include "meshreel/progress.h"
#include "meshreel/status.h"

namespace meshreel {

struct PoissonParams {
  int depth = 8;                        // octree depth: at most 2^depth cells along the largest side (2..12)
  double density_trim_quantile = 0.02;  // drop vertices whose sample density is below this quantile (0: keep
                                        // all, watertight); 0.02-0.1 removes the balloon past a scan's rim
  double scale = 1.5;                   // the reconstruction cube's side relative to the bounding box. Open3D's
                                        // 1.1 lets the surface over a hole at the box's side bulge into the
                                        // cube's wall and stay open (sphere test: open at 1.1, closed at 1.5)
  bool linear_fit = false;              // place iso-vertices by linear interpolation (else Kazhdan's default)
  int threads = 0;                      // 0: every core
  bool use_confidence = true;           // a point's confidence weights its sample (see below)
  int max_confidence_copies = 4;        // weight resolution: the most trusted point counts this many times
};

struct PoissonResult {
  Mesh mesh;                      // V, F, N; Q holds each vertex's sample density (the trimming measure)
  int64_t input_points = 0;
  int64_t samples = 0;            // points handed to the solver after confidence weighting
  int64_t dropped_points = 0;     // zero confidence or non-finite normal
  int64_t vertices_before_trim = 0;
  int64_t faces_before_trim = 0;
  double density_threshold = 0.0; // vertices with density below this were removed
  double seconds = 0.0;
};

// cloud: points in millimetres with unit normals (estimate_normals() first if it has none), optional
// confidence. Errors: no normals, no points, depth outside 2..12, no Open3D in this build.
//
// Confidence: Open3D 0.16's interface normalises every normal and gives every sample weight 1, so the
// confidence enters as multiplicity: a point with confidence c counts round(c / c_max * max_confidence_copies)
// times (at least once when c > 0; points with c = 0 are dropped). PoissonRecon sums coincident samples into
// one weighted sample, so this is the per-point weight of the screening and normal-field terms.
Expected<PoissonResult> reconstruct_poisson(const PointCloud& cloud, const PoissonParams& params = {},
                                            const ProgressFn& progress = {});

// Removes the vertices whose `density` is below its `quantile` (and the faces using them), compacting the
// mesh; returns the threshold used. density: #V values, e.g. Mesh::Q from reconstruct_poisson.
double trim_low_density(Mesh& mesh, const VectorXf& density, double quantile);

}  // namespace meshreel
