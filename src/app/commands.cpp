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
#include "meshreel/depth_frame.h"
#include "meshreel/gltf_export.h"
#include "meshreel/head_stabilization.h"
#include "meshreel/io/atomic_file.h"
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
    if (shared->depth_camera_frame) camera_to_view(shared->mesh);  // drawn upright, like the Capture tab's scans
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
      a.frame = shared->depth_camera_frame ? AssetFrame::DepthCamera : AssetFrame::Model;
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


// ---- Preparing a base model --------------------------------------------------------------------------

JobFn make_prepare_job(uint64_t asset_id, std::shared_ptr<const Mesh> mesh, PrepareStep step) {
  return [asset_id, mesh, step](const ProgressFn& progress) -> JobOutput {
    if (!mesh) return JobOutput{{}, Error{"prepare: no mesh"}, {}};
    auto work = std::make_shared<Mesh>(*mesh);
    auto r = run_prepare_step(*work, step, progress);
    if (!r) {
      if (r.error().message.find("cancelled") != std::string::npos) return {};
      return JobOutput{{}, r.error(), {}};
    }
    JobOutput out;
    out.summary = r->summary;
    for (const std::string& w : r->warnings) out.summary += "; warning: " + w;
    std::shared_ptr<const Mesh> result = work;
    const std::string label = r->summary;
    out.apply = [asset_id, mesh, result, label](Workspace& ws) {
      const Asset* a = ws.find(asset_id);
      // Another edit (an undo, a unit change) landed while this one ran: this one was made from older data.
      if (!a || a->mesh() != mesh.get()) return;
      ws.apply_edit(asset_id, result, label);
    };
    return out;
  };
}

JobFn make_photo_set_job(std::string path, PhotoCheckParams params) {
  return [path, params](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "reading the camera poses")) return {};
    auto set = read_photo_set(path);
    if (!set) return JobOutput{{}, set.error(), {}};
    if (!report(progress, 0.5, "checking")) return {};
    auto check = std::make_shared<const PhotoCheckResult>(check_photo_set(*set, params));
    // Frusta a sixth of the way to the subject: big enough to see around a head, small enough not to hide it.
    const double depth = std::max(1e-9, (check->median_camera_distance > 0 ? check->median_camera_distance : 1.0) / 6.0);
    const size_t n = set->cameras.size();
    auto frusta = std::make_shared<Mesh>();
    frusta->V.resize(Eigen::Index(5 * n), 3);
    frusta->C.resize(Eigen::Index(5 * n), 3);
    frusta->F.resize(Eigen::Index(6 * n), 3);
    std::vector<int> ring_of(n, -1);
    for (size_t r = 0; r < check->rings.size(); ++r)
      if (check->rings[r].expected_polar_deg >= 0)
        for (int c : check->rings[r].cameras)
          if (c >= 0 && size_t(c) < n) ring_of[size_t(c)] = int(r);
    const Eigen::Vector3f palette[] = {{0.2f, 0.6f, 1.0f}, {0.3f, 0.85f, 0.4f}, {1.0f, 0.8f, 0.2f}, {0.8f, 0.4f, 1.0f}};
    for (size_t i = 0; i < n; ++i) {
      const PhotoCamera& c = set->cameras[i];
      const double f = c.focal_px > 0 ? c.focal_px : 1.0;
      const double hw = c.width_px > 0 ? depth * 0.5 * c.width_px / f : 0.5 * depth;
      const double hh = c.height_px > 0 ? depth * 0.5 * c.height_px / f : 0.375 * depth;
      const Eigen::Vector3d base = c.center + depth * c.forward();
      const Eigen::Index v = Eigen::Index(5 * i);
      frusta->V.row(v) = c.center.cast<float>().transpose();
      frusta->V.row(v + 1) = (base - hw * c.right() + hh * c.up()).cast<float>().transpose();
      frusta->V.row(v + 2) = (base + hw * c.right() + hh * c.up()).cast<float>().transpose();
      frusta->V.row(v + 3) = (base + hw * c.right() - hh * c.up()).cast<float>().transpose();
      frusta->V.row(v + 4) = (base - hw * c.right() - hh * c.up()).cast<float>().transpose();
      const Eigen::Vector3f colour = ring_of[i] >= 0 ? palette[size_t(ring_of[i]) % 4] : Eigen::Vector3f(1.0f, 0.2f, 0.15f);
      for (int k = 0; k < 5; ++k) frusta->C.row(v + k) = colour.transpose();
      const int a = int(v);
      const Eigen::Index t = Eigen::Index(6 * i);
      frusta->F.row(t) << a, a + 2, a + 1;
      frusta->F.row(t + 1) << a, a + 3, a + 2;
      frusta->F.row(t + 2) << a, a + 4, a + 3;
      frusta->F.row(t + 3) << a, a + 1, a + 4;
      frusta->F.row(t + 4) << a + 1, a + 2, a + 3;  // the image plane
      frusta->F.row(t + 5) << a + 1, a + 3, a + 4;
    }
    std::shared_ptr<PointCloud> points;
    if (set->points.rows() > 0) {
      points = std::make_shared<PointCloud>();
      points->P = set->points.cast<float>();
    }
    JobOutput out;
    out.summary = path + ": " + std::to_string(check->photos) + " photos (" + photo_set_format_name(set->format) +
                  "): " + verdict_name(check->verdict);
    for (const PhotoCheck& c : check->checks)
      if (c.verdict == Verdict::Fail || c.verdict == Verdict::Warn)
        out.summary += "; " + c.name + " " + verdict_name(c.verdict) + ": " + c.message;
    const std::string stem = std::filesystem::path(path).filename().string();
    std::shared_ptr<const Mesh> cams = frusta;
    std::shared_ptr<const PointCloud> pts = points;
    out.apply = [cams, pts, check, stem, path](Workspace& ws) {
      if (pts) {
        Asset p;
        p.name = stem + " points";
        p.data = pts;
        ws.add(std::move(p));
      }
      Asset a;
      a.name = stem + " cameras";
      a.source_path = path;
      a.data = cams;
      a.coloring = Coloring::VertexColor;
      a.photo_check = check;
      ws.select(ws.add(std::move(a)));
    };
    report(progress, 1.0, "done");
    return out;
  };
}

