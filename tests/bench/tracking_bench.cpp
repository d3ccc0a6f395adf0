// Tracking a whole take against ground truth (issue: tracking quality). The ICT face is driven by a real
// recorded performance (../shared/data/performances/llv-dao: ARKit weights and head rotation at 60 fps,
// arkit_performance.h) or by synthetic expression curves, moved by a head motion, rendered by the virtual
// Kinect (noise on) from 800 mm, and tracked frame by frame with the core Tracker, rigid and with the graph.
// Every frame is measured against the true vertex positions, beside the best possible rigid alignment of the
// neutral model (Kabsch onto the true visible vertices): the floor no rigid method can beat. Each take's
// tracked frames are then split into head pose and expression (head_stabilization.h), and the v1 file of
// the take is measured at a 0.5 mm bound with and without that split (issue 17).
//
//   tracking_bench [--take dao|moderate|strong|still|turn|sliding|all] [--frames N] [--stride S] [--methods rigid,graph]
//                  [--data DIR] [--set NAME=VALUE ...]
// `all` is dao, moderate, strong and still; `turn` (300 frames, the head turning +-30 deg) is left out of it
// because it alone takes about as long as all of them together (5-10 minutes, the graph at ~1 s a frame), so
// it runs only when named.
// `sliding` (issue 11): strong expressions one after another, each rising and falling; with --set color=1 the
// virtual colour camera renders each frame too and the graph's texture term is on; with --set single=1 every
// frame is registered on its own from the neutral model (a fresh Tracker each frame) instead of tracked.
// --set changes one parameter for experiments (names: see `knobs` below); stdout gets markdown tables,
// stderr one line per frame.
#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "meshreel/animation.h"
#include "meshreel/arkit_performance.h"
#include "meshreel/codec_v1.h"
#include "meshreel/compressed_animation.h"
#include "meshreel/depth_frame.h"
#include "meshreel/depth_mesh.h"
#include "meshreel/mesh.h"
#include "meshreel/head_stabilization.h"
#include "meshreel/ict_sequence.h"
#include "meshreel/kabsch.h"
#include "meshreel/register_pipeline.h"
#include "meshreel/registration_target.h"
#include "meshreel/virtual_color_camera.h"
#include "meshreel/virtual_depth_camera.h"

using namespace meshreel;

namespace {

constexpr double kPi = 3.14159265358979323846;

// One take: per frame, the ICT weights and the head's pose in the model frame (rotation about the head's
// centre, then a translation, mm).
struct TakeSpec {
  std::string name, description;
  double fps = 30;
  std::vector<std::vector<double>> weights;
  std::vector<Eigen::Matrix3d> R_head;
  std::vector<Eigen::Vector3d> t_head_mm;
};

Eigen::Matrix3d ypr(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()))
      .toRotationMatrix();
}

// The recorded performance: weights mapped onto ICT, the recorded head rotation about its median pose (the
// performer faced the phone; the virtual Kinect faces the head the same way) and a slow translation.
std::optional<TakeSpec> dao_take(const std::string& data, const IctFaceModel& model, int stride) {
  auto p = read_arkit_csv(data + "/performances/llv-dao/dao_frames.csv");
  if (!p) {
    std::fprintf(stderr, "%s\n", p.error().message.c_str());
    return std::nullopt;
  }
  auto d = arkit_to_ict(*p, model.shape_names);
  if (!d) {
    std::fprintf(stderr, "%s\n", d.error().message.c_str());
    return std::nullopt;
  }
  TakeSpec t;
  t.name = "dao";
  t.fps = p->fps / stride;
  Eigen::Vector3d median;
  for (int c = 0; c < 3; ++c) {
    std::vector<double> v(p->head_ypr_rad.col(c).data(), p->head_ypr_rad.col(c).data() + p->num_frames());
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    median[c] = v[v.size() / 2];
  }
  for (int64_t f = 0; f < p->num_frames(); f += stride) {
    t.weights.emplace_back(size_t(d->weights.cols()), 0.0);
    for (size_t k = 0; k < t.weights.back().size(); ++k) t.weights.back()[k] = d->weights(f, Eigen::Index(k));
    const Eigen::Vector3d a = p->head_ypr_rad.row(f).transpose() - median;
    // ARKit's yaw turns the face to the performer's left, pitch nods down, roll tilts: the ICT model looks
    // along +z with y up, so the same signs apply about y, x and z.
    t.R_head.push_back(ypr(a[0], a[1], a[2]));
    const double tau = double(f) / p->fps;
    t.t_head_mm.emplace_back(15 * std::sin(2 * kPi * tau / 3.0), 6 * std::sin(2 * kPi * tau / 2.2),
                             10 * std::sin(2 * kPi * tau / 2.7));
  }
  t.description = "the recorded performance (LLV dao, " + std::to_string(p->num_frames()) + " frames at 60 fps" +
                  (stride > 1 ? ", every " + std::to_string(stride) + "th" : "") +
                  ") with its head rotation and a slow translation (+-15, 6, 10 mm)";
  return t;
}

// `n` expressions rising and falling over `frames` frames: sin^2 bumps, each spanning `span` of the take,
// the k-th starting at k * `stagger`, peaks drawn in [peak_lo, peak_hi]; `description` names them.
struct ExpressionCurves {
  std::vector<std::vector<double>> weights;
  std::string description;
};

ExpressionCurves expression_bumps(const IctFaceModel& model, int frames, size_t n, double span, double stagger,
                                  double peak_lo, double peak_hi, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  // Expressions that move the visible face (not the pupils or the eyes' gaze).
  const char* pool[] = {"mouthSmile_L", "mouthSmile_R", "browInnerUp_L", "jawOpen",        "mouthPucker",
                        "cheekPuff_L",  "eyeBlink_L",   "mouthFrown_R",  "browDown_R",     "mouthStretch_L",
                        "mouthFunnel",  "noseSneer_L",  "cheekSquint_R", "mouthLowerDown_L"};
  std::vector<int> shapes;
  std::vector<double> peaks;
  while (shapes.size() < n) {
    const int s = model.shape_index(pool[size_t(u(rng) * std::size(pool)) % std::size(pool)]);
    if (s >= 0 && std::find(shapes.begin(), shapes.end(), s) == shapes.end()) {
      shapes.push_back(s);
      peaks.push_back(peak_lo + (peak_hi - peak_lo) * u(rng));
    }
  }
  ExpressionCurves e;
  for (size_t k = 0; k < n; ++k) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%s%s peak %.2f", k ? ", " : "", model.shape_names[size_t(shapes[k])].c_str(), peaks[k]);
    e.description += buf;
  }
  for (int f = 0; f < frames; ++f) {
    std::vector<double> w(model.deltas.size(), 0.0);
    const double x = double(f) / std::max(1, frames - 1);
    for (size_t k = 0; k < n; ++k) {
      const double s = (x - stagger * double(k)) / span;
      if (s > 0 && s < 1) w[size_t(shapes[k])] = peaks[k] * std::pow(std::sin(kPi * s), 2);
    }
    e.weights.push_back(std::move(w));
  }
  return e;
}

// Three expressions rising and falling (each bump spans 60% of the take, starting at 0, 20% and 40%) over
// the take, the head turning a few degrees.
TakeSpec synthetic_take(const IctFaceModel& model, const std::string& name, int frames, double peak_lo,
                        double peak_hi, double turn_deg, uint32_t seed) {
  TakeSpec t;
  t.name = name;
  t.fps = 30;
  ExpressionCurves e = expression_bumps(model, frames, 3, 0.6, 0.2, peak_lo, peak_hi, seed);
  t.weights = std::move(e.weights);
  t.description = std::to_string(frames) + " frames, " + e.description;
  char buf[64];
  std::snprintf(buf, sizeof buf, "; head turning +-%.0f deg", turn_deg);
  t.description += buf;
  for (int f = 0; f < frames; ++f) {
    const double x = double(f) / std::max(1, frames - 1);
    const double deg = kPi / 180 * turn_deg;
    t.R_head.push_back(ypr(deg * std::sin(2 * kPi * x), 0.5 * deg * std::sin(2 * kPi * x + 1.0), 0));
    t.t_head_mm.emplace_back(4 * std::sin(2 * kPi * x), 2 * std::sin(2 * kPi * x + 2), 3 * std::sin(2 * kPi * x + 4));
  }
  return t;
}

