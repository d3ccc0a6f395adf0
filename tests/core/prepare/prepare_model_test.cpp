// The base-model preparation steps (orient_model.h, crop_mesh.h, clean_mesh.h, decimate_mesh.h) on small
// meshes with known answers, and automatic orientation on two real heads when ../shared/data has them.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <random>
#include <vector>

#include "../registration/synthetic.h"
#include "../repair/test_shapes.h"
#include "meshreel/boundary_loops.h"
#include "meshreel/clean_mesh.h"
#include "meshreel/crop_mesh.h"
#include "meshreel/decimate_mesh.h"
#include "meshreel/gltf_export.h"
#include "meshreel/io/gltf.h"
#include "meshreel/io/mesh_io.h"
#include "meshreel/orient_model.h"
#include "test_support.h"

using namespace meshreel;

namespace {

// Distance from p to triangle abc (Ericson, Real-Time Collision Detection, 5.1.5: the Voronoi regions).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + ab * (d1 / (d1 - d3)))).norm();
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + ac * (d2 / (d2 - d6)))).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) return (p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))))).norm();
  const double den = 1.0 / (va + vb + vc);
  return (p - (a + ab * (vb * den) + ac * (vc * den))).norm();
}

// Largest distance from a vertex of `from` to the surface of `to` (brute force: small meshes only).
double max_distance_to_surface(const Mesh& from, const Mesh& to) {
  double worst = 0;
  for (Eigen::Index i = 0; i < from.V.rows(); ++i) {
    const Eigen::Vector3d p = from.V.row(i).cast<double>().transpose();
    double best = std::numeric_limits<double>::infinity();
    for (Eigen::Index f = 0; f < to.F.rows(); ++f) {
      best = std::min(best, point_triangle_distance(p, to.V.row(to.F(f, 0)).cast<double>().transpose(),
                                                    to.V.row(to.F(f, 1)).cast<double>().transpose(),
                                                    to.V.row(to.F(f, 2)).cast<double>().transpose()));
    }
    worst = std::max(worst, best);
  }
  return worst;
}

// The bumpy 120 x 60 mm height field with a texture in two UV islands split at x = 60 (a seam), each a
// linear map of (x, y), so that the colour a UV points at is its island's (x, y).
Mesh seamed_field() {
  Mesh m = test::height_field(0, 120, 0, 60, 2.0);
  const Eigen::Index n = m.V.rows();
  m.UV.resize(2 * n, 2);  // row i: the left island's uv of vertex i, row n + i: the right island's
  for (Eigen::Index i = 0; i < n; ++i) {
    const float x = m.V(i, 0), y = m.V(i, 1);
    m.UV.row(i) << x / 120.0f * 0.9f, y / 60.0f;
    m.UV.row(n + i) << 0.55f + (x - 60.0f) / 120.0f * 0.9f, y / 60.0f;
  }
  m.FUV.resize(m.F.rows(), 3);
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    const float cx = (m.V(m.F(f, 0), 0) + m.V(m.F(f, 1), 0) + m.V(m.F(f, 2), 0)) / 3.0f;
    for (int k = 0; k < 3; ++k) m.FUV(f, k) = m.F(f, k) + (cx < 60.0f ? 0 : int32_t(n));
  }
  // Reference the unused UVs of neither island: keep_faces drops them.
  std::vector<char> all(size_t(m.F.rows()), 1);
  keep_faces(m, all);
  return m;
}

// The position a UV of seamed_field's texture shows.
Eigen::Vector2d texel_position(const Eigen::Vector2f& uv) {
  const double x = uv.x() < 0.5f ? uv.x() / 0.9 * 120.0 : 60.0 + (uv.x() - 0.55) / 0.9 * 120.0;
  return {x, uv.y() * 60.0};
}

Eigen::Vector3d row3(const Mesh& m, Eigen::Index i) { return m.V.row(i).cast<double>().transpose(); }

std::string fmt(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f, %.1f, %.1f)", v.x(), v.y(), v.z());
  return buf;
}

}  // namespace

