// One base-model preparation step with its one-line account (prepare_model.h).
#include "meshreel/prepare_model.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "meshreel/laplacian_smooth.h"

namespace meshreel {

namespace {

std::string format(const char* fmt, auto... args) {
  char text[512];
  std::snprintf(text, sizeof text, fmt, args...);
  return text;
}

}  // namespace

const char* prepare_step_name(PrepareStepKind kind) {
  switch (kind) {
    case PrepareStepKind::Scale: return "scale";
    case PrepareStepKind::Orient: return "orient";
    case PrepareStepKind::Crop: return "crop";
    case PrepareStepKind::Clean: return "clean";
    case PrepareStepKind::Decimate: return "decimate";
    case PrepareStepKind::FillHoles: return "fill_holes";
    case PrepareStepKind::Smooth: return "smooth";
  }
  return "?";
}

Expected<PrepareStepResult> run_prepare_step(Mesh& mesh, const PrepareStep& step, const ProgressFn& progress) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::string name = prepare_step_name(step.kind);
  if (mesh.F.rows() == 0 && step.kind != PrepareStepKind::Scale)
    return Error{name + ": the mesh has no triangles; preparing needs a surface"};
  if (!report(progress, 0.0, name)) return Error{name + ": cancelled"};
  PrepareStepResult out;
  switch (step.kind) {
    case PrepareStepKind::Scale: {
      auto s = scale_from_points(step.scale_a_mm, step.scale_b_mm, step.scale_true_mm);
      if (!s) return Error{"scale: " + s.error().message};
      transform_mesh(mesh, s->T_out_in);
      out.T_out_in = s->T_out_in;
      out.summary = format("scale: the points were %.4g mm apart, now %.4g mm: factor %.6g", s->measured_distance_mm,
                           step.scale_true_mm, s->factor);
      out.scale = *s;
      break;
    }
    case PrepareStepKind::Orient: {
      Expected<OrientResult> r = step.orient_auto ? orient_automatically(mesh, step.orient)
                                                  : orient_from_landmarks(step.left_eye_mm, step.right_eye_mm, step.chin_mm);
      if (!r) return Error{"orient: " + r.error().message};
      transform_mesh(mesh, r->T_out_in);
      out.T_out_in = r->T_out_in;
      const Eigen::Matrix3d R = r->T_out_in.topLeftCorner<3, 3>();
      out.rotation_deg = std::acos(std::clamp((R.trace() - 1.0) / 2.0, -1.0, 1.0)) * 180.0 / 3.14159265358979323846;
      if (step.orient_auto) {
        out.summary = format("orient: turned %.1f degrees (mirror symmetry error %.3g mm; forward confidence %.2f, up %.2f)",
                             out.rotation_deg, r->symmetry_error_mm, r->forward_confidence, r->up_confidence);
        if (!r->face_profile_found)
          out.warnings.push_back("orient: no nose, nasion and chin found on the mirror plane, so up and forward are "
                                 "guessed from the whole surface; check the result (or orient from three points)");
      } else {
        out.summary = format("orient: turned %.1f degrees about the eyes' midpoint", out.rotation_deg);
      }
      out.orient = *r;
      break;
    }
    case PrepareStepKind::Crop: {
      auto r = crop_mesh(mesh, step.crop);
      if (!r) return Error{"crop: " + r.error().message};
      out.summary = format("crop: %lld of %lld triangles and %lld vertices removed", (long long)r->faces_removed,
                           (long long)r->faces_before, (long long)r->vertices_removed);
      out.crop = *r;
      break;
    }
    case PrepareStepKind::Clean: {
      Mesh before = mesh;  // an all-degenerate mesh cleans to nothing: keep it then
      const CleanResult c = clean_mesh(mesh, step.clean, progress);
      if (mesh.F.rows() == 0) {
        mesh = std::move(before);
        return Error{"clean: no triangles would be left (all degenerate)"};
      }
      out.summary = format(
          "clean: %lld duplicate vertices and %lld texture coordinates welded, %lld degenerate and %lld duplicate "
          "triangles, %lld unused vertices; %lld of %lld parts removed (%lld triangles); %lld non-manifold edges left",
          (long long)c.duplicate_vertices_merged, (long long)c.duplicate_uvs_merged, (long long)c.degenerate_faces_removed,
          (long long)c.duplicate_faces_removed, (long long)c.unreferenced_vertices_removed, (long long)c.parts_removed,
          (long long)c.parts_found, (long long)c.part_faces_removed, (long long)c.nonmanifold_edges);
      out.clean = c;
      break;
    }
    case PrepareStepKind::Decimate: {
      auto r = decimate_mesh(mesh, step.decimate, progress);
      if (!r) return Error{"decimate: " + r.error().message};
      out.summary = format("decimate: %lld -> %lld vertices, %lld -> %lld triangles, error %.3g mm, %.2f s%s",
                           (long long)r->vertices_before, (long long)r->vertices_after, (long long)r->faces_before,
                           (long long)r->faces_after, r->error_mm, r->seconds,
                           r->reached_target ? "" : " (stopped above the budget: the boundary and seams limit it)");
      if (r->vertices_after == r->vertices_before) out.warnings.push_back("decimate: nothing could be removed within the bound");
      out.decimate = *r;
      break;
    }
    case PrepareStepKind::FillHoles: {
      if (step.holes.max_hole_edges < 3) return Error{"fill holes: the largest hole to fill needs 3 or more edges"};
      Mesh work = mesh;  // a cancel half way leaves the mesh as it was
      const HoleFillResult hr = fill_holes(work, step.holes, progress);
      if (hr.cancelled) return Error{"fill holes: cancelled"};
      mesh = std::move(work);
      out.summary = format("holes: %lld found, %lld filled, %lld left (more than %d edges), %lld triangles added",
                           (long long)hr.holes_found, (long long)hr.holes_filled, (long long)hr.holes_skipped,
                           step.holes.max_hole_edges, (long long)hr.added_faces);
      out.holes = hr;
      break;
    }
    case PrepareStepKind::Smooth: {
      if (step.smooth_iterations < 1) return Error{"smooth: needs 1 or more iterations"};
      LaplacianSmoothParams sp;
      sp.iterations = step.smooth_iterations;
      sp.lambda = 0.5;
      sp.taubin_mu = -0.53;  // Taubin's lambda|mu pair: smooths without shrinking the face
      mesh.V = laplacian_smooth(mesh.V, mesh.F, sp);
      if (mesh.has_normals()) mesh.N = vertex_normals(mesh.V, mesh.F);
      out.summary = format("smooth: %d Taubin iterations", step.smooth_iterations);
      break;
    }
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  report(progress, 1.0, name);
  return out;
}

}  // namespace meshreel