// Strong expressions that slide skin along the surface (issue 11): jawOpen, mouthLeft, mouthRight,
// mouthPucker, mouthFunnel, cheekPuff, jawForward and mouthSmile, one after another, each rising from
// neutral to its peak and back over `per_shape` frames, the head turning a few degrees.
TakeSpec sliding_take(const IctFaceModel& model, int per_shape) {
  TakeSpec t;
  t.name = "sliding";
  t.fps = 30;
  const std::vector<std::pair<std::vector<std::string>, double>> shapes = {
      {{"jawOpen"}, 0.7},      {{"mouthLeft"}, 0.9},   {{"mouthRight"}, 0.9},
      {{"mouthPucker"}, 0.8},  {{"mouthFunnel"}, 0.8}, {{"cheekPuff_L", "cheekPuff_R"}, 0.8},
      {{"jawForward"}, 0.8},   {{"mouthSmile_L", "mouthSmile_R"}, 0.8}};
  for (const auto& [names, peak] : shapes) {
    for (int f = 0; f < per_shape; ++f) {
      std::vector<double> w(model.deltas.size(), 0.0);
      const double x = double(f + 1) / double(per_shape + 1);
      for (const std::string& n : names)
        if (const int s = model.shape_index(n); s >= 0) w[size_t(s)] = peak * std::pow(std::sin(kPi * x), 2);
      t.weights.push_back(std::move(w));
    }
  }
  const int frames = int(t.weights.size());
  for (int f = 0; f < frames; ++f) {
    const double x = double(f) / std::max(1, frames - 1);
    const double deg = kPi / 180 * 5;
    t.R_head.push_back(ypr(deg * std::sin(2 * kPi * x), 0.5 * deg * std::sin(2 * kPi * x + 1.0), 0));
    t.t_head_mm.emplace_back(3 * std::sin(2 * kPi * x), 2 * std::sin(2 * kPi * x + 2), 2 * std::sin(2 * kPi * x + 4));
  }
  t.description = std::to_string(frames) + " frames: jawOpen 0.7, mouthLeft 0.9, mouthRight 0.9, mouthPucker 0.8, "
                  "mouthFunnel 0.8, cheekPuff 0.8, jawForward 0.8, mouthSmile 0.8, each rising and falling over " +
                  std::to_string(per_shape) + " frames; head turning +-5 deg";
  return t;
}

// The long turning take (issue 17): in the camera's frame a head turn this large is a motion the PCA can
// only spend components on, while stabilised frames keep the expression alone, so this is where the head
// track (HPOS) must pay for itself. 300 frames at 30 fps (10 s): yaw +-30 deg in two 5 s periods (at most
// 1.3 deg a frame), pitch +-5 deg and a drift of +-12, 5, 8 mm on other periods (so the motion is not one
// rotation about one axis), six expressions at moderate weight rising and falling in turn (each over 30% of
// the take). Motion and expressions are fixed per frame, so --frames N keeps the first N.
TakeSpec turn_take(const IctFaceModel& model) {
  constexpr int kFrames = 300;
  TakeSpec t;
  t.name = "turn";
  t.fps = 30;
  ExpressionCurves e = expression_bumps(model, kFrames, 6, 0.3, 0.14, 0.3, 0.45, 17);
  t.weights = std::move(e.weights);
  t.description = std::to_string(kFrames) + " frames at 30 fps, " + e.description +
                  "; head yawing +-30 deg (two 5 s periods), pitching +-5 deg, drifting +-12, 5, 8 mm";
  for (int f = 0; f < kFrames; ++f) {
    const double tau = double(f) / t.fps, deg = kPi / 180;
    t.R_head.push_back(ypr(30 * deg * std::sin(2 * kPi * tau / 5.0), 5 * deg * std::sin(2 * kPi * tau / 3.7 + 0.5), 0));
    t.t_head_mm.emplace_back(12 * std::sin(2 * kPi * tau / 6.1), 5 * std::sin(2 * kPi * tau / 4.4 + 1.0),
                             8 * std::sin(2 * kPi * tau / 7.3 + 2.0));
  }
  return t;
}

TakeSpec still_take(const IctFaceModel& model, int frames) {
  TakeSpec t;
  t.name = "still";
  t.description = std::to_string(frames) + " frames of the neutral face, the head still (only the noise changes)";
  for (int f = 0; f < frames; ++f) {
    t.weights.emplace_back(model.deltas.size(), 0.0);
    t.R_head.push_back(Eigen::Matrix3d::Identity());
    t.t_head_mm.push_back(Eigen::Vector3d::Zero());
  }
  return t;
}

// Regions of the face by what moves them: a vertex belongs to the region whose expressions move it the most
// (at full weight), when that is over 1 mm; "still" otherwise (forehead, nose, temples, the face's border).
const std::vector<std::pair<std::string, std::vector<std::string>>>& region_shapes() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> r = {
      {"mouth corners", {"mouthSmile", "mouthStretch", "mouthDimple", "mouthFrown"}},
      {"lips", {"mouthPucker", "mouthFunnel", "mouthRollLower", "mouthRollUpper", "mouthPress", "mouthUpperUp",
                "mouthLowerDown", "mouthClose", "mouthShrugUpper"}},
      {"chin", {"jawOpen", "jawLeft", "jawRight", "jawForward", "mouthShrugLower"}},
      {"cheeks", {"cheekPuff", "cheekSquint", "cheekRaiser", "noseSneer"}},
      {"eyes", {"eyeBlink", "eyeSquint", "eyeWide"}},
      {"brows", {"browDown", "browInnerUp", "browOuterUp"}},
  };
  return r;
}

std::vector<int> face_regions(const IctFaceModel& model, int nv) {
  const auto& rs = region_shapes();
  std::vector<int> region(size_t(nv), -1);
  std::vector<double> best(size_t(nv), 1.0);
  for (size_t r = 0; r < rs.size(); ++r) {
    for (size_t s = 0; s < model.shape_names.size(); ++s) {
      bool in = false;
      for (const std::string& prefix : rs[r].second) in = in || model.shape_names[s].rfind(prefix, 0) == 0;
      if (!in) continue;
      for (int i = 0; i < nv; ++i) {
        const double m = model.deltas[s].row(i).norm();
        if (m > best[size_t(i)]) best[size_t(i)] = m, region[size_t(i)] = int(r);
      }
    }
  }
  return region;
}

MatrixX3f apply(const Eigen::Matrix4d& T, const MatrixX3f& P) { return transform_points(P, T); }

struct FrameErrors {
  double vis_rms = 0, vis_p95 = 0, all_rms = 0;
  std::vector<double> region_sq;  // per region: sum of squared error over visible vertices
  std::vector<int> region_n;
};

FrameErrors errors(const MatrixX3f& V, const MatrixX3f& truth, const std::vector<uint8_t>& visible,
                   const std::vector<int>& region, int nregions) {
  FrameErrors e;
  e.region_sq.assign(size_t(nregions) + 1, 0.0);
  e.region_n.assign(size_t(nregions) + 1, 0);
  std::vector<double> ev;
  double sa = 0;
  const Eigen::Index n = truth.rows();
  for (Eigen::Index i = 0; i < n; ++i) {
    const double d2 = (V.row(i) - truth.row(i)).squaredNorm();
    sa += d2;
    if (!visible[size_t(i)]) continue;
    ev.push_back(std::sqrt(d2));
    const int r = region[size_t(i)] < 0 ? nregions : region[size_t(i)];
    e.region_sq[size_t(r)] += d2;
    e.region_n[size_t(r)] += 1;
  }
  e.all_rms = std::sqrt(sa / double(std::max<Eigen::Index>(1, n)));
  if (!ev.empty()) {
    double s = 0;
    for (double x : ev) s += x * x;
    e.vis_rms = std::sqrt(s / double(ev.size()));
    std::sort(ev.begin(), ev.end());
    e.vis_p95 = ev[size_t(0.95 * double(ev.size() - 1))];
  }
  return e;
}

