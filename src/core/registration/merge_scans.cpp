// Multi-view merging of static scans.
//  Y. Chen, G. Medioni, "Object modeling by registration of multiple range images", ICRA 1991: point-to-plane
//  registration of each view onto the model built so far (sequential registration onto the union, which keeps
//  every earlier overlap in play instead of chaining pairs).
//  Duplicates in overlaps are resolved per point by a quality that prefers surfaces seen head-on, as in the
//  confidence weighting of B. Curless, M. Levoy, "A volumetric method for building complex models from range
//  images", SIGGRAPH 1996 (weights falling with the angle between the view ray and the normal).
#include "meshreel/merge_scans.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "meshreel/kdtree.h"
#include "meshreel/normal_estimation.h"
#include "registration/nn_index.h"

namespace meshreel {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// One scan's finite points, with unit normals and the per-point quality used to settle duplicates.
struct PreparedScan {
  PointCloud cloud;  // P, N always; confidence, colours as given
  std::vector<float> quality;
};

PreparedScan prepare(const PointCloud& in, const MergeScansParams& params) {
  PreparedScan s;
  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < in.P.rows(); ++i) {
    if (!in.P.row(i).allFinite()) continue;
    if (in.has_normals() && !(in.N.row(i).allFinite() && in.N.row(i).squaredNorm() > 0.25f)) continue;
    rows.push_back(i);
  }
  const auto n = static_cast<Eigen::Index>(rows.size());
  s.cloud.P.resize(n, 3);
  for (Eigen::Index k = 0; k < n; ++k) s.cloud.P.row(k) = in.P.row(rows[size_t(k)]);
  if (in.has_normals()) {
    s.cloud.N.resize(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) s.cloud.N.row(k) = in.N.row(rows[size_t(k)]).normalized();
  } else if (n >= 3) {
    // Scans come in camera coordinates: the sensor is at the origin.
    s.cloud.N = estimate_normals(s.cloud.P, {.k_neighbours = params.normal_neighbours}).N;
  }
  if (in.has_confidence()) {
    s.cloud.confidence.resize(n);
    for (Eigen::Index k = 0; k < n; ++k) s.cloud.confidence(k) = in.confidence(rows[size_t(k)]);
  }
  if (in.has_colors()) {
    s.cloud.C.resize(n, 3);
    for (Eigen::Index k = 0; k < n; ++k) s.cloud.C.row(k) = in.C.row(rows[size_t(k)]);
  }
  s.quality.assign(size_t(n), 1.0f);
  for (Eigen::Index k = 0; k < n && s.cloud.has_normals(); ++k) {
    float q = s.cloud.has_confidence() ? std::max(0.0f, s.cloud.confidence(k)) : 1.0f;
    if (params.weight_by_view_angle) {
      const Eigen::Vector3f p = s.cloud.P.row(k).transpose();
      const float d = p.norm();
      q *= d > 0 ? std::abs(s.cloud.N.row(k).dot(p.transpose())) / d : 1.0f;
    }
    s.quality[size_t(k)] = q;
  }
  return s;
}

// The merged cloud as it grows: one entry per point.
struct MergedPoints {
  std::vector<Eigen::Vector3f> P, N, C;
  std::vector<float> confidence, quality;
  std::vector<int32_t> scan;

  size_t size() const { return P.size(); }
  PointCloud as_cloud(bool with_confidence, bool with_colors) const {
    PointCloud pc;
    const auto n = static_cast<Eigen::Index>(P.size());
    pc.P.resize(n, 3);
    pc.N.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      pc.P.row(i) = P[size_t(i)].transpose();
      pc.N.row(i) = N[size_t(i)].transpose();
    }
    if (with_confidence) pc.confidence = Eigen::Map<const VectorXf>(confidence.data(), n);
    if (with_colors) {
      pc.C.resize(n, 3);
      for (Eigen::Index i = 0; i < n; ++i) pc.C.row(i) = C[size_t(i)].transpose();
    }
    return pc;
  }
  // Keeps the entries whose flag is set.
  void keep(const std::vector<uint8_t>& alive) {
    size_t w = 0;
    for (size_t i = 0; i < P.size(); ++i) {
      if (!alive[i]) continue;
      P[w] = P[i];
      N[w] = N[i];
      if (!C.empty()) C[w] = C[i];
      confidence[w] = confidence[i];
      quality[w] = quality[i];
      scan[w] = scan[i];
      ++w;
    }
    P.resize(w);
    N.resize(w);
    if (!C.empty()) C.resize(w);
    confidence.resize(w);
    quality.resize(w);
    scan.resize(w);
  }
};

