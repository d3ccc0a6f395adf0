#include <cstdio>
#include <sstream>

#include "args.h"
#include "commands.h"
#include "meshreel/boundary_loops.h"
#include "meshreel/hole_filling.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/io/point_file.h"
#include "meshreel/laplacian_smooth.h"
#include "meshreel/normal_estimation.h"
#include "meshreel/poisson.h"
#include "progress_bar.h"

namespace meshreel::cli {

namespace {

constexpr const char* kHelp = R"(usage: meshreel repair IN OUT [--fill-holes MAX_EDGES] [--poisson-depth D] [--smooth N] [options]

Repairs a mesh, or builds one from points, then writes OUT (.obj or .ply). Steps, in this order, each only
when asked for:
  --poisson-depth D   rebuild the surface by screened Poisson reconstruction at octree depth D (2..12; 8 is
                      a good start) from IN's points and normals; needed when IN is a point file
  --fill-holes MAX    fill every hole with at most MAX boundary edges (triangulate, refine, fair)
  --smooth N          N iterations of Taubin smoothing (hole rims stay fixed)
IN: a mesh (.obj .ply .gltf .glb) or points (.xyzc .xyz .txt .csv .pts .bin .xyzcb, or a .ply without faces);
point files carry a confidence per point, used as the Poisson weight.
Options:
  --trim Q            after Poisson, drop vertices below this density quantile (default 0.02; 0 keeps the
                      closed surface, 0.05-0.1 for single scans)
  --scale S           Poisson cube relative to the bounding box (default 1.5)
  --k K               neighbours per normal estimate, when IN's points have no normals (default 16)
  --viewpoint X,Y,Z   the sensor's position in mm, normals face it (default 0,0,0: camera coordinates)
  --orient MODE       viewpoint (each normal on its own, one depth frame; default) or consistent (propagated
                      over the surface from the point nearest the viewpoint: merged scans, closed objects)
  --no-confidence     ignore per-point confidence
  --no-fair           fill holes without fairing (flat patches)
  --threads N         Poisson threads (default: all cores)
  --units U           IN's unit (mm, cm, m) instead of the guess from its size
  --out-units U       OUT's unit (default: IN's unit)
  --ascii             write an ascii PLY
)";

Eigen::Vector3d parse_vec3(const std::string& s, const std::string& name) {
  Eigen::Vector3d v;
  std::string t = s;
  for (char& c : t) {
    if (c == ',') c = ' ';
  }
  std::istringstream in(t);
  if (!(in >> v.x() >> v.y() >> v.z()) || !(in >> std::ws).eof()) {
    throw UsageError("--" + name + " expects X,Y,Z in mm, got '" + s + "'");
  }
  return v;
}

bool is_point_path(const std::string& path) {
  const PointFileFormat f = point_format_from_path(path);
  return f == PointFileFormat::Ascii || f == PointFileFormat::Binary;
}

}  // namespace

