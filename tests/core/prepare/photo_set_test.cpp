// The photo-set checks (photo_set.h) on synthetic shoots with known answers, written as COLMAP text models
// and as Meshroom cameras.sfm; and bad input, which must give an Error naming the file and the line or
// element, never a crash.
#include "meshreel/photo_set.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>

#include "photo_set_synthetic.h"
#include "test_support.h"

using namespace meshreel;
using namespace meshreel::photo_test;
using meshreel::test_support::TempDir;
using meshreel::test_support::write_text;

namespace {

const PhotoCheck& check(const PhotoCheckResult& r, const std::string& name) {
  for (const PhotoCheck& c : r.checks)
    if (c.name == name) return c;
  static const PhotoCheck none{"absent", Verdict::Skip, "absent"};
  ADD_FAILURE() << "no check " << name;
  return none;
}

std::string dump(const PhotoCheckResult& r) {
  std::string s = "verdict " + std::string(verdict_name(r.verdict)) + "\n";
  for (const PhotoCheck& c : r.checks)
    s += "  " + c.name + " " + verdict_name(c.verdict) + ": " + c.message + "\n";
  return s;
}

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / M_PI;
}

PhotoCheckResult check_colmap(const Shoot& s, const PhotoCheckParams& p = {}) {
  TempDir d;
  write_colmap(d.path(), s);
  auto set = read_photo_set(d.path().string());
  EXPECT_TRUE(set.ok()) << (set.ok() ? "" : set.error().message);
  if (!set.ok()) return {};
  return check_photo_set(*set, p);
}

// Expects an Error from reading `dir` whose message holds every piece of `parts`.
void expect_error(const std::string& dir, std::initializer_list<std::string> parts) {
  auto set = read_photo_set(dir);
  ASSERT_FALSE(set.ok()) << "read " << set->cameras.size() << " cameras from " << dir;
  for (const std::string& p : parts)
    EXPECT_NE(set.error().message.find(p), std::string::npos) << set.error().message;
}

}  // namespace

TEST(PhotoSet, GoodShootPassesEveryRule) {
  const Shoot s = make_shoot({});
  TempDir d;
  write_colmap(d.path(), s);
  auto set = read_colmap_text_model(d.path().string());
  ASSERT_TRUE(set.ok()) << set.error().message;
  ASSERT_EQ(set->cameras.size(), 108u);
  EXPECT_EQ(set->points.rows(), 2000);
  EXPECT_EQ(set->intrinsics, 1);
  EXPECT_EQ(set->cameras[0].name, "IMG_0001.jpg");
  EXPECT_EQ(set->cameras[0].observations, 2);  // point ids 1 and 2; -1 is unmatched
  // The pose round trip: the centre is -R^T t and the rotation is world to camera.
  EXPECT_LT((set->cameras[0].center - s.cameras[0].center).norm(), 1e-9);
  EXPECT_LT((set->cameras[0].R_camera_model - s.cameras[0].R_camera_model).norm(), 1e-9);
  EXPECT_NEAR(set->cameras[0].focal_35mm, 50.0 * 36.0 / 23.5, 1e-6);  // 50 mm on APS-C: 76.6 mm equivalent

  const PhotoCheckResult r = check_photo_set(*set);
  EXPECT_EQ(r.verdict, Verdict::Pass) << dump(r);
  EXPECT_EQ(r.photos, 108);
  EXPECT_EQ(r.center_method, "viewing rays");
  EXPECT_LT((r.center - s.head_center).norm(), 0.01 * kWorldScale) << r.center.transpose();
  EXPECT_TRUE(r.have_points_center);
  EXPECT_LT((r.center_from_points - s.head_center).norm(), 0.01 * kWorldScale);
  EXPECT_LT(angle_deg(r.up, s.up), 1.0) << r.up.transpose() << " vs " << s.up.transpose();
  EXPECT_EQ(r.up_method, "camera horizons");
  EXPECT_LT(angle_deg(r.front, s.front), 3.0);
  EXPECT_NEAR(r.subject_radius, 0.095 * kWorldScale, 0.015 * kWorldScale);
  ASSERT_EQ(r.rings.size(), 3u) << dump(r);
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(r.rings[k].cameras.size(), 36u);
    EXPECT_NEAR(r.rings[k].polar_deg, 45.0 * double(k + 1), 1.5);
    EXPECT_EQ(r.rings[k].expected_polar_deg, 45.0 * double(k + 1));
    EXPECT_LT(r.rings[k].largest_gap_deg, 14.0);
    EXPECT_NEAR(r.rings[k].median_step_deg, 10.0, 1.5);
  }
  EXPECT_TRUE(r.missing_rings_deg.empty());
  EXPECT_TRUE(r.cameras_outside_rings.empty());
  EXPECT_TRUE(r.cameras_not_aimed.empty());
  EXPECT_DOUBLE_EQ(r.coverage_fraction, 1.0) << check(r, "coverage").message;
  EXPECT_TRUE(r.unseen_regions.empty());
  EXPECT_LT(r.focal_relative_spread, 1e-9);
  EXPECT_EQ(check(r, "lens").verdict, Verdict::Skip);      // COLMAP has no sensor size
  EXPECT_EQ(check(r, "exposure").verdict, Verdict::Skip);  // nor EXIF
  EXPECT_EQ(check(r, "photos").verdict, Verdict::Pass);
}

