// Synthetic photogrammetry shoots for the photo-set checks (photo_set.h): cameras on rings around a
// head-sized point cloud, written as a COLMAP text model or a Meshroom cameras.sfm, in a world frame that is
// turned, shifted and scaled (structure from motion fixes none of them) so that nothing lines up with the
// axes. Shared by tests/core/prepare/photo_set_test.cpp and tests/cli/photos_cli_test.cpp.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <string>
#include <vector>

namespace meshreel::photo_test {

struct ShotCamera {
  std::string name;
  Eigen::Vector3d center;
  Eigen::Matrix3d R_camera_model;  // rows: right, down, forward in world coordinates
  double focal_px;
  int width, height;
};

struct Shoot {
  std::vector<ShotCamera> cameras;
  std::vector<Eigen::Vector3d> points;
  Eigen::Vector3d head_center, up, front;  // world
};

struct ShootParams {
  std::vector<double> ring_polar_deg = {90.0, 45.0,
                                        135.0};  // the level ring first: photo 1 faces the subject
  double step_deg = 10.0;
  std::vector<double> skip_azimuths_deg;  // photos not taken, in the level (90°) ring
  double distance = 1.2;                  // metres before the world scale
  double head_radius = 0.1;
  double focal_px = 50.0 * 6000.0 / 23.5;  // a 50 mm lens on an APS-C body (23.5 mm), 6000 x 4000 photos
  int width = 6000, height = 4000;
  double other_focal_px = 0.0;  // when > 0: every second photo uses this focal length
  int portrait_every = 0;       // when > 0: every n-th photo is held on its side
  bool jitter = true;           // a hand-held shoot: a little off in angle, aim and roll
  int points = 2000;
};

// The world frame: a turn, a shift and a scale, fixed so that the tests are repeatable.
inline Eigen::Matrix3d world_rotation() {
  return Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
}
inline Eigen::Vector3d world_shift() { return {0.3, -0.5, 2.0}; }
constexpr double kWorldScale = 3.7;

inline Eigen::Vector3d to_world(const Eigen::Vector3d& local) {
  return world_rotation() * (kWorldScale * local) + world_shift();
}

// In the local frame the head is at the origin, up is +z, the face looks along +x, the subject's left is +y.
inline Shoot make_shoot(const ShootParams& p) {
  Shoot s;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double d2r = M_PI / 180.0;
  const Eigen::Matrix3d Rw = world_rotation();
  s.head_center = to_world(Eigen::Vector3d::Zero());
  s.up = Rw * Eigen::Vector3d::UnitZ();
  s.front = Rw * Eigen::Vector3d::UnitX();
  int index = 0;
  for (double polar : p.ring_polar_deg) {
    for (double az = 0.0; az < 360.0 - 1e-9; az += p.step_deg) {
      bool skip = false;
      for (double k : p.skip_azimuths_deg) skip |= polar == 90.0 && std::abs(k - az) < 1e-6;
      if (skip) continue;
      const double j = p.jitter ? 1.0 : 0.0;
      const double th = (polar + 2.0 * j * u(rng)) * d2r, ph = (az + 1.5 * j * u(rng)) * d2r;
      const Eigen::Vector3d c(p.distance * std::sin(th) * std::cos(ph),
                              p.distance * std::sin(th) * std::sin(ph), p.distance * std::cos(th));
      const Eigen::Vector3d aim(0.01 * j * u(rng), 0.01 * j * u(rng), 0.01 * j * u(rng));
      const Eigen::Vector3d f = (aim - c).normalized();
      Eigen::Vector3d right = (-Eigen::Vector3d::UnitZ()).cross(f).normalized();
      Eigen::Vector3d down = f.cross(right);
      // A little roll, as a hand-held camera has.
      const double roll = 1.0 * j * u(rng) * d2r;
      Eigen::Vector3d r2 = std::cos(roll) * right + std::sin(roll) * down, d2 = f.cross(r2);
      ++index;
      if (p.portrait_every > 0 && index % p.portrait_every == 0) {  // turned 90° about the viewing axis
        const Eigen::Vector3d r3 = d2, d3 = -r2;
        r2 = r3;
        d2 = d3;
      }
      ShotCamera cam;
      char name[32];
      std::snprintf(name, sizeof name, "IMG_%04d.jpg", index);
      cam.name = name;
      cam.center = to_world(c);
      cam.R_camera_model.row(0) = (Rw * r2).transpose();
      cam.R_camera_model.row(1) = (Rw * d2).transpose();
      cam.R_camera_model.row(2) = (Rw * f).transpose();
      cam.focal_px = p.other_focal_px > 0 && index % 2 == 0 ? p.other_focal_px : p.focal_px;
      const bool portrait = p.portrait_every > 0 && index % p.portrait_every == 0;
      cam.width = portrait ? p.height : p.width;
      cam.height = portrait ? p.width : p.height;
      s.cameras.push_back(cam);
    }
  }
  // A head-sized cloud: an ellipsoid a little narrower than deep and tall.
  std::normal_distribution<double> g(0.0, 1.0);
  for (int i = 0; i < p.points; ++i) {
    Eigen::Vector3d d(g(rng), g(rng), g(rng));
    d.normalize();
    const Eigen::Vector3d local(0.11 * d.x() * p.head_radius / 0.1, 0.08 * d.y() * p.head_radius / 0.1,
                                0.1 * d.z() * p.head_radius / 0.1);
    s.points.push_back(to_world(local));
  }
  return s;
}

inline void write_file(const std::filesystem::path& path, const std::string& text) {
  std::filesystem::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string num(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.12g", v);
  return b;
}

// cameras.txt (one SIMPLE_RADIAL camera per focal length), images.txt, points3D.txt.
inline void write_colmap(const std::filesystem::path& dir, const Shoot& s) {
  std::map<double, int> camera_of_focal;
  std::string cams =
      "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n";
  std::string imgs = "# Image list with two lines of data per image:\n";
  for (const ShotCamera& c : s.cameras) {
    if (!camera_of_focal.count(c.focal_px * 1e6 + c.width)) {
      const int id = int(camera_of_focal.size()) + 1;
      camera_of_focal[c.focal_px * 1e6 + c.width] = id;
      cams += std::to_string(id) + " SIMPLE_RADIAL " + std::to_string(c.width) + " " +
              std::to_string(c.height) + " " + num(c.focal_px) + " " + num(c.width / 2.0) + " " +
              num(c.height / 2.0) + " 0.01\n";
    }
  }
  int image_id = 0;
  for (const ShotCamera& c : s.cameras) {
    const Eigen::Quaterniond q(c.R_camera_model);
    const Eigen::Vector3d t = -c.R_camera_model * c.center;
    imgs += std::to_string(++image_id) + " " + num(q.w()) + " " + num(q.x()) + " " + num(q.y()) + " " +
            num(q.z()) + " " + num(t.x()) + " " + num(t.y()) + " " + num(t.z()) + " " +
            std::to_string(camera_of_focal[c.focal_px * 1e6 + c.width]) + " " + c.name + "\n";
    imgs += "100.5 200.25 1 300 400 -1 10.0 20.0 2\n";
  }
  std::string pts = "# 3D point list with one line of data per point:\n";
  for (size_t i = 0; i < s.points.size(); ++i) {
    const Eigen::Vector3d& p = s.points[i];
    pts += std::to_string(i + 1) + " " + num(p.x()) + " " + num(p.y()) + " " + num(p.z()) +
           " 128 100 90 0.5 1 0 2 1\n";
  }
  write_file(dir / "cameras.txt", cams);
  write_file(dir / "images.txt", imgs);
  write_file(dir / "points3D.txt", pts);
}

inline std::string quoted(const std::string& s) { return "\"" + s + "\""; }

// cameras.sfm as Meshroom writes it: numbers as strings, the world-to-camera rotation column by column.
inline void write_meshroom(const std::filesystem::path& path, const Shoot& s, double sensor_width_mm = 23.5,
                           bool with_exif = true, bool with_structure = true) {
  std::map<double, int> intr;
  std::string views, intrinsics, poses;
  for (const ShotCamera& c : s.cameras) {
    const double key = c.focal_px * 1e6 + c.width;
    if (!intr.count(key)) {
      const int id = 1000 + int(intr.size());
      intr[key] = id;
      intrinsics += std::string(intrinsics.empty() ? "" : ",\n") +
                    "{\"intrinsicId\": " + quoted(std::to_string(id)) +
                    ", \"width\": " + quoted(std::to_string(c.width)) +
                    ", \"height\": " + quoted(std::to_string(c.height)) +
                    ", \"sensorWidth\": " + quoted(num(sensor_width_mm)) +
                    ", \"type\": \"radial3\", \"pxFocalLength\": " + quoted(num(c.focal_px)) + "}";
    }
  }
  int id = 0;
  for (const ShotCamera& c : s.cameras) {
    ++id;
    const std::string exif = with_exif
                                 ? ", \"metadata\": {\"Exif:PhotographicSensitivity\": \"100\", \"FNumber\": "
                                   "\"8\", \"ExposureTime\": \"0.01\", \"Make\": \"Canon\"}"
                                 : "";
    views += std::string(views.empty() ? "" : ",\n") + "{\"viewId\": " + quoted(std::to_string(id)) +
             ", \"poseId\": " + quoted(std::to_string(id)) +
             ", \"intrinsicId\": " + quoted(std::to_string(intr[c.focal_px * 1e6 + c.width])) +
             ", \"path\": " + quoted("/shoot/images/" + c.name) + exif + "}";
    std::string rot;
    for (int k = 0; k < 9; ++k)
      rot += std::string(k ? ", " : "") + quoted(num(c.R_camera_model(k % 3, k / 3)));
    poses += std::string(poses.empty() ? "" : ",\n") + "{\"poseId\": " + quoted(std::to_string(id)) +
             ", \"pose\": {\"transform\": {\"rotation\": [" + rot + "], \"center\": [" +
             quoted(num(c.center.x())) + ", " + quoted(num(c.center.y())) + ", " + quoted(num(c.center.z())) +
             "]}, \"locked\": \"0\"}}";
  }
  std::string structure;
  if (with_structure) {
    for (size_t i = 0; i < s.points.size(); ++i) {
      const Eigen::Vector3d& p = s.points[i];
      structure += std::string(structure.empty() ? "" : ",\n") +
                   "{\"landmarkId\": " + quoted(std::to_string(i)) + ", \"descType\": \"sift\", \"X\": [" +
                   quoted(num(p.x())) + ", " + quoted(num(p.y())) + ", " + quoted(num(p.z())) + "]}";
    }
  }
  write_file(path, "{\n\"version\": [\"1\", \"2\", \"0\"],\n\"views\": [\n" + views +
                       "\n],\n\"intrinsics\": [\n" + intrinsics + "\n],\n\"poses\": [\n" + poses + "\n]" +
                       (with_structure ? ",\n\"structure\": [\n" + structure + "\n]" : std::string()) +
                       "\n}\n");
}

}  // namespace meshreel::photo_test
