// Decimation through meshoptimizer's simplifier (meshopt_simplify: edge collapses in order of quadric error,
// Garland and Heckbert, "Surface simplification using quadric error metrics", SIGGRAPH 1997, restricted to
// collapses onto existing vertices). The simplifier works on a GPU-style vertex buffer; it recognises
// vertices that share a position as one point split by a seam, and keeps such seams, so the mesh is given
// to it as one vertex per (position, UV) pair (split_seams) and the result is mapped back to MeshReel's
// separate position and UV indices.
#include "meshreel/decimate_mesh.h"

#include <meshoptimizer.h>

#include <chrono>
#include <cfloat>
#include <cmath>
#include <vector>

#include "meshreel/clean_mesh.h"

namespace meshreel {

Expected<DecimateResult> decimate_mesh(Mesh& mesh, const DecimateParams& params, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const int64_t nv = mesh.V.rows(), nf = mesh.F.rows();
  if (nf == 0) return Error{"decimate: the mesh has no triangles"};
  if (params.target_vertices <= 0 && params.target_error_mm <= 0.0) {
    return Error{"decimate: give a vertex budget or an error bound in mm"};
  }
  if (params.target_vertices < 0) return Error{"decimate: the vertex budget must be positive"};
  if (params.target_vertices > 0 && params.target_vertices >= nv) {
    return Error{"decimate: the budget of " + std::to_string(params.target_vertices) +
                 " vertices is not below the mesh's " + std::to_string(nv) + " vertices"};
  }
  if (params.target_vertices > 0 && params.target_vertices < 3) {
    return Error{"decimate: a budget below 3 vertices leaves no triangle"};
  }
  if (params.target_error_mm < 0.0 || !std::isfinite(params.target_error_mm)) {
    return Error{"decimate: the error bound must be a positive number of mm"};
  }

  // One simplifier vertex per (vertex, uv) corner pair; without UVs the mesh's own vertices.
  const bool uvs = mesh.has_uvs();
  SeamSplit split = split_seams(mesh);
  const size_t ns = split.source_vertex.size();
  std::vector<float> pos(3 * ns);
  for (size_t i = 0; i < ns; ++i) {
    for (int a = 0; a < 3; ++a) pos[3 * i + size_t(a)] = mesh.V(split.source_vertex[i], a);
  }
  std::vector<unsigned int> indices(size_t(split.F.size()));
  for (Eigen::Index i = 0; i < split.F.size(); ++i) indices[size_t(i)] = unsigned(split.F.data()[i]);

  const float scale_mm = meshopt_simplifyScale(pos.data(), ns, 3 * sizeof(float));
  const float target_error = params.target_error_mm > 0 && scale_mm > 0
                                 ? float(params.target_error_mm / double(scale_mm))
                                 : FLT_MAX;
  const unsigned options = params.lock_border ? unsigned(meshopt_SimplifyLockBorder) : 0u;

  std::vector<unsigned int> out(indices.size()), best;
  std::vector<char> used(static_cast<size_t>(nv));
  auto count_vertices = [&](size_t n_idx) {
    std::fill(used.begin(), used.end(), 0);
    int64_t n = 0;
    for (size_t i = 0; i < n_idx; ++i) {
      char& u = used[size_t(split.source_vertex[out[i]])];
      n += u == 0;
      u = 1;
    }
    return n;
  };

  DecimateResult r;
  r.vertices_before = nv;
  r.faces_before = nf;
  float best_error = 0.0f;
  int64_t best_vertices = nv;
  // The simplifier's goal is a triangle count; a mesh with boundary has fewer than two triangles per
  // vertex, so start from the mesh's own ratio and correct it by what each pass achieved.
  double target_faces = params.target_vertices > 0 ? double(params.target_vertices) * double(nf) / double(nv) : 0.0;
  const int passes = params.target_vertices > 0 ? std::max(1, params.max_passes) : 1;
  for (int pass = 0; pass < passes; ++pass) {
    if (!report(progress, double(pass) / passes, "decimate")) return Error{"decimate: cancelled"};
    const size_t target_index = size_t(std::max(1.0, std::round(target_faces))) * 3;
    float error = 0.0f;
    const size_t n_idx = meshopt_simplify(out.data(), indices.data(), indices.size(), pos.data(), ns, 3 * sizeof(float),
                                          params.target_vertices > 0 ? target_index : 0, target_error, options, &error);
    const int64_t got = count_vertices(n_idx);
    ++r.passes;
    const bool better = best.empty() ||
                        std::abs(double(got - params.target_vertices)) < std::abs(double(best_vertices - params.target_vertices));
    if (better && n_idx >= 3) {
      best.assign(out.begin(), out.begin() + std::ptrdiff_t(n_idx));
      best_error = error;
      best_vertices = got;
    }
    if (params.target_vertices <= 0 || got <= 0) break;
    const double miss = double(got - params.target_vertices) / double(params.target_vertices);
    if (std::abs(miss) <= params.budget_tolerance) break;
    if (got > params.target_vertices && n_idx > target_index) break;  // stopped short: more passes do not help
    target_faces *= double(params.target_vertices) / double(got);
  }
  if (best.size() < 3) return Error{"decimate: the simplifier left no triangles"};

  const Eigen::Index nf_out = Eigen::Index(best.size() / 3);
  MatrixX3i F(nf_out, 3), FUV;
  if (uvs) FUV.resize(nf_out, 3);
  for (Eigen::Index f = 0; f < nf_out; ++f) {
    for (int k = 0; k < 3; ++k) {
      const unsigned s = best[size_t(3 * f + k)];
      F(f, k) = split.source_vertex[s];
      if (uvs) FUV(f, k) = int32_t(s);
    }
  }
  mesh.F = std::move(F);
  if (uvs) {
    mesh.UV = std::move(split.UV);
    mesh.FUV = std::move(FUV);
  }
  keep_faces(mesh, std::vector<char>(size_t(nf_out), 1));
  mesh.source_polygon_count = mesh.F.rows();
  r.vertices_after = mesh.V.rows();
  r.faces_after = mesh.F.rows();
  r.error_mm = double(best_error) * double(scale_mm);
  r.reached_target = params.target_vertices <= 0 ||
                     double(r.vertices_after) <= double(params.target_vertices) * (1.0 + params.budget_tolerance);
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report(progress, 1.0, "decimate");
  return r;
}

}  // namespace meshreel
