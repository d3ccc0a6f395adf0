// The headless pipeline demo: what `scripts/run` shows on a machine without a display. It runs every stage on
// the bundled sample: the recording (made by the virtual sensor from the ICT face) played through OpenNI2,
// its still frames combined into a static scan, the base model tracked through every frame with the
// deformation graph (the core Tracker, as `meshreel track` does), the result compressed with the v1 codec and
// exported as glTF. Because the recording was rendered from known expressions, it also measures the tracked
// shapes against the true vertex positions, beside the best any rigid registration could do.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/capture/depth_scan.h"
#include "meshreel/capture/depth_source.h"
#include "meshreel/codec_v1.h"
#include "meshreel/depth_fusion.h"
#include "meshreel/depth_target.h"
#include "meshreel/gltf_export.h"
#include "meshreel/head_stabilization.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/three_ba.h"
#include "meshreel/kabsch.h"
#include "meshreel/register_pipeline.h"
#include "progress_bar.h"
#include "registration_common.h"
#include "virtual_driver/virtual_sensor.h"

namespace meshreel::cli {

namespace fs = std::filesystem;

namespace {

constexpr const char* kHelp = R"(usage: meshreel demo [--out DIR] [--data DIR] [--frames N] [--method M]

Runs the MeshReel pipeline headless on the bundled sample (data/ict-face): the recording through OpenNI2 to a
static scan, the base model tracked through every frame with the deformation graph, the animation compressed
(.3ba v1) and exported (glTF), and a per-frame table of the fit and of the error against the true shapes the
recording was rendered from (those need ../shared/data/ict-facekit; without it they are skipped).
  --out DIR    where results go (default: meshreel-demo in the current folder): ict_face_scan.ply,
               demo.3ba, demo.glb, report.json
  --data DIR   the sample folder (default: the repository's data/, or $MESHREEL_DATA_DIR)
  --frames N   track only the first N recorded frames (default: all)
  --method M   graph (default), rigid, affine or rbf: how the base model is tracked (to compare methods
               against the same truth)
Exit code 0 when every stage worked, 1 otherwise (one line naming the file and the problem).
)";

// Tracking and the truth work in the camera frame (x right, y down, z away); the files the demo writes are in
// the view frame, the camera frame turned 180 degrees about x (y up, the face towards +z): how the workbench
// shows captures, and glTF's y-up convention, so the animation plays upright beside the Capture tab's take.
const Eigen::Matrix4d kViewFromCamera = view_from_camera();

constexpr int kStillFrames = 10;       // the recording holds the neutral face still for its first 10 frames
constexpr double kMaxDepthMm = 800;    // the face, not the wall 250 mm behind it
constexpr double kNodeSpacingMm = 25;  // see cmd_demo
// Codec bound on the largest vertex error: about the tracking's own frame-to-frame noise, which a tighter
// bound keeps: at 0.25 mm the codec needs 78 of the 87 possible components and the glTF is 82 MB; at 1 mm 58,
// 62 MB.
constexpr double kMaxErrorMm = 1.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

// The recording's frames, held in memory, as a source: static_scan reads the still frames from it.
class FrameListSource final : public capture::DepthSource {
 public:
  FrameListSource(capture::SourceInfo info, const std::vector<DepthFrame>& frames, size_t count)
      : info_(std::move(info)), frames_(frames), count_(std::min(count, frames.size())) {
    info_.frame_count = static_cast<int64_t>(count_);
  }
  const capture::SourceInfo& info() const override { return info_; }
  Expected<std::optional<DepthFrame>> next_frame(int) override {
    if (next_ >= count_) return std::optional<DepthFrame>();
    return std::optional<DepthFrame>(frames_[next_++]);
  }
  void close() override {}

