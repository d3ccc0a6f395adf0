#include "commands.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include <algorithm>
#include <fstream>
#include <limits>

#include <Eigen/Geometry>

#include "meshreel/animation_io.h"
#include "meshreel/codec_v1.h"
#include "meshreel/gltf_export.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/three_ba.h"
#include "meshreel/legacy_3ba.h"

namespace meshreel::app {

JobFn make_open_mesh_job(std::string path, std::optional<Unit> unit) {
  return [path = std::move(path), unit](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "reading")) return {};
    ReadMeshParams params;
    params.units = unit;
    bool cancelled = false;
    // The reader polls this while parsing, so Cancel stops a large file half way.
    params.progress = [&](double f, std::string_view stage) {
      cancelled = !report(progress, 0.9 * f, stage);
      return !cancelled;
    };
    Expected<ImportedMesh> imported = read_mesh(path, params);
    if (cancelled) return {};
    if (!imported) return JobOutput{{}, imported.error(), {}};
    if (!report(progress, 0.95, "adding")) return {};

    auto shared = std::make_shared<ImportedMesh>(std::move(*imported));
    const Mesh& m = shared->mesh;
    char summary[256];
    std::snprintf(summary, sizeof summary, "%s: %lld vertices, %lld faces, %s%s in %s (%s)", path.c_str(),
                  static_cast<long long>(m.num_vertices()), static_cast<long long>(m.num_faces()),
                  m.has_uvs() ? "UVs, " : "", m.has_normals() ? "normals" : "no normals",
                  unit_name(shared->file_unit), shared->unit_was_guessed ? "guessed" : "given");
    JobOutput out;
    out.summary = summary;
    out.apply = [shared, path](Workspace& ws) {
      Asset a;
      a.name = std::filesystem::path(path).filename().string();
      a.source_path = path;
      a.format = shared->format;
      a.file_unit = shared->file_unit;
      a.unit_was_guessed = shared->unit_was_guessed;
      a.unit_guess = shared->guess;
      a.data = std::shared_ptr<const Mesh>(shared, &shared->mesh);  // aliasing: keeps the import alive
      ws.select(ws.add(std::move(a)));
    };
    report(progress, 1.0, "done");
    return out;
  };
}

uint64_t open_mesh(Jobs& jobs, const std::string& path, std::optional<Unit> unit) {
  return jobs.submit("Open " + std::filesystem::path(path).filename().string(), make_open_mesh_job(path, unit));
}


// ---- Opening any supported input ----------------------------------------------------------------------

namespace {

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

std::string file_name(const std::string& path) {
  std::string name = std::filesystem::path(path).filename().string();
  if (name.empty()) name = std::filesystem::path(path).parent_path().filename().string();
  return name.empty() ? path : name;
}

// Progress for a sub-range [lo, hi) of a job; remembers a cancel.
struct SubProgress {
  const ProgressFn& outer;
  double lo, hi;
  bool cancelled = false;
  ProgressFn fn() {
    return [this](double f, std::string_view stage) {
      cancelled = cancelled || !report(outer, lo + (hi - lo) * f, stage);
      return !cancelled;
    };
  }
};

std::string format_summary(const char* fmt, double a, double b, double c) {
  char text[256];
  std::snprintf(text, sizeof text, fmt, a, b, c);
  return text;
}

}  // namespace

OpenKind classify_open_path(const std::string& path, const OpenParams& params) {
  const std::string ext = lower_extension(path);
  if (ext == ".3ba") return OpenKind::ThreeBa;
  if (ext == ".pc2") return OpenKind::Animation;
  if (ext == ".png" || ext == ".tif" || ext == ".tiff") return OpenKind::DepthImage;
  if ((ext == ".gltf" || ext == ".glb") && params.as_animation) return OpenKind::Animation;
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return OpenKind::Animation;
  if (path.find_first_of("*?[") != std::string::npos) return OpenKind::Animation;
  return OpenKind::Mesh;
}