TEST(PhotoSet, SensorWidthLetsColmapCheckTheLens) {
  PhotoCheckParams p;
  p.sensor_width_mm = 23.5;
  const PhotoCheckResult r = check_colmap(make_shoot({}), p);
  EXPECT_EQ(check(r, "lens").verdict, Verdict::Pass) << check(r, "lens").message;
  EXPECT_NEAR(r.focal_min_mm, 50.0, 1e-6);
  p.sensor_width_mm = 36.0;  // the same pixels on a full-frame sensor: a 76.6 mm lens
  EXPECT_EQ(check(check_colmap(make_shoot({}), p), "lens").verdict, Verdict::Warn);
}

TEST(PhotoSet, MissingRingFailsAndLeavesTheChinUnseen) {
  ShootParams sp;
  sp.ring_polar_deg = {90.0, 45.0};
  const Shoot s = make_shoot(sp);
  const PhotoCheckResult r = check_colmap(s);
  EXPECT_EQ(r.verdict, Verdict::Fail) << dump(r);
  EXPECT_EQ(check(r, "rings").verdict, Verdict::Fail);
  ASSERT_EQ(r.missing_rings_deg.size(), 1u);
  EXPECT_EQ(r.missing_rings_deg[0], 135.0);
  EXPECT_NE(check(r, "rings").message.find("135°"), std::string::npos) << check(r, "rings").message;
  EXPECT_NE(check(r, "rings").message.find("below the head"), std::string::npos);
  EXPECT_EQ(r.rings.size(), 2u);
  EXPECT_EQ(check(r, "gaps").verdict, Verdict::Pass);
  // Without the low ring, directions more than ~60° past level are seen by nobody at a good angle.
  EXPECT_LT(r.coverage_fraction, 0.96);
  EXPECT_GT(r.coverage_fraction, 0.85);
  ASSERT_FALSE(r.unseen_regions.empty());
  EXPECT_EQ(r.unseen_regions[0].name, "under the chin");
  EXPECT_LT(angle_deg(r.unseen_regions[0].direction, -s.up), 10.0);
}

