// meshreel prepare: a raw photogrammetry scan to a base model (scale, orient, crop, clean, decimate, fill
// holes, smooth), each step a core function; the texture travels with the mesh.
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "meshreel/boundary_loops.h"
#include "meshreel/clean_mesh.h"
#include "meshreel/crop_mesh.h"
#include "meshreel/decimate_mesh.h"
#include "meshreel/hole_filling.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/laplacian_smooth.h"
#include "meshreel/orient_model.h"
#include "meshreel/prepare_model.h"
#include "progress_bar.h"
#include "registration_common.h"

namespace meshreel::cli {

namespace {

namespace fs = std::filesystem;
using ojson = nlohmann::ordered_json;

constexpr const char* kHelp = R"(usage: meshreel prepare IN OUT [steps] [--units U] [--out-units U] [--report R.json]

Turns a photogrammetry scan into a base model. Steps run in this order, each only when asked for (clean
always runs):
  --scale-points X1,Y1,Z1:X2,Y2,Z2 --scale-mm D
                      scale so that the two points are D mm apart (e.g. the outer eye corners)
  --orient auto       face along +z with +y up: principal axes and the face's mirror symmetry
  --orient L:R:C      the same from three points X,Y,Z: the outer corners of the subject's left and right
                      eyes and the chin (the subject's left ends up at +x)
  --crop-sphere CX,CY,CZ,R | --crop-box X0,Y0,Z0:X1,Y1,Z1
                      keep the triangles wholly inside the sphere or box
  clean               weld vertices that share a position (seams stay in the UVs), drop degenerate and
                      duplicate triangles and unused vertices; with --keep-largest only the largest connected
                      part stays, with --min-part-fraction F parts with fewer than F of all vertices go
  --decimate VERTICES | --decimate-error-mm E
                      meshoptimizer's simplifier to a vertex budget or an error bound, boundary and texture
                      seams kept
  --fill-holes MAX    fill holes with at most MAX boundary edges (Liepa; the rim of a face scan is longer)
  --smooth N          N iterations of Taubin smoothing (boundary fixed)
Points and radii are in IN's unit and IN's coordinates (as a viewer shows the file), whatever the steps
before them did; --scale-mm and --decimate-error-mm are millimetres.
IN and OUT: .obj (with its .mtl and texture image: the image is copied beside OUT), .glb/.gltf in and .glb
out (texture embedded), .ply (no texture). A texture that cannot be found is a warning.
Options:
  --units U           IN's unit (mm, cm, m) instead of the guess from its size
  --out-units U       OUT's unit (default: IN's unit)
  --report R.json     each step's counts, errors and time
)";

Eigen::Vector3d point(const std::vector<double>& v, size_t at) { return {v[at], v[at + 1], v[at + 2]}; }

// "X,Y,Z:X,Y,Z..." with `count` points, each multiplied by `to_mm`.
std::vector<Eigen::Vector3d> points_option(const std::string& text, const std::string& name, size_t count,
                                           double to_mm) {
  std::vector<Eigen::Vector3d> out;
  size_t start = 0;
  while (start <= text.size()) {
    const size_t colon = text.find(':', start);
    const std::string item = text.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    const std::vector<double> v = number_list(item, name);
    if (v.size() != 3) throw UsageError("--" + name + ": expected X,Y,Z, got '" + item + "'");
    out.push_back(to_mm * point(v, 0));
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  if (out.size() != count) {
    throw UsageError("--" + name + ": expected " + std::to_string(count) + " points X,Y,Z separated by ':', got " +
                     std::to_string(out.size()));
  }
  return out;
}

ojson vec_json(const Eigen::Vector3d& v) { return ojson::array({v.x(), v.y(), v.z()}); }

ojson mesh_json(const Mesh& m) {
  return {{"vertices", m.V.rows()}, {"faces", m.F.rows()}, {"uvs", m.has_uvs() ? m.UV.rows() : 0},
          {"boundary_edges", count_boundary_edges(m.F)}};
}


double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

int cmd_prepare(const Argv& argv) {
  Args args(argv,
            {"units", "out-units", "scale-points", "scale-mm", "orient", "crop-sphere", "crop-box", "min-part-fraction",
             "decimate", "decimate-error-mm", "fill-holes", "smooth", "report"},
            {"help", "keep-largest"});
  if (args.flag("help")) {
    std::fputs(kHelp, stdout);
    return 0;
  }
  if (args.positional().size() != 2) throw UsageError("needs IN and OUT (see --help)");
  const std::string& in = args.positional()[0];
  const std::string& out = args.positional()[1];
  const MeshFormat out_format = format_from_path(out);
  if (out_format == MeshFormat::Unknown) throw UsageError(out + ": OUT must be .obj, .ply or .glb");
  std::string out_ext = fs::path(out).extension().string();
  for (char& c : out_ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (out_format == MeshFormat::Gltf && out_ext != ".glb") {
    throw UsageError(out + ": glTF is written as .glb (binary, texture embedded)");
  }
  // Every option is checked before the (possibly long) read, so a typo costs nothing.
  if (args.get("scale-points").has_value() != args.get("scale-mm").has_value()) {
    throw UsageError("--scale-points and --scale-mm go together");
  }
  if (args.get("crop-sphere") && args.get("crop-box")) throw UsageError("give --crop-sphere or --crop-box, not both");
  if (args.flag("keep-largest") && args.get("min-part-fraction")) {
    throw UsageError("give --keep-largest or --min-part-fraction, not both");
  }
  if (args.get("decimate") && args.get("decimate-error-mm")) {
    throw UsageError("give --decimate or --decimate-error-mm, not both");
  }
  const double scale_mm = args.get_double("scale-mm", 0.0);
  if (args.get("scale-mm") && !(scale_mm > 0)) throw UsageError("--scale-mm expects a distance > 0 in mm");
  CleanParams clean;
  clean.keep_largest_part = args.flag("keep-largest");
  clean.min_part_vertex_fraction = args.get_double("min-part-fraction", 0.0);
  if (!(clean.min_part_vertex_fraction >= 0.0 && clean.min_part_vertex_fraction < 1.0)) {
    throw UsageError("--min-part-fraction expects 0 <= F < 1");
  }
  DecimateParams dp;
  if (auto d = args.get("decimate")) {
    dp.target_vertices = args.get_int("decimate", 0);
    if (dp.target_vertices < 3) throw UsageError("--decimate expects a vertex budget of at least 3, got '" + *d + "'");
  }
  dp.target_error_mm = args.get_double("decimate-error-mm", 0.0);
  if (args.get("decimate-error-mm") && !(dp.target_error_mm > 0)) {
    throw UsageError("--decimate-error-mm expects an error > 0 in mm");
  }
  const int fill = args.get_int("fill-holes", 0);
  if (args.get("fill-holes") && fill < 3) throw UsageError("--fill-holes expects MAX_EDGES >= 3");
  const int smooth = args.get_int("smooth", 0);
  if (smooth < 0) throw UsageError("--smooth expects N >= 0");
  if (auto o = args.get("orient"); o && *o != "auto" && o->find(':') == std::string::npos) {
    throw UsageError("--orient expects auto or three points X,Y,Z:X,Y,Z:X,Y,Z, got '" + *o + "'");
  }

  const auto t_start = std::chrono::steady_clock::now();
  ProgressBar bar("prepare");
  ReadMeshParams rp;
  rp.units = unit_option(args, "units");
  rp.progress = [&](double f, std::string_view s) { return bar.update(0.1 * f, s); };  // reading: the first tenth
  auto imported = read_mesh(in, rp);
  if (!imported) throw UsageError(imported.error().message);
  Mesh mesh = std::move(imported->mesh);
  if (mesh.F.rows() == 0) throw UsageError(in + ": has no triangles; prepare needs a surface");
  const Unit file_unit = imported->file_unit;
  const double u = mm_per_unit(file_unit);
  ojson warnings = ojson::array();
  auto warn = [&](const std::string& w) {
    std::fprintf(stderr, "meshreel prepare: warning: %s\n", w.c_str());
    warnings.push_back(w);
  };
  if (mesh.material.texture_data.empty() && !mesh.material.texture_path.empty() &&
      !fs::is_regular_file(mesh.material.texture_path)) {
    warn("texture " + mesh.material.texture_path + " not found; the output has no texture");
    mesh.material.texture_path.clear();
  }
  std::printf("%s: %lld vertices, %lld triangles%s (unit %s%s)\n", in.c_str(), (long long)mesh.V.rows(),
              (long long)mesh.F.rows(), mesh.has_uvs() ? ", textured" : "", unit_name(file_unit),
              imported->unit_was_guessed ? ", guessed" : "");

  ojson report;
  report["input"] = {{"path", in}, {"format", format_name(imported->format)}, {"unit", unit_name(file_unit)},
                     {"unit_guessed", imported->unit_was_guessed}};
  if (args.get("report")) report["input"].update(mesh_json(mesh));  // its edge counts cost seconds on a big scan
  ojson steps = ojson::array();
  // Maps the input's coordinates (mm) to the current mesh's, so later points can be given in the input's.
  Eigen::Matrix4d T_cur_in = Eigen::Matrix4d::Identity();
  auto to_current = [&](const Eigen::Vector3d& p_in) {
    return Eigen::Vector3d((T_cur_in * p_in.homogeneous()).head<3>());
  };

  // Each step through run_prepare_step (prepare_model.h), as the Import tab runs them; the report gets each
  // step's figures from its result.
  auto run = [&](const PrepareStep& step, double lo, double hi) -> PrepareStepResult {
    auto r = run_prepare_step(mesh, step, [&](double f, std::string_view s) { return bar.update(lo + (hi - lo) * f, s); });
    if (!r) throw UsageError(in + ": " + r.error().message);
    std::printf("%s\n", r->summary.c_str());
    for (const std::string& w : r->warnings) warn(w);
    T_cur_in = r->T_out_in * T_cur_in;
    return std::move(*r);
  };
  if (auto sp = args.get("scale-points")) {
    const auto pts = points_option(*sp, "scale-points", 2, u);
    PrepareStep st;
    st.kind = PrepareStepKind::Scale;
    st.scale_a_mm = to_current(pts[0]);
    st.scale_b_mm = to_current(pts[1]);
    st.scale_true_mm = scale_mm;
    const PrepareStepResult r = run(st, 0.1, 0.12);
    steps.push_back(ojson{{"step", "scale"}, {"measured_distance_mm", r.scale->measured_distance_mm},
                          {"true_distance_mm", scale_mm}, {"factor", r.scale->factor}, {"seconds", r.seconds}});
  }
  if (auto o = args.get("orient")) {
    PrepareStep st;
    st.kind = PrepareStepKind::Orient;
    st.orient_auto = *o == "auto";
    if (!st.orient_auto) {
      const auto pts = points_option(*o, "orient", 3, u);
      st.left_eye_mm = to_current(pts[0]);
      st.right_eye_mm = to_current(pts[1]);
      st.chin_mm = to_current(pts[2]);
    }
    const PrepareStepResult r = run(st, 0.12, 0.2);
    ojson j = {{"step", "orient"}, {"mode", st.orient_auto ? "auto" : "landmarks"}, {"rotation_deg", r.rotation_deg},
               {"pivot_mm", vec_json(r.orient->pivot_mm)}, {"T_out_in", matrix_json(r.T_out_in)}};
    if (st.orient_auto) {
      j["symmetry_error_mm"] = r.orient->symmetry_error_mm;
      j["forward_confidence"] = r.orient->forward_confidence;
      j["up_confidence"] = r.orient->up_confidence;
      j["face_profile_found"] = r.orient->face_profile_found;
      if (r.orient->face_profile_found) {
        j["nose_tip_mm"] = vec_json(r.orient->nose_tip_mm);
        j["nasion_mm"] = vec_json(r.orient->nasion_mm);
        j["chin_mm"] = vec_json(r.orient->chin_mm);
      }
    }
    j["seconds"] = r.seconds;
    steps.push_back(j);
  }
  if (args.get("crop-sphere") || args.get("crop-box")) {
    PrepareStep st;
    st.kind = PrepareStepKind::Crop;
    CropParams& cp = st.crop;
    ojson j = {{"step", "crop"}};
    if (auto s = args.get("crop-sphere")) {
      const std::vector<double> v = number_list(*s, "crop-sphere");
      if (v.size() != 4) throw UsageError("--crop-sphere expects CX,CY,CZ,R, got '" + *s + "'");
      if (!(v[3] > 0)) throw UsageError("--crop-sphere: the radius must be positive, got '" + *s + "'");
      cp.shape = CropShape::Sphere;
      cp.center_mm = u * point(v, 0);
      cp.radius_mm = u * v[3];
      j["shape"] = "sphere";
      j["center_mm"] = vec_json(cp.center_mm);
      j["radius_mm"] = cp.radius_mm;
    } else {
      const auto c = points_option(*args.get("crop-box"), "crop-box", 2, u);
      cp.shape = CropShape::Box;
      cp.box_min_mm = c[0].cwiseMin(c[1]);
      cp.box_max_mm = c[0].cwiseMax(c[1]);
      j["shape"] = "box";
      j["min_mm"] = vec_json(cp.box_min_mm);
      j["max_mm"] = vec_json(cp.box_max_mm);
    }
    cp.T_region_mesh = T_cur_in.inverse();
    const PrepareStepResult r = run(st, 0.2, 0.3);
    j["faces_removed"] = r.crop->faces_removed;
    j["vertices_removed"] = r.crop->vertices_removed;
    j["seconds"] = r.seconds;
    steps.push_back(j);
  }
  {
    PrepareStep st;
    st.kind = PrepareStepKind::Clean;
    st.clean = clean;
    const PrepareStepResult r = run(st, 0.3, 0.4);
    const CleanResult& c = *r.clean;
    steps.push_back(ojson{{"step", "clean"},
                     {"duplicate_vertices_merged", c.duplicate_vertices_merged},
                     {"duplicate_uvs_merged", c.duplicate_uvs_merged},
                     {"degenerate_faces_removed", c.degenerate_faces_removed},
                     {"duplicate_faces_removed", c.duplicate_faces_removed},
                     {"unreferenced_vertices_removed", c.unreferenced_vertices_removed},
                     {"parts_found", c.parts_found},
                     {"parts_removed", c.parts_removed},
                     {"part_faces_removed", c.part_faces_removed},
                     {"part_vertices_removed", c.part_vertices_removed},
                     {"nonmanifold_edges", c.nonmanifold_edges},
                     {"vertices", c.vertices_after},
                     {"faces", c.faces_after},
                     {"seconds", r.seconds}});
  }
  if (dp.target_vertices > 0 || dp.target_error_mm > 0) {
    PrepareStep st;
    st.kind = PrepareStepKind::Decimate;
    st.decimate = dp;
    const PrepareStepResult pr = run(st, 0.4, 0.8);
    const DecimateResult& r = *pr.decimate;
    steps.push_back(ojson{{"step", "decimate"},
                     {"target_vertices", dp.target_vertices},
                     {"target_error_mm", dp.target_error_mm},
                     {"vertices_before", r.vertices_before},
                     {"vertices", r.vertices_after},
                     {"faces_before", r.faces_before},
                     {"faces", r.faces_after},
                     {"error_mm", r.error_mm},
                     {"reached_target", r.reached_target},
                     {"passes", r.passes},
                     {"seconds", r.seconds}});
  }
  if (fill > 0) {
    PrepareStep st;
    st.kind = PrepareStepKind::FillHoles;
    st.holes.max_hole_edges = fill;
    const PrepareStepResult pr = run(st, 0.8, 0.9);
    const HoleFillResult& hr = *pr.holes;
    steps.push_back(ojson{{"step", "fill_holes"}, {"max_hole_edges", fill}, {"holes_found", hr.holes_found},
                     {"holes_filled", hr.holes_filled}, {"holes_skipped", hr.holes_skipped},
                     {"added_vertices", hr.added_vertices}, {"added_faces", hr.added_faces},
                     {"fairing_converged", hr.fairing_converged}, {"seconds", hr.seconds}});
  }
  if (smooth > 0) {
    PrepareStep st;
    st.kind = PrepareStepKind::Smooth;
    st.smooth_iterations = smooth;
    const PrepareStepResult r = run(st, 0.9, 0.9);
    steps.push_back(ojson{{"step", "smooth"}, {"iterations", smooth}, {"seconds", r.seconds}});
  }
  bar.update(0.9, "write");

  WriteMeshParams wp;
  wp.units = unit_option(args, "out-units").value_or(file_unit);
  std::string texture_out;
  if (out_format == MeshFormat::Obj) {
    auto placed = place_texture_beside(mesh, out);
    if (!placed) throw UsageError(placed.error().message);
    texture_out = *placed;
  } else if (out_format == MeshFormat::Ply && (!mesh.material.texture_data.empty() || !mesh.material.texture_path.empty())) {
    warn(out + ": PLY keeps no texture; write .obj or .glb to keep it");
  } else if (out_format == MeshFormat::Gltf && (!mesh.material.texture_data.empty() || !mesh.material.texture_path.empty())) {
    texture_out = "embedded";
  }
  if (Status st = write_mesh(out, mesh, wp); !st) throw UsageError(st.error().message);
  bar.finish();
  const AlignedBox3 box = bounding_box(mesh.V);
  std::printf("%s: %lld vertices, %lld triangles, %.1f x %.1f x %.1f mm, written in %s%s%s\n", out.c_str(),
              (long long)mesh.V.rows(), (long long)mesh.F.rows(), box.size().x(), box.size().y(), box.size().z(),
              unit_name(wp.units), texture_out.empty() ? "" : "; texture ", texture_out.c_str());
  if (auto rpath = args.get("report")) {
    report["steps"] = steps;
    report["output"] = {{"path", out}, {"unit", unit_name(wp.units)}};
    report["output"].update(mesh_json(mesh));
    report["output"]["size_mm"] = vec_json(box.size().cast<double>());
    report["output"]["texture"] = texture_out;
    report["warnings"] = warnings;
    report["seconds"] = seconds_since(t_start);
    write_report(*rpath, report);
  }
  return 0;
}

}  // namespace meshreel::cli
