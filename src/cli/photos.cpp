// meshreel photos: checks a photogrammetry shoot's camera poses (a COLMAP text model or Meshroom's
// cameras.sfm) against the thesis' photo rules (photo_set.h), optionally running COLMAP first.
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/photo_set.h"
#include "registration_common.h"

extern char** environ;

namespace meshreel::cli {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

constexpr const char* kHelp = R"(usage: meshreel photos MODEL [--report R.json] [options]
       meshreel photos --run IMAGES_DIR --out MODEL_DIR [--report R.json] [options]

Checks the photos of a photogrammetry shoot against the thesis' rules (ISO 100, f/8, 1/100 s, a 50 mm lens,
at least 15 photos, 10 degree steps around the head, rings at polar angles 45, 90 and 135 degrees, measured
from the top of the head), from the camera poses a reconstruction found. MODEL is a COLMAP text model
folder (cameras.txt, images.txt, points3D.txt; also found in MODEL/sparse/0), a Meshroom cameras.sfm or a
folder holding one (also a Meshroom project's MeshroomCache/StructureFromMotion/*/cameras.sfm).
Each check prints PASS, WARN, FAIL or SKIP (the data cannot tell) with what to do; then the verdict.
Exit code 0 whatever the verdict (with --strict, 2 when it is FAIL); 1 when MODEL cannot be read.
Options:
  --report R.json         every check, the rings, the gaps, the focal lengths and the unseen regions
  --run IMAGES_DIR        run COLMAP first (feature_extractor, exhaustive_matcher, mapper on the CPU,
                          model_converter to text) into --out MODEL_DIR; needs `colmap` on PATH
  --sensor-width-mm W     the sensor's long side, so a COLMAP model's focal length can be checked in mm
  --up X,Y,Z              the model's up axis (default: estimated from the cameras' horizons)
  --front X,Y,Z           from the head towards the face (default: towards the first photo by name)
  --center rays|points    the subject's centre from the cameras' viewing rays or the sparse points' median
                          (default: rays, points when the rays are nearly parallel)
  --rings A,B,...         the rings' polar angles in degrees (default 45,90,135)
  --min-photos N          default 15
  --max-gap-deg G         a larger gap in a ring fails (default 20: two photos missing in a row)
  --strict                exit code 2 when the verdict is FAIL
)";

std::string vec_text(const Eigen::Vector3d& v) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.4g, %.4g, %.4g)", v.x(), v.y(), v.z());
  return b;
}

ojson vec_json(const Eigen::Vector3d& v) { return ojson::array({v.x(), v.y(), v.z()}); }

Eigen::Vector3d vector_option(const Args& args, const char* name) {
  const auto s = args.get(name);
  if (!s) return Eigen::Vector3d::Zero();
  const std::vector<double> v = number_list(*s, name);
  if (v.size() != 3 || Eigen::Vector3d(v[0], v[1], v[2]).norm() == 0)
    throw UsageError(std::string("--") + name + " expects a non-zero X,Y,Z, got '" + *s + "'");
  return {v[0], v[1], v[2]};
}

std::string upper(const char* s) {
  std::string u(s);
  for (char& c : u) c = char(std::toupper(static_cast<unsigned char>(c)));
  return u;
}

// The first `colmap` on PATH, or empty.
std::string find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::string p(path);
  size_t start = 0;
  while (start <= p.size()) {
    const size_t colon = p.find(':', start);
    const std::string dir = p.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    const fs::path candidate = fs::path(dir.empty() ? "." : dir) / program;
    if (::access(candidate.c_str(), X_OK) == 0 && fs::is_regular_file(candidate)) return candidate.string();
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return {};
}