 private:
  capture::SourceInfo info_;
  const std::vector<DepthFrame>& frames_;
  size_t count_, next_ = 0;
};

// Equal depth, except that the recorder's 16z codec now and then gives the last pixel or two of a frame the
// value of the pixel after them (docs/capture.md).
bool same_depth(const std::vector<uint16_t>& a, const std::vector<uint16_t>& b) {
  if (a.size() != b.size()) return false;
  for (size_t q = 0; q < a.size(); ++q)
    if (a[q] != b[q] && (q + 8 < a.size() || std::abs(int(a[q]) - int(b[q])) > 16)) return false;
  return true;
}

// The truth for each recorded frame: the sensor frame it is (the OpenNI recorder starts asynchronously, so
// the file may begin at sensor frame 0 or 1) and the subject's true vertices and visibility there.
struct GroundTruth {
  bool available = false;
  std::string note;                                 // why it is missing, or which sensor frames were found
  capture::VirtualSensorTruth still;                // the neutral pose of the still frames (the static scan)
  std::vector<int64_t> sensor_frame;                // per recorded frame; -1: matches no rendered frame
  std::vector<capture::VirtualSensorTruth> frames;  // per recorded frame (empty where sensor_frame is -1)
};

// Matches the first `count` recorded frames.
GroundTruth ground_truth(const std::string& spec_path, const std::vector<DepthFrame>& recorded, size_t count,
                         int64_t vertices) {
  GroundTruth gt;
  auto spec = capture::read_virtual_sensor_spec(spec_path);
  if (!spec) {
    gt.note = spec.error().message;
    return gt;
  }
  auto sensor = capture::VirtualSensor::load(*spec);
  if (!sensor) {
    gt.note = sensor.error().message;
    return gt;
  }
  gt.still = sensor->true_vertices(0);
  if (gt.still.V_camera_mm.rows() != vertices) {
    gt.note = spec_path + ": the sensor's mesh has " + std::to_string(gt.still.V_camera_mm.rows()) +
              " vertices, the base model " + std::to_string(vertices);
    return gt;
  }
  // Each recorded frame is the sensor frame after the previous one's; the first is searched for among 0..3.
  int64_t next = 0, span = 4;
  int matched = 0;
  for (size_t k = 0; k < count && k < recorded.size(); ++k) {
    const DepthFrame& f = recorded[k];
    int64_t found = -1;
    for (int64_t i = next; i < next + span && found < 0; ++i) {
      auto ref = sensor->frame(i);
      if (ref && same_depth(ref->depth, f.depth)) found = i;
    }
    gt.sensor_frame.push_back(found);
    gt.frames.push_back(found >= 0 ? sensor->true_vertices(found) : capture::VirtualSensorTruth{});
    if (found >= 0) {
      next = found + 1;
      span = 2;
      ++matched;
    } else {
      ++next;
    }
  }
  if (matched == 0) {
    gt.note = "no recorded frame equals a frame the sensor " + spec_path + " renders";
    return gt;
  }
  gt.available = true;
  if (gt.sensor_frame.front() >= 0) gt.still = gt.frames.front();  // the still frames' pose
  gt.note = "recorded frame 0 is sensor frame " + std::to_string(gt.sensor_frame.front()) + "; " +
            std::to_string(matched) + " of " + std::to_string(gt.sensor_frame.size()) + " frames matched";
  return gt;
}

// RMS distances from the true positions, over the vertices the camera sees.
struct TruthError {
  double tracked_rms_mm = kNaN;     // the registered shape
  double best_rigid_rms_mm = kNaN;  // the neutral base model's best rigid fit (Kabsch)
  int64_t visible = 0;              // how many vertices were measured
};

TruthError truth_error(const MatrixX3f& V, const MatrixX3f& rest, const capture::VirtualSensorTruth& truth) {
  TruthError e;
  if (truth.V_camera_mm.rows() == 0 || V.rows() != truth.V_camera_mm.rows()) return e;
  std::vector<Eigen::Index> rows;
  for (Eigen::Index v = 0; v < V.rows(); ++v)
    if (truth.visible[static_cast<size_t>(v)]) rows.push_back(v);
  e.visible = static_cast<int64_t>(rows.size());
  if (rows.size() < 3) return e;
  MatrixX3d source(rows.size(), 3), target(rows.size(), 3);
  double sum = 0;
  for (size_t k = 0; k < rows.size(); ++k) {
    source.row(k) = rest.row(rows[k]).cast<double>();
    target.row(k) = truth.V_camera_mm.row(rows[k]).cast<double>();
    sum += (V.row(rows[k]).cast<double>() - target.row(k)).squaredNorm();
  }
  e.tracked_rms_mm = std::sqrt(sum / double(rows.size()));
  const RigidFit fit = fit_rigid(source, target);
  if (fit.valid) e.best_rigid_rms_mm = fit.rms_mm;
  return e;
}

// NaN (a column that was skipped) as JSON null.
nlohmann::ordered_json number_or_null(double x) {
  return std::isfinite(x) ? nlohmann::ordered_json(x) : nullptr;
}

// 11 characters: "    1.23 mm", or "-" in its place.
std::string mm_cell(double x) {
  char buf[32];
  if (std::isfinite(x))
    std::snprintf(buf, sizeof(buf), "%8.2f mm", x);
  else
    std::snprintf(buf, sizeof(buf), "%8s   ", "-");
  return buf;
}

struct FrameRow {
  std::string name;  // "scan" or the recorded frame's index
  int64_t sensor_frame = -1;
  TrackFrameResult result;
  TruthError truth;
  TruthError played;  // the frame as played: stabilised, head track and expression smoothed, re-posed
};

nlohmann::ordered_json row_json(const FrameRow& r) {
  return {{"frame", r.name},
          {"sensor_frame", r.sensor_frame >= 0 ? nlohmann::ordered_json(r.sensor_frame) : nullptr},
          {"status", r.result.ok ? "ok" : "failed"},
          {"rms_mm", r.result.rms_mm},
          {"inlier_fraction", r.result.inlier_fraction},
          {"iterations", r.result.iterations},
          {"seconds", r.result.seconds},
          {"truth_rms_mm", number_or_null(r.truth.tracked_rms_mm)},
          {"played_truth_rms_mm", number_or_null(r.played.tracked_rms_mm)},
          {"best_rigid_rms_mm", number_or_null(r.truth.best_rigid_rms_mm)},
          {"visible_vertices", r.truth.visible},
          {"start", r.result.start},
          {"message", r.result.message}};
}

void write_bytes(const std::string& path, const std::string& bytes) {
  Status st = write_file_atomically(path, [&](std::ostream& o) {
    o.write(bytes.data(), std::streamsize(bytes.size()));
    return Status::Ok();
  });
  if (!st) throw UsageError(st.error().message);
}

template <typename A>
bool same_matrix(const A& a, const A& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && a == b;
}

bool same_compressed(const CompressedAnimation& a, const CompressedAnimation& b) {
  return same_matrix(a.pca.mean, b.pca.mean) && same_matrix(a.pca.basis, b.pca.basis) &&
         same_matrix(a.pca.coeffs, b.pca.coeffs) && same_matrix(a.topology.F, b.topology.F) &&
         same_matrix(a.topology.UV, b.topology.UV) && same_matrix(a.topology.FUV, b.topology.FUV) &&
         a.fps == b.fps;
}

}  // namespace

std::string sample_data_dir() {
  if (const char* env = std::getenv("MESHREEL_DATA_DIR")) return env;
  return std::string(MESHREEL_SOURCE_DIR) + "/data";
}

int cmd_demo(const Argv& argv) {
  Args args(argv, {"out", "data", "frames", "method"}, {"help"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const std::string data = args.get("data").value_or(sample_data_dir());
  const fs::path out = args.get("out").value_or("meshreel-demo");
  const int max_frames = args.get_int("frames", std::numeric_limits<int>::max());
  if (max_frames < 1) throw UsageError("--frames must be at least 1");
  const std::string sample = data + "/ict-face/ict_neutral.obj";
  const std::string recording = data + "/ict-face/ict_face_expressions.oni";
  const std::string sensor_spec = data + "/ict-face/ict_face_sensor.vsensor";
  const fs::path scan_path = out / "ict_face_scan.ply", anim_path = out / "demo.3ba",
                 glb_path = out / "demo.glb", report_path = out / "report.json";
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw UsageError("cannot create output folder " + out.string() + ": " + ec.message());

  ProgressBar bar("demo");
  const auto t0 = std::chrono::steady_clock::now();

  // 1. The base model and the recording, and the static scan from its still frames.
  bar.update(0.0, "import base model");
  auto imported = read_mesh(sample);
  if (!imported) throw UsageError(imported.error().message);
  const Mesh& base = imported->mesh;
  if (base.num_vertices() < 4 || base.F.rows() == 0) throw UsageError(sample + ": not a triangle mesh");
  const double t_import = seconds_since(t0);

  bar.update(0.01, "read recording");
  const auto tc = std::chrono::steady_clock::now();
  auto src = capture::open_oni_file(recording);
  if (!src) throw UsageError(src.error().message);
  const capture::SourceInfo info = (*src)->info();
  std::vector<DepthFrame> recorded;
  while (true) {
    auto f = (*src)->next_frame(5000);
    if (!f) throw UsageError(f.error().message);
    if (!f->has_value()) break;
    recorded.push_back(std::move(**f));
  }
  (*src)->close();
  if (recorded.size() <= size_t(kStillFrames))
    throw UsageError(recording + ": holds " + std::to_string(recorded.size()) +
                     " frames, the demo needs more than " + std::to_string(kStillFrames));
  FrameListSource still(info, recorded, kStillFrames);
  const size_t tracked = std::min(recorded.size(), static_cast<size_t>(max_frames));
  capture::StaticScanParams sp;
  sp.frames = kStillFrames;
  sp.max_depth_mm = kMaxDepthMm;
  sp.mesh = capture::ScanMesh::Grid;
  auto scan = capture::static_scan(still, sp);
  if (!scan) throw UsageError(recording + ": static scan: " + scan.error().message);
  if (scan->points < 1000 || scan->mesh.F.rows() < 1000)
    throw UsageError(recording + ": the static scan holds only " + std::to_string(scan->points) + " points");
  {
    // Written in the view frame, as the workbench shows captures and as glTF expects (y up).
    Mesh shown = scan->mesh;
    shown.V = transform_points(shown.V, kViewFromCamera);
    if (shown.N.rows() == shown.V.rows()) shown.N = transform_points(shown.N, kViewFromCamera);
    if (Status st = write_mesh(scan_path.string(), shown); !st) throw UsageError(st.error().message);
  }
  const double t_capture = seconds_since(tc);

  // The truth behind the recording, from the sensor spec that rendered it (needs the ICT expressions).
  bar.update(0.03, "ground truth");
  const auto tg = std::chrono::steady_clock::now();
  const GroundTruth truth = ground_truth(sensor_spec, recorded, tracked, base.num_vertices());
  const double t_truth = seconds_since(tg);

  // 2. Tracking: the first call registers onto the clean static scan (automatic start orientation, rigid ICP,
  // then the graph's full stiffness schedule); every recorded frame after it starts from the last good one.
  // Every frame is tracked, with the Tracker's defaults but one: the graph's node spacing. At the default 18
  // mm the recording took 78-97 s to track on the 2-core development machine, most of it in the sparse
  // factorisation, whose size follows the node count; at 25 mm it takes 34-39 s, and the error against the
  // truth is about the same (3.88 against 3.75 mm mean over the first 16 frames).
  TrackParams tp;
  tp.plan.method = method_option(args, RegisterMethod::Graph);
  tp.plan.start.kind = StartKind::Automatic;
  tp.plan.graph.node_spacing_mm = kNodeSpacingMm;
  Tracker tracker(base, tp);
  const auto tt = std::chrono::steady_clock::now();
  auto scan_target = make_target(scan->mesh);
  if (!scan_target) throw UsageError(scan_path.string() + ": " + scan_target.error().message);
  {
    // The static scan's noise model, so the graph's evidence test runs on the first call as it does on the
    // frames (a mesh target gets none of its own): the sensor's axial sigma at each point's depth over the
    // square root of the frames averaged. Without it the graph was free on the scan and landed 1.08 mm from
    // the truth (the rigid stage 0.39); with it 0.42 (docs/registration.md).
    scan_target->raw_P = scan_target->cloud.P;
    scan_target->noise_var_mm2.resize(size_t(scan_target->cloud.P.rows()));
    for (Eigen::Index i = 0; i < scan_target->cloud.P.rows(); ++i) {
      const double s = kinect_axial_sigma_mm(scan_target->cloud.P(i, 2));
      scan_target->noise_var_mm2[size_t(i)] = float(s * s / kStillFrames);
    }
  }
  constexpr double kTrackFrom = 0.04, kTrackTo = 0.90;
  const double per_call = (kTrackTo - kTrackFrom) / double(tracked + 1);
  auto progress_for = [&](size_t call, const std::string& what) -> ProgressFn {
    const double a = kTrackFrom + per_call * double(call);
    return
        [&bar, a, per_call, what](double f, std::string_view) { return bar.update(a + per_call * f, what); };
  };
  FrameRow scan_row;
  scan_row.name = "scan";
  scan_row.result = tracker.track(*scan_target, progress_for(0, "track: static scan"));
  if (!scan_row.result.ok)
    throw UsageError(scan_path.string() +
                     ": the base model did not register onto the static scan: " + scan_row.result.message);
  scan_row.truth = truth_error(scan_row.result.V, base.V, truth.still);
  // The rigid stage alone against the truth: below a millimetre when the camera frame of the back-projected
  // depth and the truth's agree (hundreds when they do not).
  const TruthError rigid_only =
      truth_error(transform_points(base.V, scan_row.result.state.T_rest), base.V, truth.still);

  std::vector<FrameRow> rows(tracked);
  Animation anim;
  anim.topology = base;
  anim.topology.N.resize(0, 3);
  anim.fps = info.fps;
  BackProjectParams bp;
  bp.max_depth_mm = kMaxDepthMm;
  int failed = 0;
  MatrixX3f last = scan_row.result.V;
  for (size_t k = 0; k < rows.size(); ++k) {
    FrameRow& row = rows[k];
    row.name = std::to_string(k);
    // Back-projected into the camera frame (the truth's frame too); MLS denoising by TargetParams' default.
    // The recording's registered colour comes with it: the graph's texture term.
    auto target = make_depth_target(recorded[k], bp);
    if (!target) throw UsageError(recording + ": frame " + row.name + ": " + target.error().message);
    row.result = tracker.track(*target, progress_for(k + 1, "track: frame " + row.name));
    if (!row.result.ok) ++failed;
    // A failed frame keeps the last good shape in the animation (the tracker goes on from it too).
    if (row.result.ok && row.result.V.rows() == base.V.rows()) last = row.result.V;
    anim.frames.push_back(transform_points(last, kViewFromCamera));  // the truth is measured in the camera frame
    if (truth.available) {
      row.sensor_frame = truth.sensor_frame[k];
      row.truth = truth_error(row.result.V, base.V, truth.frames[k]);
    }
  }
  std::string played_note;
  // As played: what `meshreel track` and the Register tab make of the tracked frames by default (the head's
  // pose split off, the head track and the expression smoothed over the take, each frame re-posed), against
  // the same truth.
  if (truth.available && rows.size() > 2) {
    std::vector<MatrixX3f> seen;
    std::vector<uint8_t> valid;
    for (const FrameRow& r : rows) {
      seen.push_back(r.result.ok && r.result.V.rows() == base.V.rows() ? r.result.V : seen.empty() ? base.V : seen.back());
      valid.push_back(r.result.ok ? 1 : 0);
    }
    auto st = stabilize_take(base.V, seen);
    if (!st) throw UsageError(recording + ": " + st.error().message);
    const Eigen::Vector3d centre = base.V.cast<double>().colwise().mean().transpose();
    auto head = smooth_head_track(st->T_frame_model, centre, {}, valid);
    if (!head) throw UsageError(recording + ": " + head.error().message);
    auto face = smooth_expression(st->frames, {}, valid);
    if (!face) throw UsageError(recording + ": " + face.error().message);
    char note[96];
    std::snprintf(note, sizeof note, "the head track smoothed at sigma %.1f frames, the expression at %.1f",
                  head->sigma_frames, face->sigma_frames);
    played_note = note;
    for (size_t k = 0; k < rows.size(); ++k)
      rows[k].played = truth_error(transform_points(face->frames[k], head->T_frame_model[k]), base.V, truth.frames[k]);
  }
  const double t_track = seconds_since(tt);

  // 3. Compression (v1) and the check that the file reads back as the encoder decoded it.
  bar.update(kTrackTo, "compress");
  const auto tz = std::chrono::steady_clock::now();
  CodecV1Params vp;
  vp.max_error_mm = kMaxErrorMm;
  auto enc = encode_v1(
      anim, vp, [&](double f, std::string_view) { return bar.update(kTrackTo + 0.08 * f, "compress"); });
  if (!enc) throw UsageError(anim_path.string() + ": " + enc.error().message);
  write_bytes(anim_path.string(), enc->bytes);
  auto back = read_3ba(anim_path.string());
  if (!back) throw UsageError(back.error().message);
  const bool read_back_identical = same_compressed(*back, enc->decoded);
  if (!read_back_identical)
    throw UsageError(anim_path.string() + ": reads back differently from what was encoded");
  const double t_compress = seconds_since(tz);

  // 4. glTF export of the file as read back.
  bar.update(0.98, "export glTF");
  const auto te = std::chrono::steady_clock::now();
  auto glb = export_glb(*back);
  if (!glb) throw UsageError(glb_path.string() + ": " + glb.error().message);
  write_bytes(glb_path.string(), glb->bytes);
  const double t_export = seconds_since(te);
  bar.update(1.0, "done");
  bar.finish();

  // 5. What each stage did, the per-frame table and the report. Nothing is printed before (a failure is one
  // line on stderr).
  const double t_total = seconds_since(t0);
  std::printf("MeshReel demo (headless)\n  base model  %s\n  recording   %s\n  output      %s\n\n",
              sample.c_str(), recording.c_str(), out.string().c_str());
  std::printf("1. import   %s: %lld vertices, %lld triangles, unit %s (%.2f s)\n", sample.c_str(),
              static_cast<long long>(base.num_vertices()), static_cast<long long>(base.F.rows()),
              unit_name(imported->file_unit), t_import);
  std::printf(
      "2. capture  %s, %.0f fps, fx=%.1f: %zu frames; the first %d combined per pixel into %s, %lld points, "
      "%lld triangles (%.2f s)\n",
      info.description.c_str(), info.fps, info.intrinsics.fx, recorded.size(), kStillFrames,
      scan_path.string().c_str(), static_cast<long long>(scan->points),
      static_cast<long long>(scan->mesh.F.rows()), t_capture);
  if (truth.available)
    std::printf("   truth    %s: %s (%.2f s)\n", sensor_spec.c_str(), truth.note.c_str(), t_truth);
  else
    std::printf("   truth    skipped, so the truth columns show '-': %s\n", truth.note.c_str());
  if (tp.plan.method == RegisterMethod::Graph)
    std::printf("3. track    deformation graph (node spacing %.0f mm), ", tp.plan.graph.node_spacing_mm);
  else
    std::printf("3. track    %s, ", method_name(tp.plan.method));
  std::printf("the static scan and then %zu recorded frames: %d failed (%.2f s)\n", tracked, failed, t_track);
  std::printf("   scan     %s\n", scan_row.result.start.c_str());
  if (truth.available)
    std::printf(
        "   scan     against the truth: the rigid stage alone %.2f mm, the graph %.2f mm, the best "
        "rigid fit %.2f mm\n",
        rigid_only.tracked_rms_mm, scan_row.truth.tracked_rms_mm, scan_row.truth.best_rigid_rms_mm);
  std::printf(
      "\n   frame  sensor  status      RMS fit  inliers  truth error    as played   best rigid   (mm; the truth over "
      "the vertices the camera sees)\n");
  double sum_tracked = 0, sum_rigid = 0, sum_played = 0;
  int n_truth = 0;
  // The static scan combines the still frames: their sensor frames, where known.
  std::string still_sensor_frames = "-";
  if (truth.available && truth.sensor_frame.size() >= size_t(kStillFrames) &&
      truth.sensor_frame.front() >= 0 && truth.sensor_frame[kStillFrames - 1] >= 0)
    still_sensor_frames = std::to_string(truth.sensor_frame.front()) + "-" +
                          std::to_string(truth.sensor_frame[kStillFrames - 1]);
  const nlohmann::ordered_json still_sensor_json =
      still_sensor_frames == "-"
          ? nlohmann::ordered_json(nullptr)
          : nlohmann::ordered_json{truth.sensor_frame.front(), truth.sensor_frame[kStillFrames - 1]};
  auto print_row = [&](const FrameRow& r) {
    std::string sensor = r.sensor_frame >= 0 ? std::to_string(r.sensor_frame) : "-";
    if (&r == &scan_row) sensor = still_sensor_frames;
    std::printf("   %5s  %6s  %-6s  %s  %6.0f%%  %s  %s  %s\n", r.name.c_str(), sensor.c_str(),
                r.result.ok ? "ok" : "FAILED", mm_cell(r.result.rms_mm).c_str(),
                100.0 * r.result.inlier_fraction, mm_cell(r.truth.tracked_rms_mm).c_str(),
                mm_cell(r.played.tracked_rms_mm).c_str(), mm_cell(r.truth.best_rigid_rms_mm).c_str());
  };
  print_row(scan_row);
  nlohmann::ordered_json frames_json = nlohmann::ordered_json::array();
  for (const FrameRow& r : rows) {
    print_row(r);
    frames_json.push_back(row_json(r));
    if (std::isfinite(r.truth.tracked_rms_mm) && std::isfinite(r.truth.best_rigid_rms_mm)) {
      sum_tracked += r.truth.tracked_rms_mm;
      sum_rigid += r.truth.best_rigid_rms_mm;
      sum_played += std::isfinite(r.played.tracked_rms_mm) ? r.played.tracked_rms_mm : kNaN;
      ++n_truth;
    }
  }
  const double mean_tracked = n_truth ? sum_tracked / n_truth : kNaN,
               mean_rigid = n_truth ? sum_rigid / n_truth : kNaN, mean_played = n_truth ? sum_played / n_truth : kNaN;
  if (n_truth > 0)
    std::printf("   %5s  %6s  %-6s  %11s  %7s  %s  %s  %s   (over %d frames)\n", "mean", "", "", "", "",
                mm_cell(mean_tracked).c_str(), mm_cell(mean_played).c_str(), mm_cell(mean_rigid).c_str(), n_truth);
  if (!played_note.empty()) std::printf("   as played: %s\n", played_note.c_str());
  const double bpfv = 8.0 * double(enc->bytes.size()) / double(anim.num_frames() * anim.num_vertices());
  std::printf(
      "\n4. compress %s: %d components, %zu bytes (%.3f bpfv, %.0fx smaller than float32 frames), max error "
      "%.3f mm, RMS %.3f mm; read back identical (%.2f s)\n",
      anim_path.string().c_str(), enc->components, enc->bytes.size(), bpfv, 96.0 / bpfv, enc->error.max_mm,
      enc->error.rms_mm, t_compress);
  std::printf("5. export   %s: %lld vertices after the seam split, %d morph targets, %zu bytes (%.2f s)\n",
              glb_path.string().c_str(), static_cast<long long>(glb->vertices), glb->morph_targets,
              glb->bytes.size(), t_export);

  nlohmann::ordered_json report = {
      {"base_model", {{"path", sample}, {"vertices", base.num_vertices()}, {"triangles", base.F.rows()}}},
      {"recording",
       {{"path", recording},
        {"frames", recorded.size()},
        {"fps", info.fps},
        {"width", info.intrinsics.width},
        {"height", info.intrinsics.height}}},
      {"static_scan",
       {{"path", scan_path.string()},
        {"frames", scan->frames_read},
        {"points", scan->points},
        {"triangles", scan->mesh.F.rows()},
        {"sensor_frames", still_sensor_json}}},
      {"ground_truth",
       {{"available", truth.available},
        {"note", truth.note},
        {"rigid_stage_rms_mm", number_or_null(rigid_only.tracked_rms_mm)},
        {"mean_truth_rms_mm", number_or_null(mean_tracked)},
        {"mean_played_truth_rms_mm", number_or_null(mean_played)},
        {"played", played_note},
        {"mean_best_rigid_rms_mm", number_or_null(mean_rigid)},
        {"frames_measured", n_truth}}},
      {"tracking",
       {{"method", method_name(tp.plan.method)},
        {"node_spacing_mm", tp.plan.graph.node_spacing_mm},
        {"frames", tracked},
        {"frames_ok", int(tracked) - failed},
        {"frames_failed", failed},
        {"T_scan_model_mm", matrix_json(scan_row.result.state.T_rest)},  // camera frame
        {"files_frame", "view: the camera frame turned 180 degrees about x (y up), as the workbench shows captures"},
        {"seconds", t_track}}},
      {"scan_registration", row_json(scan_row)},
      {"frames", frames_json},
      {"compression",
       {{"path", anim_path.string()},
        {"format", "v1"},
        {"max_error_bound_mm", kMaxErrorMm},
        {"components", enc->components},
        {"bytes", enc->bytes.size()},
        {"bpfv", bpfv},
        {"rms_mm", enc->error.rms_mm},
        {"max_mm", enc->error.max_mm},
        {"kg_percent", enc->error.kg_percent},
        {"bound_met", enc->bound_met},
        {"read_back_identical", read_back_identical}}},
      {"gltf",
       {{"path", glb_path.string()},
        {"bytes", glb->bytes.size()},
        {"vertices", glb->vertices},
        {"morph_targets", glb->morph_targets}}},
      {"seconds",
       {{"import", t_import},
        {"capture", t_capture},
        {"ground_truth", t_truth},
        {"track", t_track},
        {"compress", t_compress},
        {"export", t_export},
        {"total", t_total}}}};
  write_report(report_path.string(), report);
  std::printf("6. report   %s\n\ndemo finished in %.2f s\n", report_path.string().c_str(), seconds_since(t0));
  // As `meshreel track`: 2 when the run went through but some frames missed their bounds.
  if (failed > 0) {
    std::fprintf(stderr, "meshreel demo: %s: %d of %d frames did not track (%s says why)\n", recording.c_str(), failed,
                 int(tracked), report_path.string().c_str());
    return 2;
  }
  return 0;
}

}  // namespace meshreel::cli