JobFn make_open_job(std::string path, OpenParams params) {
  const OpenKind kind = classify_open_path(path, params);
  if (kind == OpenKind::Mesh) return make_open_mesh_job(std::move(path), params.unit);
  return [path = std::move(path), params, kind](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "reading")) return {};
    JobOutput out;
    if (kind == OpenKind::ThreeBa) {
      Expected<ThreeBaInfo> info = inspect_3ba(path);
      if (!info) return JobOutput{{}, info.error(), {}};
      Expected<CompressedAnimation> read = read_3ba(path);
      if (!read) return JobOutput{{}, read.error(), {}};
      if (!report(progress, 0.6, "decoding")) return {};
      auto compressed = std::make_shared<const CompressedAnimation>(std::move(*read));
      auto decoded = std::make_shared<Animation>(decode_animation(*compressed));
      if (decoded->topology.V.rows() == 0 && !decoded->frames.empty()) decoded->topology.V = decoded->frames[0];
      CompressionInfo ci;
      ci.codec = info->format == ThreeBaFormat::V1 ? "v1" : "legacy";
      ci.file_bytes = info->file_bytes;
      ci.components = static_cast<int>(compressed->pca.num_components());
      char summary[256];
      std::snprintf(summary, sizeof summary, "%s: %s .3ba, %lld frames x %lld vertices, n = %d, %.2f bpfv",
                    path.c_str(), ci.codec.c_str(), static_cast<long long>(decoded->num_frames()),
                    static_cast<long long>(decoded->num_vertices()), ci.components, info->bpfv());
      out.summary = summary;
      out.apply = [path, compressed, decoded = std::shared_ptr<const Animation>(decoded), ci](Workspace& ws) {
        Asset a;
        a.name = file_name(path);
        a.source_path = path;
        a.data = decoded;
        a.compressed = compressed;
        a.compression = ci;
        ws.select(ws.add(std::move(a)));
      };
    } else if (kind == OpenKind::Animation) {
      AnimationLoadParams lp;
      lp.units = params.unit;
      lp.fps = params.fps;
      lp.topology_path = params.topology_path;
      if (lp.topology_path.empty() && lower_extension(path) == ".pc2") {
        lp.topology_path = std::filesystem::path(path).replace_extension(".obj").string();
      }
      SubProgress sub{progress, 0.0, 0.95};
      Expected<LoadedAnimation> loaded = load_animation(path, lp, sub.fn());
      if (sub.cancelled) return {};
      if (!loaded) return JobOutput{{}, loaded.error(), {}};
      auto anim = std::make_shared<const Animation>(std::move(loaded->animation));
      const Unit unit = loaded->file_unit;
      const bool guessed = loaded->unit_was_guessed;
      out.summary = path + ": " + std::to_string(anim->num_frames()) + " frames x " +
                    std::to_string(anim->num_vertices()) + " vertices at " +
                    format_summary("%.3g fps", anim->fps, 0, 0);
      out.apply = [path, anim, unit, guessed](Workspace& ws) {
        Asset a;
        a.name = file_name(path);
        a.source_path = path;
        a.file_unit = unit;
        a.unit_was_guessed = guessed;
        a.data = anim;
        ws.select(ws.add(std::move(a)));
      };
    } else {
      Expected<DepthFrame> frame = read_depth_image(path, params.intrinsics, params.depth_units_per_metre);
      if (!frame) return JobOutput{{}, frame.error(), {}};
      if (!report(progress, 0.5, "back-projecting")) return {};
      BackProjectParams bp;
      bp.stride_px = std::max(1, params.depth_stride_px);
      OrganizedPointCloud organized = back_project(*frame, bp);
      if (organized.cloud.size() == 0) return JobOutput{{}, Error{path + ": no valid depth pixels"}, {}};
      auto cloud = std::make_shared<const PointCloud>(std::move(organized.cloud));
      out.summary = path + ": " + std::to_string(cloud->size()) + " points from a " +
                    std::to_string(frame->width()) + "x" + std::to_string(frame->height()) + " depth image";
      out.apply = [path, cloud](Workspace& ws) {
        Asset a;
        a.name = file_name(path);
        a.source_path = path;
        a.data = cloud;
        ws.select(ws.add(std::move(a)));
      };
    }
    report(progress, 1.0, "done");
    return out;
  };
}

uint64_t open_file(Jobs& jobs, const std::string& path, const OpenParams& params) {
  return jobs.submit("Open " + file_name(path), make_open_job(path, params));
}

// ---- Compression --------------------------------------------------------------------------------------