TEST(PhotoSet, FortyDegreeGapFailsAndSaysWhere) {
  ShootParams sp;
  sp.skip_azimuths_deg = {130.0, 140.0, 150.0};  // behind the subject's left ear
  const PhotoCheckResult r = check_colmap(make_shoot(sp));
  EXPECT_EQ(r.verdict, Verdict::Fail) << dump(r);
  const PhotoCheck& g = check(r, "gaps");
  EXPECT_EQ(g.verdict, Verdict::Fail);
  EXPECT_NE(g.message.find("ring 90°"), std::string::npos) << g.message;
  EXPECT_NE(g.message.find("back left"), std::string::npos) << g.message;
  EXPECT_NE(g.message.find("3 photos missing"), std::string::npos) << g.message;
  ASSERT_EQ(r.rings.size(), 3u);
  EXPECT_NEAR(r.rings[1].largest_gap_deg, 40.0, 3.5);
  EXPECT_NEAR(r.rings[1].gap_from_azimuth_deg, 120.0, 2.0);
  EXPECT_EQ(check(r, "rings").verdict, Verdict::Pass);
  EXPECT_EQ(check(r, "photos").verdict, Verdict::Pass);

  sp.skip_azimuths_deg = {140.0};  // one photo: a 20° gap is a warning, not a failure
  const PhotoCheckResult one = check_colmap(make_shoot(sp));
  EXPECT_EQ(check(one, "gaps").verdict, Verdict::Warn) << dump(one);
  EXPECT_EQ(one.verdict, Verdict::Warn);
}

TEST(PhotoSet, TooFewPhotosFail) {
  ShootParams sp;
  sp.step_deg = 90.0;  // 4 per ring, 12 in all
  const PhotoCheckResult r = check_colmap(make_shoot(sp));
  EXPECT_EQ(r.photos, 12);
  EXPECT_EQ(check(r, "photos").verdict, Verdict::Fail) << dump(r);
  EXPECT_NE(check(r, "photos").message.find("only 12"), std::string::npos);
  EXPECT_EQ(check(r, "gaps").verdict, Verdict::Fail);
  EXPECT_EQ(r.verdict, Verdict::Fail);
}

TEST(PhotoSet, MixedFocalLengthsFail) {
  ShootParams sp;
  sp.other_focal_px = sp.focal_px * 35.0 / 50.0;  // half the photos at 35 mm
  const PhotoCheckResult r = check_colmap(make_shoot(sp));
  const PhotoCheck& f = check(r, "focal");
  EXPECT_EQ(f.verdict, Verdict::Fail) << dump(r);
  EXPECT_NEAR(r.focal_relative_spread, 0.3 * 2 / 1.7, 0.05);  // (50 - 35) / the median, between the two
  EXPECT_NEAR(r.focal_min_35mm, 35.0 * 36 / 23.5, 0.1);
  EXPECT_NEAR(r.focal_max_35mm, 50.0 * 36 / 23.5, 0.1);
  EXPECT_NE(f.message.find("zoom"), std::string::npos);
  EXPECT_EQ(r.verdict, Verdict::Fail);
  EXPECT_EQ(check(r, "rings").verdict, Verdict::Pass);
}