TEST(PrepareScale, TwoPointsAndTheirTrueDistance) {
  auto r = scale_from_points({10, 0, 0}, {10, 0, 40}, 100.0);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(r->factor, 2.5, 1e-12);
  EXPECT_NEAR(r->measured_distance_mm, 40.0, 1e-12);
  Mesh m = test::icosphere(20.0, 1);
  transform_mesh(m, r->T_out_in);
  EXPECT_NEAR(m.V.row(0).norm(), 50.0, 1e-3);

  auto same = scale_from_points({1, 2, 3}, {1, 2, 3}, 60.0);
  ASSERT_FALSE(same.ok());
  EXPECT_NE(same.error().message.find("coincide"), std::string::npos) << same.error().message;
  EXPECT_FALSE(scale_from_points({0, 0, 0}, {1, 0, 0}, 0.0).ok());
  EXPECT_FALSE(scale_from_points({0, 0, 0}, {NAN, 0, 0}, 5.0).ok());
}

TEST(PrepareOrient, ThreeLandmarksGiveTheFaceFrame) {
  // A face looking along +z with +y up, then turned and moved: the landmarks must undo the turn.
  const Eigen::Vector3d left(32, 40, 10), right(-32, 40, 10), chin(0, -60, 18);
  const Eigen::Matrix4d T = test::make_transform(35, -70, 120, Eigen::Vector3d(5, -300, 40));
  auto moved = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d((T * p.homogeneous()).head<3>()); };
  auto r = orient_from_landmarks(moved(left), moved(right), moved(chin));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const Eigen::Matrix3d R = r->T_out_in.topLeftCorner<3, 3>() * T.topLeftCorner<3, 3>();
  // The chin is not below the eyes along -y exactly (it is further forward), so the frame tilts by the angle
  // of (0, -100, 8) from -y about x: the expected rotation is that tilt alone.
  const double tilt = std::atan2(8.0, 100.0);
  const Eigen::Matrix3d expected = Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()).toRotationMatrix();
  EXPECT_LT((R - expected).norm(), 1e-9) << R;
  const double det = r->T_out_in.topLeftCorner<3, 3>().determinant();
  EXPECT_NEAR(det, 1.0, 1e-12);

  EXPECT_NE(orient_from_landmarks(left, left, chin).error().message.find("coincide"), std::string::npos);
  EXPECT_NE(orient_from_landmarks(left, right, Eigen::Vector3d(0, 40, 10)).error().message.find("line"),
            std::string::npos);
}

TEST(PrepareOrient, TransformKeepsTrianglesFacingOutwards) {
  Mesh m = test::icosphere(10.0, 1);
  m.N = vertex_normals(m.V, m.F);
  Eigen::Matrix4d mirror = Eigen::Matrix4d::Identity();
  mirror(0, 0) = -1;
  transform_mesh(m, mirror);
  const MatrixX3f N = vertex_normals(m.V, m.F);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) {
    EXPECT_GT(N.row(i).dot(m.V.row(i)), 0.0f);
    EXPECT_NEAR(m.N.row(i).dot(N.row(i)), 1.0f, 0.05f);
  }
}