// RMS over vertices and inner frames of x[t+1] - 2 x[t] + x[t-1] (mm per frame^2).
double jitter(const std::vector<MatrixX3f>& frames) {
  double s = 0;
  int64_t n = 0;
  for (size_t t = 1; t + 1 < frames.size(); ++t) {
    if (frames[t - 1].rows() == 0 || frames[t].rows() == 0 || frames[t + 1].rows() == 0) continue;
    s += (frames[t + 1] - 2 * frames[t] + frames[t - 1]).rowwise().squaredNorm().sum();
    n += frames[t].rows();
  }
  return n ? std::sqrt(s / double(n)) : 0.0;
}

// The same split by what the camera saw in the three frames of a second difference: all three, none (a part
// the camera does not see then) or some (a vertex crossing the silhouette), so that jitter of the unseen parts
// is told apart from noise-fitting.
std::array<double, 3> jitter_split(const std::vector<MatrixX3f>& frames, const std::vector<std::vector<uint8_t>>& visible) {
  double s[3] = {0, 0, 0};
  int64_t n[3] = {0, 0, 0};
  for (size_t t = 1; t + 1 < frames.size(); ++t) {
    if (frames[t - 1].rows() == 0 || frames[t].rows() == 0 || frames[t + 1].rows() == 0) continue;
    for (Eigen::Index i = 0; i < frames[t].rows(); ++i) {
      const int seen = int(visible[t - 1][size_t(i)] != 0) + int(visible[t][size_t(i)] != 0) + int(visible[t + 1][size_t(i)] != 0);
      const int k = seen == 3 ? 0 : seen == 0 ? 1 : 2;
      s[k] += (frames[t + 1].row(i) - 2 * frames[t].row(i) + frames[t - 1].row(i)).squaredNorm();
      ++n[k];
    }
  }
  std::array<double, 3> out{};
  for (int k = 0; k < 3; ++k) out[size_t(k)] = n[k] ? std::sqrt(s[k] / double(n[k])) : 0.0;
  return out;
}

struct Knobs {
  ExpressionSmoothParams expression_smooth;
  double smooth_sigma_frames = 0;  // > 0: a centred Gaussian over each vertex's trajectory after tracking
  // The product's head-track smoothing (0: off): each run also as played, its stabilised frames re-posed.
  double head_smooth_sigma_frames = HeadTrackSmoothParams{}.sigma_frames;
  // Colour (issue 11): the virtual colour camera renders the subject with data/ict-face/ict_albedo.png beside
  // each depth frame, under a light that swings by light_swing_deg over the take, and the target carries it.
  bool color = false;
  double light_swing_deg = 10.0;
  bool oracle = false;  // the texture term's aperture oracle: true correspondences, tensor-weighted
  // Each frame registered on its own from the neutral model (a fresh Tracker per frame: its first-frame path,
  // the start orientation search, rigid ICP, the graph's full schedule), as `meshreel register` does a scan.
  bool single = false;
  bool second_pass = false;  // the graph's second pass over the take (retrack_frame), after the forward pass
  // --flow-diag FILE: every texture constraint the graph makes, its target beside the oracle's truth (CSV),
  // and FILE.vertices: the graph's per-vertex visible RMS over the take.
  std::string flow_diag;
  VirtualColorCameraParams color_camera;  // its light, specular, blur and noise (intrinsics: the depth camera's)
  StabilizeParams stabilize;              // the head stabilisation table's
  TrackParams track;
  TargetParams target;
  VirtualDepthCameraParams camera;
  // The target as the workbench made a take in its store from a recording (before it read the recording
  // again): the grid mesh's points and normals as an unorganized cloud, not denoised.
  bool as_store_cloud = false;
};

// A depth frame's grid mesh as a point cloud with its normals (Knobs::as_store_cloud).
PointCloud grid_cloud(const OrganizedPointCloud& organized) {
  const Mesh m = grid_mesh(organized);
  PointCloud c;
  c.P = m.V;
  c.N = m.N.rows() == m.V.rows() ? m.N : vertex_normals(m.V, m.F);
  return c;
}

// --set NAME=VALUE: the parameters an experiment may change.
bool set_knob(Knobs& k, const std::string& spec) {
  const size_t eq = spec.find('=');
  if (eq == std::string::npos) return false;
  const std::string name = spec.substr(0, eq);
  const double v = std::atof(spec.c_str() + eq + 1);
  DeformationGraphParams& g = k.track.plan.graph;
  RigidIcpParams& r = k.track.plan.rigid;
  const std::map<std::string, std::function<void()>> knobs = {
      {"single", [&] { k.single = v != 0; }},
      {"graph.node_spacing_mm", [&] { g.node_spacing_mm = v; }},
      {"graph.w_fit", [&] { g.w_fit = v; }},
      {"graph.rigid_alternative_margin", [&] { g.rigid_alternative_margin = v; }},
      {"graph.w_point", [&] { g.w_point = v; }},
      {"graph.w_point_end", [&] { g.w_point_end = v; }},
      {"graph.w_plane", [&] { g.w_plane = v; }},
      {"graph.w_reverse", [&] { g.w_reverse = v; }},
      {"graph.w_conf", [&] { g.w_conf = v; }},
      {"graph.w_rigid_end", [&] { g.w_rigid_end = v; }},
      {"graph.w_smooth_end", [&] { g.w_smooth_end = v; }},
      {"graph.w_rigid_start", [&] { g.w_rigid_start = v; }},
      {"graph.w_smooth_start", [&] { g.w_smooth_start = v; }},
      {"graph.max_iterations", [&] { g.max_iterations = int(v); }},
      {"graph.prior_iterations", [&] { g.prior_iterations = int(v); }},
      {"graph.temporal_scale_mm", [&] { g.temporal_scale_mm = v; }},
      {"graph.iterations_per_stage", [&] { g.iterations_per_stage = int(v); }},
      {"graph.nodes_per_vertex", [&] { g.nodes_per_vertex = int(v); }},
      {"graph.evidence_z_start", [&] { g.evidence_z_start = v; }},
      {"graph.evidence_z_full", [&] { g.evidence_z_full = v; }},
      {"graph.texture_w", [&] { g.texture.w_texture = v; }},
      {"graph.texture_flow_sigma_px", [&] { g.texture.flow_sigma_px = v; }},
      {"graph.texture_gradient_noise", [&] { g.texture.gradient_noise = v; }},
      {"graph.texture_inset_mm", [&] { g.texture.inset_mm = v; }},
      {"graph.texture_floor", [&] { g.texture.normalise_floor = v; }},
      {"graph.texture_stride_px", [&] { g.texture.stride_px = int(v); }},
      {"graph.texture_fill_outside", [&] { g.texture.fill_outside = v != 0; }},
      {"graph.texture_flow_finest_scale", [&] { g.texture.flow_finest_scale = int(v); }},
      {"graph.texture_flow_finest_scale_stiff", [&] { g.texture.flow_finest_scale_stiff = int(v); }},
      {"color", [&] { k.color = v != 0; }},
      {"stabilize.scale_mm", [&] { k.stabilize.scale_mm = v; }},
      {"stabilize.iterations", [&] { k.stabilize.iterations = int(v); }},
      {"stabilize.fine_scale_mm", [&] { k.stabilize.fine_scale_mm = v; }},
      {"stabilize.min_fine_fraction", [&] { k.stabilize.min_fine_fraction = v; }},
      {"color.light_swing_deg", [&] { k.light_swing_deg = v; }},
      {"color.oracle", [&] { k.oracle = v != 0; }},
      {"color.specular", [&] { k.color_camera.specular = v; }},
      {"color.noise", [&] { k.color_camera.noise_sigma = v; }},
      {"color.blur_px", [&] { k.color_camera.blur_sigma_px = v; }},
      {"color.ambient", [&] { k.color_camera.ambient = v; }},
      {"color.light", [&] { k.color_camera.light_intensity = v; }},
      {"graph.adaptive_sigma", [&] { g.correspondence.adaptive_rejection_sigma = v; }},
      {"graph.max_dist_mm", [&] { g.correspondence.max_correspondence_dist_mm = v; }},
      {"graph.max_angle_deg", [&] { g.correspondence.max_normal_angle_deg = v; }},
      {"rigid.max_iterations", [&] { r.max_iterations = int(v); }},
      {"rigid.refine_on_measurements", [&] { k.track.plan.refine_on_measurements = v != 0; }},
      {"rigid.refit_huber_k", [&] { k.track.plan.measurement_refit.huber_k = v; }},
      {"rigid.refit_gate_sigma", [&] { k.track.plan.measurement_refit.gate_sigma = v; }},
      {"target.as_store_cloud", [&] { k.as_store_cloud = v != 0; }},
      {"rigid.refit_tolerance_mm", [&] { k.track.plan.measurement_refit.tolerance_mm = v; }},
      {"rigid.refit_max_iterations", [&] { k.track.plan.measurement_refit.max_iterations = int(v); }},
      {"rigid.adaptive_sigma", [&] { r.correspondence.adaptive_rejection_sigma = v; }},
      {"rigid.max_dist_mm", [&] { r.correspondence.max_correspondence_dist_mm = v; }},
      {"rigid.point_to_point", [&] { r.metric = v != 0 ? IcpMetric::PointToPoint : IcpMetric::PointToPlane; }},
      {"rigid.projective", [&] { r.correspondence.search = v != 0 ? CorrespondenceSearch::Projective : CorrespondenceSearch::KdTree; }},
      {"track.warm_rigid_iterations", [&] { k.track.warm_rigid_iterations = int(v); }},
      {"track.warm_stiffness_factor", [&] { k.track.warm_stiffness_factor = v; }},
      {"track.w_temporal", [&] { k.track.w_temporal = v; }},
      {"track.source_pose_candidate", [&] { k.track.source_pose_candidate = v != 0; }},
      {"track.rigid_when_nothing_moved", [&] { k.track.rigid_when_nothing_moved = v != 0; }},
      {"second_pass", [&] { k.second_pass = v != 0; }},
      {"track.second_pass_w_temporal", [&] { k.track.second_pass_w_temporal = v; }},
      {"target.denoise_auto_mm", [&] { k.target.denoise_radius_auto_mm = v; }},
      {"target.denoise_mm", [&] { k.target.denoise_radius_mm = v; }},
      {"camera.noise", [&] { k.camera.noise = v != 0; }},
      {"smooth_sigma_frames", [&] { k.smooth_sigma_frames = v; }},
      {"expression_kink_ratio", [&] { k.expression_smooth.kink_ratio = v; }},
      {"expression_smooth_sigma", [&] { k.expression_smooth.sigma_frames = v; }},

      {"head_smooth_sigma_frames", [&] { k.head_smooth_sigma_frames = v; }},
      {"camera.axial_sigma_base_mm", [&] { k.camera.axial_sigma_base_mm = v; }},
  };
  const auto it = knobs.find(name);
  if (it == knobs.end()) return false;
  it->second();
  return true;
}

