#include <cstdio>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/boundary_loops.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/point_file.h"
#include "meshreel/merge_scans.h"
#include "meshreel/poisson.h"
#include "meshreel/registration_io.h"
#include "progress_bar.h"
#include "registration_common.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp =
    R"(usage: meshreel merge SCAN1 SCAN2 [...] --out MERGED.ply [--init-dir DIR | --init K:T.txt ...] [options]

Aligns static scans of one subject taken from different views and merges them into one point cloud, ready
for Poisson. SCAN1 fixes the merged frame; every other scan, in order, is registered onto the scans merged
before it by rigid point-to-plane ICP, then joined; where views overlap, of two points closer than
--duplicate-radius-mm the one seen more head-on (and with the higher confidence) is kept. A scan that fails
to register (ICP not converged, too little of it on the merged surface, RMS too high) is reported and left
out; failed scans are tried again once the others are in.
SCAN: a point file (.ply .xyzc .xyz .txt .csv .pts .bin .xyzcb) or a mesh (.obj .gltf .glb; its vertices),
in its sensor's frame (as `meshreel capture` and `frames` write them). Normals are used when present.
Starts (default: the scan's centroid onto the merged cloud's, turned about the sensor's vertical axis by 0,
+-20, +-40, +-60 deg or nodded by +-20 deg, keeping the best; for a subject turning in front of a fixed
sensor; give starts for a moving sensor or views more than ~60 deg apart):
  --init K:T.txt        start for scan K (1 for SCAN1): 4 rows of 4 numbers mapping scan K's points into
                        SCAN1's frame, in the files' own units; repeat for other scans
  --init-dir DIR        DIR/<scan file name without extension>.txt for each scan that has one (what
                        --transforms-out writes)
Outputs:
  --out MERGED          the merged points with normals (.ply; point formats keep no normals), SCAN1's unit
  --poisson-depth D     also rebuild a surface by screened Poisson at octree depth D (2..12), written to
  --mesh-out MESH       (.obj or .ply, SCAN1's unit); --trim Q drops vertices below this density quantile
                        (default 0.05); --threads N Poisson threads (default: all cores)
  --transforms-out DIR  DIR/<scan name>.txt: each merged scan's transform into SCAN1's frame
  --report R.json       per scan: transform, converged, iterations, RMS, inlier and overlap fractions, points
                        in and kept, why a scan was left out
Options:
  --units U             unit of every scan file (mm, cm, m) instead of the guess from its size
  --max-dist-mm D       ICP rejects pairs farther apart (default 30: starts within ~10 mm and ~5 deg)
  --max-iterations N    ICP iterations per scan (default 200)
  --min-overlap F       fraction of a scan's points that must lie on the merged surface (default 0.2)
  --max-rms-mm R        a scan whose ICP RMS is higher is left out (default 5; 0: no limit)
  --duplicate-radius-mm R   points of two views closer than this are duplicates (default 3)
  --no-view-weight      settle duplicates by confidence alone (scans not in their sensor's frame)
  --ascii               write ascii PLY
Exit code 0 when every scan was merged, 2 when some were left out (the others are still written; nothing is
written when fewer than two scans merged), 1 on errors.
)";

// "K:PATH" with K a scan number counted from 1.
std::pair<size_t, std::string> parse_init(const std::string& s, size_t num_scans) {
  const size_t colon = s.find(':');
  size_t k = 0;
  if (colon != std::string::npos && colon > 0) {
    std::istringstream in(s.substr(0, colon));
    if (!(in >> k) || !(in >> std::ws).eof()) k = 0;
  }
  if (k == 0 || colon + 1 >= s.size())
    throw UsageError("--init expects K:T.txt with K a scan number from 1, got '" + s + "'");
  if (k > num_scans)
    throw UsageError("--init " + s + ": there are only " + std::to_string(num_scans) + " scans");
  return {k - 1, s.substr(colon + 1)};
}

struct LoadedScan {
  PointCloud cloud;  // mm
  Unit unit = Unit::Millimetre;
  bool guessed = false;
};

LoadedScan load_scan(const std::string& path, const std::optional<Unit>& units) {
  LoadedScan s;
  const PointFileFormat f = point_format_from_path(path);
  if (f != PointFileFormat::Unknown) {
    ReadPointFileParams rp;
    rp.units = units;
    auto pts = read_point_file(path, rp);
    if (!pts) throw UsageError(pts.error().message);
    s.cloud = std::move(pts->cloud);
    s.unit = pts->file_unit;
    s.guessed = pts->unit_was_guessed;
    return s;
  }
  ReadMeshParams rp;
  rp.units = units;
  auto m = read_mesh(path, rp);
  if (!m) throw UsageError(m.error().message);
  s.cloud = to_point_cloud(m->mesh);
  if (!s.cloud.has_normals() && m->mesh.F.rows() > 0) s.cloud.N = vertex_normals(m->mesh.V, m->mesh.F);
  s.unit = m->file_unit;
  s.guessed = m->unit_was_guessed;
  return s;
}

std::string stem(const std::string& path) { return std::filesystem::path(path).stem().string(); }

}  // namespace

