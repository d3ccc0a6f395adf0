// Multi-view merging of static scans, before Poisson reconstruction (the step the original work did with a
// third-party tool). Scans are registered in order onto the growing merged cloud, each by rigid point-to-plane
// ICP (rigid_icp.h) from an optional start, so scan k sees the overlap with every scan merged before it, not
// only with scan k-1: pairwise chaining would compound each pair's error and lose the overlap a side view
// has with the view on the other side. A scan that fails (too few pairs, not converged, too little of it on
// the merged surface, RMS too high) is reported and left out; failed scans are tried again once the others
// are in, since a scan may overlap only views that come after it.
//
// Joining: a scan point that lies within duplicate_radius_mm of a merged point from an earlier scan, with
// normals that agree, is a duplicate of that surface; of the two, the one with the lower quality is dropped
// (quality: confidence, 1 where a scan has none, times the cosine of the angle between the normal and the
// ray to the scan's sensor). Overlap regions thus keep one scan's sampling, the one that saw them best.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "meshreel/point_cloud.h"
#include "meshreel/progress.h"
#include "meshreel/registration_target.h"
#include "meshreel/rigid_icp.h"
#include "meshreel/status.h"

namespace meshreel {

// The ICP settings merge_scans starts from: point-to-plane with the usual rejection (far pairs by the adaptive
// rule, normals over 60 deg apart, target boundary), a fixed 30 mm cap so a coarse start cannot pull in an
// unrelated surface, and 10,000 source points per solve.
RigidIcpParams merge_icp_defaults();
// The target settings merge_scans starts from: make_target's, with 4 mm MLS denoising.
TargetParams merge_target_defaults();

struct MergeScansParams {
  // Start poses T_merged_scan, one per scan (or empty: none). The merged frame is the frame these are given
  // in; the first usable scan (the reference) is not registered and keeps its start (identity when it has
  // none).
  std::vector<std::optional<Eigen::Matrix4d>> init_T_merged_scan;
  // For a scan without a start: each of these rotations (axis times angle in degrees, merged frame) about the
  // scan's centroid, after the reference's rotation and centroid alignment, starts an ICP; the result with
  // most of the scan on the merged surface wins. Default: turns about the vertical (camera y) of 0, +-20,
  // +-40 and +-60 deg and nods (camera x) of +-20 deg, for a subject turning in front of a fixed sensor.
  std::vector<Eigen::Vector3d> auto_start_rotations_deg = {{0, 0, 0},  {0, 20, 0},  {0, -20, 0},
                                                           {0, 40, 0}, {0, -40, 0}, {0, 60, 0},
                                                           {0, -60, 0}, {20, 0, 0}, {-20, 0, 0}};
  RigidIcpParams icp = merge_icp_defaults();
  // How the merged cloud becomes a registration target. Its depth noise is smoothed first (MLS, 4 mm), only
  // in the target: in merge_scans_test the poses are as good either way (0.05-0.13 deg), but ICP stops in
  // 16 iterations instead of 32-49 and the overlap check sees 72% of a side view on the surface instead of
  // 62%, which separates right from wrong starts better. Set 0 for clean (laser) scans.
  TargetParams target = merge_target_defaults();
  double overlap_dist_mm = 4.0;          // a scan point this close to the merged surface (normals agreeing)
                                         // overlaps it
  double min_overlap_fraction = 0.2;     // a registered scan with less of its points on the merged surface fails
  double max_rms_mm = 5.0;               // a registered scan with a higher ICP RMS fails (0: no limit)
  int64_t min_scan_points = 100;         // a scan with fewer finite points is left out as empty
  double duplicate_radius_mm = 3.0;      // a point this close to one of another scan may duplicate it (two
                                         // Kinect views of one surface at 0.7 m differ by ~2 mm rms)
  // ... when their normals are within this angle: raw normals scatter by tens of degrees, the two sides of an
  // ear are ~180 deg apart.
  double duplicate_normal_angle_deg = 75.0;
  bool weight_by_view_angle = true;      // quality includes the cosine of the view angle; scans must then be in
                                         // their sensor's frame (sensor at the origin, as capture writes them)
  int normal_neighbours = 12;            // PCA normals for scans without normals (oriented to the origin)
};

struct MergedScanReport {
  bool merged = false;                  // its points are in the merged cloud (the reference is merged)
  bool reference = false;               // the scan that fixes the merged frame (not registered)
  std::string message;                  // why it was left out, or how registration ended
  Eigen::Matrix4d T_merged_scan = Eigen::Matrix4d::Identity();  // maps scan points into the merged frame
  Eigen::Matrix4d init_T_merged_scan = Eigen::Matrix4d::Identity();  // where the kept ICP started
  std::string start;                    // "given", or the automatic start's rotation
  bool converged = false;               // of the ICP (true for the reference)
  int iterations = 0;
  double rms_mm = 0.0;                  // ICP RMS over accepted pairs
  double inlier_fraction = 0.0;         // ICP's accepted pairs / source points used
  double overlap_fraction = 0.0;        // of its points, those on the merged surface after registration
  int attempts = 0;                     // registrations tried (a failed scan is tried again after the others)
  int64_t points_in = 0;                // finite points of the scan
  int64_t duplicates_dropped = 0;       // of its points, dropped in favour of a better merged point
  int64_t points_replaced = 0;          // merged points of earlier scans it replaced
  int64_t points_kept = 0;              // of its points, in the final merged cloud
  double seconds = 0.0;
};

struct MergeScansResult {
  bool success = false;                 // at least two scans merged
  std::string message;
  PointCloud merged;                    // mm, merged frame; N always; confidence when any scan has it (1 where
                                        // a scan had none); colours when every merged scan has them
  std::vector<int32_t> scan_of_point;   // #merged: the scan each point came from
  int reference_scan = -1;
  std::vector<MergedScanReport> scans;  // one per input scan, in input order
  int64_t duplicates_removed = 0;       // points dropped or replaced as duplicates, all scans
  double seconds = 0.0;
};

// scans: point clouds in millimetres (normals optional). Errors: fewer than 2 scans, init_T_merged_scan not
// empty and not one per scan, a non-finite start. Registration failures are data in the result.
Expected<MergeScansResult> merge_scans(const std::vector<PointCloud>& scans, const MergeScansParams& params = {},
                                       const ProgressFn& progress = {});

}  // namespace meshreel