TEST(PhotoSet, MeshroomGivesTheSameAnswer) {
  const Shoot s = make_shoot({});
  TempDir d;
  write_colmap(d.path() / "colmap", s);
  write_meshroom(d.path() / "meshroom" / "cameras.sfm", s);
  auto colmap = read_photo_set((d.path() / "colmap").string());
  auto meshroom = read_photo_set((d.path() / "meshroom").string());  // the folder: cameras.sfm found in it
  ASSERT_TRUE(colmap.ok()) << colmap.error().message;
  ASSERT_TRUE(meshroom.ok()) << meshroom.error().message;
  EXPECT_EQ(meshroom->format, PhotoSetFormat::MeshroomSfm);
  ASSERT_EQ(meshroom->cameras.size(), colmap->cameras.size());
  EXPECT_EQ(meshroom->points.rows(), colmap->points.rows());
  for (size_t i = 0; i < colmap->cameras.size(); ++i) {
    EXPECT_EQ(meshroom->cameras[i].name, colmap->cameras[i].name);
    EXPECT_LT((meshroom->cameras[i].center - colmap->cameras[i].center).norm(), 1e-9);
    EXPECT_LT((meshroom->cameras[i].R_camera_model - colmap->cameras[i].R_camera_model).norm(), 1e-9);
    EXPECT_NEAR(meshroom->cameras[i].focal_px, colmap->cameras[i].focal_px, 1e-6);
  }
  EXPECT_NEAR(meshroom->cameras[0].focal_mm, 50.0, 1e-6);
  EXPECT_EQ(meshroom->cameras[0].iso, 100.0);
  EXPECT_EQ(meshroom->cameras[0].f_number, 8.0);
  EXPECT_EQ(meshroom->cameras[0].exposure_s, 0.01);

  const PhotoCheckResult a = check_photo_set(*colmap), b = check_photo_set(*meshroom);
  EXPECT_EQ(b.verdict, Verdict::Pass) << dump(b);
  EXPECT_EQ(a.verdict, b.verdict);
  EXPECT_LT((a.center - b.center).norm(), 1e-9);
  EXPECT_LT((a.up - b.up).norm(), 1e-9);
  ASSERT_EQ(a.rings.size(), b.rings.size());
  for (size_t k = 0; k < a.rings.size(); ++k) {
    EXPECT_EQ(a.rings[k].cameras, b.rings[k].cameras);
    EXPECT_NEAR(a.rings[k].largest_gap_deg, b.rings[k].largest_gap_deg, 1e-9);
  }
  EXPECT_EQ(a.coverage_fraction, b.coverage_fraction);
  // What only Meshroom knows: the sensor (so the lens) and the EXIF exposure.
  EXPECT_EQ(check(b, "lens").verdict, Verdict::Pass) << check(b, "lens").message;
  EXPECT_EQ(check(b, "exposure").verdict, Verdict::Pass) << check(b, "exposure").message;

  // The file itself, and the folders a Meshroom project and a COLMAP project put them in.
  EXPECT_TRUE(read_photo_set((d.path() / "meshroom" / "cameras.sfm").string()).ok());
  write_meshroom(d.path() / "project" / "MeshroomCache" / "StructureFromMotion" / "a1b2" / "cameras.sfm", s);
  EXPECT_TRUE(read_photo_set((d.path() / "project").string()).ok());
  write_colmap(d.path() / "colmap_project" / "sparse" / "0", s);
  auto nested = read_photo_set((d.path() / "colmap_project").string());
  ASSERT_TRUE(nested.ok()) << nested.error().message;
  EXPECT_EQ(nested->format, PhotoSetFormat::ColmapText);
  auto by_file = read_photo_set((d.path() / "colmap" / "images.txt").string());
  ASSERT_TRUE(by_file.ok()) << by_file.error().message;
}

TEST(PhotoSet, MeshroomUnposedViewsAndExposureWarn) {
  const Shoot s = make_shoot({});
  TempDir d;
  const std::string sfm = d.file("cameras.sfm");
  write_meshroom(sfm, s, 23.5, true, false);
  // A view whose pose SfM did not find, and an ISO that differs on one photo.
  std::string text = test_support::read_text(sfm);
  text.replace(text.find("\"views\": [\n") + 11, 0,
               "{\"viewId\": \"999\", \"poseId\": \"999\", \"intrinsicId\": \"1000\", \"path\": "
               "\"/x/blurred.jpg\"},\n");
  text.replace(text.find("\"100\""), 5, "\"400\"");
  write_text(sfm, text);
  auto set = read_photo_set(sfm);
  ASSERT_TRUE(set.ok()) << set.error().message;
  EXPECT_EQ(set->unposed_photos, 1);
  EXPECT_EQ(set->points.rows(), 0);
  ASSERT_FALSE(set->notes.empty());
  const PhotoCheckResult r = check_photo_set(*set);
  EXPECT_EQ(check(r, "photos").verdict, Verdict::Warn) << dump(r);
  EXPECT_NE(check(r, "photos").message.find("1 more could not be placed"), std::string::npos);
  EXPECT_EQ(check(r, "exposure").verdict, Verdict::Warn);
  EXPECT_NE(check(r, "exposure").message.find("ISO 100 to 400"), std::string::npos)
      << check(r, "exposure").message;
  EXPECT_EQ(r.center_method, "viewing rays");  // no points needed
  EXPECT_DOUBLE_EQ(r.coverage_fraction, 1.0);
}

