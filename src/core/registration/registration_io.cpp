#include "meshreel/registration_io.h"

#include <cmath>
#include <fstream>
#include <sstream>
#include <vector>

#include "meshreel/io/atomic_file.h"


namespace meshreel {

namespace {

// Reads the numbers of each non-empty line (after stripping comments).
Expected<std::vector<std::vector<double>>> read_rows(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot open"};
  std::vector<std::vector<double>> rows;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (auto h = line.find('#'); h != std::string::npos) line.resize(h);
    std::istringstream ss(line);
    std::vector<double> row;
    std::string tok;
    while (ss >> tok) {
      char* end = nullptr;
      const double v = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0' || !std::isfinite(v))
        return Error{path + ":" + std::to_string(lineno) + ": not a finite number: '" + tok + "'"};
      row.push_back(v);
    }
    if (!row.empty()) rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace

Expected<Eigen::Matrix4d> read_transform(const std::string& path) {
  auto rows = read_rows(path);
  if (!rows) return rows.error();
  std::vector<double> all;
  for (const auto& r : *rows) all.insert(all.end(), r.begin(), r.end());
  if (all.size() != 16) return Error{path + ": expected 16 numbers (4 rows of 4), found " + std::to_string(all.size())};
  Eigen::Matrix4d T;
  for (int i = 0; i < 16; ++i) T(i / 4, i % 4) = all[static_cast<size_t>(i)];
  if ((T.row(3) - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() > 1e-6)
    return Error{path + ": last row must be 0 0 0 1"};
  return T;
}

Status write_transform(const std::string& path, const Eigen::Matrix4d& T, const std::string& comment) {
  std::ostringstream ss;
  if (!comment.empty()) ss << "# " << comment << "\n";
  ss.precision(12);
  for (int r = 0; r < 4; ++r) ss << T(r, 0) << " " << T(r, 1) << " " << T(r, 2) << " " << T(r, 3) << "\n";
  const std::string text = ss.str();
  return write_file_atomically(path, [&](std::ostream& os) -> Status {
    os << text;
    return Status::Ok();
  }, false);
}

Expected<LandmarkPairs> read_landmarks(const std::string& path) {
  auto rows = read_rows(path);
  if (!rows) return rows.error();
  LandmarkPairs lp;
  lp.source.resize(static_cast<Eigen::Index>(rows->size()), 3);
  lp.target.resize(static_cast<Eigen::Index>(rows->size()), 3);
  for (size_t i = 0; i < rows->size(); ++i) {
    const auto& r = (*rows)[i];
    if (r.size() != 6)
      return Error{path + ": landmark " + std::to_string(i + 1) + " has " + std::to_string(r.size()) +
                   " numbers; expected 6 (source xyz, target xyz)"};
    for (int k = 0; k < 3; ++k) {
      lp.source(static_cast<Eigen::Index>(i), k) = r[static_cast<size_t>(k)];
      lp.target(static_cast<Eigen::Index>(i), k) = r[static_cast<size_t>(k + 3)];
    }
  }
  return lp;
}

Eigen::Matrix4d transform_to_mm(const Eigen::Matrix4d& T_file, double mm_per_source_unit, double mm_per_target_unit) {
  Eigen::Matrix4d Ss = Eigen::Matrix4d::Identity(), St = Eigen::Matrix4d::Identity();
  Ss.topLeftCorner<3, 3>() *= 1.0 / mm_per_source_unit;
  St.topLeftCorner<3, 3>() *= mm_per_target_unit;
  return St * T_file * Ss;
}

Eigen::Matrix4d transform_from_mm(const Eigen::Matrix4d& T_mm, double mm_per_source_unit, double mm_per_target_unit) {
  Eigen::Matrix4d Ss = Eigen::Matrix4d::Identity(), St = Eigen::Matrix4d::Identity();
  Ss.topLeftCorner<3, 3>() *= mm_per_source_unit;
  St.topLeftCorner<3, 3>() *= 1.0 / mm_per_target_unit;
  return St * T_mm * Ss;
}

}  // namespace meshreel