namespace {

// Angle between row `k` of the found rotation (the out frame's axis in the input's coordinates) and of the
// expected one: k = 1 for up, 2 for forward.
double axis_error_deg(const Eigen::Matrix3d& R, const Eigen::Matrix3d& expected, int k) {
  const double c = R.row(k).normalized().dot(expected.row(k).normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

// Runs orient_automatically on `mesh` turned by each of `turns` (degrees about x, y, z, then moved), and
// checks that up and forward land within tol_deg of R_ref (which maps the unturned mesh into the true frame).
void expect_frame_recovered(const Mesh& mesh, const Eigen::Matrix3d& R_ref, const std::vector<Eigen::Vector3d>& turns,
                            double tol_deg, const std::string& what) {
  for (const Eigen::Vector3d& angles : turns) {
    const Eigen::Matrix4d T = test::make_transform(angles.x(), angles.y(), angles.z(), Eigen::Vector3d(40, -10, 7));
    Mesh turned = mesh;
    transform_mesh(turned, T);
    auto r = orient_automatically(turned);
    ASSERT_TRUE(r.ok()) << r.error().message;
    const Eigen::Matrix3d R = r->T_out_in.topLeftCorner<3, 3>() * T.topLeftCorner<3, 3>();
    EXPECT_TRUE(r->face_profile_found) << what << " turned " << angles.transpose();
    EXPECT_LT(axis_error_deg(R, R_ref, 1), tol_deg) << what << " turned " << angles.transpose() << ": up\n" << R;
    EXPECT_LT(axis_error_deg(R, R_ref, 2), tol_deg) << what << " turned " << angles.transpose() << ": forward\n" << R;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  }
}

// Upright, upside down, facing away, on its side, and three arbitrary turns.
const std::vector<Eigen::Vector3d> kTurns = {{0, 0, 0},   {180, 0, 0},   {0, 180, 0},    {0, 0, 90},
                                             {90, 0, 30}, {-60, 45, 170}, {35, -70, 120}};

// The ICT FaceKit generic neutral head (head, neck cut open below, eyes and mouth modelled inside) is in the
// frame wanted: it looks along +z with +y up. Its landmark table (vertex_indices.json, the iBUG 68 points)
// names the vertices used here: 4857 the nose tip (30), 3721 and 1507 the outer eye corners (45, 36), 966
// the chin (8).
const char* kIctHead = "/ict-facekit/generic_neutral_mesh.obj";

}  // namespace

TEST(PrepareOrient, AutomaticRecoversTheIctHeadFrameFromAnyTurn) {
  const std::string path = std::string(MESHREEL_SHARED_DATA_DIR) + kIctHead;
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared/data)";
  auto imported = read_mesh(path, {});
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  const Mesh head = std::move(imported->mesh);
  // Measured: 1.1 degrees from any turn (its chin-to-nasion line leans back by that much).
  expect_frame_recovered(head, Eigen::Matrix3d::Identity(), kTurns, 3.0, "ICT head");

  auto r = orient_automatically(head);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->symmetry_error_mm, 0.1);  // a model, mirror symmetric by construction
  EXPECT_LT((r->nose_tip_mm - row3(head, 4857)).norm(), 5.0) << r->nose_tip_mm.transpose();
  EXPECT_GT(r->forward_confidence, 0.5);
  EXPECT_GT(r->up_confidence, 0.3);

  // The same face as an open mask (the front 90 mm, no skull or neck), which the mean normal used to handle.
  Mesh mask = head;
  CropParams box;
  box.shape = CropShape::Box;
  box.box_min_mm = Eigen::Vector3d(-200, -110, 40);
  box.box_max_mm = Eigen::Vector3d(200, 200, 200);
  ASSERT_TRUE(crop_mesh(mask, box).ok());
  expect_frame_recovered(mask, Eigen::Matrix3d::Identity(), {{0, 0, 0}, {-60, 45, 170}}, 3.0, "ICT mask");
}

