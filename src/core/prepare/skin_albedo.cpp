// Procedural skin albedo baked into UV space (skin_albedo.h). Value noise after K. Perlin, "An image
// synthesizer", SIGGRAPH 1985 (lattice values, smooth interpolation, octaves); the features are placed by
// distance along the surface's holes (boundary_loops.h), in millimetres.
#include "meshreel/skin_albedo.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_map>

#include "meshreel/boundary_loops.h"

namespace meshreel {

namespace {

double fade(double t) { return t * t * (3 - 2 * t); }

double lattice(int64_t x, int64_t y, int64_t z, uint64_t seed) {
  uint64_t h = seed * 0x9E3779B97F4A7C15ull;
  for (int64_t v : {x, y, z}) {
    h ^= uint64_t(v) + 0x9E3779B97F4A7C15ull + (h << 6) + (h >> 2);
    h *= 0xBF58476D1CE4E5B9ull;
    h ^= h >> 31;
  }
  return double(h >> 11) * (1.0 / 9007199254740992.0);  // [0, 1)
}

// Smooth value noise in [-1, 1] with features of about `wavelength` (same units as p).
double value_noise(const Eigen::Vector3d& p, double wavelength, uint64_t seed) {
  const Eigen::Vector3d q = p / wavelength;
  const int64_t x0 = int64_t(std::floor(q.x())), y0 = int64_t(std::floor(q.y())), z0 = int64_t(std::floor(q.z()));
  const double fx = fade(q.x() - double(x0)), fy = fade(q.y() - double(y0)), fz = fade(q.z() - double(z0));
  double acc = 0;
  for (int dz = 0; dz < 2; ++dz)
    for (int dy = 0; dy < 2; ++dy)
      for (int dx = 0; dx < 2; ++dx) {
        const double w = (dx ? fx : 1 - fx) * (dy ? fy : 1 - fy) * (dz ? fz : 1 - fz);
        acc += w * lattice(x0 + dx, y0 + dy, z0 + dz, seed);
      }
  return 2 * acc - 1;
}

double smoothstep(double e0, double e1, double x) { return fade(std::clamp((x - e0) / (e1 - e0), 0.0, 1.0)); }

double distance_to_polyline(const Eigen::Vector3d& p, const std::vector<Eigen::Vector3d>& loop) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < loop.size(); ++i) {
    const Eigen::Vector3d& a = loop[i];
    const Eigen::Vector3d& b = loop[(i + 1) % loop.size()];
    const Eigen::Vector3d ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * ab - p).squaredNorm());
  }
  return std::sqrt(best);
}

struct Hole {
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double half_width = 0;  // along x
};

Eigen::Vector3f mix(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double t) { return a + float(std::clamp(t, 0.0, 1.0)) * (b - a); }

}  // namespace