Expected<std::shared_ptr<const TakeFrames>> generate_take(const TakeGeneration& gen, const ProgressFn& progress) {
  auto src = capture::open_depth_source(gen.source);
  if (!src) return src.error();
  const double total = (*src)->info().frame_count ? static_cast<double>(*(*src)->info().frame_count) : 0.0;
  // One take asset holding every frame (view frame, points with normals): the Register tab tracks it, the
  // viewport shows the frame Play is on. A grid mesh's faces only gave its normals, which stay.
  auto take = std::make_shared<TakeFrames>();
  take->fps = (*src)->info().fps > 0 ? (*src)->info().fps : 30.0;
  take->source = gen.source.location;
  take->generation = gen;
  OrganizedPointCloud scratch;  // one back-projection buffer for every frame
  while (gen.max_frames == 0 || static_cast<int>(take->frames.size()) < gen.max_frames) {
    auto f = (*src)->next_frame(10000);
    if (!f) return f.error();
    if (!f.value()) break;
    auto m = capture::mesh_depth_frame(*f.value(), gen.mesh, gen.min_depth_mm, gen.max_depth_mm, {}, 8, scratch);
    if (!m) return m.error();
    camera_to_view(m.value());
    auto cloud = std::make_shared<PointCloud>();
    cloud->P = std::move(m->V);
    if (m->N.rows() == cloud->P.rows()) cloud->N = std::move(m->N);
    else if (m->F.rows() > 0) cloud->N = vertex_normals(cloud->P, m->F);
    if (m->C.rows() == cloud->P.rows()) cloud->C = std::move(m->C);
    take->frames.push_back(std::move(cloud));
    const double denom = gen.max_frames > 0 ? (total > 0 ? std::min<double>(total, gen.max_frames) : gen.max_frames) : total;
    if (!report(progress, denom > 0 ? static_cast<double>(take->frames.size()) / denom : 0.5,
                "frame " + std::to_string(take->frames.size()))) {
      return Error{"cancelled"};
    }
  }
  (*src)->close();
  if (take->frames.empty()) return Error{gen.source.location + ": no depth frames to generate from"};
  return std::shared_ptr<const TakeFrames>(std::move(take));
}

