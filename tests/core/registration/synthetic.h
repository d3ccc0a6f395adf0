// Synthetic shapes for the registration tests: a bumpy height field with no symmetry that lets ICP slide.
#pragma once

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include "meshreel/mesh.h"
#include "meshreel/register_pipeline.h"

namespace meshreel::test {

inline double bumpy(double x, double y) {
  return 25.0 * std::exp(-((x - 40) * (x - 40) + (y - 30) * (y - 30)) / 300.0) +
         18.0 * std::exp(-((x - 90) * (x - 90) + (y - 70) * (y - 70)) / 200.0) -
         15.0 * std::exp(-((x - 120) * (x - 120) + (y - 20) * (y - 20)) / 250.0) +
         6.0 * std::sin(x / 9.0) * std::cos(y / 13.0);
}

// A grid over [x0, x1] x [y0, y1] (mm) with spacing h, triangulated.
inline Mesh height_field(double x0, double x1, double y0, double y1, double h) {
  const int nx = static_cast<int>(std::round((x1 - x0) / h)) + 1, ny = static_cast<int>(std::round((y1 - y0) / h)) + 1;
  Mesh m;
  m.V.resize(nx * ny, 3);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const double x = x0 + i * h, y = y0 + j * h;
      m.V.row(j * nx + i) << float(x), float(y), float(bumpy(x, y));
    }
  m.F.resize(2 * (nx - 1) * (ny - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < ny; ++j)
    for (int i = 0; i + 1 < nx; ++i) {
      const int a = j * nx + i, b = a + 1, c = a + nx, d = c + 1;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  return m;
}

// The bumpy field over 120 x 60 mm (2 mm grid) bent about the y axis by z += c (x - 60)^2: frames of a
// deforming surface for the pipeline, Tracker and Track job tests.
inline Mesh bent_strip(double c) {
  Mesh m = height_field(0, 120, 0, 60, 2.0);
  for (Eigen::Index i = 0; i < m.V.rows(); ++i) m.V(i, 2) += float(c * (m.V(i, 0) - 60) * (m.V(i, 0) - 60));
  return m;
}

inline Eigen::Matrix4d make_transform(double rx_deg, double ry_deg, double rz_deg, const Eigen::Vector3d& t) {
  const double d = M_PI / 180.0;
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(rz_deg * d, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(ry_deg * d, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(rx_deg * d, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  T.topRightCorner<3, 1>() = t;
  return T;
}

using meshreel::transform_points;  // the pipeline's (register_pipeline.h)

inline double rotation_error_deg(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  const Eigen::Matrix3d R = A.topLeftCorner<3, 3>().transpose() * B.topLeftCorner<3, 3>();
  return Eigen::AngleAxisd(R).angle() * 180.0 / M_PI;
}
inline double translation_error(const Eigen::Matrix4d& A, const Eigen::Matrix4d& B) {
  return (A.topRightCorner<3, 1>() - B.topRightCorner<3, 1>()).norm();
}

}  // namespace meshreel::test