TEST(PhotoSet, PortraitPhotosAndNoPointsStillFindUp) {
  ShootParams sp;
  sp.portrait_every = 3;
  sp.points = 0;
  const Shoot s = make_shoot(sp);
  const PhotoCheckResult r = check_colmap(s);
  EXPECT_LT(angle_deg(r.up, s.up), 1.0) << r.up.transpose();
  EXPECT_EQ(r.portrait_photos, 36);
  EXPECT_FALSE(r.have_points_center);
  EXPECT_NEAR(r.subject_radius, 0.1 * 1.2 * kWorldScale, 0.01 * kWorldScale);  // 0.1 of the camera distance
  EXPECT_EQ(r.verdict, Verdict::Pass) << dump(r);
}

TEST(PhotoSet, GivenAxesAndSparsePointCentre) {
  const Shoot s = make_shoot({});
  PhotoCheckParams p;
  p.up_axis = s.up;
  p.front_axis = -s.front;  // the face is where the back was: regions turn round
  p.center_from = SubjectCenter::SparsePoints;
  ShootParams sp;
  sp.skip_azimuths_deg = {130.0, 140.0, 150.0};
  const PhotoCheckResult r = check_colmap(make_shoot(sp), p);
  EXPECT_EQ(r.up_method, "given");
  EXPECT_EQ(r.front_from, "given");
  EXPECT_EQ(r.center_method, "sparse points");
  EXPECT_NE(check(r, "gaps").message.find("front right"), std::string::npos) << check(r, "gaps").message;
}

TEST(PhotoSet, CamerasLookingAwayFailAim) {
  Shoot s = make_shoot({});
  // Turned half round about their up axes: each looks away from the head (a convention mix-up).
  for (ShotCamera& c : s.cameras)
    c.R_camera_model = Eigen::Vector3d(-1, 1, -1).asDiagonal() * c.R_camera_model;
  const PhotoCheckResult r = check_colmap(s);
  EXPECT_EQ(check(r, "aim").verdict, Verdict::Fail) << dump(r);
  EXPECT_EQ(r.cameras_not_aimed.size(), 108u);
  EXPECT_EQ(check(r, "coverage").verdict, Verdict::Fail);
  EXPECT_EQ(r.coverage_fraction, 0.0);
}

TEST(PhotoSet, EmptySetFailsWithoutCrashing) {
  const PhotoCheckResult r = check_photo_set(PhotoSet{});
  EXPECT_EQ(r.verdict, Verdict::Fail);
  EXPECT_EQ(check(r, "photos").verdict, Verdict::Fail);
  EXPECT_EQ(check(r, "coverage").verdict, Verdict::Skip);
}