// Runs `argv` (no shell: paths with spaces need no quoting), its output going to ours.
void run_step(const std::vector<std::string>& argv) {
  std::string shown;
  for (const std::string& a : argv) shown += (shown.empty() ? "" : " ") + a;
  std::printf("run: %s\n", shown.c_str());
  std::fflush(stdout);
  std::vector<char*> cargv;
  for (const std::string& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  pid_t pid = 0;
  if (int e = ::posix_spawn(&pid, argv[0].c_str(), nullptr, nullptr, cargv.data(), environ); e != 0)
    throw UsageError("could not start " + argv[0] + ": " + std::strerror(e));
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw UsageError("waiting for " + argv[0] + ": " + std::strerror(errno));
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw UsageError(
        "colmap " + argv[1] + " failed (" +
        (WIFEXITED(status) ? "exit code " + std::to_string(WEXITSTATUS(status)) : std::string("killed")) +
        ")");
}

// COLMAP's sparse pipeline on the CPU (option names of COLMAP 3.x), then the first model as text into
// `out`. Tested where Debian's colmap is installed (CliPhotos.RunPosesRenderedPhotosOfTheHeadWithColmap).
void run_colmap(const std::string& images, const std::string& out) {
  const std::string colmap = find_on_path("colmap");
  if (colmap.empty())
    throw UsageError(
        "colmap is not installed (no `colmap` on PATH); install COLMAP, or run it yourself and give "
        "meshreel photos its text model folder (colmap model_converter --output_type TXT)");
  if (!fs::is_directory(images)) throw UsageError(images + ": not a folder of images");
  std::error_code ec;
  fs::create_directories(fs::path(out) / "sparse", ec);
  if (ec) throw UsageError(out + ": cannot create it (" + ec.message() + ")");
  const std::string db = (fs::path(out) / "database.db").string();
  const std::string sparse = (fs::path(out) / "sparse").string();
  run_step({colmap, "feature_extractor", "--database_path", db, "--image_path", images,
            "--SiftExtraction.use_gpu", "0"});
  run_step({colmap, "exhaustive_matcher", "--database_path", db, "--SiftMatching.use_gpu", "0"});
  run_step({colmap, "mapper", "--database_path", db, "--image_path", images, "--output_path", sparse});
  const fs::path model = fs::path(sparse) / "0";
  if (!fs::is_directory(model))
    throw UsageError("colmap mapper made no model in " + sparse + ": the photos did not match");
  run_step({colmap, "model_converter", "--input_path", model.string(), "--output_path", out, "--output_type",
            "TXT"});
}

}  // namespace