struct Moved {
  MatrixX3f P, N;  // the scan's points and normals in the merged frame
};

Moved move_scan(const PointCloud& c, const Eigen::Matrix4d& T) {
  const Eigen::Matrix3f R = T.topLeftCorner<3, 3>().cast<float>();
  const Eigen::RowVector3f t = T.topRightCorner<3, 1>().cast<float>().transpose();
  Moved m;
  m.P = (c.P * R.transpose()).rowwise() + t;
  m.N = c.N * R.transpose();
  return m;
}

// Appends the scan's points (already in the merged frame) to `merged`, settling duplicates: a new point whose
// nearest old point (within the radius, normals agreeing) is at least as good is dropped; then an old point
// whose nearest kept new point is better is removed. Only kept points replace old ones, so no spot loses
// both.
void join(MergedPoints& merged, const detail::NnIndex& old_index, const PreparedScan& s, const Moved& m,
          int scan, bool keep_colors, const MergeScansParams& params, MergedScanReport& rep) {
  const float r2 = float(params.duplicate_radius_mm * params.duplicate_radius_mm);
  const float cos_max = float(std::cos(params.duplicate_normal_angle_deg * M_PI / 180.0));
  const size_t n_old = merged.size();
  const auto n_new = static_cast<Eigen::Index>(m.P.rows());
  std::vector<uint8_t> keep_new(size_t(n_new), 1);
  for (Eigen::Index i = 0; i < n_new; ++i) {
    const Eigen::Vector3f p = m.P.row(i).transpose();
    float d2 = 0;
    const int32_t o = old_index.nearest(p.data(), &d2);
    if (o < 0 || d2 > r2 || merged.N[size_t(o)].dot(m.N.row(i)) < cos_max) continue;
    if (merged.quality[size_t(o)] >= s.quality[size_t(i)]) keep_new[size_t(i)] = 0;
  }
  std::vector<int32_t> kept;
  for (Eigen::Index i = 0; i < n_new; ++i)
    if (keep_new[size_t(i)]) kept.push_back(int32_t(i));
  MatrixX3f K(static_cast<Eigen::Index>(kept.size()), 3);
  for (size_t k = 0; k < kept.size(); ++k) K.row(Eigen::Index(k)) = m.P.row(kept[k]);
  const KdTree kept_tree(std::move(K));
  std::vector<uint8_t> alive(n_old + kept.size(), 1);
  for (size_t o = 0; o < n_old && !kept.empty(); ++o) {
    const Neighbor nb = kept_tree.nearest(merged.P[o]);
    if (nb.index < 0 || nb.squared_distance_mm2 > r2) continue;
    const int32_t i = kept[size_t(nb.index)];
    if (merged.N[o].dot(m.N.row(i)) < cos_max) continue;
    if (s.quality[size_t(i)] > merged.quality[o]) {
      alive[o] = 0;
      ++rep.points_replaced;
    }
  }
  rep.duplicates_dropped = n_new - static_cast<int64_t>(kept.size());
  for (int32_t i : kept) {
    merged.P.push_back(m.P.row(i).transpose());
    merged.N.push_back(m.N.row(i).transpose());
    if (keep_colors) merged.C.push_back(s.cloud.C.row(i).transpose());
    merged.confidence.push_back(s.cloud.has_confidence() ? s.cloud.confidence(i) : 1.0f);
    merged.quality.push_back(s.quality[size_t(i)]);
    merged.scan.push_back(scan);
  }
  merged.keep(alive);
}

// Of the moved scan's points, the fraction within overlap_dist_mm of the merged surface with agreeing
// normals.
double overlap_fraction(const RegistrationTarget& target, const Moved& m, const MergeScansParams& params) {
  if (m.P.rows() == 0) return 0.0;
  const float d2max = float(params.overlap_dist_mm * params.overlap_dist_mm);
  const float cos_max =
      float(std::cos(std::min(180.0, params.icp.correspondence.max_normal_angle_deg) * M_PI / 180.0));
  int64_t on = 0;
  for (Eigen::Index i = 0; i < m.P.rows(); ++i) {
    float d2 = 0;
    const int32_t j = target.index->nearest(m.P.row(i).data(), &d2);
    if (j >= 0 && d2 <= d2max && target.cloud.N.row(j).dot(m.N.row(i)) >= cos_max) ++on;
  }
  return double(on) / double(m.P.rows());
}

}  // namespace