TEST(PhotoSet, BadColmapInputNamesTheFileAndLine) {
  TempDir d;
  const std::string dir = d.path().string();
  // No files at all, and only cameras.txt.
  expect_error(dir, {"no COLMAP text model"});
  expect_error(d.file("nothing_here"), {"no such file"});
  write_text(d.file("cameras.txt"), "# c\n1 PINHOLE 100 80 50 50 50 40\n");
  EXPECT_FALSE(read_photo_set(dir).ok());  // images.txt missing: not a model
  {
    auto r = read_colmap_text_model(dir);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.error().message.find("images.txt: no such file"), std::string::npos) << r.error().message;
  }
  const std::string good_image = "1 1 0 0 0 0 0 1 1 a.jpg\n\n";
  auto images = [&](const std::string& text) { write_text(d.file("images.txt"), "# header\n" + text); };
  images(good_image);
  ASSERT_TRUE(read_photo_set(dir).ok());

  images("1 1 0 0 0 0 0\n\n");
  expect_error(dir, {"images.txt:2:", "missing TZ"});
  images(good_image + "2 0 0 0 0 0 0 1 1 b.jpg\n\n");
  expect_error(dir, {"images.txt:4:", "zero length"});
  images("1 1 0 x 0 0 0 1 1 a.jpg\n\n");
  expect_error(dir, {"images.txt:2:", "QY 'x' is not a number"});
  images("1 1 0 0 0 0 0 1 7 a.jpg\n\n");
  expect_error(dir, {"images.txt:2:", "CAMERA_ID 7 is not in cameras.txt"});
  images("1 1 0 0 0 nan 0 1 1 a.jpg\n\n");
  expect_error(dir, {"images.txt:2:", "TX 'nan'"});
  images("1 1 0 0 0 0 0 1 1\n\n");
  expect_error(dir, {"images.txt:2:", "missing NAME"});
  images(good_image + "1 1 0 0 0 0 0 1 1 b.jpg\n\n");
  expect_error(dir, {"images.txt:4:", "IMAGE_ID 1 appears twice"});
  images("1 1 0 0 0 0 0 1 1 a.jpg\n1.5 2.5\n");
  expect_error(dir, {"images.txt:3:", "missing POINT3D_ID"});
  images("1 1 0 0 0 0 0 1 1 a.jpg\n1.5 2.5 z\n");
  expect_error(dir, {"images.txt:3:", "POINT3D_ID 'z'"});
  images("1 1 0 0 0 0 0 1 1 a.jpg");  // no final newline and no points line: accepted
  ASSERT_TRUE(read_photo_set(dir).ok());
  images(good_image);

  auto cameras = [&](const std::string& text) { write_text(d.file("cameras.txt"), "# c\n" + text); };
  cameras("1 PINHOLE 100 80 50 50 50\n");
  expect_error(dir, {"cameras.txt:2:", "PINHOLE has 4 parameters, found 3"});
  cameras("1 PINHOLE 100 80 50 50 50 40 9\n");
  expect_error(dir, {"cameras.txt:2:", "more follow"});
  cameras("1 PANORAMA 100 80 50 50 50 40\n");
  expect_error(dir, {"cameras.txt:2:", "unknown camera model 'PANORAMA'"});
  cameras("1 SIMPLE_PINHOLE 99999999999 80 50 50 40\n");
  expect_error(dir, {"cameras.txt:2:", "image size"});
  cameras("1 SIMPLE_PINHOLE 100 80 -5 50 40\n");
  expect_error(dir, {"cameras.txt:2:", "not positive"});
  cameras("one SIMPLE_PINHOLE 100 80 5 50 40\n");
  expect_error(dir, {"cameras.txt:2:", "CAMERA_ID 'one'"});
  cameras("1 SIMPLE_PINHOLE 100 80 5 50 40\n1 PINHOLE 100 80 5 5 50 40\n");
  expect_error(dir, {"cameras.txt:3:", "defined twice"});
  cameras("1 FULL_OPENCV 100 80 60 70 50 40 0 0 0 0 0 0 0 0\n");
  auto full = read_photo_set(dir);
  ASSERT_TRUE(full.ok()) << full.error().message;
  EXPECT_EQ(full->cameras[0].focal_px, 65.0);  // the mean of fx and fy

  write_text(d.file("points3D.txt"),
             "# p\n1 0.5 0.5 0.5 10 20 30 0.1 1 0\n2 0.5 oops 0.5 10 20 30 0.1 1 0\n");
  expect_error(dir, {"points3D.txt:3:", "Y 'oops' is not a number"});
  write_text(d.file("points3D.txt"), "# p\n1 0.5 0.5 0.5 10 20\n");
  expect_error(dir, {"points3D.txt:2:", "missing B"});
  std::filesystem::remove(d.file("points3D.txt"));
  auto no_points = read_photo_set(dir);
  ASSERT_TRUE(no_points.ok());
  EXPECT_EQ(no_points->points.rows(), 0);
  ASSERT_EQ(no_points->notes.size(), 1u);
  EXPECT_NE(no_points->notes[0].find("points3D.txt"), std::string::npos);

  // A binary model only: say how to convert it.
  TempDir b;
  write_text(b.file("sparse/0/cameras.bin"), std::string(64, '\0'));
  expect_error(b.path().string(), {"binary COLMAP model", "model_converter", "--output_type TXT"});
}