namespace {

uint64_t legacy_size(const CompressedAnimation& c) {
  const Mesh& t = c.topology;
  return legacy_3ba_size(c.pca.num_frames(), c.pca.num_vertices(), c.pca.num_components(), t.num_faces(),
                         t.has_uvs() ? t.UV.rows() : 0);
}

double bpfv_of(uint64_t bytes, const Animation& a) {
  const double fv = static_cast<double>(a.num_frames()) * static_cast<double>(a.num_vertices());
  return fv > 0 ? 8.0 * static_cast<double>(bytes) / fv : 0.0;
}

}  // namespace

JobFn make_compress_job(std::shared_ptr<const Animation> input, std::string name, CompressSettings settings) {
  return [input, name = std::move(name), settings](const ProgressFn& progress) -> JobOutput {
    if (!input || input->num_frames() == 0) return JobOutput{{}, Error{"no frames to compress"}, {}};
    if (!report(progress, 0.0, "compressing")) return {};
    const double main_share = settings.rate_distortion ? 0.5 : 1.0;
    SubProgress sub{progress, 0.0, main_share};
    CompressedAnimation compressed;
    CompressionInfo info;
    if (settings.codec == Codec::V1) {
      CodecV1Params p;
      p.components = settings.components;
      p.max_error_mm = settings.max_error_mm;
      p.kg_percent = settings.kg_percent;
      Expected<CodecV1Result> r = encode_v1(*input, p, sub.fn());
      if (sub.cancelled) return {};
      if (!r) return JobOutput{{}, r.error(), {}};
      info.codec = "v1";
      info.file_bytes = r->sizes.total != 0 ? r->sizes.total : r->bytes.size();
      info.components = r->components;
      info.error = r->error;
      info.v1_bytes = std::make_shared<const std::string>(std::move(r->bytes));
      compressed = std::move(r->decoded);
    } else {
      PcaParams p;
      p.components = settings.components;
      p.max_error_mm = settings.max_error_mm;
      p.kg_percent = settings.kg_percent;
      Expected<PcaResult> r = pca_compress(*input, p, sub.fn());
      if (sub.cancelled) return {};
      if (!r) return JobOutput{{}, r.error(), {}};
      info.codec = "legacy";
      info.components = static_cast<int>(r->pca.num_components());
      info.error = r->error;
      compressed = make_compressed(*input, std::move(r->pca));
      info.file_bytes = legacy_size(compressed);
    }

    if (settings.rate_distortion) {
      const int most = static_cast<int>(std::min<int64_t>(3 * input->num_frames(), input->num_vertices()));
      std::vector<int> ns;
      for (int n = 1; n <= most && static_cast<int>(ns.size()) < settings.max_curve_points; n *= 2) ns.push_back(n);
      if (std::find(ns.begin(), ns.end(), info.components) == ns.end()) ns.push_back(info.components);
      std::sort(ns.begin(), ns.end());
      for (size_t i = 0; i < ns.size(); ++i) {
        const double lo = main_share + (1.0 - main_share) * static_cast<double>(i) / static_cast<double>(ns.size());
        const double hi = main_share + (1.0 - main_share) * static_cast<double>(i + 1) / static_cast<double>(ns.size());
        SubProgress point{progress, lo, hi};
        RatePoint rp;
        rp.components = ns[i];
        if (!report(progress, lo, "rate-distortion n = " + std::to_string(ns[i]))) return {};
        if (settings.codec == Codec::V1) {
          CodecV1Params p;
          p.components = ns[i];
          p.zstd_level = 3;  // the curve is about the trade-off, not the last percent of size
          Expected<CodecV1Result> r = encode_v1(*input, p, point.fn());
          if (point.cancelled) return {};
          if (!r) continue;
          rp.bpfv = bpfv_of(r->bytes.size(), *input);
          rp.max_error_mm = r->error.max_mm;
          rp.kg_percent = r->error.kg_percent;
        } else {
          PcaParams p;
          p.components = ns[i];
          Expected<PcaResult> r = pca_compress(*input, p, point.fn());
          if (point.cancelled) return {};
          if (!r) continue;
          const CompressedAnimation c = make_compressed(*input, r->pca);
          rp.bpfv = bpfv_of(legacy_size(c), *input);
          rp.max_error_mm = r->error.max_mm;
          rp.kg_percent = r->error.kg_percent;
        }
        info.curve.push_back(rp);
      }
    }

    auto shared = std::make_shared<const CompressedAnimation>(std::move(compressed));
    auto decoded = std::make_shared<Animation>(decode_animation(*shared));
    decoded->fps = input->fps;
    const double bpfv = info.bpfv(decoded->num_frames(), decoded->num_vertices());
    const double raw_bytes = static_cast<double>(input->num_frames()) * input->num_vertices() * 12.0;
    char summary[256];
    std::snprintf(summary, sizeof summary, "%s, n = %d: %llu bytes, %.3f bpfv (%.1f:1), max error %.3f mm, KG %.4f %%",
                  info.codec.c_str(), info.components, static_cast<unsigned long long>(info.file_bytes), bpfv,
                  info.file_bytes ? raw_bytes / static_cast<double>(info.file_bytes) : 0.0,
                  info.error ? info.error->max_mm : 0.0, info.error ? info.error->kg_percent : 0.0);
    JobOutput out;
    out.summary = summary;
    out.apply = [name, shared, decoded = std::shared_ptr<const Animation>(decoded), info, input](Workspace& ws) {
      Asset a;
      a.name = name + ".3ba";
      a.data = decoded;
      a.compressed = shared;
      a.compression = info;
      a.original = input;
      // The input stays in the store; hide it so the result is what plays.
      for (const Asset& other : ws.assets()) {
        if (other.animation() == input.get()) ws.set_visible(other.id, false);
      }
      ws.select(ws.add(std::move(a)));
    };
    report(progress, 1.0, "done");
    return out;
  };
}