TargetParams merge_target_defaults() {
  TargetParams p;
  p.denoise_radius_mm = 4.0;
  return p;
}

RigidIcpParams merge_icp_defaults() {
  RigidIcpParams p;
  p.metric = IcpMetric::PointToPlane;
  p.correspondence.max_correspondence_dist_mm = 30.0;
  p.max_source_points = 10000;
  return p;
}

Expected<MergeScansResult> merge_scans(const std::vector<PointCloud>& scans, const MergeScansParams& params,
                                       const ProgressFn& progress) {
  const auto t0 = Clock::now();
  if (scans.size() < 2) return Error{"merging needs at least 2 scans, got " + std::to_string(scans.size())};
  if (!params.init_T_merged_scan.empty() && params.init_T_merged_scan.size() != scans.size())
    return Error{"init_T_merged_scan has " + std::to_string(params.init_T_merged_scan.size()) +
                 " entries for " + std::to_string(scans.size()) + " scans"};
  for (size_t k = 0; k < params.init_T_merged_scan.size(); ++k)
    if (params.init_T_merged_scan[k] && !params.init_T_merged_scan[k]->allFinite())
      return Error{"scan " + std::to_string(k) + ": start transform is not finite"};
  auto init_of = [&](size_t k) -> std::optional<Eigen::Matrix4d> {
    return params.init_T_merged_scan.empty() ? std::nullopt : params.init_T_merged_scan[k];
  };

  MergeScansResult res;
  res.scans.resize(scans.size());
  std::vector<PreparedScan> prepared(scans.size());
  bool any_confidence = false, all_colors = true;
  std::vector<size_t> usable;
  for (size_t k = 0; k < scans.size(); ++k) {
    prepared[k] = prepare(scans[k], params);
    MergedScanReport& rep = res.scans[k];
    rep.points_in = prepared[k].cloud.size();
    if (rep.points_in < std::max<int64_t>(3, params.min_scan_points)) {
      rep.message = "empty: " + std::to_string(rep.points_in) + " usable points (needs " +
                    std::to_string(std::max<int64_t>(3, params.min_scan_points)) + ")";
      continue;
    }
    usable.push_back(k);
    any_confidence = any_confidence || prepared[k].cloud.has_confidence();
    all_colors = all_colors && prepared[k].cloud.has_colors();
  }
  if (usable.empty()) {
    res.message = "no scan has enough points";
    res.seconds = seconds_since(t0);
    return res;
  }

  MergedPoints merged;
  const size_t ref = usable.front();
  res.reference_scan = int(ref);
  {
    MergedScanReport& rep = res.scans[ref];
    rep.reference = rep.merged = rep.converged = true;
    rep.T_merged_scan = rep.init_T_merged_scan = init_of(ref).value_or(Eigen::Matrix4d::Identity());
    rep.message = "reference: fixes the merged frame";
    rep.start = init_of(ref) ? "given" : "identity";
    const detail::NnIndex none(MatrixX3f(0, 3));
    join(merged, none, prepared[ref], move_scan(prepared[ref].cloud, rep.T_merged_scan), int(ref), all_colors,
         params, rep);
  }
  const Eigen::Matrix3d R_ref = res.scans[ref].T_merged_scan.topLeftCorner<3, 3>();

  // Registration passes: a scan that failed is tried again only after another scan has joined since.
  std::vector<size_t> pending(usable.begin() + 1, usable.end());
  std::vector<int> merged_count_at_try(scans.size(), -1);
  int merged_scans = 1;
  const double total = double(std::max<size_t>(1, usable.size() - 1));
  int done_tries = 0;
  bool cancelled = false;
  std::optional<RegistrationTarget> target;
  while (!pending.empty() && !cancelled) {
    std::vector<size_t> failed;
    bool tried = false;
    for (size_t k : pending) {
      if (merged_count_at_try[k] == merged_scans) {
        failed.push_back(k);
        continue;
      }
      tried = true;
      merged_count_at_try[k] = merged_scans;
      const auto ts = Clock::now();
      MergedScanReport& rep = res.scans[k];
      ++rep.attempts;
      if (!target) {
        auto t = make_target(merged.as_cloud(false, false), params.target);
        if (!t) {
          res.message = "merged cloud: " + t.error().message;
          res.seconds = seconds_since(t0);
          return res;
        }
        target = std::move(*t);
      }
      const PreparedScan& s = prepared[k];
      // The given start, or every automatic one; the attempt with most of the scan on the merged surface
      // wins.
      std::vector<std::pair<Eigen::Matrix4d, std::string>> starts;
      if (init_of(k)) {
        starts.emplace_back(*init_of(k), "given");
      } else {
        for (const Eigen::Vector3d& rv : params.auto_start_rotations_deg) {
          const double deg = rv.norm();
          const Eigen::Matrix3d R = deg > 0
                                        ? Eigen::AngleAxisd(deg * M_PI / 180.0, rv / deg).toRotationMatrix()
                                        : Eigen::Matrix3d::Identity();
          char name[96];
          std::snprintf(name, sizeof name, "automatic, turned (%g, %g, %g) deg", rv.x(), rv.y(), rv.z());
          starts.emplace_back(centroid_alignment(target->cloud.P, s.cloud.P, R * R_ref), name);
        }
        if (starts.empty())
          starts.emplace_back(centroid_alignment(target->cloud.P, s.cloud.P, R_ref), "automatic");
      }
      const double f0 = std::min(1.0, done_tries / total);
      RigidIcpResult r;
      double best_overlap = -1.0;
      for (size_t j = 0; j < starts.size() && !cancelled; ++j) {
        const RigidIcpResult rj =
            align_rigid(*target, s.cloud, starts[j].first, params.icp, [&](double f, std::string_view stage) {
              return report(progress, std::min(1.0, f0 + (double(j) + f) / double(starts.size()) / total),
                            stage);
            });
        if (rj.message == "cancelled") {
          cancelled = true;
          break;
        }
        const double ov = overlap_fraction(*target, move_scan(s.cloud, rj.T_target_source), params);
        // A converged attempt beats one that did not converge, whatever their overlaps.
        if (best_overlap < 0 || (rj.converged && !r.converged) ||
            (rj.converged == r.converged && ov > best_overlap)) {
          r = rj;
          best_overlap = ov;
          rep.init_T_merged_scan = starts[j].first;
          rep.start = starts[j].second;
        }
      }
      ++done_tries;
      if (cancelled) {
        rep.message = "cancelled";
        break;
      }
      rep.T_merged_scan = r.T_target_source;
      rep.converged = r.converged;
      rep.iterations = r.iterations;
      rep.rms_mm = r.rms_mm;
      rep.inlier_fraction = r.inlier_fraction;
      const Moved m = move_scan(s.cloud, rep.T_merged_scan);
      rep.overlap_fraction = best_overlap;
      char why[160] = "";
      if (!r.converged)
        std::snprintf(why, sizeof why, "not registered: ICP did not converge (%s)", r.message.c_str());
      else if (rep.overlap_fraction < params.min_overlap_fraction)
        std::snprintf(why, sizeof why,
                      "not registered: %.1f%% of its points on the merged surface (needs %.1f%%)",
                      100 * rep.overlap_fraction, 100 * params.min_overlap_fraction);
      else if (params.max_rms_mm > 0 && r.rms_mm > params.max_rms_mm)
        std::snprintf(why, sizeof why, "not registered: RMS %.2f mm (limit %.2f mm)", r.rms_mm,
                      params.max_rms_mm);
      if (why[0]) {
        rep.message = why;
        rep.seconds += seconds_since(ts);
        failed.push_back(k);
        continue;
      }
      // The target's points are the merged points in the same order (all finite), only smoothed: its index
      // answers for the merged cloud, with less noise in the distances.
      join(merged, *target->index, s, m, int(k), all_colors, params, rep);
      target.reset();
      rep.merged = true;
      rep.message = "merged (" + r.message + ")";
      ++merged_scans;
      rep.seconds += seconds_since(ts);
    }
    pending = std::move(failed);
    if (!tried) break;
  }

  res.merged = merged.as_cloud(any_confidence, all_colors);
  res.scan_of_point = merged.scan;
  for (int32_t k : merged.scan) ++res.scans[size_t(k)].points_kept;
  for (const MergedScanReport& rep : res.scans)
    res.duplicates_removed += rep.duplicates_dropped + rep.points_replaced;
  res.success = merged_scans >= 2 && !cancelled;
  if (cancelled)
    res.message = "cancelled";
  else
    res.message = std::to_string(merged_scans) + " of " + std::to_string(scans.size()) + " scans merged";
  res.seconds = seconds_since(t0);
  return res;
}

}  // namespace meshreel