int cmd_merge(const Argv& argv) {
  Args args(
      argv,
      {"out", "init", "init-dir", "poisson-depth", "mesh-out", "trim", "threads", "transforms-out", "report",
       "units", "max-dist-mm", "max-iterations", "min-overlap", "max-rms-mm", "duplicate-radius-mm"},
      {"help", "ascii", "no-view-weight"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  const std::vector<std::string>& paths = args.positional();
  if (paths.size() < 2)
    throw UsageError("needs at least two scans, got " + std::to_string(paths.size()) + " (see --help)");
  const auto out = args.get("out");
  if (!out) throw UsageError("needs --out MERGED.ply (see --help)");
  if (point_format_from_path(*out) == PointFileFormat::Unknown)
    throw UsageError(*out + ": --out must be a point file (.ply, .xyzc, .bin, ...)");
  const bool do_poisson = args.get("poisson-depth").has_value();
  const auto mesh_out = args.get("mesh-out");
  if (do_poisson != mesh_out.has_value()) throw UsageError("--poisson-depth and --mesh-out go together");
  if (mesh_out && format_from_path(*mesh_out) != MeshFormat::Obj &&
      format_from_path(*mesh_out) != MeshFormat::Ply)
    throw UsageError(*mesh_out + ": --mesh-out must be .obj or .ply");
  if (args.get("init") && args.get("init-dir")) throw UsageError("give --init or --init-dir, not both");

  MergeScansParams mp;
  mp.icp.correspondence.max_correspondence_dist_mm =
      args.get_double("max-dist-mm", mp.icp.correspondence.max_correspondence_dist_mm);
  mp.icp.max_iterations = args.get_int("max-iterations", mp.icp.max_iterations);
  mp.min_overlap_fraction = args.get_double("min-overlap", mp.min_overlap_fraction);
  mp.max_rms_mm = args.get_double("max-rms-mm", mp.max_rms_mm);
  mp.duplicate_radius_mm = args.get_double("duplicate-radius-mm", mp.duplicate_radius_mm);
  mp.weight_by_view_angle = !args.flag("no-view-weight");
  if (!(mp.icp.correspondence.max_correspondence_dist_mm >= 0))
    throw UsageError("--max-dist-mm must be >= 0 (0: adaptive only)");
  if (mp.icp.max_iterations < 1) throw UsageError("--max-iterations must be at least 1");
  if (!(mp.min_overlap_fraction >= 0 && mp.min_overlap_fraction <= 1))
    throw UsageError("--min-overlap expects 0 <= F <= 1");
  if (!(mp.max_rms_mm >= 0)) throw UsageError("--max-rms-mm must be >= 0 (0: no limit)");
  if (!(mp.duplicate_radius_mm >= 0)) throw UsageError("--duplicate-radius-mm must be >= 0");

  std::vector<std::pair<size_t, std::string>> inits;  // checked before any scan is read
  for (const std::string& s : args.get_all("init")) inits.push_back(parse_init(s, paths.size()));

  const std::optional<Unit> units = unit_option(args, "units");
  std::vector<LoadedScan> loaded;
  std::vector<PointCloud> clouds;
  for (const std::string& p : paths) {
    loaded.push_back(load_scan(p, units));
    clouds.push_back(loaded.back().cloud);
    std::printf("%s: %lld points%s (unit %s%s)\n", p.c_str(), (long long)loaded.back().cloud.size(),
                loaded.back().cloud.has_normals() ? " with normals" : "", unit_name(loaded.back().unit),
                loaded.back().guessed ? ", guessed" : "");
  }
  // Transforms in files are in the files' units, from scan K's unit into SCAN1's.
  const double s_merged = mm_per_unit(loaded[0].unit);
  auto read_start = [&](size_t k, const std::string& file) {
    auto T = read_transform(file);
    if (!T) throw UsageError(T.error().message);
    if (mp.init_T_merged_scan.empty()) mp.init_T_merged_scan.resize(paths.size());
    mp.init_T_merged_scan[k] = transform_to_mm(*T, mm_per_unit(loaded[k].unit), s_merged);
  };
  for (const auto& [k, file] : inits) read_start(k, file);
  if (auto dir = args.get("init-dir")) {
    if (!std::filesystem::is_directory(*dir)) throw UsageError(*dir + ": --init-dir is not a folder");
    for (size_t k = 0; k < paths.size(); ++k) {
      const std::string file = (std::filesystem::path(*dir) / (stem(paths[k]) + ".txt")).string();
      if (std::filesystem::exists(file)) read_start(k, file);
    }
  }

  ProgressBar bar("merge");
  auto res = merge_scans(clouds, mp, bar.callback());
  if (!res) throw UsageError(res.error().message);
  int left_out = 0;
  for (size_t k = 0; k < paths.size(); ++k) {
    const MergedScanReport& s = res->scans[k];
    if (!s.merged) ++left_out;
    if (s.reference) {
      std::printf("%s: reference, %lld of %lld points kept\n", paths[k].c_str(), (long long)s.points_kept,
                  (long long)s.points_in);
    } else if (s.merged) {
      std::printf(
          "%s: merged, RMS %.3f mm, overlap %.1f%%, inliers %.1f%%, %d iterations, %lld of %lld points "
          "kept (%lld duplicates dropped, %lld earlier points replaced)\n",
          paths[k].c_str(), s.rms_mm, 100 * s.overlap_fraction, 100 * s.inlier_fraction, s.iterations,
          (long long)s.points_kept, (long long)s.points_in, (long long)s.duplicates_dropped,
          (long long)s.points_replaced);
    } else {
      std::printf("%s: LEFT OUT: %s\n", paths[k].c_str(), s.message.c_str());
    }
  }
  std::printf("merged: %lld points from %d of %zu scans, %lld duplicates removed, %.2f s\n",
              (long long)res->merged.size(), int(paths.size()) - left_out, paths.size(),
              (long long)res->duplicates_removed, res->seconds);

  if (auto path = args.get("report")) {
    nlohmann::ordered_json scans = nlohmann::ordered_json::array();
    for (size_t k = 0; k < paths.size(); ++k) {
      const MergedScanReport& s = res->scans[k];
      scans.push_back({{"file", paths[k]},
                       {"merged", s.merged},
                       {"reference", s.reference},
                       {"message", s.message},
                       {"T_merged_scan", matrix_json(transform_from_mm(s.T_merged_scan, mm_per_unit(loaded[k].unit), s_merged))},
                       {"converged", s.converged},
                       {"iterations", s.iterations},
                       {"attempts", s.attempts},
                       {"rms_mm", s.rms_mm},
                       {"inlier_fraction", s.inlier_fraction},
                       {"overlap_fraction", s.overlap_fraction},
                       {"points_in", s.points_in},
                       {"points_kept", s.points_kept},
                       {"duplicates_dropped", s.duplicates_dropped},
                       {"points_replaced", s.points_replaced},
                       {"seconds", s.seconds}});
    }
    write_report(*path, {{"merged_points", res->merged.size()},
                         {"success", res->success},
                         {"message", res->message},
                         {"unit", unit_name(loaded[0].unit)},
                         {"duplicates_removed", res->duplicates_removed},
                         {"seconds", res->seconds},
                         {"scans", scans}});
  }
  if (!res->success) {
    bar.finish();
    std::fprintf(stderr, "meshreel merge: %s; nothing written\n", res->message.c_str());
    return 2;
  }
  if (auto dir = args.get("transforms-out")) {
    std::error_code ec;
    std::filesystem::create_directories(*dir, ec);
    if (ec) throw UsageError(*dir + ": cannot create folder: " + ec.message());
    for (size_t k = 0; k < paths.size(); ++k) {
      if (!res->scans[k].merged) continue;
      const std::string file = (std::filesystem::path(*dir) / (stem(paths[k]) + ".txt")).string();
      const Eigen::Matrix4d T =
          transform_from_mm(res->scans[k].T_merged_scan, mm_per_unit(loaded[k].unit), s_merged);
      if (Status st = write_transform(
              file, T, "T_merged_scan: maps " + paths[k] + " points into " + paths[0] + "'s frame");
          !st)
        throw UsageError(st.error().message);
    }
  }
  WritePointFileParams wp;
  wp.units = loaded[0].unit;
  if (args.flag("ascii") && point_format_from_path(*out) == PointFileFormat::Ply) {
    WriteMeshParams wm;
    wm.units = wp.units;
    wm.ply_ascii = true;
    if (Status st = write_mesh(*out, to_point_mesh(res->merged), wm); !st)
      throw UsageError(st.error().message);
  } else if (Status st = write_point_file(*out, res->merged, wp); !st) {
    throw UsageError(st.error().message);
  }
  std::printf("%s: %lld points written in %s\n", out->c_str(), (long long)res->merged.size(),
              unit_name(wp.units));

  if (do_poisson) {
    PoissonParams pp;
    pp.depth = args.get_int("poisson-depth", pp.depth);
    pp.density_trim_quantile = args.get_double("trim", 0.05);
    pp.threads = args.get_int("threads", 0);
    if (pp.density_trim_quantile < 0.0 || pp.density_trim_quantile >= 1.0)
      throw UsageError("--trim expects 0 <= Q < 1");
    auto pr = reconstruct_poisson(res->merged, pp, bar.callback());
    bar.finish();
    if (!pr) throw UsageError(pr.error().message);
    std::printf(
        "poisson: depth %d, %lld samples, %lld -> %lld vertices after trimming quantile %.3f, %lld "
        "triangles, "
        "%.2f s\n",
        pp.depth, (long long)pr->samples, (long long)pr->vertices_before_trim, (long long)pr->mesh.V.rows(),
        pp.density_trim_quantile, (long long)pr->mesh.F.rows(), pr->seconds);
    WriteMeshParams wm;
    wm.units = loaded[0].unit;
    wm.ply_ascii = args.flag("ascii");
    if (Status st = write_mesh(*mesh_out, pr->mesh, wm); !st) throw UsageError(st.error().message);
    std::printf("%s: %lld vertices, %lld triangles, %lld boundary edges, written in %s\n", mesh_out->c_str(),
                (long long)pr->mesh.V.rows(), (long long)pr->mesh.F.rows(),
                (long long)count_boundary_edges(pr->mesh.F), unit_name(wm.units));
  }
  bar.finish();
  return left_out > 0 ? 2 : 0;
}

}  // namespace meshreel::cli