struct MethodRun {
  std::string name;
  RegisterMethod method = RegisterMethod::Rigid;
  std::vector<FrameErrors> err;
  std::vector<MatrixX3f> V;
  std::vector<double> cpu;
  std::vector<Eigen::Matrix4d> pose;  // per frame: the tracker's own rigid pose (TrackState::T_pose)
  std::vector<std::optional<TrackState>> state;  // per frame, when it was ok (the second pass starts there)
  int failed = 0;
  // As the product plays a stabilised take: the stabilised frames re-posed by the smoothed head track
  // (smooth_head_track), when it is on.
  Expected<StabilizeResult> stabilised = Error{"not stabilised"};  // its frames split (once, for every table)
  std::vector<MatrixX3f> played;
  std::vector<FrameErrors> played_err;
  std::vector<Eigen::Matrix4d> smoothed_poses;
  std::vector<MatrixX3f> stabilised_raw;  // the stabilised frames before the expression was smoothed
  std::string smoothing;                  // the widths the automatic smoothing chose, for the tables
};

constexpr double kSizeBoundMm = 0.5;

struct V1Size {
  int components = 0;
  uint64_t bytes = 0;
  double max_mm = 0;
  bool met = true;
  double seconds = 0;
  CodecV1Sizes sizes;
  std::string error;  // non-empty: not encoded
};