Expected<SkinAlbedoResult> bake_skin_albedo(const Mesh& mesh, const SkinAlbedoParams& P) {
  if (!mesh.has_uvs()) return Error{"the mesh has no UVs to bake an albedo into"};
  if (P.resolution_px < 16 || P.resolution_px > 8192) return Error{"resolution must be 16 .. 8192 texels"};
  const int64_t nface = P.face_vertices > 0 ? std::min<int64_t>(P.face_vertices, mesh.V.rows()) : mesh.V.rows();
  SkinAlbedoResult out;
  // The face part's holes: the mouth and the eyes.
  std::vector<Eigen::Vector3i> face_tris;
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f)
    if (mesh.F.row(f).maxCoeff() < nface) face_tris.emplace_back(mesh.F.row(f));
  MatrixX3i Ff(Eigen::Index(face_tris.size()), 3);
  for (size_t i = 0; i < face_tris.size(); ++i) Ff.row(Eigen::Index(i)) = face_tris[i].transpose();
  std::vector<BoundaryLoop> loops = boundary_loops(mesh.V, Ff);
  out.holes_found = int(loops.size());
  if (loops.size() < 4)
    return Error{"the face part has " + std::to_string(loops.size()) +
                 " boundary loops; the mouth and eyes are found as its holes (outer border + mouth + 2 eyes): give "
                 "the face's vertex count"};
  std::sort(loops.begin(), loops.end(), [](const BoundaryLoop& a, const BoundaryLoop& b) { return a.perimeter_mm > b.perimeter_mm; });
  std::vector<Hole> holes;
  for (size_t i = 1; i < loops.size(); ++i) {
    Hole h;
    double xmin = 1e30, xmax = -1e30;
    for (int32_t v : loops[i].vertices) {
      h.points.push_back(mesh.V.row(v).cast<double>().transpose());
      h.centre += h.points.back();
      xmin = std::min(xmin, h.points.back().x());
      xmax = std::max(xmax, h.points.back().x());
    }
    h.centre /= double(h.points.size());
    h.half_width = 0.5 * (xmax - xmin);
    holes.push_back(std::move(h));
  }
  // Small holes (a nostril, a pinch) are not features: the three largest after the border, by perimeter.
  holes.resize(std::min<size_t>(holes.size(), 3));
  std::sort(holes.begin(), holes.end(), [](const Hole& a, const Hole& b) { return a.centre.y() < b.centre.y(); });
  const Hole& mouth = holes[0];
  const Hole* eyes[2] = {&holes[1], &holes[2]};
  out.mouth_centre_mm = mouth.centre;
  out.eye_centres_mm[0] = eyes[0]->centre;
  out.eye_centres_mm[1] = eyes[1]->centre;
  if (!(eyes[0]->centre.y() > mouth.centre.y() + 20))
    return Error{"the face part's holes do not look like a mouth below two eyes (lowest three holes at y " +
                 std::to_string(mouth.centre.y()) + ", " + std::to_string(eyes[0]->centre.y()) + ", " +
                 std::to_string(eyes[1]->centre.y()) + " mm)"};

  // Freckles: spots sampled over the face part by area, bucketed in 4 mm cells.
  struct Spot {
    Eigen::Vector3d c;
    double r;
  };
  std::unordered_map<int64_t, std::vector<Spot>> cells;
  const double cell = 4.0;
  auto cell_key = [&](const Eigen::Vector3d& p) {
    const int64_t x = int64_t(std::floor(p.x() / cell)), y = int64_t(std::floor(p.y() / cell)), z = int64_t(std::floor(p.z() / cell));
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  if (P.freckles_per_cm2 > 0) {
    std::vector<double> cum;
    double area = 0;
    for (const auto& t : face_tris) {
      const Eigen::Vector3d a = mesh.V.row(t.x()).cast<double>(), b = mesh.V.row(t.y()).cast<double>(), c = mesh.V.row(t.z()).cast<double>();
      area += 0.5 * (b - a).cross(c - a).norm();
      cum.push_back(area);
    }
    std::mt19937_64 rng(P.seed ^ 0xF7ECC1E5ull);
    std::uniform_real_distribution<double> uni(0, 1);
    const int64_t n = std::min<int64_t>(200000, int64_t(P.freckles_per_cm2 * area / 100.0));
    for (int64_t k = 0; k < n; ++k) {
      const size_t t = size_t(std::lower_bound(cum.begin(), cum.end(), uni(rng) * area) - cum.begin());
      const auto& tri = face_tris[std::min(t, face_tris.size() - 1)];
      double s = uni(rng), r = uni(rng);
      if (s + r > 1) s = 1 - s, r = 1 - r;
      const Eigen::Vector3d p = (1 - s - r) * mesh.V.row(tri.x()).cast<double>().transpose() +
                                s * mesh.V.row(tri.y()).cast<double>().transpose() + r * mesh.V.row(tri.z()).cast<double>().transpose();
      const Spot sp{p, 0.5 + 0.7 * uni(rng)};
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) cells[cell_key(p + cell * Eigen::Vector3d(dx, dy, dz))].push_back(sp);
    }
  }

  auto albedo_at = [&](const Eigen::Vector3d& p) -> Eigen::Vector3f {
    // Blotches: octaves between blotch_min_mm and blotch_max_mm.
    const double w0 = P.blotch_max_mm, w1 = std::sqrt(P.blotch_min_mm * P.blotch_max_mm), w2 = P.blotch_min_mm;
    const double lum = (0.5 * value_noise(p, w0, P.seed) + 0.3 * value_noise(p, w1, P.seed + 1) + 0.2 * value_noise(p, w2, P.seed + 2));
    const double red = value_noise(p, w1, P.seed + 3);
    Eigen::Vector3f c = P.skin_srgb * float(1.0 + P.blotch_contrast * lum);
    c.x() += float(P.blotch_redness * red);
    c.z() -= float(0.5 * P.blotch_redness * red);
    // Lips: the vermilion within its height of the mouth opening, tapering towards the corners.
    const double dm = distance_to_polyline(p, mouth.points);
    const double across = std::abs(p.x() - mouth.centre.x()) / std::max(1.0, mouth.half_width);
    const double height = (p.y() >= mouth.centre.y() ? P.upper_lip_mm : P.lower_lip_mm) * (1.0 - 0.6 * std::pow(std::min(1.0, across), 4));
    if (p.z() > mouth.centre.z() - 15) {
      const double lip = 1.0 - smoothstep(height - P.lip_edge_mm, height + P.lip_edge_mm, dm);
      c = mix(c, P.lip_srgb * float(1.0 + 0.03 * value_noise(p, 2.0, P.seed + 4)), lip);
      const double border = std::exp(-0.5 * std::pow((dm - height) / P.lip_edge_mm, 2));
      c *= float(1.0 - 0.06 * border);
    }
    for (int k = 0; k < 2; ++k) {
      const Hole& e = *eyes[k];
      const double de = distance_to_polyline(p, e.points);
      c = mix(c, P.lash_srgb, 0.85 * (1.0 - smoothstep(0.6 * P.lash_width_mm, P.lash_width_mm, de)));
      // Brows: an arched band above the eye, thinner towards its ends, on the front of the face.
      const double t = (p.x() - e.centre.x()) / (e.half_width + 4.0);
      if (std::abs(t) < 1.2 && p.z() > e.centre.z() - 12) {
        const double dy = p.y() - e.centre.y();
        const double centre = P.brow_above_eye_mm * (0.85 + 0.25 * (1 - t * t));
        const double half = 0.5 * P.brow_thickness_mm * (1 - 0.45 * t * t);
        const double band = 1.0 - smoothstep(half - 1.2, half + 1.2, std::abs(dy - centre));
        const double ends = 1.0 - smoothstep(0.9, 1.2, std::abs(t));
        // Strands: fine across the brow (0.6 mm), long along it (4 mm).
        const Eigen::Vector3d q(p.x() / 4.0, p.y() / 0.6, p.z() / 0.6);
        const double strands = 0.55 + 0.45 * value_noise(q, 1.0, P.seed + 5 + uint64_t(k));
        c = mix(c, P.brow_srgb, P.brow_density * band * ends * strands);
      }
    }
    if (!cells.empty()) {
      auto it = cells.find(cell_key(p));
      if (it != cells.end())
        for (const Spot& s : it->second) {
          const double d = (p - s.c).norm();
          if (d < s.r + 0.3) c = mix(c, P.skin_srgb.cwiseProduct(Eigen::Vector3f(0.78f, 0.62f, 0.55f)), 0.7 * (1 - smoothstep(s.r - 0.3, s.r + 0.3, d)));
        }
    }
    return c.cwiseMax(0.0f).cwiseMin(1.0f);
  };

  const int R = P.resolution_px;
  std::vector<Eigen::Vector3f> tex(size_t(R) * size_t(R), Eigen::Vector3f::Zero());
  std::vector<uint8_t> covered(size_t(R) * size_t(R), 0);
  for (Eigen::Index f = 0; f < mesh.F.rows(); ++f) {
    if (mesh.F.row(f).maxCoeff() >= nface) continue;
    Eigen::Vector2d uv[3];
    bool tile0 = true;
    for (int k = 0; k < 3; ++k) {
      uv[k] = mesh.UV.row(mesh.FUV(f, k)).cast<double>().transpose();
      tile0 = tile0 && uv[k].x() >= 0 && uv[k].x() <= 1 && uv[k].y() >= 0 && uv[k].y() <= 1;
    }
    if (!tile0) continue;
    // Texel (x, y) has its centre at u = (x + 0.5) / R, v = 1 - (y + 0.5) / R.
    double px[3], py[3];
    for (int k = 0; k < 3; ++k) {
      px[k] = uv[k].x() * R - 0.5;
      py[k] = (1 - uv[k].y()) * R - 0.5;
    }
    const double area = (px[1] - px[0]) * (py[2] - py[0]) - (px[2] - px[0]) * (py[1] - py[0]);
    if (std::abs(area) < 1e-12) continue;
    const int x0 = std::max(0, int(std::ceil(std::min({px[0], px[1], px[2]})))), x1 = std::min(R - 1, int(std::floor(std::max({px[0], px[1], px[2]}))));
    const int y0 = std::max(0, int(std::ceil(std::min({py[0], py[1], py[2]})))), y1 = std::min(R - 1, int(std::floor(std::max({py[0], py[1], py[2]}))));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double w0 = ((px[1] - x) * (py[2] - y) - (px[2] - x) * (py[1] - y)) / area;
        const double w1 = ((px[2] - x) * (py[0] - y) - (px[0] - x) * (py[2] - y)) / area;
        const double w2 = 1 - w0 - w1;
        if (w0 < -1e-9 || w1 < -1e-9 || w2 < -1e-9) continue;
        const Eigen::Vector3d p = w0 * mesh.V.row(mesh.F(f, 0)).cast<double>().transpose() +
                                  w1 * mesh.V.row(mesh.F(f, 1)).cast<double>().transpose() +
                                  w2 * mesh.V.row(mesh.F(f, 2)).cast<double>().transpose();
        const size_t i = size_t(y) * size_t(R) + size_t(x);
        tex[i] = albedo_at(p);
        if (!covered[i]) ++out.texels_covered;
        covered[i] = 1;
      }
  }
  // Bleed the islands outwards a few texels, so bilinear lookups at seams never reach the unbaked background.
  for (int pass = 0; pass < 6; ++pass) {
    std::vector<uint8_t> next = covered;
    for (int y = 0; y < R; ++y)
      for (int x = 0; x < R; ++x) {
        const size_t i = size_t(y) * size_t(R) + size_t(x);
        if (covered[i]) continue;
        Eigen::Vector3f sum = Eigen::Vector3f::Zero();
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= R || yy >= R) continue;
            const size_t j = size_t(yy) * size_t(R) + size_t(xx);
            if (covered[j]) sum += tex[j], ++n;
          }
        if (n) tex[i] = sum / float(n), next[i] = 1;
      }
    covered.swap(next);
  }
  out.image.width = out.image.height = R;
  out.image.rgb.resize(size_t(R) * size_t(R) * 3);
  for (size_t i = 0; i < tex.size(); ++i) {
    const Eigen::Vector3f c = covered[i] ? tex[i] : P.skin_srgb;
    for (int k = 0; k < 3; ++k) out.image.rgb[i * 3 + size_t(k)] = uint8_t(std::lround(std::clamp(c(k), 0.0f, 1.0f) * 255.0f));
  }
  out.message = "mouth at y " + std::to_string(int(mouth.centre.y())) + " mm, eyes at y " + std::to_string(int(eyes[0]->centre.y())) +
                " and " + std::to_string(int(eyes[1]->centre.y())) + " mm; " + std::to_string(out.texels_covered) + " texels baked";
  return out;
}

}  // namespace meshreel