// The Lee Perry-Smith bust (a photogrammetry head with neck and shoulders, closed at the base). Its file
// roughly faces +z with +y up; the reference frame was measured on it by hand, in a scratch program that
// rendered it orthographically with a millimetre grid (as read here, its unit guessed as cm):
// - the outer eye corners, where the closed lids' slit ends, zoomed 160 pixels per mm on each eye, and the
//   chin, where the midline profile under the chin turns 50 degrees from facing forward (where ICT's chin
//   landmark sits); depths from the surface under each point.
// - orient_from_landmarks on them leans back 12.8 degrees from the file's axes, but that frame's up, chin to
//   eyes, is not a level head's: on ICT the same three landmarks lean back 9.4 degrees from its frame (the
//   chin is 18 mm in front of the eye corners). The reference is the landmark frame less ICT's lean,
//   R_ict_landmarks^T R_lps_landmarks: 3.5 degrees from the file's axes, mostly pitch (3.3).
// - a cross-check: ICT's face fitted to the bust (scaled, trimmed ICP within 70-130 mm of the nose tip) puts
//   ICT's frame within 1.5-2.2 degrees of that reference, its pitch within 1.
// The old estimate (axis of least spread) was 18 degrees off it: the chest behind the chin tilted it.
TEST(PrepareOrient, AutomaticFindsTheBustFrameDespiteTheShoulders) {
  const std::string path = std::string(MESHREEL_SHARED_DATA_DIR) + "/photogrammetry/LeePerrySmith.glb";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared/data)";
  auto imported = read_mesh(path, {});
  ASSERT_TRUE(imported.ok()) << imported.error().message;
  const Mesh raw = imported->mesh;  // glTF splits the seams; orient runs before clean in `meshreel prepare`
  Mesh head = std::move(imported->mesh);
  clean_mesh(head);

  auto lps = orient_from_landmarks({7.94, 16.44, 16.99}, {-9.69, 16.19, 17.23}, {-0.76, -4.2, 21.75});
  auto ict = orient_from_landmarks({44.5898, 34.321, 86.0292}, {-44.5898, 34.321, 86.0292}, {0, -75.671, 104.32});
  ASSERT_TRUE(lps.ok() && ict.ok());
  const Eigen::Matrix3d R_ref = ict->T_out_in.topLeftCorner<3, 3>().transpose() * lps->T_out_in.topLeftCorner<3, 3>();
  ASSERT_NEAR(Eigen::AngleAxisd(R_ref).angle() * 180.0 / M_PI, 3.5, 0.1);

  // Measured: 1.0-1.7 degrees from any turn (pitch within 0.1 of the reference; the rest is the hand-placed
  // eye corners' roll and yaw, about 1 degree each, which the mirror plane does not share).
  expect_frame_recovered(head, R_ref, kTurns, 3.0, "bust");
  expect_frame_recovered(raw, R_ref, {{0, 0, 0}, {90, 0, 30}}, 3.0, "bust with split seams");
  auto r = orient_automatically(head);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LT(r->symmetry_error_mm, 1.0);
  EXPECT_GT(r->forward_confidence, 0.3);
  EXPECT_GT(r->up_confidence, 0.3);

  // Cut below the shoulders (the studio's crop, the lower fifth): about as wide as deep, its principal axes
  // mix left-right with front-back, so the mirror plane must come from the wider search.
  Mesh cut = head;
  CropParams box;
  box.shape = CropShape::Box;
  box.box_min_mm = Eigen::Vector3d(-100, -23.8, -100);
  box.box_max_mm = Eigen::Vector3d(100, 100, 100);
  ASSERT_TRUE(crop_mesh(cut, box).ok());
  expect_frame_recovered(cut, R_ref, {{0, 0, 0}, {-60, 45, 170}}, 3.0, "cut bust");
}