JobFn make_save_3ba_job(std::shared_ptr<const CompressedAnimation> compressed,
                        std::shared_ptr<const std::string> v1_bytes, std::string path) {
  return [compressed, v1_bytes, path = std::move(path)](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "writing")) return {};
    if (v1_bytes) {
      std::ofstream f(path, std::ios::binary);
      f.write(v1_bytes->data(), static_cast<std::streamsize>(v1_bytes->size()));
      if (!f) return JobOutput{{}, Error{path + ": cannot write"}, {}};
    } else {
      Status s = write_legacy_3ba(path, *compressed);
      if (!s) return JobOutput{{}, s.error(), {}};
    }
    JobOutput out;
    out.summary = "saved " + path;
    out.apply = [](Workspace&) {};
    return out;
  };
}

JobFn make_export_glb_job(std::shared_ptr<const CompressedAnimation> compressed, std::string path) {
  return [compressed, path = std::move(path)](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "exporting")) return {};
    Status s = write_glb(path, *compressed);
    if (!s) return JobOutput{{}, s.error(), {}};
    JobOutput out;
    out.summary = "exported " + path;
    out.apply = [](Workspace&) {};
    return out;
  };
}

// ---- Registration -------------------------------------------------------------------------------------

const char* register_method_name(RegisterMethod method) {
  switch (method) {
    case RegisterMethod::Rigid: return "rigid";
    case RegisterMethod::Affine: return "affine";
    case RegisterMethod::Rbf: return "rbf";
    case RegisterMethod::Graph: return "graph";
  }
  return "?";
}

VectorXf distances_to(const KdTree& tree, const MatrixX3f& V) {
  VectorXf d(V.rows());
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Neighbor n = tree.nearest(V.row(i).transpose());
    d[i] = n.index >= 0 ? std::sqrt(n.squared_distance_mm2) : 0.0f;
  }
  return d;
}

struct RegisterSession::Impl {
  std::shared_ptr<const Mesh> source;
  RegisterTargetData target_data;
  uint64_t source_id = 0, target_id = 0;
  bool initialised = false;
  RegistrationTarget target;
  KdTree tree;
  Mesh start;  // the source after the initial transform (non-rigid methods start from it)
  Eigen::Matrix4d T_init = Eigen::Matrix4d::Identity();
  RigidIcpSolver rigid;
  AffineIcpSolver affine;
  RbfDeformSolver rbf;
  DeformationGraphSolver graph;
};

RegisterSession::RegisterSession(std::shared_ptr<const Mesh> source, RegisterTargetData target,
                                 RegisterSettings settings, uint64_t source_id, uint64_t target_id, std::string name)
    : impl_(std::make_unique<Impl>()), settings_(std::move(settings)), name_(std::move(name)) {
  impl_->source = std::move(source);
  impl_->target_data = std::move(target);
  impl_->source_id = source_id;
  impl_->target_id = target_id;
}

RegisterSession::~RegisterSession() = default;

