#include "registration_common.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <tuple>

#include <nlohmann/json.hpp>

#include "meshreel/capture/depth_source.h"
#include "meshreel/depth_frame.h"
#include "meshreel/depth_target.h"
#include "meshreel/io/atomic_file.h"

namespace meshreel::cli {

RegisterMethod method_option(const Args& args, RegisterMethod fallback) {
  const auto name = args.get("method");
  if (!name) return fallback;
  if (auto m = parse_method(*name)) return *m;
  throw UsageError(std::string("--method must be ") + kMethodChoices + ", got '" + *name + "'");
}

namespace {

std::string lower_ext(const std::string& path) {
  auto dot = path.find_last_of('.');
  std::string e = dot == std::string::npos ? "" : path.substr(dot + 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

// --denoise-mm R: MLS denoising radius for any target (0: off); default: automatic (depth images only).
TargetParams target_params(const Args& args) {
  TargetParams tp;
  if (args.get("denoise-mm")) {
    tp.denoise_radius_mm = args.get_double("denoise-mm", 0.0);
    if (!(tp.denoise_radius_mm >= 0)) throw UsageError("--denoise-mm must be >= 0 (0: off)");
  }
  return tp;
}

}  // namespace

LoadedTarget load_target(const std::string& path, const Args& args) {
  LoadedTarget lt;
  const std::string ext = lower_ext(path);
  if (ext == "png" || ext == "tif" || ext == "tiff") {
    CameraIntrinsics K;
    if (auto s = args.get("intrinsics")) {
      const auto v = number_list(*s, "intrinsics");
      if (v.size() != 4) throw UsageError("--intrinsics expects fx,fy,cx,cy");
      K.fx = v[0];
      K.fy = v[1];
      K.cx = v[2];
      K.cy = v[3];
    } else {
      throw UsageError("a depth image target needs --intrinsics fx,fy,cx,cy");
    }
    const double scale = args.get_double("depth-scale", 1000.0);
    auto frame = read_depth_image(path, K, scale);
    if (!frame) throw UsageError(frame.error().message);
    if (auto c = args.get("color"); c && !args.flag("no-color")) {
      // Registered colour: the graph's texture term matches the source's texture against it.
      auto color = read_color_image(*c);
      if (!color) throw UsageError(color.error().message);
      if (color->width != frame->width() || color->height != frame->height())
        throw UsageError(*c + ": colour is " + std::to_string(color->width) + "x" + std::to_string(color->height) + ", the depth image " +
                         path + " is " + std::to_string(frame->width()) + "x" + std::to_string(frame->height()) +
                         " (colour must be registered to depth: same size and intrinsics)");
      frame->color = std::move(*color);
    }
    auto t = make_depth_target(*frame, {}, target_params(args));
    if (!t) throw UsageError(path + ": " + t.error().message);
    lt.target = std::move(*t);
    lt.depth_camera_frame = true;
    return lt;
  }
  ReadMeshParams rp;
  rp.units = unit_option(args, "target-units");
  if (!rp.units) rp.units = unit_option(args, "units");
  auto m = read_mesh(path, rp);
  if (!m) throw UsageError(m.error().message);
  auto t = make_target(m->mesh, target_params(args));
  if (!t) throw UsageError(path + ": " + t.error().message);
  lt.target = std::move(*t);
  lt.mm_per_unit = mm_per_unit(m->file_unit);
  lt.depth_camera_frame = m->depth_camera_frame;
  return lt;
}

capture::TakeParams take_params(const Args& args) {
  capture::TakeParams tp;
  tp.units = unit_option(args, "target-units");
  if (!tp.units) tp.units = unit_option(args, "units");
  if (auto s = args.get("intrinsics")) {
    auto K = capture::parse_intrinsics(*s);
    if (!K) throw UsageError("--intrinsics: " + K.error().message);
    tp.intrinsics = *K;
  }
  tp.depth_units_per_metre = args.get_double("depth-scale", tp.depth_units_per_metre);
  if (!(tp.depth_units_per_metre > 0)) throw UsageError("--depth-scale must be > 0 (depth units per metre)");
  tp.min_depth_mm = args.get_double("min-depth-mm", tp.min_depth_mm);
  tp.max_depth_mm = args.get_double("max-depth-mm", tp.max_depth_mm);
  if (!(tp.max_depth_mm > tp.min_depth_mm)) throw UsageError("--max-depth-mm must be larger than --min-depth-mm");
  tp.background_gap_mm = args.get_double("background-gap-mm", tp.background_gap_mm);
  if (!(tp.background_gap_mm >= 0)) throw UsageError("--background-gap-mm must be >= 0 (0: keep the background)");
  tp.fps = args.get_double("fps", tp.fps);
  if (!(tp.fps > 0)) throw UsageError("--fps must be > 0");
  tp.target = target_params(args);
  return tp;
}

RegisterPlan plan_from_args(const Args& args, RegisterMethod method) {
  RegisterPlan plan;
  plan.method = method;
  RigidIcpParams& rp = plan.rigid;
  rp.max_iterations = args.get_int("max-iterations", rp.max_iterations);
  if (auto m = args.get("metric")) {
    if (*m == "p2p") rp.metric = IcpMetric::PointToPoint;
    else if (*m == "p2plane") rp.metric = IcpMetric::PointToPlane;
    else throw UsageError("--metric must be p2p or p2plane");
  }
  if (auto c = args.get("correspondence")) {
    if (*c == "kdtree") rp.correspondence.search = CorrespondenceSearch::KdTree;
    else if (*c == "brute") rp.correspondence.search = CorrespondenceSearch::BruteForce;
    else if (*c == "projective") rp.correspondence.search = CorrespondenceSearch::Projective;
    else throw UsageError("--correspondence must be kdtree, brute or projective");
  }
  const double max_dist = args.get_double("max-dist-mm", 0.0);
  if (!(max_dist >= 0)) throw UsageError("--max-dist-mm must be >= 0 (0: adaptive only)");
  for (CorrespondenceParams* c : {&rp.correspondence, &plan.affine.correspondence, &plan.rbf.correspondence,
                                  &plan.graph.correspondence})
    c->max_correspondence_dist_mm = max_dist;
  plan.graph.node_spacing_mm = args.get_double("node-spacing-mm", plan.graph.node_spacing_mm);
  if (!(plan.graph.node_spacing_mm > 0)) throw UsageError("--node-spacing-mm must be > 0");
  // Colour is used where the target has it (and the source a texture); --no-color is depth alone.
  if (args.flag("no-color")) plan.graph.texture.w_texture = 0;
  // On by default where it applies (a denoised depth image); off: the ICP's pose as it is.
  if (args.flag("no-measurement-refit")) plan.refine_on_measurements = false;
  if (auto e = args.get("evidence-z")) {
    const auto z = parse_evidence_z(*e);
    if (!z) throw UsageError("--evidence-z must be A:B with 0 <= A < B (or 0:0: off), got '" + *e + "'");
    std::tie(plan.graph.evidence_z_start, plan.graph.evidence_z_full) = *z;
  }
  return plan;
}

Status write_like_source(const std::string& out_path, const std::string& source_path, const ImportedMesh& source,
                         const MatrixX3f& V_mm, bool depth_camera_frame) {
  const double s = 1.0 / mm_per_unit(source.file_unit);
  if (source.format == MeshFormat::Obj && lower_ext(out_path) == "obj") {
    std::ifstream in(source_path);
    if (!in) return Error{source_path + ": cannot reopen"};
    return write_file_atomically(out_path, [&](std::ostream& os) -> Status {
      std::string line;
      Eigen::Index k = 0;
      char buf[128];
      if (depth_camera_frame) os << "# " << kDepthCameraFrameMarker << "\n";
      while (std::getline(in, line)) {
        // The source's own marker is not copied: the output's frame is the one given here.
        if (line.find(kDepthCameraFrameMarker) != std::string::npos) continue;
        if (line.size() > 2 && line[0] == 'v' && (line[1] == ' ' || line[1] == '\t')) {
          if (k >= V_mm.rows()) return Error{source_path + ": more vertices than the registered mesh"};
          std::snprintf(buf, sizeof(buf), "v %.9g %.9g %.9g", V_mm(k, 0) * s, V_mm(k, 1) * s, V_mm(k, 2) * s);
          os << buf << "\n";
          ++k;
        } else if (line.rfind("mtllib", 0) == 0) {
          os << line << "\n";  // relative to the source; copied as is
        } else {
          os << line << "\n";
        }
      }
      if (k != V_mm.rows()) return Error{source_path + ": vertex count changed while reading"};
      return Status::Ok();
    }, false);
  }
  Mesh m = source.mesh;
  m.V = V_mm;
  m.N.resize(0, 3);
  WriteMeshParams wp;
  wp.units = source.file_unit;
  wp.depth_camera_frame = depth_camera_frame;
  return write_mesh(out_path, m, wp);
}

nlohmann::ordered_json matrix_json(const Eigen::Matrix4d& T) {
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (int i = 0; i < 4; ++i) rows.push_back({T(i, 0), T(i, 1), T(i, 2), T(i, 3)});
  return rows;
}

nlohmann::ordered_json result_json(const RegisterResult& r) {
  return {{"method", method_name(r.method)},
          {"start", r.start},
          {"T_target_source_mm", matrix_json(r.T_target_source)},
          {"rigid",
           {{"converged", r.rigid.converged},
            {"iterations", r.rigid.iterations},
            {"rms_mm", r.rigid.rms_mm},
            {"inlier_fraction", r.rigid.inlier_fraction},
            {"message", r.rigid.message},
            {"rms_history_mm", r.rigid.rms_history_mm},
            {"measurement_refit",
             {{"iterations", r.measurement_refit.iterations},
              {"converged", r.measurement_refit.converged},
              {"pairs", r.measurement_refit.pairs},
              {"noise_scale", r.measurement_refit.noise_scale},
              {"moved_mm", r.measurement_refit.moved_mm},
              {"undetermined_motions", r.measurement_refit.free_directions},
              {"message", r.measurement_refit.message}}}}},
          {"converged", r.converged},
          {"iterations", r.iterations},
          {"rms_mm", r.rms_mm},
          {"inlier_fraction", r.inlier_fraction},
          {"seconds", r.seconds},
          {"nodes", r.num_nodes},
          {"evidence", {{"nodes_held", r.nodes_held}, {"nodes_partial", r.nodes_partial}, {"nodes_free", r.nodes_free}}},
          {"message", r.message}};
}

void write_report(const std::string& path, const nlohmann::ordered_json& report) {
  // Invalid UTF-8 in a file name is replaced, not thrown at the end of a long run.
  const std::string text = report.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + "\n";
  Status st = write_file_atomically(path, [&](std::ostream& os) -> Status {
    os << text;
    return Status::Ok();
  }, false);
  if (!st) throw UsageError(st.error().message);
}

}  // namespace meshreel::cli