namespace {

// The bench's big input in small (tests/bench/prepare_bench.cpp): every face split 1-to-4 `levels` times,
// each new vertex at Phong tessellation's edge midpoint (the midpoint projected on both end vertices'
// tangent planes, averaged, blended by 3/4), then Gaussian noise of noise_mm along the vertex normals.
Mesh phong_refined(const Mesh& in, int levels, double noise_mm, unsigned seed = 12) {
  std::vector<Eigen::Vector3f> V(size_t(in.V.rows())), N(V.size(), Eigen::Vector3f::Zero());
  for (Eigen::Index i = 0; i < in.V.rows(); ++i) V[size_t(i)] = in.V.row(i).transpose();
  std::vector<std::array<int32_t, 3>> F(size_t(in.F.rows()));
  for (Eigen::Index f = 0; f < in.F.rows(); ++f) F[size_t(f)] = {in.F(f, 0), in.F(f, 1), in.F(f, 2)};
  for (const auto& t : F) {
    const Eigen::Vector3f n = (V[size_t(t[1])] - V[size_t(t[0])]).cross(V[size_t(t[2])] - V[size_t(t[0])]);
    for (int32_t v : t) N[size_t(v)] += n;
  }
  for (Eigen::Vector3f& n : N) n = n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : Eigen::Vector3f(0, 0, 1);
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int32_t, int32_t>, int32_t> mid;
    auto midpoint = [&](int32_t a, int32_t b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const Eigen::Vector3f m = 0.5f * (V[size_t(a)] + V[size_t(b)]);
      const Eigen::Vector3f qa = m - (m - V[size_t(a)]).dot(N[size_t(a)]) * N[size_t(a)];
      const Eigen::Vector3f qb = m - (m - V[size_t(b)]).dot(N[size_t(b)]) * N[size_t(b)];
      const Eigen::Vector3f n = N[size_t(a)] + N[size_t(b)];
      V.push_back(0.25f * m + 0.375f * (qa + qb));
      N.push_back(n.norm() > 0 ? Eigen::Vector3f(n.normalized()) : N[size_t(a)]);
      return mid[key] = int32_t(V.size()) - 1;
    };
    std::vector<std::array<int32_t, 3>> next;
    next.reserve(4 * F.size());
    for (const auto& t : F) {
      const int32_t a = midpoint(t[0], t[1]), b = midpoint(t[1], t[2]), c = midpoint(t[2], t[0]);
      next.push_back({t[0], a, c});
      next.push_back({a, t[1], b});
      next.push_back({c, b, t[2]});
      next.push_back({a, b, c});
    }
    F = std::move(next);
  }
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0.0f, float(noise_mm));
  if (noise_mm > 0) {
    for (size_t i = 0; i < V.size(); ++i) V[i] += noise(rng) * N[i];
  }
  Mesh out;
  out.V.resize(Eigen::Index(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) out.V.row(Eigen::Index(i)) = V[i].transpose();
  out.F.resize(Eigen::Index(F.size()), 3);
  for (size_t f = 0; f < F.size(); ++f) out.F.row(Eigen::Index(f)) << F[f][0], F[f][1], F[f][2];
  return out;
}

// Lee Perry-Smith as the bench reads it: welded, scaled to 160 mm across.
Mesh bench_head() {
  const std::string path = std::string(MESHREEL_SHARED_DATA_DIR) + "/photogrammetry/LeePerrySmith.glb";
  auto imported = read_mesh(path, {});
  if (!imported.ok()) return {};
  Mesh head = std::move(imported->mesh);
  head.V *= 160.0f / bounding_box(head.V).size().x();
  clean_mesh(head);
  return head;
}

// The bench's piece of floor: a 240 mm square of 100 x 100 cells, 15 mm below the mesh, a little uneven;
// more surface than the Lee Perry-Smith bust at 160 mm across (58,000 against 51,000 mm2).
void add_floor(Mesh& m) {
  const AlignedBox3 b = bounding_box(m.V);
  const Eigen::Vector3f centre = 0.5f * (b.min + b.max);
  const int n = 100;
  const float size = 240.0f, y = b.min.y() - 15.0f;
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> bump(-0.3f, 0.3f);
  const Eigen::Index base = m.V.rows(), fb = m.F.rows();
  m.V.conservativeResize(base + (n + 1) * (n + 1), 3);
  m.F.conservativeResize(fb + 2 * n * n, 3);
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) {
      m.V.row(base + i * (n + 1) + j) << centre.x() - 0.5f * size + size * float(j) / n, y + bump(rng),
          centre.z() - 0.5f * size + size * float(i) / n;
    }
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int32_t a = int32_t(base) + i * (n + 1) + j, c = a + n + 1;
      m.F.row(fb + 2 * (i * n + j)) << a, c, c + 1;
      m.F.row(fb + 2 * (i * n + j) + 1) << a, c + 1, a + 1;
    }
  }
}

}  // namespace