TEST(PhotoSet, BadMeshroomInputNamesTheElement) {
  TempDir d;
  const std::string sfm = d.file("cameras.sfm");
  write_meshroom(sfm, make_shoot({}));
  const std::string good = test_support::read_text(sfm);
  auto with = [&](const std::string& from, const std::string& to) {
    std::string t = good;
    const size_t at = t.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) t.replace(at, from.size(), to);
    write_text(sfm, t);
  };
  with("\"views\": [", "\"views\": [[");
  expect_error(sfm, {"cameras.sfm: byte ", "not valid JSON"});
  with("\"poses\": [", "\"nothing\": [");
  auto unposed = read_photo_set(sfm);  // no poses at all: every view unposed, nothing judged
  ASSERT_TRUE(unposed.ok());
  EXPECT_EQ(unposed->cameras.size(), 0u);
  EXPECT_EQ(unposed->unposed_photos, 108);
  EXPECT_EQ(check_photo_set(*unposed).verdict, Verdict::Fail);
  with("\"intrinsicId\": \"1000\", \"path\"", "\"intrinsicId\": \"77\", \"path\"");
  expect_error(sfm, {"cameras.sfm: views[0].intrinsicId: 77 is not in \"intrinsics\""});
  with("\"rotation\": [\"", "\"rotation\": [\"1\", \"");
  expect_error(sfm, {"poses[0].pose.transform.rotation", "expected 9 numbers"});
  with("\"center\": [\"", "\"center\": [\"north\", \"");
  expect_error(sfm, {"poses[0].pose.transform.center", "expected 3 numbers"});
  with("\"center\": [\"", "\"center\": [\"x");
  expect_error(sfm, {"poses[0].pose.transform.center[0]", "expected a number"});
  with("\"poseId\": \"1\", \"pose\"", "\"poseId\": \"one\", \"pose\"");
  expect_error(sfm, {"poses[0].poseId", "expected an integer"});
  with("\"pxFocalLength\": \"", "\"pxFocalLength\": \"f");
  expect_error(sfm, {"intrinsics[0].pxFocalLength", "expected a number"});
  with("\"width\": \"6000\"", "\"width\": \"-6000\"");
  expect_error(sfm, {"intrinsics[0]", "image size"});
  // A rotation that is not one (a zero matrix, as a zero quaternion would be).
  std::string t = good;
  const size_t r0 = t.find("\"rotation\": [");
  const size_t r1 = t.find(']', r0);
  t.replace(r0, r1 - r0 + 1, "\"rotation\": [\"0\",\"0\",\"0\",\"0\",\"0\",\"0\",\"0\",\"0\",\"0\"]");
  write_text(sfm, t);
  expect_error(sfm, {"poses[0].pose.transform.rotation", "is not a rotation"});
  write_text(sfm, "[1, 2, 3]");
  expect_error(sfm, {"not an SfMData JSON object"});
  write_text(sfm, "{\"views\": 5}");
  expect_error(sfm, {"views", "expected an array"});
  write_text(sfm, "");
  expect_error(sfm, {"byte", "not valid JSON"});
}
