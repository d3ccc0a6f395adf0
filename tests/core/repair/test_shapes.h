// Small analytic meshes and point sets for the repair tests.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "meshreel/mesh.h"

namespace meshreel::test {

// Icosphere of `radius` around `center`, `subdivisions` times split (20 * 4^s faces), outward-facing.
inline Mesh icosphere(double radius, int subdivisions, Eigen::Vector3d center = Eigen::Vector3d::Zero()) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                                    {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (auto& p : v) p.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[size_t(a)] + v[size_t(b)]).normalized());
      return mid[key] = int(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> nf;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]), c = midpoint(tri[2], tri[0]);
      nf.push_back({tri[0], a, c});
      nf.push_back({tri[1], b, a});
      nf.push_back({tri[2], c, b});
      nf.push_back({a, b, c});
    }
    f = nf;
  }
  Mesh m;
  m.V.resize(Eigen::Index(v.size()), 3);
  for (size_t i = 0; i < v.size(); ++i) m.V.row(Eigen::Index(i)) = (center + radius * v[i]).cast<float>().transpose();
  m.F.resize(Eigen::Index(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(Eigen::Index(i)) = f[i].transpose();
  m.source_polygon_count = m.F.rows();
  return m;
}

// Removes the faces whose centroid direction (from `center`) is within `angle_rad` of `axis`: a round hole.
inline Mesh cut_cap(const Mesh& m, Eigen::Vector3d axis, double angle_rad, Eigen::Vector3d center = Eigen::Vector3d::Zero()) {
  axis.normalize();
  std::vector<Eigen::RowVector3i> keep;
  for (Eigen::Index f = 0; f < m.F.rows(); ++f) {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3; ++k) c += m.V.row(m.F(f, k)).cast<double>().transpose();
    c = c / 3.0 - center;
    if (std::acos(std::clamp(c.normalized().dot(axis), -1.0, 1.0)) > angle_rad) keep.push_back(m.F.row(f));
  }
  Mesh out = m;
  out.F.resize(Eigen::Index(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) out.F.row(Eigen::Index(i)) = keep[i];
  out.source_polygon_count = out.F.rows();
  return out;  // vertices of the removed cap stay, unreferenced
}

// Points on a sphere, uniformly, with outward normals; those within `hole_angle_rad` of any of `hole_axes`
// are left out.
inline void sphere_points(int n, double radius, const std::vector<Eigen::Vector3d>& hole_axes, double hole_angle_rad,
                          MatrixX3f& P, MatrixX3f& N, uint32_t seed = 7, double noise_mm = 0.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::Vector3d> pts, nrm;
  while (int(pts.size()) < n) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    if (d.norm() < 1e-9) continue;
    d.normalize();
    bool in_hole = false;
    for (const auto& a : hole_axes) in_hole |= std::acos(std::clamp(d.dot(a.normalized()), -1.0, 1.0)) < hole_angle_rad;
    if (in_hole) continue;
    pts.push_back(d * (radius + noise_mm * g(rng)));
    nrm.push_back(d);
  }
  P.resize(n, 3);
  N.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    P.row(i) = pts[size_t(i)].cast<float>().transpose();
    N.row(i) = nrm[size_t(i)].cast<float>().transpose();
  }
}

}  // namespace meshreel::test
