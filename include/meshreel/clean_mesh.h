// Cleaning a photogrammetry mesh before it becomes a base model: welding vertices that share a position
// (glTF and many exporters split every texture seam into separate vertices) and texture coordinates that
// share a value (OBJ exporters often write one per corner), dropping degenerate and
// duplicate triangles, removing small disconnected parts (floaters: specks of background, a piece of floor)
// and vertices no triangle uses. Texture coordinates keep their own per-corner indices (Mesh::FUV), so a weld
// joins the geometry without touching the texture mapping.
#pragma once

#include <cstdint>
#include <vector>

#include "meshreel/mesh.h"
#include "meshreel/progress.h"

namespace meshreel {

struct CleanParams {
  bool merge_duplicate_vertices = true;  // weld vertices at the same position (UVs stay per corner)
  double weld_tolerance_mm = 0.0;        // 0: identical positions only; else positions in one cell of this size
  bool merge_duplicate_uvs = true;       // one texture coordinate per distinct (u, v) value
  bool remove_degenerate_faces = true;   // a repeated vertex, or an area of at most min_face_area_mm2
  double min_face_area_mm2 = 0.0;
  bool remove_duplicate_faces = true;    // the same three vertices in any order (a flipped twin included)
  bool keep_largest_part = false;        // keep only the connected part with the most vertices
  double min_part_vertex_fraction = 0.0; // remove parts with fewer vertices than this share of all vertices
};

struct CleanResult {
  int64_t vertices_before = 0, faces_before = 0;
  int64_t vertices_after = 0, faces_after = 0;
  int64_t duplicate_vertices_merged = 0;
  int64_t duplicate_uvs_merged = 0;
  int64_t degenerate_faces_removed = 0;
  int64_t duplicate_faces_removed = 0;
  int64_t parts_found = 0;               // connected parts (sharing vertices) after welding
  int64_t parts_removed = 0;
  int64_t part_faces_removed = 0;
  int64_t part_vertices_removed = 0;
  int64_t unreferenced_vertices_removed = 0;  // used by no face before the parts step (welded ones not counted)
  int64_t nonmanifold_edges = 0;         // left in place, reported (count_nonmanifold_edges after cleaning)
};

// Cleans `mesh` in place in the order the fields are listed. Never fails; a mesh can end up empty (when
// every face is degenerate, or it had none: vertices on no face are dropped), which the caller reports.
// Progress names each stage (a 2M-triangle scan takes seconds); it cannot cancel half way.
CleanResult clean_mesh(Mesh& mesh, const CleanParams& params = {}, const ProgressFn& progress = {});

// Connected parts of the triangles (faces sharing a vertex): part index per face, numbered from 0 in order
// of each part's first face. `num_parts` receives the count.
std::vector<int32_t> face_parts(const MatrixX3i& F, int64_t num_vertices, int64_t* num_parts = nullptr);

struct CompactCounts {
  int64_t faces_removed = 0;
  int64_t vertices_removed = 0;
  int64_t uvs_removed = 0;
};

// Keeps the faces whose `keep_face` entry is non-zero (#F entries), then drops vertices and texture
// coordinates no kept face uses, renumbering F and FUV and carrying N, C and Q along.
CompactCounts keep_faces(Mesh& mesh, const std::vector<char>& keep_face);

}  // namespace meshreel