// Issue 12: the bench's input (tests/bench/prepare_bench.cpp: this head refined three times and split once
// more at the front, 2M triangles, on a piece of floor, with floaters) was turned 104 degrees: its floor has
// more surface than the head, and the head alone was never looked at. Its 30k-vertex decimation came out
// upside down (180 degrees): decimation leaves pinches (4 faces on an edge) and one on the nasal bridge cut
// the profile below the nasion. Smaller versions of both, and a noisier scan: each within 2 degrees of the
// unrefined head's frame. Measured: 0.3 (floor), 0.8 (decimated), 0.9 (0.8 mm noise); before: 139, 180, 2.5.
TEST(PrepareOrient, AutomaticIgnoresTheFloorRefinementNoiseAndDecimation) {
  const std::string path = std::string(MESHREEL_SHARED_DATA_DIR) + "/photogrammetry/LeePerrySmith.glb";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent (../shared/data)";
  const Mesh head = bench_head();
  ASSERT_GT(head.F.rows(), 0);
  auto base = orient_automatically(head);
  ASSERT_TRUE(base.ok()) << base.error().message;
  ASSERT_TRUE(base->face_profile_found);
  const Eigen::Matrix3d R0 = base->T_out_in.topLeftCorner<3, 3>();
  auto expect_like_base = [&](const Mesh& m, const std::string& what) {
    auto r = orient_automatically(m);
    ASSERT_TRUE(r.ok()) << what << ": " << r.error().message;
    const Eigen::Matrix3d R = r->T_out_in.topLeftCorner<3, 3>();
    EXPECT_TRUE(r->face_profile_found) << what;
    EXPECT_LT(Eigen::AngleAxisd(R * R0.transpose()).angle() * 180.0 / M_PI, 2.0)
        << what << ": tip " << fmt(r->nose_tip_mm) << ", nasion " << fmt(r->nasion_mm) << ", chin " << fmt(r->chin_mm)
        << " (unrefined: " << fmt(base->nose_tip_mm) << ", " << fmt(base->nasion_mm) << ", " << fmt(base->chin_mm) << ")";
    EXPECT_LT((r->nose_tip_mm - base->nose_tip_mm).norm(), 2.0) << what << ": tip " << fmt(r->nose_tip_mm);
    EXPECT_GT(r->forward_confidence, 0.3) << what;
    EXPECT_GT(r->up_confidence, 0.3) << what;
  };

  Mesh on_floor = phong_refined(head, 1, 0.02);  // 70,736 triangles
  add_floor(on_floor);
  expect_like_base(on_floor, "refined once, on the floor");

  Mesh decimated = phong_refined(head, 2, 0.02);  // 282,944 triangles
  DecimateParams dp;
  dp.target_vertices = 30000;
  ASSERT_TRUE(decimate_mesh(decimated, dp).ok());
  ASSERT_GT(count_nonmanifold_edges(decimated.F), 0);  // the pinches this is about
  expect_like_base(decimated, "refined twice, decimated to 30k vertices");

  // Noise of 0.8 mm along the normals, more than the refined edges are long: the section is crumpled.
  expect_like_base(phong_refined(head, 1, 0.8), "refined once, 0.8 mm noise");
}

TEST(PrepareOrient, AutomaticWithoutAFaceFallsBackToTheWholeSurface) {
  // An ellipsoid has mirror planes but no nose, nasion or chin: the whole-surface estimate decides, and the
  // result is still a rotation.
  Mesh m = test::icosphere(1.0, 3);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V.row(i) = m.V.row(i).cwiseProduct(Eigen::RowVector3f(60, 90, 40));
  auto r = orient_automatically(m);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_FALSE(r->face_profile_found);
  const Eigen::Matrix3d R = r->T_out_in.topLeftCorner<3, 3>();
  EXPECT_LT((R * R.transpose() - Eigen::Matrix3d::Identity()).norm(), 1e-9);
  EXPECT_NEAR(R.determinant(), 1.0, 1e-9);
  EXPECT_LT(r->symmetry_error_mm, 1.0);
}

