// Checking the photo set of a photogrammetry shoot against the thesis' rules for the base model's photos
// (ISO 100, f/8, 1/100 s, a 50 mm lens, at least 15 photos, 10 degree steps around the head, rings of cameras
// at polar angles of 45, 90 and 135 degrees), from the camera poses a reconstruction recovered: a COLMAP
// sparse model in text form or Meshroom's cameras.sfm. The readers give one plain PhotoSet; check_photo_set
// judges it and says, check by check, pass, warn or fail with a message a photographer can act on ("ring
// 90°: a 40° gap behind the subject's left ear").
//
// Angles: the polar angle of a camera is measured at the subject's centre from the up axis (0: above the
// head, 90: level with it, 180: below the chin); the azimuth from the front, growing towards the subject's
// left (90: the subject's left, 180: behind, 270: the subject's right). Lengths are in the reconstruction's
// own unit: structure from motion has no scale, so no length here is millimetres.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "meshreel/status.h"

namespace meshreel {

// One posed photo.
struct PhotoCamera {
  std::string name;  // the image as the reconstruction names it (COLMAP's NAME, Meshroom's path)
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // optical centre, model coordinates
  // Rows: the camera's right, down and viewing axes in model coordinates (COLMAP's and AliceVision's camera
  // frame: x right, y down, z forward), so p_camera = R_camera_model (p_model - center).
  Eigen::Matrix3d R_camera_model = Eigen::Matrix3d::Identity();
  double focal_px = 0.0;    // mean of fx and fy for two-focal models
  double focal_mm = 0.0;    // the lens' focal length; 0 where the sensor size is unknown (COLMAP)
  double focal_35mm = 0.0;  // 35 mm-equivalent from the field of view: focal_px * 36 / the long image side
  int width_px = 0, height_px = 0;
  int64_t intrinsic_id = -1;  // COLMAP's CAMERA_ID, Meshroom's intrinsicId
  int64_t observations = -1;  // 2D points with a 3D point (COLMAP's images.txt); -1 unknown
  // From the photo's EXIF where the reconstruction keeps it (Meshroom's view metadata); 0 unknown.
  double iso = 0.0, f_number = 0.0, exposure_s = 0.0;