namespace {
MatrixX3f transformed(const MatrixX3f& V, const Eigen::Matrix4d& T) {
  const Eigen::Matrix3f A = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::RowVector3f b = T.topRightCorner<3, 1>().cast<float>().transpose();
  return ((V * A.transpose()).rowwise() + b).eval();
}
}  // namespace

Status RegisterSession::init() {
  Impl& s = *impl_;
  if (s.initialised) return Status::Ok();
  if (!s.source || s.source->num_vertices() == 0) return Error{"the source has no vertices"};
  Expected<RegistrationTarget> target = std::visit(
      [this](const auto& t) -> Expected<RegistrationTarget> {
        if (!t) return Error{"no target"};
        return make_target(*t, settings_.target);
      },
      s.target_data);
  if (!target) return target.error();
  s.target = std::move(*target);
  s.tree = KdTree(s.target.cloud.P);

  if (settings_.T_target_source_init) {
    s.T_init = *settings_.T_target_source_init;
  } else if (settings_.centroid_start && settings_.method != RegisterMethod::Rbf &&
             settings_.method != RegisterMethod::Graph) {
    s.T_init = centroid_alignment(s.target.cloud.P, s.source->V);
  }
  s.start = *s.source;
  s.start.N.resize(0, 3);
  Status st = Status::Ok();
  switch (settings_.method) {
    case RegisterMethod::Rigid:
      st = s.rigid.init(s.target, registration_source(*s.source), s.T_init, settings_.rigid);
      break;
    case RegisterMethod::Affine:
      st = s.affine.init(s.target, registration_source(*s.source), s.T_init, settings_.affine);
      break;
    case RegisterMethod::Rbf:
      s.start.V = transformed(s.source->V, s.T_init);
      st = s.rbf.init(s.target, s.start, settings_.rbf);
      break;
    case RegisterMethod::Graph:
      s.start.V = transformed(s.source->V, s.T_init);
      st = s.graph.init(s.target, s.start, settings_.graph);
      break;
  }
  if (!st) return st;
  s.initialised = true;
  return Status::Ok();
}

bool RegisterSession::step() {
  Impl& s = *impl_;
  if (!s.initialised) return false;
  switch (settings_.method) {
    case RegisterMethod::Rigid: return s.rigid.step();
    case RegisterMethod::Affine: return s.affine.step();
    case RegisterMethod::Rbf: return s.rbf.step();
    case RegisterMethod::Graph: return s.graph.step();
  }
  return false;
}

bool RegisterSession::done() const {
  const Impl& s = *impl_;
  if (!s.initialised) return false;
  switch (settings_.method) {
    case RegisterMethod::Rigid: return s.rigid.done();
    case RegisterMethod::Affine: return s.affine.done();
    case RegisterMethod::Rbf: return s.rbf.done();
    case RegisterMethod::Graph: return s.graph.done();
  }
  return true;
}

int RegisterSession::max_iterations() const {
  switch (settings_.method) {
    case RegisterMethod::Rigid: return settings_.rigid.max_iterations;
    case RegisterMethod::Affine: return settings_.affine.max_iterations;
    case RegisterMethod::Rbf: return settings_.rbf.outer_iterations;
    case RegisterMethod::Graph: return settings_.graph.max_iterations;
  }
  return 1;
}

std::shared_ptr<const Mesh> RegisterSession::result_mesh() const {
  const Impl& s = *impl_;
  auto m = std::make_shared<Mesh>(*s.source);
  m->N.resize(0, 3);  // the shape changed: the viewer recomputes normals
  switch (settings_.method) {
    case RegisterMethod::Rigid: m->V = transformed(s.source->V, s.rigid.result().T_target_source); break;
    case RegisterMethod::Affine: m->V = transformed(s.source->V, s.affine.result().T_target_source); break;
    case RegisterMethod::Rbf:
      m->V = s.rbf.result().V.rows() == s.source->V.rows() ? s.rbf.result().V : s.start.V;
      break;
    case RegisterMethod::Graph:
      m->V = s.graph.result().V.rows() == s.source->V.rows() ? s.graph.result().V : s.start.V;
      break;
  }
  if (s.initialised) m->Q = distances_to(s.tree, m->V);
  return m;
}