TEST(PrepareCrop, BoxKeepsOneOfTwoSpheresWithItsUvs) {
  Mesh a = test::icosphere(10.0, 2), b = test::icosphere(10.0, 2, Eigen::Vector3d(50, 0, 0));
  Mesh both;
  both.V.resize(a.V.rows() * 2, 3);
  both.V << a.V, b.V;
  both.F.resize(a.F.rows() * 2, 3);
  both.F << a.F, (b.F.array() + int32_t(a.V.rows())).matrix();
  both.UV.resize(both.V.rows(), 2);
  for (Eigen::Index i = 0; i < both.V.rows(); ++i) both.UV.row(i) << both.V(i, 0) / 100.0f, both.V(i, 1) / 100.0f;
  both.FUV = both.F;
  Mesh cropped = both;
  CropParams cp;
  cp.shape = CropShape::Box;
  cp.box_min_mm = Eigen::Vector3d(30, -20, -20);
  cp.box_max_mm = Eigen::Vector3d(70, 20, 20);
  auto r = crop_mesh(cropped, cp);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_EQ(r->faces_removed, a.F.rows());
  EXPECT_EQ(r->vertices_removed, a.V.rows());
  EXPECT_EQ(validate_mesh(cropped), "");
  EXPECT_EQ(cropped.UV.rows(), b.V.rows());
  for (Eigen::Index f = 0; f < cropped.F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      // Each corner's UV still belongs to its vertex.
      EXPECT_FLOAT_EQ(cropped.UV(cropped.FUV(f, k), 0), cropped.V(cropped.F(f, k), 0) / 100.0f);
    }
  }
  // The same region in a turned frame: T_region_mesh maps the mesh into it.
  Mesh turned = both;
  const Eigen::Matrix4d T = test::make_transform(0, 0, 90, Eigen::Vector3d::Zero());
  transform_mesh(turned, T);
  cp.T_region_mesh = T.inverse();
  ASSERT_TRUE(crop_mesh(turned, cp).ok());
  EXPECT_EQ(turned.F.rows(), b.F.rows());

  // A sphere that holds no whole triangle is an error, and the mesh is left as it was.
  Mesh untouched = both;
  CropParams nothing;
  nothing.center_mm = Eigen::Vector3d(25, 0, 0);
  nothing.radius_mm = 5.0;
  auto none = crop_mesh(untouched, nothing);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.error().message.find("removes all"), std::string::npos) << none.error().message;
  EXPECT_EQ(untouched.F.rows(), both.F.rows());
}

TEST(PrepareClean, FloatersDuplicatesAndDegenerates) {
  Mesh m = test::height_field(0, 40, 0, 40, 2.0);  // 441 vertices, 800 triangles
  const Eigen::Index nv = m.V.rows(), nf = m.F.rows();
  // A floater: a tetrahedron away from the field; a split copy of vertex 0 (as glTF writes seams) used
  // by the first face; a face twice (flipped); a face with a repeated vertex; an unused vertex.
  m.V.conservativeResize(nv + 6, 3);
  m.V.row(nv + 0) << 100, 100, 0;
  m.V.row(nv + 1) << 102, 100, 0;
  m.V.row(nv + 2) << 100, 102, 0;
  m.V.row(nv + 3) << 100, 100, 2;
  m.V.row(nv + 4) = m.V.row(0);
  m.V.row(nv + 5) << -50, -50, -50;
  m.F(0, 0) = int32_t(nv + 4);
  m.F.conservativeResize(nf + 6, 3);
  const int32_t t = int32_t(nv);
  m.F.row(nf + 0) << t, t + 2, t + 1;
  m.F.row(nf + 1) << t, t + 1, t + 3;
  m.F.row(nf + 2) << t, t + 3, t + 2;
  m.F.row(nf + 3) << t + 1, t + 2, t + 3;
  m.F.row(nf + 4) << m.F(5, 0), m.F(5, 2), m.F(5, 1);
  m.F.row(nf + 5) << 7, 7, 8;
  ASSERT_EQ(validate_mesh(m), "");

  Mesh kept = m;
  const CleanResult r = clean_mesh(kept);  // no part removal asked for
  EXPECT_EQ(r.duplicate_vertices_merged, 1);
  EXPECT_EQ(r.duplicate_faces_removed, 1);
  EXPECT_EQ(r.degenerate_faces_removed, 1);
  EXPECT_EQ(r.unreferenced_vertices_removed, 1);
  EXPECT_EQ(r.parts_found, 2);
  EXPECT_EQ(r.parts_removed, 0);
  EXPECT_EQ(kept.F.rows(), nf + 4);

  CleanParams p;
  p.min_part_vertex_fraction = 0.05;  // 4 of 445 vertices is under 5%
  const CleanResult floaters = clean_mesh(m, p);
  EXPECT_EQ(floaters.parts_removed, 1);
  EXPECT_EQ(floaters.part_faces_removed, 4);
  EXPECT_EQ(floaters.part_vertices_removed, 4);
  EXPECT_EQ(m.V.rows(), nv);
  EXPECT_EQ(m.F.rows(), nf);
  EXPECT_EQ(validate_mesh(m), "");
  EXPECT_EQ(floaters.nonmanifold_edges, 0);
}