  Eigen::Vector3d right() const { return R_camera_model.row(0).transpose(); }
  Eigen::Vector3d up() const { return -R_camera_model.row(1).transpose(); }  // image up: rows grow downwards
  Eigen::Vector3d forward() const { return R_camera_model.row(2).transpose(); }
};

enum class PhotoSetFormat { ColmapText, MeshroomSfm };
const char* photo_set_format_name(PhotoSetFormat f);

struct PhotoSet {
  PhotoSetFormat format = PhotoSetFormat::ColmapText;
  std::string path;                  // the folder (COLMAP) or the .sfm file read
  std::vector<PhotoCamera> cameras;  // posed photos, in name order
  int64_t unposed_photos = 0;        // listed but not reconstructed (Meshroom views without a pose)
  int64_t intrinsics = 0;            // distinct cameras / intrinsics the file defines
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points;  // sparse points, #P x 3 (may be 0 rows)
  std::vector<std::string> notes;  // what the reader noticed without failing (no points3D.txt, ...)
};

// A COLMAP sparse model in text form: `dir`/cameras.txt, images.txt and, optionally, points3D.txt. An Error
// naming the file and the line for a missing file, a malformed line, an unknown camera model or CAMERA_ID,
// a quaternion of zero length or a non-numeric field.
Expected<PhotoSet> read_colmap_text_model(const std::string& dir);

// Meshroom's (AliceVision's) cameras.sfm: intrinsics, views and poses (the optional "structure" gives the
// sparse points). An Error naming the file and the element (views[3].poseId) or, for broken JSON, the byte.
Expected<PhotoSet> read_meshroom_sfm(const std::string& path);

// `path` is a .sfm file, or a folder holding cameras.txt + images.txt (also in sparse/0 or 0 under it) or
// cameras.sfm. A folder with only a binary COLMAP model (cameras.bin) is an Error saying how to convert it.
Expected<PhotoSet> read_photo_set(const std::string& path);

enum class Verdict { Pass, Warn, Fail, Skip };  // Skip: the data cannot tell (no sensor size, no EXIF)
const char* verdict_name(Verdict v);            // "pass", "warn", "fail", "skip"

enum class SubjectCenter { Auto, ViewingRays, SparsePoints };

struct PhotoCheckParams {
  // The thesis' rules.
  int min_photos = 15;
  std::vector<double> ring_polar_angles_deg = {45.0, 90.0, 135.0};
  double ring_tolerance_deg = 15.0;  // a camera within this of a ring's polar angle belongs to it
  int min_ring_photos = 4;           // fewer cameras at one polar angle are stray shots, not a ring
  double azimuth_step_deg = 10.0;    // the rule's step between neighbouring photos of a ring
  // A gap over warn_gap_deg is one photo missing: its neighbours, 20° apart, still overlap (a 50 mm lens on
  // an APS-C body sees about 27° across), so features still match. Over max_gap_deg two or more in a row are
  // missing and the neighbours barely overlap: matching breaks there and the texture stretches.
  double warn_gap_deg = 15.0;
  double max_gap_deg = 20.0;
  // Focal length spread (max - min) / median over the photos: autofocus breathing and per-intrinsic
  // refinement move it a little; more is a zoom that moved during the shoot.
  double focal_warn_spread = 0.02;
  double focal_max_spread = 0.10;
  double lens_focal_mm = 50.0;   // the rule's lens, checked where the sensor size is known
  double lens_tolerance = 0.10;  // relative
  double sensor_width_mm = 0.0;  // the long side of the sensor, for COLMAP models (0: unknown)
  double iso = 100.0, f_number = 8.0, exposure_s = 1.0 / 100.0;  // the rule's exposure, checked from EXIF
  // Coverage: directions around the subject's centre that no camera sees at a good angle.
  int coverage_directions = 400;         // Fibonacci sphere samples
  double good_view_angle_deg = 60.0;     // between a direction (the surface normal) and the way to the camera
  int min_views_per_direction = 1;       // raise to 2 to ask for triangulation from the good views alone
  double coverage_warn_fraction = 0.98;  // seen share below this: warn; below the next: fail
  double coverage_fail_fraction = 0.90;
  // The subject. Zero vectors mean "estimate" (see PhotoCheckResult).
  SubjectCenter center_from = SubjectCenter::Auto;
  Eigen::Vector3d up_axis = Eigen::Vector3d::Zero();     // model coordinates, towards the top of the head
  Eigen::Vector3d front_axis = Eigen::Vector3d::Zero();  // from the centre towards the face
  double subject_radius = 0.0;  // model units; 0: the sparse points' median distance from the centre, or
                                // without points 0.1 of the median camera distance (a head at ~1 m)
};

struct PhotoCheck {
  std::string name;  // photos, rings, gaps, focal, lens, exposure, aim, coverage
  Verdict verdict = Verdict::Skip;
  std::string message;
};

struct PhotoRing {
  double polar_deg = 0.0;             // mean polar angle of its cameras
  double expected_polar_deg = -1.0;   // the rule's ring it stands for; -1: none within the tolerance
  std::vector<int> cameras;           // indices into PhotoSet::cameras, by azimuth
  double largest_gap_deg = 360.0;     // between neighbouring cameras around the ring (360 for one camera)
  double gap_from_azimuth_deg = 0.0;  // where that gap starts (it runs towards larger azimuths)
  double median_step_deg = 0.0;
};

struct CoverageRegion {
  std::string name;       // "top of the head", "under the chin", "front left", "upper back", ...
  int directions = 0;     // unseen sample directions in it
  double fraction = 0.0;  // of all sample directions
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // their mean, unit, model coordinates
};

struct PhotoCheckResult {
  int photos = 0;
  // The subject's centre: with Auto, the least-squares point nearest every camera's viewing ray (where the
  // photographer aimed, untouched by background points), or the sparse points' coordinate-wise median when
  // the rays are nearly parallel; the cameras' centroid when neither exists.
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  std::string center_method;  // "viewing rays", "sparse points", "camera centroid", "given"
  Eigen::Vector3d center_from_rays = Eigen::Vector3d::Zero(), center_from_points = Eigen::Vector3d::Zero();
  bool have_rays_center = false, have_points_center = false;
  // The up axis: perpendicular to the cameras' horizontal image axes (a photographer keeps the horizon
  // level, so each photo's right axis, or its up axis for a portrait-held photo, is horizontal whatever
  // the pitch), signed like the mean image-up vector; the mean image-up alone when those axes do not span
  // a plane.
  Eigen::Vector3d up = Eigen::Vector3d::UnitY();
  std::string up_method;    // "camera horizons", "mean image up", "given"
  int portrait_photos = 0;  // held on their side (the image's up axis was the horizontal one)
  Eigen::Vector3d front = Eigen::Vector3d::UnitZ();  // horizontal, from the centre towards the face
  std::string front_from;  // "given", or the first photo by name (assumed to face the subject)
  double subject_radius = 0.0, median_camera_distance = 0.0;
  std::vector<double> polar_deg, azimuth_deg;  // per camera
  std::vector<PhotoRing> rings;                // by polar angle
  std::vector<double> missing_rings_deg;       // the rule's rings with no ring found
  std::vector<int> cameras_outside_rings;      // indices
  double focal_min_px = 0, focal_max_px = 0, focal_median_px = 0, focal_relative_spread = 0;
  double focal_min_35mm = 0, focal_max_35mm = 0;
  double focal_min_mm = 0, focal_max_mm = 0;  // 0 where unknown
  std::vector<int> cameras_not_aimed;         // the centre falls outside their frame (or behind them)
  int coverage_directions = 0;
  double coverage_fraction = 0.0;                  // of the sample directions seen at a good angle
  std::vector<Eigen::Vector3d> unseen_directions;  // unit, model coordinates
  std::vector<CoverageRegion> unseen_regions;      // largest first
  std::vector<PhotoCheck> checks;
  Verdict verdict = Verdict::Skip;  // the worst of the checks' (skips ignored)
};

// Judges `set`. Never fails: a set too small to judge gets failing checks that say so.
PhotoCheckResult check_photo_set(const PhotoSet& set, const PhotoCheckParams& params = {});

}  // namespace meshreel