int cmd_photos(const Argv& argv) {
  Args args(argv,
            {"report", "run", "out", "sensor-width-mm", "up", "front", "center", "rings", "min-photos",
             "max-gap-deg"},
            {"help", "strict"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  PhotoCheckParams params;
  params.sensor_width_mm = args.get_double("sensor-width-mm", 0.0);
  if (!(params.sensor_width_mm >= 0)) throw UsageError("--sensor-width-mm expects a width in mm > 0");
  params.up_axis = vector_option(args, "up");
  params.front_axis = vector_option(args, "front");
  if (auto c = args.get("center")) {
    if (*c == "rays")
      params.center_from = SubjectCenter::ViewingRays;
    else if (*c == "points")
      params.center_from = SubjectCenter::SparsePoints;
    else
      throw UsageError("--center expects rays or points, got '" + *c + "'");
  }
  if (auto r = args.get("rings")) {
    params.ring_polar_angles_deg = number_list(*r, "rings");
    for (double a : params.ring_polar_angles_deg)
      if (!(a >= 0 && a <= 180))
        throw UsageError("--rings: polar angles are 0 to 180 degrees, got '" + *r + "'");
  }
  params.min_photos = args.get_int("min-photos", params.min_photos);
  if (params.min_photos < 1) throw UsageError("--min-photos expects N >= 1");
  params.max_gap_deg = args.get_double("max-gap-deg", params.max_gap_deg);
  if (!(params.max_gap_deg > 0 && params.max_gap_deg <= 360))
    throw UsageError("--max-gap-deg expects 0 < G <= 360");
  params.warn_gap_deg = std::min(params.warn_gap_deg, params.max_gap_deg);

  std::string model;
  if (auto run = args.get("run")) {
    const auto out = args.get("out");
    if (!out) throw UsageError("--run IMAGES_DIR needs --out MODEL_DIR");
    if (!args.positional().empty())
      throw UsageError("give --run IMAGES_DIR --out MODEL_DIR or MODEL, not both");
    run_colmap(*run, *out);
    model = *out;
  } else {
    if (args.get("out")) throw UsageError("--out goes with --run");
    if (args.positional().size() != 1) throw UsageError("needs one MODEL folder or .sfm file (see --help)");
    model = args.positional()[0];
  }

  auto set = read_photo_set(model);
  if (!set) throw UsageError(set.error().message);
  const PhotoCheckResult r = check_photo_set(*set, params);

  std::printf("%s (%s): %d posed photos, %lld sparse points, %lld set%s of intrinsics\n", set->path.c_str(),
              photo_set_format_name(set->format), r.photos, (long long)set->points.rows(),
              (long long)set->intrinsics, set->intrinsics == 1 ? "" : "s");
  for (const std::string& n : set->notes) std::printf("note: %s\n", n.c_str());
  if (r.photos > 0) {
    std::printf("subject: centre %s from the %s, radius %.3g; up %s from the %s; front: %s\n",
                vec_text(r.center).c_str(), r.center_method.c_str(), r.subject_radius, vec_text(r.up).c_str(),
                r.up_method.c_str(), r.front_from.c_str());
  }
  std::string failing;
  int skipped = 0;
  for (const PhotoCheck& c : r.checks) {
    std::printf("  %-4s  %-9s %s\n", upper(verdict_name(c.verdict)).c_str(), c.name.c_str(),
                c.message.c_str());
    if (c.verdict == Verdict::Fail || (r.verdict == Verdict::Warn && c.verdict == Verdict::Warn))
      failing += (failing.empty() ? "" : ", ") + c.name;
    if (c.verdict == Verdict::Skip) ++skipped;
  }
  std::printf("verdict: %s%s\n", upper(verdict_name(r.verdict)).c_str(),
              failing.empty() ? "" : (" (" + failing + ")").c_str());

  if (auto rpath = args.get("report")) {
    ojson rep;
    rep["input"] = {{"path", set->path}, {"format", photo_set_format_name(set->format)}};
    rep["photos"] = r.photos;
    rep["unposed_photos"] = set->unposed_photos;
    rep["intrinsics"] = set->intrinsics;
    rep["sparse_points"] = set->points.rows();
    rep["notes"] = set->notes;
    rep["subject"] = {{"center", vec_json(r.center)},
                      {"center_method", r.center_method},
                      {"up", vec_json(r.up)},
                      {"up_method", r.up_method},
                      {"front", vec_json(r.front)},
                      {"front_from", r.front_from},
                      {"radius", r.subject_radius},
                      {"median_camera_distance", r.median_camera_distance},
                      {"portrait_photos", r.portrait_photos}};
    ojson checks = ojson::array();
    for (const PhotoCheck& c : r.checks)
      checks.push_back({{"name", c.name}, {"verdict", verdict_name(c.verdict)}, {"message", c.message}});
    rep["checks"] = checks;
    ojson rings = ojson::array();
    for (const PhotoRing& ring : r.rings) {
      ojson names = ojson::array();
      for (int i : ring.cameras) names.push_back(set->cameras[size_t(i)].name);
      rings.push_back({{"polar_deg", ring.polar_deg},
                       {"expected_polar_deg",
                        ring.expected_polar_deg < 0 ? ojson(nullptr) : ojson(ring.expected_polar_deg)},
                       {"photos", ring.cameras.size()},
                       {"largest_gap_deg", ring.largest_gap_deg},
                       {"gap_from_azimuth_deg", ring.gap_from_azimuth_deg},
                       {"median_step_deg", ring.median_step_deg},
                       {"cameras", names}});
    }
    rep["rings"] = rings;
    rep["missing_rings_deg"] = r.missing_rings_deg;
    ojson outside = ojson::array();
    for (int i : r.cameras_outside_rings) outside.push_back(set->cameras[size_t(i)].name);
    rep["photos_outside_rings"] = outside;
    ojson not_aimed = ojson::array();
    for (int i : r.cameras_not_aimed) not_aimed.push_back(set->cameras[size_t(i)].name);
    rep["photos_not_aimed"] = not_aimed;
    rep["focal"] = {{"min_px", r.focal_min_px},
                    {"max_px", r.focal_max_px},
                    {"median_px", r.focal_median_px},
                    {"relative_spread", r.focal_relative_spread},
                    {"min_35mm", r.focal_min_35mm},
                    {"max_35mm", r.focal_max_35mm},
                    {"min_mm", r.focal_min_mm > 0 ? ojson(r.focal_min_mm) : ojson(nullptr)},
                    {"max_mm", r.focal_max_mm > 0 ? ojson(r.focal_max_mm) : ojson(nullptr)}};
    ojson regions = ojson::array();
    for (const CoverageRegion& g : r.unseen_regions)
      regions.push_back({{"name", g.name},
                         {"directions", g.directions},
                         {"fraction", g.fraction},
                         {"direction", vec_json(g.direction)}});
    ojson unseen = ojson::array();
    for (const Eigen::Vector3d& d : r.unseen_directions) unseen.push_back(vec_json(d));
    rep["coverage"] = {{"directions", r.coverage_directions},
                       {"seen_fraction", r.coverage_fraction},
                       {"good_view_angle_deg", params.good_view_angle_deg},
                       {"unseen_regions", regions},
                       {"unseen_directions", unseen}};
    ojson cams = ojson::array();
    for (size_t i = 0; i < set->cameras.size(); ++i) {
      const PhotoCamera& c = set->cameras[i];
      cams.push_back({{"name", c.name},
                      {"center", vec_json(c.center)},
                      {"forward", vec_json(c.forward())},
                      {"polar_deg", r.polar_deg[i]},
                      {"azimuth_deg", r.azimuth_deg[i]},
                      {"focal_px", c.focal_px},
                      {"focal_35mm", c.focal_35mm},
                      {"width", c.width_px},
                      {"height", c.height_px}});
    }
    rep["cameras"] = cams;
    rep["skipped_checks"] = skipped;
    rep["verdict"] = verdict_name(r.verdict);
    write_report(*rpath, rep);
  }
  return args.flag("strict") && r.verdict == Verdict::Fail ? 2 : 0;
}

}  // namespace meshreel::cli