TEST(PrepareDecimate, BudgetWithinErrorBoundAndTextureStillMatches) {
  const Mesh original = seamed_field();  // 1891 vertices
  Mesh m = original;
  DecimateParams p;
  p.target_vertices = 400;
  auto r = decimate_mesh(m, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_NEAR(double(r->vertices_after), 400.0, 400.0 * 0.05);
  EXPECT_EQ(m.V.rows(), r->vertices_after);
  EXPECT_EQ(validate_mesh(m), "");
  EXPECT_GT(r->error_mm, 0.0);
  // Every original vertex lies near the result: the error the simplifier reports bounds it, up to the
  // quadrics measuring distance to planes rather than to the final triangles.
  EXPECT_LT(max_distance_to_surface(original, m), 2.0 * r->error_mm + 1e-3) << r->error_mm;
  // The boundary stays: the grid's outline is the same rectangle.
  const AlignedBox3 b0 = bounding_box(original.V), b1 = bounding_box(m.V);
  EXPECT_LT((b0.min - b1.min).norm() + (b0.max - b1.max).norm(), 1e-4);
  // Each triangle's UVs still show the texture where the triangle is: at its centroid the texel's position is
  // the centroid's (a triangle joining the two islands across the seam would point into the gap).
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    Eigen::Vector2f uv = Eigen::Vector2f::Zero();
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      uv += m.UV.row(m.FUV(f, k)).transpose() / 3.0f;
      c += row3(m, m.F(f, k)) / 3.0;
    }
    ASSERT_LT((texel_position(uv) - c.head<2>()).norm(), 1e-3) << "face " << f;
  }
}

TEST(PrepareDecimate, ErrorBoundAndBadBudgets) {
  const Mesh original = seamed_field();
  Mesh m = original;
  DecimateParams p;
  p.target_error_mm = 0.05;
  auto r = decimate_mesh(m, p);
  ASSERT_TRUE(r.ok()) << r.error().message;
  EXPECT_LE(r->error_mm, 0.05 + 1e-9);
  EXPECT_LT(r->vertices_after, original.V.rows());
  EXPECT_LT(max_distance_to_surface(original, m), 0.1);

  Mesh same = original;
  DecimateParams too_many;
  too_many.target_vertices = original.V.rows();
  auto big = decimate_mesh(same, too_many);
  ASSERT_FALSE(big.ok());
  EXPECT_NE(big.error().message.find("not below"), std::string::npos) << big.error().message;
  EXPECT_EQ(same.V.rows(), original.V.rows());
  EXPECT_FALSE(decimate_mesh(same, DecimateParams{}).ok());
}

TEST(PrepareGlb, StaticMeshWithEmbeddedTextureReadsBack) {
  test_support::TempDir dir;
  Mesh m = seamed_field();
  const std::string png("\x89PNG\r\n\x1a\n0000 not a real image body", 32);
  m.material.texture_data.assign(png.begin(), png.end());
  ASSERT_TRUE(write_mesh(dir.file("field.glb"), m, {}).ok());
  auto back = read_gltf(dir.file("field.glb"));
  ASSERT_TRUE(back.ok()) << back.error().message;
  EXPECT_EQ(back->F.rows(), m.F.rows());
  EXPECT_EQ(std::string(back->material.texture_data.begin(), back->material.texture_data.end()), png);
  // glTF has one UV per vertex: the seam's vertices come back split, and welding joins them again.
  EXPECT_GT(back->V.rows(), m.V.rows());
  clean_mesh(*back);
  EXPECT_EQ(back->V.rows(), m.V.rows());
  EXPECT_FALSE(write_mesh(dir.file("field.gltf"), m, {}).ok());
}