// The v1 file of `frames` (the topology's triangles) bounded at kSizeBoundMm. With head poses the file holds
// them too, and the error is taken after moving each decoded frame by its pose, against `seen`.
V1Size v1_size(const Mesh& topology, const std::vector<MatrixX3f>& frames, const std::vector<Eigen::Matrix4d>& poses,
               const std::vector<MatrixX3f>& seen, double fps) {
  Animation a;
  a.topology = topology;
  a.frames = frames;
  a.fps = fps;
  a.head_poses = poses;
  CodecV1Params p;
  p.max_error_mm = kSizeBoundMm;
  auto r = encode_v1(a, p);
  V1Size z;
  if (!r) {
    z.error = r.error().message;
    return z;
  }
  z.components = r->components;
  z.bytes = r->bytes.size();
  z.seconds = r->seconds;
  z.sizes = r->sizes;
  const Animation d = decode_animation(r->decoded);
  for (size_t f = 0; f < seen.size(); ++f) {
    const MatrixX3f P = poses.empty() ? d.frames[f] : transform_points(d.frames[f], d.head_poses[f]);
    z.max_mm = std::max(z.max_mm, double((P - seen[f]).rowwise().norm().maxCoeff()));
  }
  // The codec's own check, in the frames it was given: moving them back by float64 poses adds only float
  // rounding (~1e-4 mm), which must not be reported as a missed bound.
  z.met = r->bound_met;
  return z;
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

int run_take(const TakeSpec& take, const IctFaceModel& model, const Knobs& knobs,
             const std::vector<RegisterMethod>& methods) {
  // Subject: the face, the head and neck and the eyeballs (what a depth camera sees); the base model
  // tracked onto it is the face part alone, as a face scan from photogrammetry would be.
  std::vector<Eigen::Vector3i> tris;
  auto rendered = [](int v) { return v <= 11247 || (v >= 21451 && v <= 24590); };
  for (Eigen::Index f = 0; f < model.neutral.F.rows(); ++f) {
    const Eigen::Vector3i t = model.neutral.F.row(f).transpose();
    if (rendered(t[0]) && rendered(t[1]) && rendered(t[2])) tris.push_back(t);
  }
  MatrixX3i F_subject(Eigen::Index(tris.size()), 3);
  for (size_t i = 0; i < tris.size(); ++i) F_subject.row(Eigen::Index(i)) = tris[i].transpose();
  Mesh source = ict_face_part(model.neutral);
  Mesh subject;  // what the colour camera sees: the rendered parts, textured
  AlbedoSource albedo;
  if (knobs.color) {
    const std::string tex = std::string(MESHREEL_SOURCE_DIR) + "/data/ict-face/ict_albedo.png";
    source.material.texture_path = tex;
    auto a = load_albedo(source);
    if (!a || a->texture.empty() || !source.has_uvs()) {
      std::fprintf(stderr, "colour: %s\n", a ? "the ICT model has no UVs" : a.error().message.c_str());
      return 1;
    }
    albedo = std::move(*a);
    subject = model.neutral;
    subject.F = F_subject;
    if (model.neutral.has_uvs()) {
      std::vector<Eigen::Vector3i> fuv;
      for (Eigen::Index f = 0; f < model.neutral.F.rows(); ++f) {
        const Eigen::Vector3i t = model.neutral.F.row(f).transpose();
        if (rendered(t[0]) && rendered(t[1]) && rendered(t[2])) fuv.push_back(model.neutral.FUV.row(f).transpose());
      }
      subject.FUV.resize(Eigen::Index(fuv.size()), 3);
      for (size_t i = 0; i < fuv.size(); ++i) subject.FUV.row(Eigen::Index(i)) = fuv[i].transpose();
    }
  }
  const int nv = int(source.V.rows());
  const std::vector<int> region = face_regions(model, nv);
  const int nregions = int(region_shapes().size());
  const Eigen::Vector3d centre = source.V.cast<double>().colwise().mean().transpose();

  std::vector<MethodRun> runs;
  for (RegisterMethod m : methods) {
    MethodRun r;
    r.name = method_name(m);
    r.method = m;
    runs.push_back(std::move(r));
  }
  MethodRun best;
  best.name = "best rigid (Kabsch onto the truth)";
  // The aperture oracle's truth for the frame being tracked: the source's true positions and the camera.
  struct OracleFrame {
    MatrixX3f truth;
    std::vector<float> z_buffer;
    CameraIntrinsics K;
    int frame = 0, call = 0;
  };
  auto oracle_frame = std::make_shared<OracleFrame>();
  const MatrixX3i Fs = source.F;
  const auto truth_at = [oracle_frame, Fs](int32_t f, const Eigen::Vector2f& b) -> std::optional<Eigen::Vector2d> {
    const OracleFrame& o = *oracle_frame;
    const Eigen::Vector3d p = double(1 - b.x() - b.y()) * o.truth.row(Fs(f, 0)).cast<double>().transpose() +
                              double(b.x()) * o.truth.row(Fs(f, 1)).cast<double>().transpose() +
                              double(b.y()) * o.truth.row(Fs(f, 2)).cast<double>().transpose();
    const double u = o.K.fx * p.x() / p.z() + o.K.cx, v = o.K.fy * p.y() / p.z() + o.K.cy;
    const int ui = int(std::lround(u)), vi = int(std::lround(v));
    if (ui < 0 || vi < 0 || ui >= o.K.width || vi >= o.K.height) return std::nullopt;
    const float z = o.z_buffer[size_t(vi) * size_t(o.K.width) + size_t(ui)];
    if (!(z > 0) || p.z() > z + 3.0) return std::nullopt;  // occluded where it truly is
    return Eigen::Vector2d(u, v);
  };
  std::shared_ptr<FILE> diag;
  if (!knobs.flow_diag.empty()) {
    diag.reset(std::fopen(knobs.flow_diag.c_str(), "w"), [](FILE* f) { if (f) std::fclose(f); });
    if (diag) std::fprintf(diag.get(), "frame,call,vertex,region,w_trace,w_min,u,v,tu,tv,ou,ov,border\n");
  }
  std::vector<Tracker> trackers;
  std::vector<TrackParams> track_params;
  for (const MethodRun& r : runs) {
    TrackParams tp = knobs.track;
    tp.plan.method = r.method;
    if (knobs.oracle) tp.plan.graph.texture.oracle = truth_at;
    if (diag && r.method == RegisterMethod::Graph) {
      const double w = std::max(1e-12, tp.plan.graph.texture.w_texture);
      tp.plan.graph.texture.inspect = [oracle_frame, truth_at, diag, region, w](const TextureTermResult& tr) {
        OracleFrame& o = *oracle_frame;
        for (const TextureConstraint& c : tr.constraints) {
          const auto t = truth_at(c.triangle, c.bary);
          const Eigen::Matrix2d Wn = c.weight / w;
          const double wmin = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(Wn).eigenvalues()(0);
          std::fprintf(diag.get(), "%d,%d,%d,%d,%.4f,%.4f,%.2f,%.2f,%.3f,%.3f,%.3f,%.3f,%.1f\n", o.frame, o.call, c.vertex,
                       region[size_t(c.vertex)], Wn.trace(), wmin, c.source_px.x(), c.source_px.y(), c.target_px.x(),
                       c.target_px.y(), t ? t->x() : std::nan(""), t ? t->y() : std::nan(""), c.border_px);
        }
        ++o.call;
      };
    }
    trackers.emplace_back(source, tp);
    track_params.push_back(tp);
  }
  std::vector<MatrixX3f> truth_frames, truth_model_frames;
  std::vector<RegistrationTarget> targets;  // kept for the second pass
  std::vector<Eigen::Matrix4d> truth_poses;
  std::vector<std::vector<uint8_t>> visible_frames;
  const int frames = int(take.weights.size());
  double target_cpu = 0;  // back-projection, denoising and its noise estimate, every frame (shared by the methods)
  for (int f = 0; f < frames; ++f) {
    // Model frame: the expression, the head's motion about its centre; camera: the face seen from 800 mm.
    const MatrixX3f X = model.pose(take.weights[size_t(f)]);
    Eigen::Matrix4d head = Eigen::Matrix4d::Identity();
    head.topLeftCorner<3, 3>() = take.R_head[size_t(f)];
    head.topRightCorner<3, 1>() = centre - take.R_head[size_t(f)] * centre + take.t_head_mm[size_t(f)];
    Eigen::Matrix4d cam = Eigen::Matrix4d::Identity();
    cam.topLeftCorner<3, 3>() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
    cam.topRightCorner<3, 1>() = Eigen::Vector3d(0, 0, 800) - cam.topLeftCorner<3, 3>() * centre;
    const Eigen::Matrix4d T_cam_model = cam * head;
    VirtualDepthCameraParams cp = knobs.camera;
    cp.seed = 1000 + uint64_t(f);
    const VirtualDepthResult scan = render_depth(X, F_subject, Eigen::Isometry3d(T_cam_model), cp);
    const std::clock_t ct0 = std::clock();
    const OrganizedPointCloud organized = back_project(scan.frame);
    auto target = knobs.as_store_cloud ? make_target(grid_cloud(organized), TargetParams{.denoise_radius_mm = 0.0})
                                       : make_target(organized, knobs.target);
    target_cpu += double(std::clock() - ct0) / CLOCKS_PER_SEC;
    if (target && knobs.color) {
      VirtualColorCameraParams cc = knobs.color_camera;
      cc.intrinsics = cp.intrinsics;
      cc.seed = 5000 + uint64_t(f);
      const double swing = kPi / 180 * knobs.light_swing_deg * std::sin(2 * kPi * double(f) / std::max(1, frames - 1));
      cc.light_direction_camera = Eigen::AngleAxisd(swing, Eigen::Vector3d::UnitY()) * cc.light_direction_camera;
      target->color = render_color(subject, albedo, X, Eigen::Isometry3d(T_cam_model), cc).image;
    }
    if (!target) {
      std::fprintf(stderr, "%s frame %d: %s\n", take.name.c_str(), f, target.error().message.c_str());
      return 1;
    }
    const MatrixX3f truth = apply(T_cam_model, MatrixX3f(X.topRows(nv)));
    oracle_frame->truth = truth;
    oracle_frame->z_buffer = scan.true_depth_mm;
    oracle_frame->K = cp.intrinsics;
    oracle_frame->frame = f;
    oracle_frame->call = 0;
    truth_frames.push_back(truth);
    truth_model_frames.push_back(X.topRows(nv));
    if (knobs.second_pass) targets.push_back(*target);
    truth_poses.push_back(T_cam_model);
    const std::vector<uint8_t> visible(scan.vertex_visible.begin(), scan.vertex_visible.begin() + nv);
    visible_frames.push_back(visible);
    // The floor: the neutral model rigidly fitted to the true visible positions.
    {
      std::vector<int> idx;
      for (int i = 0; i < nv; ++i)
        if (visible[size_t(i)]) idx.push_back(i);
      MatrixX3d S(Eigen::Index(idx.size()), 3), T(Eigen::Index(idx.size()), 3);
      for (size_t k = 0; k < idx.size(); ++k) {
        S.row(Eigen::Index(k)) = source.V.row(idx[k]).cast<double>();
        T.row(Eigen::Index(k)) = truth.row(idx[k]).cast<double>();
      }
      const RigidFit fit = fit_rigid(S, T);
      const MatrixX3f Vb = apply(fit.T_target_source, source.V);
      best.err.push_back(errors(Vb, truth, visible, region, nregions));
      best.V.push_back(Vb);
    }
    std::fprintf(stderr, "%s frame %3d: %6lld pts, best rigid %.4f", take.name.c_str(), f, (long long)target->size(),
                 best.err.back().vis_rms);
    for (size_t m = 0; m < runs.size(); ++m) {
      if (knobs.single && f > 0) trackers[m] = Tracker(source, track_params[m]);
      const std::clock_t c0 = std::clock();
      const TrackFrameResult r = trackers[m].track(*target);
      runs[m].cpu.push_back(double(std::clock() - c0) / CLOCKS_PER_SEC);
      if (!r.ok) ++runs[m].failed;
      const MatrixX3f V = r.V.rows() == nv ? r.V : best.V.back();
      runs[m].err.push_back(errors(V, truth, visible, region, nregions));
      runs[m].V.push_back(V);
      runs[m].pose.push_back(r.state.T_pose);
      if (knobs.second_pass) runs[m].state.push_back(r.ok ? std::optional<TrackState>(r.state) : std::nullopt);
      std::fprintf(stderr, " | %s %.4f (%.1fs%s)", runs[m].name.c_str(), runs[m].err.back().vis_rms,
                   runs[m].cpu.back(), r.ok ? "" : ", FAILED");
      // The evidence test's nodes held / part way / free: where a graph frame differs from rigid and why.
      if (runs[m].method == RegisterMethod::Graph)
        std::fprintf(stderr, " [%d/%d/%d]", r.nodes_held, r.nodes_partial, r.nodes_free);
    }
    std::fprintf(stderr, "\n");
  }

  if (knobs.second_pass) {
    for (size_t m = 0; m < runs.size(); ++m) {
      MethodRun& r = runs[m];
      if (r.method != RegisterMethod::Graph) continue;
      std::vector<MatrixX3f> V2 = r.V;
      std::vector<Eigen::Matrix4d> P2 = r.pose;
      for (int f = 0; f < frames; ++f) {
        if (!r.state[size_t(f)]) continue;
        const TrackState* before = f > 0 && r.state[size_t(f - 1)] ? &*r.state[size_t(f - 1)] : nullptr;
        const TrackState* after = f + 1 < frames && r.state[size_t(f + 1)] ? &*r.state[size_t(f + 1)] : nullptr;
        const std::clock_t c0 = std::clock();
        const TrackFrameResult t2 = retrack_frame(source, track_params[m], targets[size_t(f)], *r.state[size_t(f)], before, after);
        r.cpu[size_t(f)] += double(std::clock() - c0) / CLOCKS_PER_SEC;
        if (t2.ok) V2[size_t(f)] = t2.V, P2[size_t(f)] = t2.state.T_pose;
        std::fprintf(stderr, "%s second pass frame %3d: %.3f -> %.3f%s\n", take.name.c_str(), f, r.err[size_t(f)].vis_rms,
                     errors(V2[size_t(f)], truth_frames[size_t(f)], visible_frames[size_t(f)], region, nregions).vis_rms,
                     t2.ok ? "" : (" (" + t2.message + ")").c_str());
      }
      r.V = std::move(V2);
      r.pose = std::move(P2);
      for (int f = 0; f < frames; ++f)
        r.err[size_t(f)] = errors(r.V[size_t(f)], truth_frames[size_t(f)], visible_frames[size_t(f)], region, nregions);
    }
  }
  if (knobs.smooth_sigma_frames > 0) {
    for (MethodRun& r : runs) {
      const std::vector<MatrixX3f> raw = r.V;
      const int h = int(std::ceil(3 * knobs.smooth_sigma_frames));
      for (int f = 0; f < frames; ++f) {
        MatrixX3f acc = MatrixX3f::Zero(nv, 3);
        double wsum = 0;
        for (int k = std::max(0, f - h); k <= std::min(frames - 1, f + h); ++k) {
          const double w = std::exp(-0.5 * (k - f) * (k - f) / (knobs.smooth_sigma_frames * knobs.smooth_sigma_frames));
          acc += float(w) * raw[size_t(k)];
          wsum += w;
        }
        r.V[size_t(f)] = acc / float(wsum);
      }
    }
    // Errors again, on the smoothed frames (the truth and visibility of each frame are re-derived cheaply from
    // what errors() needs: kept per frame below).
    for (MethodRun& r : runs)
      for (int f = 0; f < frames; ++f)
        r.err[size_t(f)] = errors(r.V[size_t(f)], truth_frames[size_t(f)], visible_frames[size_t(f)], region, nregions);
  }

  for (MethodRun& r : runs) {
    r.stabilised = stabilize_take(source.V, r.V, knobs.stabilize);
    if (r.stabilised) r.stabilised_raw = r.stabilised->frames;
    if (r.stabilised && knobs.expression_smooth.sigma_frames != 0) {
      auto sm = smooth_expression(r.stabilised->frames, knobs.expression_smooth);
      if (sm) {
        std::string cv;
        for (const auto& [sg, e] : sm->cv_mm) cv += " " + std::to_string(sg).substr(0, 4) + ":" + std::to_string(e).substr(0, 6);
        std::fprintf(stderr, "%s expression smoothed (sigma %.2f; cv%s): correction RMS %.3f mm, max %.3f\n", r.name.c_str(),
                     sm->sigma_frames, cv.c_str(), sm->rms_correction_mm, sm->max_correction_mm);
        r.stabilised->frames = std::move(sm->frames);
        r.smoothing = "expression sigma " + std::to_string(sm->sigma_frames).substr(0, 4);
      }
    }
  }
  if (knobs.head_smooth_sigma_frames != 0) {
    const Eigen::Vector3d c = source.V.cast<double>().colwise().mean().transpose();
    HeadTrackSmoothParams hp;
    hp.sigma_frames = knobs.head_smooth_sigma_frames;

    for (MethodRun& r : runs) {
      const auto& st = r.stabilised;
      if (!st) continue;
      auto sm = smooth_head_track(st->T_frame_model, c, hp);
      if (!sm) continue;
      std::string cv;
      for (const auto& [sg, e] : sm->cv_mm) cv += " " + std::to_string(sg).substr(0, 4) + ":" + std::to_string(e).substr(0, 6);
      std::fprintf(stderr, "%s head track smoothed (sigma %.2f; cv%s): correction mean %.3f deg %.3f mm, max %.3f deg %.3f mm, kept %d\n",
                   r.name.c_str(), sm->sigma_frames, cv.c_str(), sm->mean_correction_deg, sm->mean_correction_mm, sm->max_correction_deg,
                   sm->max_correction_mm, sm->kept);
      r.smoothed_poses = sm->T_frame_model;
      r.smoothing += std::string(r.smoothing.empty() ? "" : ", ") + "head track sigma " + std::to_string(sm->sigma_frames).substr(0, 4);
      for (int f = 0; f < frames; ++f) {
        r.played.push_back(apply(sm->T_frame_model[size_t(f)], st->frames[size_t(f)]));
        r.played_err.push_back(errors(r.played.back(), truth_frames[size_t(f)], visible_frames[size_t(f)], region, nregions));
      }
    }
  }

  // Tables.
  std::printf("### take `%s`: %s\n\n", take.name.c_str(), take.description.c_str());
  const double truth_jitter = jitter(truth_frames);
  std::printf("| method | mean visible RMS | worst frame | all-face RMS | visible p95 | jitter (truth %.3f) | CPU s/frame | failed |\n",
              truth_jitter);
  std::printf("|---|---|---|---|---|---|---|---|\n");
  auto row = [&](const std::string& name, const std::vector<FrameErrors>& err, const std::vector<MatrixX3f>& V,
                 const MethodRun* r) {
    std::vector<double> v, a, p;
    for (const FrameErrors& e : err) v.push_back(e.vis_rms), a.push_back(e.all_rms), p.push_back(e.vis_p95);
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %s | %s |\n", name.c_str(), mean(v),
                *std::max_element(v.begin(), v.end()), mean(a), mean(p), jitter(V),
                !r || r->cpu.empty() ? "-" : (std::to_string(mean(r->cpu)).substr(0, 4)).c_str(),
                !r || r->cpu.empty() ? "-" : std::to_string(r->failed).c_str());
  };
  row(best.name, best.err, best.V, nullptr);
  for (const MethodRun& r : runs) {
    row(r.name, r.err, r.V, &r);
    if (!r.played.empty()) row(r.name + ", as played (" + r.smoothing + ")", r.played_err, r.played, nullptr);
  }
  {
    const char* sep = "";
    const auto print = [&](const std::string& name, const std::vector<MatrixX3f>& V) {
      const auto j = jitter_split(V, visible_frames);
      std::printf("%s%s %.3f / %.3f / %.3f", sep, name.c_str(), j[0], j[1], j[2]);
      sep = "; ";
    };
    std::printf("\nJitter by visibility (seen in all three frames / in none / in some: crossing the silhouette): ");
    print("truth", truth_frames);
    for (const MethodRun& r : runs) {
      print(r.name, r.V);
      if (!r.played.empty()) print(r.name + " as played", r.played);
    }
    std::printf("\n");
  }
  std::printf("\nVisible RMS per region (mm, RMS over the take's frames):\n\n| method |");
  for (const auto& [name, _] : region_shapes()) std::printf(" %s |", name.c_str());
  std::printf(" still |\n|---|");
  for (int r = 0; r <= nregions; ++r) std::printf("---|");
  std::printf("\n");
  auto region_row = [&](const MethodRun& m) {
    std::printf("| %s |", m.name.c_str());
    for (int r = 0; r <= nregions; ++r) {
      double s = 0;
      int n = 0;
      for (const FrameErrors& e : m.err) s += e.region_sq[size_t(r)], n += e.region_n[size_t(r)];
      std::printf(" %.3f |", n ? std::sqrt(s / n) : 0.0);
    }
    std::printf("\n");
  };
  region_row(best);
  for (const MethodRun& r : runs) region_row(r);
  if (!knobs.flow_diag.empty()) {
    for (const MethodRun& r : runs) {
      if (r.method != RegisterMethod::Graph) continue;
      FILE* vf = std::fopen((knobs.flow_diag + ".vertices").c_str(), "w");
      if (!vf) break;
      std::fprintf(vf, "vertex,region,rms,n,x,y,z\n");
      for (int i = 0; i < nv; ++i) {
        double s2 = 0;
        int n = 0;
        for (int f = 0; f < frames; ++f)
          if (visible_frames[size_t(f)][size_t(i)]) s2 += (r.V[size_t(f)].row(i) - truth_frames[size_t(f)].row(i)).squaredNorm(), ++n;
        std::fprintf(vf, "%d,%d,%.4f,%d,%.2f,%.2f,%.2f\n", i, region[size_t(i)], n ? std::sqrt(s2 / n) : 0.0, n,
                     source.V(i, 0), source.V(i, 1), source.V(i, 2));
      }
      std::fclose(vf);
    }
  }
  // Head stabilisation (head_stabilization.h) of each method's frames: the recovered head pose against the
  // true one, and the stabilised frames against the true expression in the model's frame, beside the
  // unstabilised frames' error against the true camera-frame positions (stabilising must not add error).
  std::printf("\nHead stabilisation of the tracked frames (robust Kabsch onto the base model):\n\n");
  std::printf("| method | rotation error deg (mean / worst) | translation error mm (mean / worst) | stabilised visible RMS (expression smoothed) | stabilised, not smoothed | unstabilised visible RMS | tracker's own pose: deg / mm (mean / worst) | stabilised by it |\n|---|---|---|---|---|---|---|---|\n");
  if (auto st = stabilize_take(source.V, truth_frames, knobs.stabilize)) {
    // The stabiliser's own limit: the true frames in, where only the expression can pull the fit.
    double rot = 0, rot_max = 0, tr = 0, tr_max = 0, stab = 0;
    for (int f = 0; f < frames; ++f) {
      const PoseError e = pose_error(st->T_frame_model[size_t(f)], truth_poses[size_t(f)], centre);
      rot += e.rotation_deg, tr += e.translation_mm;
      rot_max = std::max(rot_max, e.rotation_deg), tr_max = std::max(tr_max, e.translation_mm);
      stab += errors(st->frames[size_t(f)], truth_model_frames[size_t(f)], visible_frames[size_t(f)], region, nregions).vis_rms;
    }
    std::printf("| the true frames | %.3f / %.3f | %.3f / %.3f | %.3f | - | 0 | - | - |\n", rot / frames, rot_max, tr / frames,
                tr_max, stab / frames);
  }
  for (const MethodRun& r : runs) {
    const auto& st = r.stabilised;
    if (!st) {
      std::printf("| %s | %s | | | | | | |\n", r.name.c_str(), st.error().message.c_str());
      continue;
    }
    double rot = 0, rot_max = 0, tr = 0, tr_max = 0, stab = 0, unstab = 0;
    double own_rot = 0, own_rot_max = 0, own_tr = 0, own_tr_max = 0, own_stab = 0, stab_raw = 0;
    for (int f = 0; f < frames; ++f) {
      const PoseError o = pose_error(r.pose[size_t(f)], truth_poses[size_t(f)], centre);
      own_stab += errors(apply(r.pose[size_t(f)].inverse(), r.V[size_t(f)]), truth_model_frames[size_t(f)],
                         visible_frames[size_t(f)], region, nregions).vis_rms;
      own_rot += o.rotation_deg, own_tr += o.translation_mm;
      own_rot_max = std::max(own_rot_max, o.rotation_deg), own_tr_max = std::max(own_tr_max, o.translation_mm);
      const PoseError e = pose_error(st->T_frame_model[size_t(f)], truth_poses[size_t(f)], centre);
      rot += e.rotation_deg, tr += e.translation_mm;
      rot_max = std::max(rot_max, e.rotation_deg), tr_max = std::max(tr_max, e.translation_mm);
      stab += errors(st->frames[size_t(f)], truth_model_frames[size_t(f)], visible_frames[size_t(f)], region, nregions).vis_rms;
      stab_raw += errors(r.stabilised_raw[size_t(f)], truth_model_frames[size_t(f)], visible_frames[size_t(f)], region, nregions).vis_rms;
      unstab += r.err[size_t(f)].vis_rms;
    }
    std::printf("| %s | %.3f / %.3f | %.3f / %.3f | %.3f | %.3f | %.3f | %.3f / %.3f, %.3f / %.3f | %.3f |\n", r.name.c_str(),
                rot / frames, rot_max, tr / frames, tr_max, stab / frames, stab_raw / frames, unstab / frames, own_rot / frames, own_rot_max,
                own_tr / frames, own_tr_max, own_stab / frames);
  }
  // The v1 file of the take at a 0.5 mm bound (issue 17): as seen (camera frame) and split into the head
  // track and the expression in the model frame, as the product writes a stabilised take. The issue expected
  // rigid motion to cost PCA components in the camera frame. In v1's trajectory PCA (one column per vertex,
  // 3F rows) it cannot: moving frame f rigidly turns its 3 rows by R_f and adds t_f, the mean over vertices
  // takes t_f, so the centred matrix is only multiplied by an orthogonal block-diagonal matrix: the same
  // singular values and per-vertex errors at every component count. What the split changes is how the mean
  // and basis code in time, against the head track's cost; this table measures that balance.
  // The error is where the file is played: each decoded frame moved by its head pose, against the frames as
  // they were tracked (the bound holds in the model frame; the rigid poses keep it, float64 in the file).
  std::printf("\nv1 size at %.1f mm max error (stabilised: the frames in the model frame plus the head track, HPOS; "
              "error in the camera frame, as played back; ratio: stabilised / unstabilised bytes):\n\n",
              kSizeBoundMm);
  std::printf("| frames | components | file bytes | bpfv | achieved max error mm | ratio |\n|---|---|---|---|---|---|\n");
  auto size_row = [&](const std::string& label, const V1Size& z, const V1Size* unstabilised) {
    if (!z.error.empty()) {
      std::printf("| %s | %s | | | | |\n", label.c_str(), z.error.c_str());
      return;
    }
    char ratio[32] = "-";
    if (unstabilised && unstabilised->error.empty() && unstabilised->bytes > 0)
      std::snprintf(ratio, sizeof ratio, "%.3f", double(z.bytes) / double(unstabilised->bytes));
    std::printf("| %s | %d | %llu | %.3f | %.3f%s | %s |\n", label.c_str(), z.components, (unsigned long long)z.bytes,
                8.0 * double(z.bytes) / (double(frames) * nv), z.max_mm, z.met ? "" : " (bound NOT met)", ratio);
  };
  auto measured = [&](const std::string& what, const std::vector<MatrixX3f>& V, const std::vector<Eigen::Matrix4d>& poses,
                      const std::vector<MatrixX3f>& seen) {
    const V1Size z = v1_size(source, V, poses, seen, take.fps);
    // The sections' shares on stderr: the header's includes the head track.
    std::fprintf(stderr, "%s v1 %s: %d components, %llu bytes (header+HPOS %llu, mean %llu, basis %llu, coefficients "
                 "%llu, triangles %llu, UVs %llu, texture %llu), max %.3f mm, %.1f s%s%s\n", take.name.c_str(), what.c_str(), z.components,
                 (unsigned long long)z.bytes, (unsigned long long)z.sizes.header, (unsigned long long)z.sizes.mean,
                 (unsigned long long)z.sizes.basis, (unsigned long long)z.sizes.coefficients,
                 (unsigned long long)z.sizes.topology, (unsigned long long)z.sizes.uvs,
                 (unsigned long long)z.sizes.texture, z.max_mm, z.seconds, z.error.empty() ? "" : ", ", z.error.c_str());
    return z;
  };
  const V1Size truth_cam = measured("truth, camera frame", truth_frames, {}, truth_frames);
  const V1Size truth_model = measured("truth, model frame", truth_model_frames, truth_poses, truth_frames);
  size_row("ground truth, camera frame", truth_cam, nullptr);
  size_row("ground truth, model frame (the expression) + true head track", truth_model, &truth_cam);
  for (size_t m = 0; m < runs.size(); ++m) {
    const MethodRun& r = runs[m];
    const V1Size raw = measured(r.name + " unstabilised", r.V, {}, r.V);
    size_row(r.name + ", unstabilised", raw, nullptr);
    const auto& stabilised = r.stabilised;
    if (!stabilised) {
      V1Size none;
      none.error = "not stabilised (see above)";
      size_row(r.name + ", stabilised", none, nullptr);
      continue;
    }
    // With smoothing on, the file holds the smoothed head track, and its error is against the frames as played.
    const V1Size st = r.played.empty()
                          ? measured(r.name + " stabilised", stabilised->frames, stabilised->T_frame_model, r.V)
                          : measured(r.name + " stabilised", stabilised->frames, r.smoothed_poses, r.played);
    size_row(r.name + ", stabilised", st, &raw);
  }
  // The targets: per frame against rigid tracking and the best rigid alignment.
  const MethodRun* rigid = nullptr;
  const MethodRun* graph = nullptr;
  for (const MethodRun& r : runs) {
    if (r.method == RegisterMethod::Rigid) rigid = &r;
    if (r.method == RegisterMethod::Graph) graph = &r;
  }
  std::printf("\n");
  if (graph) {
    int worse_than_rigid = 0, worse_than_best = 0;
    double worst_excess = 0, worst_rigid_excess = 0, sg = 0, sb = 0;
    for (int f = 0; f < frames; ++f) {
      const double g = graph->err[size_t(f)].vis_rms, b = best.err[size_t(f)].vis_rms;
      if (rigid && g > rigid->err[size_t(f)].vis_rms) ++worse_than_rigid;
      if (rigid) worst_rigid_excess = std::max(worst_rigid_excess, g - rigid->err[size_t(f)].vis_rms);
      if (g > b) ++worse_than_best;
      worst_excess = std::max(worst_excess, g - b);
      sg += g, sb += b;
    }
    // Excess in mm, not a ratio: on a neutral frame the best rigid alignment is exact (0 mm), and a still
    // take's truth does not move at all, so those ratios are not given.
    char ratio[64] = "n/a (the best rigid alignment is exact)", jit[128] = "n/a (the truth is still)";
    if (sb > 1e-3 * frames) std::snprintf(ratio, sizeof ratio, "%.2fx", sg / sb);
    if (truth_jitter > 1e-3 && graph->played.empty())
      std::snprintf(jit, sizeof jit, "%.2fx", jitter(graph->V) / truth_jitter);
    else if (truth_jitter > 1e-3)
      std::snprintf(jit, sizeof jit, "%.2fx (as played, the head track and the expression smoothed: %.2fx)", jitter(graph->V) / truth_jitter,
                    jitter(graph->played) / truth_jitter);
    std::printf("Graph: worse than rigid tracking on %s of %d frames (by up to %.3f mm); worse than the best rigid "
                "alignment on %d (by up to %.3f mm); mean %s the best rigid alignment's mean; jitter %s the "
                "truth's.\n",
                rigid ? std::to_string(worse_than_rigid).c_str() : "(rigid not run)", frames, worst_rigid_excess,
                worse_than_best, worst_excess, ratio, jit);
  }
  if (graph && rigid && !graph->played_err.empty() && !rigid->played_err.empty()) {
    // The same per frame as the product plays both (each stabilised, smoothed and re-posed by its own head
    // track), against the best rigid alignment too.
    int worse = 0, worse_best = 0;
    double excess = 0, excess_best = 0;
    for (int f = 0; f < frames; ++f) {
      const double g = graph->played_err[size_t(f)].vis_rms, q = rigid->played_err[size_t(f)].vis_rms;
      const double b = best.err[size_t(f)].vis_rms;
      worse += g > q, worse_best += g > b;
      excess = std::max(excess, g - q), excess_best = std::max(excess_best, g - b);
    }
    std::printf("Graph as played: worse than rigid tracking as played on %d of %d frames (by up to %.3f mm); worse "
                "than the best rigid alignment on %d (by up to %.3f mm).\n",
                worse, frames, excess, worse_best, excess_best);
  }
  if (rigid) {
    double d = 0;
    for (int f = 0; f < frames; ++f) d += rigid->err[size_t(f)].vis_rms - best.err[size_t(f)].vis_rms;
    std::printf("Rigid tracking: %.3f mm visible RMS above the best rigid alignment on average.\n", d / frames);
  }
  std::printf("Target per frame (back-projection, denoising, noise estimate; before any method): %.2f s CPU.\n",
              target_cpu / std::max(1, frames));
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string take = "all", data = std::string(MESHREEL_SOURCE_DIR) + "/../shared/data";
  int frames = 0, stride = 1;
  std::vector<RegisterMethod> methods = {RegisterMethod::Rigid, RegisterMethod::Graph};
  Knobs knobs;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--take") take = value();
    else if (a == "--frames") frames = std::atoi(value().c_str());
    else if (a == "--stride") stride = std::max(1, std::atoi(value().c_str()));
    else if (a == "--data") data = value();
    else if (a == "--flow-diag") knobs.flow_diag = value();
    else if (a == "--methods") {
      methods.clear();
      std::string list = value();
      for (size_t s = 0; s <= list.size();) {
        const size_t e = std::min(list.find(',', s), list.size());
        auto m = parse_method(list.substr(s, e - s));
        if (!m) {
          std::fprintf(stderr, "unknown method in %s\n", list.c_str());
          return 2;
        }
        methods.push_back(*m);
        s = e + 1;
      }
    } else if (a == "--set") {
      const std::string spec = value();
      if (!set_knob(knobs, spec)) {
        std::fprintf(stderr, "unknown --set %s\n", spec.c_str());
        return 2;
      }
    } else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  auto model = load_ict_face_model(data + "/ict-facekit");
  if (!model) {
    std::fprintf(stderr, "%s\n", model.error().message.c_str());
    return 1;
  }
  std::vector<TakeSpec> takes;
  const int synth_frames = frames > 0 ? frames : 20;
  if (take == "dao" || take == "all") {
    auto t = dao_take(data, *model, stride);
    if (!t) return 1;
    if (frames > 0 && int(t->weights.size()) > frames) {
      t->weights.resize(size_t(frames));
      t->R_head.resize(size_t(frames));
      t->t_head_mm.resize(size_t(frames));
      t->description += ", the first " + std::to_string(frames) + " of them";
    }
    takes.push_back(std::move(*t));
  }
  if (take == "moderate" || take == "all") takes.push_back(synthetic_take(*model, "moderate", synth_frames, 0.3, 0.4, 3, 5));
  if (take == "strong" || take == "all") takes.push_back(synthetic_take(*model, "strong", synth_frames, 0.8, 1.0, 8, 9));
  if (take == "still" || take == "all") takes.push_back(still_take(*model, synth_frames));
  if (take == "sliding") takes.push_back(sliding_take(*model, frames > 0 ? std::max(3, frames / 8) : 8));
  if (take == "turn") {
    TakeSpec t = turn_take(*model);
    if (frames > 0 && int(t.weights.size()) > frames) {
      t.weights.resize(size_t(frames));
      t.R_head.resize(size_t(frames));
      t.t_head_mm.resize(size_t(frames));
      t.description += ", the first " + std::to_string(frames) + " of them";
    }
    takes.push_back(std::move(t));
  }
  if (takes.empty()) {
    std::fprintf(stderr, "unknown take %s (dao, moderate, strong, still, turn, sliding or all)\n", take.c_str());
    return 2;
  }
  std::printf("Errors are distances to the true vertex positions (mm) of the face part of the ICT model (9409 "
              "vertices); visible: the vertices the virtual camera sees. Jitter: RMS of each vertex's "
              "frame-to-frame acceleration (mm/frame^2), beside the truth's own. CPU: one core, per frame.\n\n");
  int rc = 0;
  for (const TakeSpec& t : takes) rc |= run_take(t, *model, knobs, methods);
  return rc;
}