int cmd_repair(const Argv& argv) {
  Args args(argv, {"fill-holes", "poisson-depth", "smooth", "trim", "scale", "k", "viewpoint", "orient", "threads",
                   "units", "out-units"},
            {"help", "ascii", "no-confidence", "no-fair"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 2) throw UsageError("needs IN and OUT (see --help)");
  const std::string& in = args.positional()[0];
  const std::string& out = args.positional()[1];
  const bool do_poisson = args.get("poisson-depth").has_value();
  const bool do_fill = args.get("fill-holes").has_value();
  const int smooth = args.get_int("smooth", 0);
  if (smooth < 0) throw UsageError("--smooth expects N >= 0");
  if (!do_poisson && !do_fill && smooth == 0) {
    throw UsageError("nothing to do: give --poisson-depth, --fill-holes and/or --smooth (see --help)");
  }
  if (format_from_path(out) != MeshFormat::Obj && format_from_path(out) != MeshFormat::Ply) {
    throw UsageError(out + ": OUT must be .obj or .ply");
  }
  NormalParams np;
  np.k_neighbours = args.get_int("k", np.k_neighbours);
  if (np.k_neighbours < 3) throw UsageError("--k expects at least 3");
  if (auto v = args.get("viewpoint")) np.viewpoint_mm = parse_vec3(*v, "viewpoint");
  if (auto o = args.get("orient")) {
    if (*o == "viewpoint") {
      np.orientation = NormalOrientation::TowardsViewpoint;
    } else if (*o == "consistent") {
      np.orientation = NormalOrientation::ConsistentFromViewpoint;
    } else {
      throw UsageError("--orient must be viewpoint or consistent, got '" + *o + "'");
    }
  }

  // Read: a mesh, or points.
  Mesh mesh;
  PointCloud cloud;
  Unit file_unit = Unit::Millimetre;
  bool guessed = false;
  const std::optional<Unit> in_units = unit_option(args, "units");
  if (is_point_path(in)) {
    ReadPointFileParams rp;
    rp.units = in_units;
    auto pts = read_point_file(in, rp);
    if (!pts) throw UsageError(pts.error().message);
    cloud = std::move(pts->cloud);
    file_unit = pts->file_unit;
    guessed = pts->unit_was_guessed;
  } else {
    ReadMeshParams rp;
    rp.units = in_units;
    auto imported = read_mesh(in, rp);
    if (!imported) throw UsageError(imported.error().message);
    mesh = std::move(imported->mesh);
    file_unit = imported->file_unit;
    guessed = imported->unit_was_guessed;
    cloud = to_point_cloud(mesh);
  }
  const bool have_faces = mesh.F.rows() > 0;
  if (!have_faces && !do_poisson) {
    throw UsageError(in + ": has points but no faces; --poisson-depth D builds a surface from them");
  }
  std::printf("%s: %lld points, %lld triangles (unit %s%s)\n", in.c_str(), (long long)cloud.size(),
              (long long)mesh.F.rows(), unit_name(file_unit), guessed ? ", guessed" : "");

  ProgressBar bar("repair");
  if (do_poisson) {
    PoissonParams pp;
    pp.depth = args.get_int("poisson-depth", pp.depth);
    pp.density_trim_quantile = args.get_double("trim", pp.density_trim_quantile);
    pp.scale = args.get_double("scale", pp.scale);
    pp.threads = args.get_int("threads", 0);
    pp.use_confidence = !args.flag("no-confidence");
    if (pp.density_trim_quantile < 0.0 || pp.density_trim_quantile >= 1.0) throw UsageError("--trim expects 0 <= Q < 1");
    if (pp.scale < 1.0) throw UsageError("--scale expects S >= 1");
    if (!cloud.has_normals()) {
      if (have_faces) {
        cloud.N = vertex_normals(mesh.V, mesh.F);
        std::printf("normals: from the faces\n");
      } else {
        const NormalResult nr = estimate_normals(cloud.P, np, bar.callback());
        cloud.N = nr.N;
        std::printf("normals: estimated from %d neighbours in %.2f s, %lld of %lld facing the viewpoint%s\n",
                    np.k_neighbours, nr.seconds, (long long)nr.facing_viewpoint, (long long)cloud.size(),
                    nr.degenerate ? (", " + std::to_string(nr.degenerate) + " degenerate").c_str() : "");
      }
    }
    auto pr = reconstruct_poisson(cloud, pp, bar.callback());
    if (!pr) throw UsageError(pr.error().message);
    mesh = std::move(pr->mesh);
    std::printf("poisson: depth %d, %lld samples (%lld points dropped), %lld -> %lld vertices after trimming "
                "quantile %.3f, %lld triangles, %.2f s\n",
                pp.depth, (long long)pr->samples, (long long)pr->dropped_points, (long long)pr->vertices_before_trim,
                (long long)mesh.V.rows(), pp.density_trim_quantile, (long long)mesh.F.rows(), pr->seconds);
  }
  if (do_fill) {
    HoleFillParams hp;
    hp.max_hole_edges = args.get_int("fill-holes", hp.max_hole_edges);
    if (hp.max_hole_edges < 3) throw UsageError("--fill-holes expects MAX_EDGES >= 3");
    hp.fair = !args.flag("no-fair");
    const HoleFillResult hr = fill_holes(mesh, hp, bar.callback());
    std::printf("holes: %lld found, %lld filled, %lld left (more than %d edges), %lld vertices and %lld triangles "
                "added, %.2f s%s\n",
                (long long)hr.holes_found, (long long)hr.holes_filled, (long long)hr.holes_skipped, hp.max_hole_edges,
                (long long)hr.added_vertices, (long long)hr.added_faces, hr.seconds,
                hr.fairing_converged ? "" : " (fairing failed: patches left unfaired)");
  }
  if (smooth > 0) {
    // Taubin's lambda|mu pair with uniform weights: the mu Taubin's paper gives for lambda 0.5 (pass band
    // ~0.1), which removes a scan's per-vertex noise without shrinking the surface.
    LaplacianSmoothParams sp;
    sp.iterations = smooth;
    sp.lambda = 0.5;
    sp.taubin_mu = -0.53;
    sp.fix_boundary = true;
    mesh.V = laplacian_smooth(mesh.V, mesh.F, sp);
    if (mesh.has_normals()) mesh.N = vertex_normals(mesh.V, mesh.F);
    std::printf("smooth: %d Taubin iterations\n", smooth);
  }
  bar.finish();
  WriteMeshParams wp;
  wp.units = unit_option(args, "out-units").value_or(file_unit);
  wp.ply_ascii = args.flag("ascii");
  if (Status st = write_mesh(out, mesh, wp); !st) throw UsageError(st.error().message);
  std::printf("%s: %lld vertices, %lld triangles, %lld boundary edges, written in %s\n", out.c_str(),
              (long long)mesh.V.rows(), (long long)mesh.F.rows(), (long long)count_boundary_edges(mesh.F),
              unit_name(wp.units));
  return 0;
}

}  // namespace meshreel::cli