JobFn make_generate_take_job(TakeGeneration gen, std::string name) {
  return [gen = std::move(gen), name = std::move(name)](const ProgressFn& progress) -> JobOutput {
    auto generated = generate_take(gen, progress);
    if (!generated) return {nullptr, generated.error(), ""};
    std::shared_ptr<const TakeFrames> take = *generated;
    JobOutput out;
    out.summary = std::to_string(take->frames.size()) + " frames in a take";
    out.apply = [take, name](Workspace& ws) {
      Asset a;
      a.name = name;
      a.frame = AssetFrame::DepthCamera;
      a.data = take;
      ws.select(ws.add(std::move(a)));
    };
    return out;
  };
}

JobFn make_save_mesh_job(std::shared_ptr<const Mesh> mesh, std::string path, Unit unit) {
  return [mesh, path, unit](const ProgressFn& progress) -> JobOutput {
    if (!mesh) return JobOutput{{}, Error{path + ": nothing to save"}, {}};
    if (!report(progress, 0.0, "writing")) return {};
    Mesh m = *mesh;
    std::string texture, warning;
    if (m.material.texture_data.empty() && !m.material.texture_path.empty() &&
        !std::filesystem::is_regular_file(m.material.texture_path)) {
      // A texture that went missing since the mesh was opened: save the geometry, say so.
      warning = "; warning: texture " + m.material.texture_path + " not found, saved without it";
      m.material.texture_path.clear();
    }
    if (format_from_path(path) == MeshFormat::Obj) {
      auto placed = place_texture_beside(m, path);
      if (!placed) return JobOutput{{}, placed.error(), {}};
      texture = *placed;
    }
    WriteMeshParams wp;
    wp.units = unit;
    if (Status st = write_mesh(path, m, wp); !st) return JobOutput{{}, st.error(), {}};
    JobOutput out;
    out.summary = path + ": " + std::to_string(m.V.rows()) + " vertices, " + std::to_string(m.F.rows()) + " triangles in " +
                  unit_name(unit) + (texture.empty() ? "" : ", texture " + texture) + warning;
    report(progress, 1.0, "done");
    return out;
  };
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
      const bool camera = loaded->depth_camera_frame;
      if (camera) {
        // Unstabilised tracked frames: drawn upright, like the scans they were tracked onto.
        camera_to_view(loaded->animation.topology);
        for (MatrixX3f& f : loaded->animation.frames) camera_to_view(f);
      }
      auto anim = std::make_shared<const Animation>(std::move(loaded->animation));
      const Unit unit = loaded->file_unit;
      const bool guessed = loaded->unit_was_guessed;
      out.summary = path + ": " + std::to_string(anim->num_frames()) + " frames x " +
                    std::to_string(anim->num_vertices()) + " vertices at " +
                    format_summary("%.3g fps", anim->fps, 0, 0);
      out.apply = [path, anim, unit, guessed, camera](Workspace& ws) {
        Asset a;
        a.name = file_name(path);
        a.source_path = path;
        a.file_unit = unit;
        a.unit_was_guessed = guessed;
        a.frame = camera ? AssetFrame::DepthCamera : AssetFrame::Model;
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
      camera_to_view(organized.cloud);
      auto cloud = std::make_shared<const PointCloud>(std::move(organized.cloud));
      out.summary = path + ": " + std::to_string(cloud->size()) + " points from a " +
                    std::to_string(frame->width()) + "x" + std::to_string(frame->height()) + " depth image";
      out.apply = [path, cloud](Workspace& ws) {
        Asset a;
        a.name = file_name(path);
        a.source_path = path;
        a.frame = AssetFrame::DepthCamera;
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

JobFn make_compress_job(std::shared_ptr<const Animation> input, std::string name, CompressSettings settings,
                        std::shared_ptr<const TakeFrames> take) {
  return [input, name = std::move(name), settings, take](const ProgressFn& progress) -> JobOutput {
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
    out.apply = [name, shared, decoded = std::shared_ptr<const Animation>(decoded), info, input, take](Workspace& ws) {
      Asset a;
      a.name = name + ".3ba";
      a.data = decoded;
      a.compressed = shared;
      a.compression = info;
      a.original = input;
      a.tracked_take = take;  // a tracked take's scans stay beside its compressed form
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
      // Temporary file, then rename: a failed save never leaves a torn .3ba in place of the user's file.
      Status s = write_file_atomically(path, [&](std::ostream& os) -> Status {
        os.write(v1_bytes->data(), static_cast<std::streamsize>(v1_bytes->size()));
        return Status::Ok();
      });
      if (!s) return JobOutput{{}, s.error(), {}};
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
  meshreel::RegisterSession pipeline;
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

Status RegisterSession::init(const ProgressFn& progress) {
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
  if (Status st = s.pipeline.init(s.target, *s.source, settings_.plan, progress); !st) return st;
  s.initialised = true;
  return Status::Ok();
}

bool RegisterSession::step() { return impl_->initialised && impl_->pipeline.step(); }
bool RegisterSession::done() const { return impl_->initialised && impl_->pipeline.done(); }
int RegisterSession::iteration_budget() const {
  if (impl_->initialised) return impl_->pipeline.iteration_budget();
  // Before init: what a whole run would take.
  return settings_.plan.rigid.max_iterations + method_iteration_budget(settings_.plan);
}
const RegisterResult& RegisterSession::result() const { return impl_->pipeline.result(); }

std::shared_ptr<const Mesh> RegisterSession::result_mesh() const {
  const Impl& s = *impl_;
  auto m = std::make_shared<Mesh>(*s.source);
  m->N.resize(0, 3);  // the shape changed: the viewer recomputes normals
  const RegisterResult& r = s.pipeline.result();
  if (s.initialised && r.V.rows() == s.source->V.rows()) m->V = r.V;
  if (s.initialised) m->Q = distances_to(s.tree, m->V);
  return m;
}

std::shared_ptr<const RegistrationInfo> RegisterSession::info() const {
  const Impl& s = *impl_;
  auto info = std::make_shared<RegistrationInfo>();
  const RegisterResult& r = s.pipeline.result();
  info->method = method_name(settings_.plan.method);
  info->source_id = s.source_id;
  info->target_id = s.target_id;
  info->before = s.source;
  info->done = done();
  info->iterations = r.iterations;
  info->converged = r.converged;
  info->rms_history_mm = r.rms_history_mm;
  info->message = r.message;
  info->start = r.start;
  return info;
}

JobFn make_register_job(std::shared_ptr<RegisterSession> session, int max_steps) {
  return [session, max_steps](const ProgressFn& progress) -> JobOutput {
    if (!report(progress, 0.0, "building the target")) return {};
    // The start search (the automatic orientation search) takes the first tenth of the bar.
    Status st = session->init([&](double f, std::string_view stage) { return report(progress, 0.1 * f, stage); });
    if (!st) return JobOutput{{}, st.error(), {}};
    const int total = max_steps > 0 ? max_steps : std::max(1, session->iteration_budget());
    int steps = 0;
    while (!session->done() && (max_steps <= 0 || steps < max_steps)) {
      const std::string stage = "iteration " + std::to_string(session->result().iterations + 1);
      if (!report(progress, 0.1 + 0.89 * std::min(1.0, static_cast<double>(steps) / total), stage)) return {};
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

// ---- Tracking a take ---------------------------------------------------------------------------------------

namespace {

// Depth data comes in the camera frame (x right, y down, z away); the store shows it turned 180 degrees about
// x (the Capture tab's convention, docs/capture.md), so a tracked animation sits where its scans are shown.
const Eigen::Matrix4d kViewFromCamera = view_from_camera();

// A frame of a file take as it is shown beside the animation: every k-th point, in the view frame, so a long
// take costs a few thousand points per frame instead of the whole scan.
std::shared_ptr<const PointCloud> display_cloud(const PointCloud& cloud, const Eigen::Matrix4d& T, int64_t max_points) {
  auto out = std::make_shared<PointCloud>();
  const int64_t n = cloud.size();
  const int64_t step = std::max<int64_t>(1, (n + max_points - 1) / std::max<int64_t>(1, max_points));
  const int64_t m = (n + step - 1) / step;
  out->P.resize(m, 3);
  if (cloud.has_normals()) out->N.resize(m, 3);
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::Vector3f t = T.topRightCorner<3, 1>().cast<float>();
  for (int64_t i = 0, k = 0; i < n; i += step, ++k) {
    out->P.row(k) = (R * cloud.P.row(i).transpose() + t).transpose();
    if (cloud.has_normals()) out->N.row(k) = (R * cloud.N.row(i).transpose()).transpose();
  }
  return out;
}

// A store take's frames read again as depth frames: its recording or image folder, with the depth range and
// sensor settings it was made with, denoised as the Register tab denoises a recording. Empty, with the reason
// in `why`, where the take names no recording the app can read (a live sensor's frames, scans, the virtual
// sensor) or the file is not there any more.
struct TakeRecording {
  std::string spec;
  capture::TakeParams params;
};
std::optional<TakeRecording> recording_of(const TakeFrames& take, const RegisterSettings& settings, std::string& why) {
  if (!take.generation) {
    why = "its frames came from no recording the workbench can read again";
    return std::nullopt;
  }
  const capture::SourceSpec& src = take.generation->source;
  if (src.kind != capture::SourceKind::OniFile && src.kind != capture::SourceKind::Images) {
    why = "its frames came from a live or virtual sensor, not a recording";
    return std::nullopt;
  }
  std::error_code ec;
  if (!std::filesystem::exists(src.location, ec)) {
    why = "its recording " + src.location + " is not there any more";
    return std::nullopt;
  }
  TakeRecording r;
  r.spec = src.location;
  r.params.intrinsics = src.intrinsics;
  if (src.depth_units_per_metre) r.params.depth_units_per_metre = *src.depth_units_per_metre;
  r.params.color_from_depth_mm = src.color_from_depth_mm;
  r.params.min_depth_mm = take.generation->min_depth_mm;
  if (take.generation->max_depth_mm > 0) r.params.max_depth_mm = take.generation->max_depth_mm;
  r.params.fps = take.fps;
  r.params.background_gap_mm = settings.background_gap_mm;
  // Depth data is denoised (automatic radius) unless the field asks for a radius of its own.
  r.params.target = settings.target.denoise_radius_mm > 0 ? settings.target : TargetParams{};
  return r;
}

// The base model and the start as they are in the store's (view) frame, turned into a depth camera's frame
// (view_from_camera() is its own inverse), so a start set up on the store's frames means the same there.
void into_camera_frame(Mesh& source, RegisterStart& start) {
  const Eigen::Matrix4d C = kViewFromCamera;
  source.V = transform_points(source.V, C);
  if (source.N.rows() == source.V.rows()) source.N = transform_points(source.N, C);
  start.T_target_source_mm = C * start.T_target_source_mm * C;
  const Eigen::Matrix3d R = C.topLeftCorner<3, 3>();
  if (start.source_landmarks_mm.rows() > 0) start.source_landmarks_mm = start.source_landmarks_mm * R.transpose();
  if (start.target_landmarks_mm.rows() > 0) start.target_landmarks_mm = start.target_landmarks_mm * R.transpose();
}

}  // namespace

JobFn make_track_job(std::shared_ptr<const Mesh> source, TakeInput take, RegisterSettings settings, std::string name,
                     std::shared_ptr<TrackLive> live) {
  return [source, take = std::move(take), settings = std::move(settings), name = std::move(name),
          live](const ProgressFn& progress) -> JobOutput {
    if (!source || source->num_vertices() < 4) return JobOutput{{}, Error{name + ": the base model has fewer than 4 vertices"}, {}};
    if (source->num_faces() == 0)
      return JobOutput{{}, Error{name + ": the base model has no faces (a point cloud cannot carry an animation's "
                                        "polygons and texture; register a mesh)"}, {}};
    // The frames, one at a time: from the store (already in the view frame) or read from files.
    std::unique_ptr<capture::TakeReader> reader;
    int64_t total = 0;
    Eigen::Matrix4d T_view_take = Eigen::Matrix4d::Identity();
    double fps = 30.0;
    std::string take_name;
    // A store take made from a recording is tracked from that recording: the depth frames as the sensor gave
    // them, denoised, with the noise model and viewing rays that the evidence test and the pose refinement
    // need. Its point clouds (the grid mesh's points, not denoised) left the graph 0.775 mm from the truth on
    // the moderate benchmark take, against 0.433 from the depth frames (tracking_bench --set
    // target.as_store_cloud=1, docs/benchmarks.md). The store's frames are still what is shown beside it.
    std::optional<TakeRecording> recording;
    std::string frames_from;  // for the summary
    if (take.store) {
      total = static_cast<int64_t>(take.store->frames.size());
      fps = take.store->fps;
      take_name = take.store->source;
      if (total == 0) return JobOutput{{}, Error{name + ": the take holds no frames"}, {}};
      std::string why;
      recording = recording_of(*take.store, settings, why);
      if (recording) {
        auto r = capture::open_take(recording->spec, recording->params);
        if (!r) {
          why = r.error().message;
        } else if ((*r)->frame_count() < total) {
          why = recording->spec + " holds " + std::to_string((*r)->frame_count()) + " frames, the take " +
                std::to_string(total);
        } else {
          reader = std::move(*r);
          T_view_take = kViewFromCamera;
          frames_from = "; frames read from the recording " + recording->spec + " (depth frames, denoised)";
        }
        if (!reader) recording.reset();
      }
      if (!recording)
        frames_from = "; the take's point clouds tracked as they are, without denoising or the sensor's noise "
                      "model (" + why + ")";
    } else {
      capture::TakeParams tp = take.params;
      auto r = capture::open_take(take.spec, tp);
      if (!r) return JobOutput{{}, r.error(), {}};
      reader = std::move(*r);
      total = reader->frame_count();
      fps = reader->fps();
      take_name = take.spec;
      if (reader->kind() != capture::TakeKind::Scans) T_view_take = kViewFromCamera;
      if (total <= 0) return JobOutput{{}, Error{take.spec + ": the take holds no frames"}, {}};
    }
    {
      std::lock_guard lock(live->mutex);
      live->frames.clear();
      live->total = total;
      live->newest.reset();
      ++live->version;
    }
    TrackParams tp = settings.track;
    tp.plan = settings.plan;
    // Tracking runs in the take's own frame; the result is brought into the view frame.
    Mesh tracked_source = *source;
    if (recording) into_camera_frame(tracked_source, tp.plan.start);
    Tracker tracker(tracked_source, tp);
    auto anim = std::make_shared<Animation>();
    anim->topology = *source;
    anim->topology.N.resize(0, 3);
    anim->topology.Q.resize(0);
    anim->fps = fps;
    auto shown = std::make_shared<TakeFrames>();
    shown->fps = fps;
    shown->source = take_name;
    auto info = std::make_shared<TrackingInfo>();
    info->method = method_name(settings.plan.method);
    info->take = take_name;
    std::optional<MatrixX3f> last_good;
    bool cancelled = false;
    // Stabilising: each frame (in the view frame) split into the head's pose and the face in the model's frame.
    // The animation keeps the pose in a depth camera's frame, as `meshreel track` writes it and .3ba v1 stores
    // it; the viewport turns it into the view frame like every camera-frame asset (view_from_camera).
    HeadStabilizer stabilizer(source->V);
    const bool camera_frame = take.store || T_view_take != Eigen::Matrix4d::Identity();
    // With the second pass, the first covers the first half of the progress bar.
    const bool second_pass = settings.second_pass && settings.plan.method == RegisterMethod::Graph;
    const double span = second_pass ? 0.5 : 1.0;
    std::vector<std::optional<TrackState>> states;  // per animation frame: the state of a good frame
    for (int64_t k = 0; k < total; ++k) {
      const double k0 = span * double(k) / double(total), k1 = span * double(k + 1) / double(total);
      const std::string stage = "frame " + std::to_string(k + 1) + " of " + std::to_string(total);
      if (!report(progress, k0, stage)) {
        cancelled = true;
        break;
      }
      std::string frame_name;
      RegistrationTarget target;
      if (take.store && !reader) {
        frame_name = "frame " + std::to_string(k);
        auto t = make_target(*take.store->frames[static_cast<size_t>(k)], settings.target);
        if (!t) return JobOutput{{}, Error{take_name + ": " + frame_name + ": " + t.error().message}, {}};
        target = std::move(*t);
        shown->frames.push_back(take.store->frames[static_cast<size_t>(k)]);
      } else {
        auto f = reader->next();
        if (!f) return JobOutput{{}, f.error(), {}};
        if (!*f) break;  // a recording that ends early
        target = std::move((*f)->target);
        if (take.store) {
          frame_name = "frame " + std::to_string(k);
          shown->frames.push_back(take.store->frames[static_cast<size_t>(k)]);
        } else {
          frame_name = (*f)->name;
          shown->frames.push_back(display_cloud(target.cloud, T_view_take, 8000));
        }
      }
      const TrackFrameResult r = tracker.track(target, [&](double f, std::string_view s) {
        return report(progress, k0 + (k1 - k0) * f, stage + ": " + std::string(s));
      });
      if (r.message == "cancelled") {
        shown->frames.pop_back();
        cancelled = true;
        break;
      }
      // A failed frame holds the last good shape (or the base model placed by the start, for a first frame
      // that failed), so the animation keeps one frame per scan.
      MatrixX3f V = r.ok ? r.V : last_good ? *last_good : (r.V.rows() == source->V.rows() ? r.V : tracked_source.V);
      if (r.ok) last_good = r.V;
      V = transform_points(V, T_view_take);
      MatrixX3f V_model;
      if (settings.stabilize) {
        auto st = stabilizer.add(V);
        if (!st) return JobOutput{{}, Error{take_name + ": " + frame_name + ": " + st.error().message}, {}};
        V_model = std::move(st->V);
        anim->head_poses.push_back(kViewFromCamera * st->T_frame_model);
      }
      info->frame_names.push_back(frame_name);
      info->ok.push_back(r.ok ? 1 : 0);
      info->rms_mm.push_back(r.rms_mm);
      info->inlier_fraction.push_back(r.inlier_fraction);
      info->frames_failed += r.ok ? 0 : 1;
      // The newest frame for the viewport, coloured by its distance to the scan.
      auto newest = std::make_shared<Mesh>(anim->topology);
      newest->V = V;
      {
        KdTree tree(shown->frames.back()->P);
        newest->Q = distances_to(tree, V);
      }
      anim->frames.push_back(settings.stabilize ? std::move(V_model) : std::move(V));
      states.push_back(r.ok ? std::optional<TrackState>(r.state) : std::nullopt);
      {
        std::lock_guard lock(live->mutex);
        live->frames.push_back({frame_name, r.ok, r.rms_mm, r.inlier_fraction, r.seconds, r.iterations, r.message});
        live->newest = std::move(newest);
        live->newest_color = target.color.empty() ? nullptr : std::make_shared<const ColorImage>(target.color);
        ++live->version;
      }
    }
    if (second_pass && !cancelled && anim->frames.size() > 1) {
      // The second pass (retrack_frame): every good frame again, tied to its neighbours' first-pass maps. A
      // frame whose second pass fails keeps its first-pass shape; a cancel keeps what both passes made.
      std::unique_ptr<capture::TakeReader> again;
      if (reader) {
        auto r = recording ? capture::open_take(recording->spec, recording->params) : capture::open_take(take.spec, take.params);
        if (!r) return JobOutput{{}, r.error(), {}};
        again = std::move(*r);
      }
      HeadStabilizer stabilizer2(source->V);
      const size_t n = anim->frames.size();
      for (size_t k = 0; k < n && !cancelled; ++k) {
        const double k0 = 0.5 + 0.5 * double(k) / double(n), k1 = 0.5 + 0.5 * double(k + 1) / double(n);
        const std::string stage = "second pass: frame " + std::to_string(k + 1) + " of " + std::to_string(n);
        if (!report(progress, k0, stage)) {
          cancelled = true;
          break;
        }
        RegistrationTarget target;
        if (!again) {
          if (!states[k]) continue;
          auto t = make_target(*take.store->frames[k], settings.target);
          if (!t) return JobOutput{{}, Error{take_name + ": frame " + std::to_string(k) + ": " + t.error().message}, {}};
          target = std::move(*t);
        } else {
          auto f = again->next();
          if (!f) return JobOutput{{}, f.error(), {}};
          if (!*f) break;
          target = std::move((*f)->target);
        }
        if (!states[k]) continue;
        const TrackState* before = k > 0 && states[k - 1] ? &*states[k - 1] : nullptr;
        const TrackState* after = k + 1 < n && states[k + 1] ? &*states[k + 1] : nullptr;
        if (!before || !after) continue;  // the ends of the take stay as tracked
        const TrackFrameResult r = retrack_frame(tracked_source, tp, target, *states[k], before, after, [&](double f, std::string_view s) {
          return report(progress, k0 + (k1 - k0) * f, stage + ": " + std::string(s));
        });
        if (r.message == "cancelled") {
          cancelled = true;
          break;
        }
        if (!r.ok) continue;
        MatrixX3f V = transform_points(r.V, T_view_take);
        if (settings.stabilize) {
          auto st = stabilizer2.add(V);
          if (!st) return JobOutput{{}, Error{take_name + ": " + info->frame_names[k] + ": " + st.error().message}, {}};
          anim->frames[k] = std::move(st->V);
          anim->head_poses[k] = kViewFromCamera * st->T_frame_model;
        } else {
          anim->frames[k] = std::move(V);
        }
        info->rms_mm[k] = r.rms_mm;
        info->inlier_fraction[k] = r.inlier_fraction;
      }
      info->second_pass = true;
    }
    std::string smoothing;  // for the summary
    // Failed frames (holding the last good shape) keep their pose and shape and split the smoothing.
    std::vector<uint8_t> valid(info->ok.begin(), info->ok.end());
    valid.resize(anim->frames.size(), 0);
    if (settings.stabilize && settings.head_smooth.sigma_frames != 0 && anim->head_poses.size() > 2) {
      // The head track smoothed over the take.
      const Eigen::Vector3d centre = source->V.cast<double>().colwise().mean().transpose();
      auto sm = smooth_head_track(anim->head_poses, centre, settings.head_smooth, valid);
      if (!sm) return JobOutput{{}, Error{take_name + ": " + sm.error().message}, {}};
      anim->head_poses = std::move(sm->T_frame_model);
      char t[120];
      std::snprintf(t, sizeof t, "; head track smoothed (sigma %.1f frames, mean correction %.3f deg, %.3f mm)",
                    sm->sigma_frames, sm->mean_correction_deg, sm->mean_correction_mm);
      smoothing = t;
    }
    if (settings.stabilize && settings.expression_smooth.sigma_frames != 0 && anim->frames.size() > 2) {
      // Each vertex's path through the stabilised frames.
      auto es = smooth_expression(anim->frames, settings.expression_smooth, valid);
      if (!es) return JobOutput{{}, Error{take_name + ": " + es.error().message}, {}};
      anim->frames = std::move(es->frames);
      if (es->sigma_frames > 0) {
        char t[120];
        std::snprintf(t, sizeof t, "; expression smoothed (sigma %.1f frames, RMS correction %.3f mm)", es->sigma_frames,
                      es->rms_correction_mm);
        smoothing += t;
      }
    }
    info->cancelled = cancelled;
    if (anim->frames.empty()) {
      if (cancelled) return {};
      return JobOutput{{}, Error{name + ": no frame was read from " + take_name}, {}};
    }
    char text[160];
    std::snprintf(text, sizeof text, "%zu of %lld frames tracked (%d failed)%s", anim->frames.size(),
                  static_cast<long long>(total), info->frames_failed, info->second_pass ? ", then a second pass" : "");
    JobOutput out;
    out.summary = text + smoothing + frames_from;
    {
      // The first failures, with their reasons, so the log says what went wrong without the plot.
      std::lock_guard lock(live->mutex);
      int listed = 0;
      for (const TrackLive::Frame& f : live->frames) {
        if (f.ok || listed == 3) continue;
        out.summary += (listed++ ? "; " : ": ") + f.name + " " + f.message;
      }
    }
    out.keep_when_cancelled = true;
    std::shared_ptr<const Animation> result = anim;
    // The scans of a whole take from the store are that take's frames: a project keeps them, like the take, by
    // reference to the recording, and reads them once for both on open.
    if (take.store && take.store->generation && shown->frames.size() == take.store->frames.size())
      shown->generation = take.store->generation;
    std::shared_ptr<const TakeFrames> frames = shown;
    std::shared_ptr<const TrackingInfo> tracking = info;
    const AssetFrame frame = !settings.stabilize && camera_frame ? AssetFrame::DepthCamera : AssetFrame::Model;
    out.apply = [result, frames, tracking, name, frame](Workspace& ws) {
      Asset a;
      a.name = name;
      a.frame = frame;
      a.data = result;
      a.tracked_take = frames;
      a.tracking = tracking;
      ws.select(ws.add(std::move(a)));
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