std::shared_ptr<const RegistrationInfo> RegisterSession::info() const {
  const Impl& s = *impl_;
  auto info = std::make_shared<RegistrationInfo>();
  info->method = register_method_name(settings_.method);
  info->source_id = s.source_id;
  info->target_id = s.target_id;
  info->before = s.source;
  info->done = done();
  auto fill = [&](const auto& r) {
    info->iterations = r.iterations;
    info->converged = r.converged;
    info->rms_history_mm = r.rms_history_mm;
    info->message = r.message;
  };
  switch (settings_.method) {
    case RegisterMethod::Rigid: fill(s.rigid.result()); break;
    case RegisterMethod::Affine: fill(s.affine.result()); break;
    case RegisterMethod::Rbf: fill(s.rbf.result()); break;
    case RegisterMethod::Graph: fill(s.graph.result()); break;
  }
  return info;
}

JobFn make_register_job(std::shared_ptr<RegisterSession> session, int max_steps) {
  return [session, max_steps](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "building the target")) return {};
    Status st = session->init();
    if (!st) return JobOutput{{}, st.error(), {}};
    const int total = max_steps > 0 ? max_steps : std::max(1, session->max_iterations());
    int steps = 0;
    while (!session->done() && (max_steps <= 0 || steps < max_steps)) {
      const std::string stage = "iteration " + std::to_string(session->info()->iterations + 1);
      if (!report(progress, std::min(0.99, static_cast<double>(steps) / total), stage)) return {};
      if (!session->step()) break;
      ++steps;
    }
    auto mesh = session->result_mesh();
    auto info = session->info();
    JobOutput out;
    char text[128];
    std::snprintf(text, sizeof text, "%d iterations, RMS %.4g mm", info->iterations,
                  info->rms_history_mm.empty() ? 0.0 : info->rms_history_mm.back());
    out.summary = text;
    if (info->done) out.summary += info->converged ? ", converged" : ", stopped: " + info->message;
    out.apply = [session, mesh, info](Workspace& ws) {
      if (session->result_asset_id != 0 && ws.find(session->result_asset_id)) {
        ws.set_data(session->result_asset_id, mesh);
        ws.set_registration(session->result_asset_id, info);
        return;
      }
      Asset a;
      a.name = session->name();
      a.data = mesh;
      a.coloring = Coloring::Scalar;
      a.registration = info;
      session->result_asset_id = ws.add(std::move(a));
      if (const Asset* src = ws.find(info->source_id)) ws.set_visible(src->id, false);
      ws.select(session->result_asset_id);
    };
    report(progress, 1.0, "done");
    return out;
  };
}

// ---- Picking ------------------------------------------------------------------------------------------

std::optional<Eigen::Vector3f> pick_point(const MatrixX3f& V, const MatrixX3i& F, const Eigen::Vector3f& origin,
                                          const Eigen::Vector3f& dir_in, float point_radius_mm) {
  const Eigen::Vector3f dir = dir_in.normalized();
  float best_t = std::numeric_limits<float>::infinity();
  std::optional<Eigen::Vector3f> best;
  if (F.rows() > 0) {
    // Moller-Trumbore, both sides (scans are open surfaces).
    for (Eigen::Index f = 0; f < F.rows(); ++f) {
      const Eigen::Vector3f a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
      const Eigen::Vector3f e1 = b - a, e2 = c - a;
      const Eigen::Vector3f p = dir.cross(e2);
      const float det = e1.dot(p);
      if (std::abs(det) < 1e-12f) continue;
      const float inv = 1.0f / det;
      const Eigen::Vector3f s = origin - a;
      const float u = s.dot(p) * inv;
      if (u < 0.0f || u > 1.0f) continue;
      const Eigen::Vector3f q = s.cross(e1);
      const float v = dir.dot(q) * inv;
      if (v < 0.0f || u + v > 1.0f) continue;
      const float t = e2.dot(q) * inv;
      if (t > 0.0f && t < best_t) {
        best_t = t;
        best = origin + t * dir;
      }
    }
    return best;
  }
  float best_d = point_radius_mm;
  for (Eigen::Index i = 0; i < V.rows(); ++i) {
    const Eigen::Vector3f w = V.row(i).transpose() - origin;
    const float t = w.dot(dir);
    if (t <= 0.0f) continue;
    const float d = (w - t * dir).norm();
    // Nearest to the ray first; among near-equal ones the closer to the eye.
    if (d < best_d || (d == best_d && t < best_t)) {
      best_d = d;
      best_t = t;
      best = V.row(i).transpose();
    }
  }
  return best;
}

}  // namespace meshreel::app
