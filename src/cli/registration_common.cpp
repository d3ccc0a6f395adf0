#include "registration_common.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "meshreel/affine_icp.h"
#include "meshreel/deformation_graph.h"
#include "meshreel/depth_frame.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/rbf_deform.h"

namespace meshreel::cli {

Method parse_method(const std::string& s) {
  if (s == "rigid") return Method::Rigid;
  if (s == "affine") return Method::Affine;
  if (s == "rbf") return Method::Rbf;
  if (s == "graph") return Method::Graph;
  throw UsageError("--method must be rigid, affine, rbf or graph, got '" + s + "'");
}

const char* method_name(Method m) {
  switch (m) {
    case Method::Rigid: return "rigid";
    case Method::Affine: return "affine";
    case Method::Rbf: return "rbf";
    case Method::Graph: return "graph";
  }
  return "?";
}

namespace {

std::string lower_ext(const std::string& path) {
  auto dot = path.find_last_of('.');
  std::string e = dot == std::string::npos ? "" : path.substr(dot + 1);
  std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return e;
}

std::vector<double> parse_list(const std::string& s, const std::string& name) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string tok;
  while (std::getline(ss, tok, ',')) {
    char* end = nullptr;
    const double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') throw UsageError("--" + name + ": not a number: '" + tok + "'");
    out.push_back(v);
  }
  return out;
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
      const auto v = parse_list(*s, "intrinsics");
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
    auto t = make_target(back_project(*frame), target_params(args));
    if (!t) throw UsageError(path + ": " + t.error().message);
    lt.target = std::move(*t);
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
  return lt;
}

// Every stage's Result has these fields; the report keeps the last stage's outcome and the total time.
template <class StageResult>
void take_outcome(StageReport& rep, const StageResult& r) {
  rep.converged = r.converged;
  rep.iterations = r.iterations;
  rep.rms_mm = r.rms_mm;
  rep.inlier_fraction = r.inlier_fraction;
  rep.seconds += r.seconds;
  rep.message = r.message;
}

StageReport run_registration(const RegistrationTarget& target, const Mesh& source, Method method,
                             const std::optional<Eigen::Matrix4d>& init_mm, const Args& args, const ProgressFn& progress,
                             bool skip_rigid_refine) {
  StageReport rep;
  rep.method = method;
  const PointCloud sp = registration_source(source);
  Eigen::Matrix4d T0;
  if (init_mm) {
    T0 = *init_mm;
    rep.start = "given";
  } else {
    const AutoOrientResult o = find_initial_orientation(target, sp, {}, progress);
    T0 = o.T_target_source;
    rep.start = "automatic orientation (start " + std::to_string(o.best_start) + " of 24, score " + std::to_string(o.best_score) + ")";
  }
  RigidIcpParams rp;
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
  rp.correspondence.max_correspondence_dist_mm = args.get_double("max-dist-mm", 0.0);
  if (skip_rigid_refine) rp.max_iterations = std::min(rp.max_iterations, 30);
  rep.rigid = align_rigid(target, sp, T0, rp, progress);
  rep.T_target_source = rep.rigid.T_target_source;
  rep.seconds = 0.0;  // the stages' own times add up from here
  take_outcome(rep, rep.rigid);
  Mesh moved = source;
  const Eigen::Matrix4d& T = rep.T_target_source;
  moved.V = ((source.V.cast<double>() * T.topLeftCorner<3, 3>().transpose()).rowwise() + T.topRightCorner<3, 1>().transpose()).cast<float>();
  rep.V = moved.V;
  if (method == Method::Rigid) return rep;
  if (method == Method::Affine) {
    AffineIcpParams ap;
    const AffineIcpResult r = align_affine(target, sp, T, ap, progress);
    rep.T_target_source = r.T_target_source;
    rep.V = r.V;
    take_outcome(rep, r);
  } else if (method == Method::Rbf) {
    RbfDeformParams bp;
    bp.rbf.regularization = 1e-3;
    const RbfDeformResult r = rbf_deform(target, moved, bp, progress);
    rep.V = r.V;
    take_outcome(rep, r);
  } else {
    DeformationGraphParams gp;
    gp.node_spacing_mm = args.get_double("node-spacing-mm", gp.node_spacing_mm);
    const DeformationGraphResult r = deformation_graph_register(target, moved, gp, progress);
    rep.V = r.V;
    take_outcome(rep, r);
  }
  return rep;
}

Status write_like_source(const std::string& out_path, const std::string& source_path, const ImportedMesh& source,
                         const MatrixX3f& V_mm) {
  const double s = 1.0 / mm_per_unit(source.file_unit);
  if (source.format == MeshFormat::Obj && lower_ext(out_path) == "obj") {
    std::ifstream in(source_path);
    if (!in) return Error{source_path + ": cannot reopen"};
    return write_file_atomically(out_path, [&](std::ostream& os) -> Status {
      std::string line;
      Eigen::Index k = 0;
      char buf[128];
      while (std::getline(in, line)) {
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
  return write_mesh(out_path, m, wp);
}

std::string json_escape(const std::string& s) {
  std::string o;
  o.reserve(s.size());
  for (char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (c == '\n') {
      o += "\\n";
    } else if (u < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", u);
      o += buf;
    } else {
      o += c;
    }
  }
  return o;
}

std::string report_json(const StageReport& r, const std::string& source, const std::string& target) {
  std::ostringstream os;
  os.precision(10);
  const auto esc = json_escape;
  os << "{\n  \"source\": \"" << esc(source) << "\",\n  \"target\": \"" << esc(target) << "\",\n  \"method\": \""
     << method_name(r.method) << "\",\n  \"start\": \"" << esc(r.start) << "\",\n  \"T_target_source_mm\": [";
  for (int i = 0; i < 16; ++i) os << (i ? ", " : "") << r.T_target_source(i / 4, i % 4);
  os << "],\n  \"rigid\": {\"converged\": " << (r.rigid.converged ? "true" : "false") << ", \"iterations\": " << r.rigid.iterations
     << ", \"rms_mm\": " << r.rigid.rms_mm << ", \"inlier_fraction\": " << r.rigid.inlier_fraction << ", \"message\": \""
     << esc(r.rigid.message) << "\", \"rms_history_mm\": [";
  for (size_t i = 0; i < r.rigid.rms_history_mm.size(); ++i) os << (i ? ", " : "") << r.rigid.rms_history_mm[i];
  os << "]},\n  \"converged\": " << (r.converged ? "true" : "false") << ",\n  \"iterations\": " << r.iterations
     << ",\n  \"rms_mm\": " << r.rms_mm << ",\n  \"inlier_fraction\": " << r.inlier_fraction << ",\n  \"seconds\": " << r.seconds
     << ",\n  \"message\": \"" << esc(r.message) << "\"\n}\n";
  return os.str();
}

}  // namespace meshreel::cli
