// Reader and writer for x y z confidence point dumps (ascii and a headerless float32 binary layout) and PLY
// point sets. The binary size is checked against the record size before anything is allocated.
#include "meshreel/io/point_file.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <vector>

#include "io/text_parse.h"
#include "meshreel/io/atomic_file.h"
#include "meshreel/io/ply.h"

namespace meshreel {

namespace {

constexpr size_t kRecordBytes = 16;

std::string lower_ext(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return ext;
}

float read_f32_le(const char* p) {
  uint32_t u;
  std::memcpy(&u, p, 4);
  if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap32(u);
  float f;
  std::memcpy(&f, &u, 4);
  return f;
}

void write_f32_le(char* p, float f) {
  uint32_t u;
  std::memcpy(&u, &f, 4);
  if constexpr (std::endian::native == std::endian::big) u = __builtin_bswap32(u);
  std::memcpy(p, &u, 4);
}

Expected<PointCloud> parse_ascii(const std::string& path, std::string_view text) {
  std::vector<float> xyz;
  std::vector<float> conf;
  int columns = 0;
  size_t line_no = 0;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    line = text::trim(line);
    if (line.empty() || line[0] == '#' || line.substr(0, 2) == "//") continue;
    double v[5];
    int n = 0;
    while (true) {
      // Commas count as separators so that CSV dumps read too.
      size_t i = 0;
      while (i < line.size() && (text::is_space(line[i]) || line[i] == ',')) ++i;
      line.remove_prefix(i);
      if (line.empty()) break;
      size_t j = 0;
      while (j < line.size() && !text::is_space(line[j]) && line[j] != ',') ++j;
      const std::string_view tok = line.substr(0, j);
      line.remove_prefix(j);
      if (n == 4) {
        return Error{path + ":" + std::to_string(line_no) + ": too many values (expected x y z confidence)"};
      }
      const text::NumberError e = text::parse_double(tok, v[n]);
      if (e != text::NumberError::None) {
        return Error{path + ":" + std::to_string(line_no) + ": value " + std::to_string(n + 1) + " '" +
                     std::string(tok) + "' " + text::describe(e)};
      }
      ++n;
    }
    if (columns == 0) {
      if (n != 3 && n != 4) {
        return Error{path + ":" + std::to_string(line_no) + ": expected 4 values (x y z confidence) or 3 (x y z), found " +
                     std::to_string(n)};
      }
      columns = n;
    } else if (n != columns) {
      return Error{path + ":" + std::to_string(line_no) + ": expected " + std::to_string(columns) +
                   " values like the first point line, found " + std::to_string(n)};
    }
    for (int c = 0; c < 3; ++c) {
      if (std::abs(v[c]) > 3.0e38) return Error{path + ":" + std::to_string(line_no) + ": coordinate out of float range"};
      xyz.push_back(float(v[c]));
    }
    if (columns == 4) {
      if (v[3] < 0.0 || v[3] > 3.0e38) {
        return Error{path + ":" + std::to_string(line_no) + ": confidence " + std::to_string(v[3]) +
                     " is not in [0, 3e38]"};
      }
      conf.push_back(float(v[3]));
    }
  }
  if (xyz.empty()) return Error{path + ": no points (empty file or only comments)"};
  PointCloud cloud;
  cloud.P = Eigen::Map<const MatrixX3f>(xyz.data(), Eigen::Index(xyz.size() / 3), 3);
  if (!conf.empty()) cloud.confidence = Eigen::Map<const VectorXf>(conf.data(), Eigen::Index(conf.size()));
  return cloud;
}

Expected<PointCloud> parse_binary(const std::string& path, std::string_view bytes) {
  if (bytes.empty()) return Error{path + ": empty file (no points)"};
  if (bytes.size() % kRecordBytes != 0) {
    const size_t whole = bytes.size() / kRecordBytes;
    return Error{path + ": " + std::to_string(bytes.size()) +
                 " bytes is not a whole number of 16-byte records (x y z confidence float32); record " +
                 std::to_string(whole) + " at byte " + std::to_string(whole * kRecordBytes) + " is truncated"};
  }
  const Eigen::Index n = Eigen::Index(bytes.size() / kRecordBytes);
  PointCloud cloud;
  cloud.P.resize(n, 3);
  cloud.confidence.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const char* rec = bytes.data() + size_t(i) * kRecordBytes;
    for (int c = 0; c < 4; ++c) {
      const float f = read_f32_le(rec + 4 * c);
      if (!std::isfinite(f)) {
        return Error{path + ": byte " + std::to_string(size_t(i) * kRecordBytes + 4 * size_t(c)) + " (point " +
                     std::to_string(i) + "): " + (c < 3 ? "coordinate" : "confidence") + " is not finite"};
      }
      if (c < 3) {
        cloud.P(i, c) = f;
      } else {
        if (f < 0.0f) {
          return Error{path + ": byte " + std::to_string(size_t(i) * kRecordBytes + 12) + " (point " +
                       std::to_string(i) + "): confidence " + std::to_string(f) + " is negative"};
        }
        cloud.confidence(i) = f;
      }
    }
  }
  return cloud;
}

}  // namespace

PointFileFormat point_format_from_path(const std::string& path) {
  const std::string ext = lower_ext(path);
  if (ext == ".xyzc" || ext == ".xyz" || ext == ".txt" || ext == ".csv" || ext == ".pts") return PointFileFormat::Ascii;
  if (ext == ".bin" || ext == ".xyzcb") return PointFileFormat::Binary;
  if (ext == ".ply") return PointFileFormat::Ply;
  return PointFileFormat::Unknown;
}

Expected<ImportedPoints> read_point_file(const std::string& path, const ReadPointFileParams& params) {
  ImportedPoints out;
  out.format = point_format_from_path(path);
  Expected<PointCloud> cloud = Error{""};
  switch (out.format) {
    case PointFileFormat::Unknown:
      return Error{path + ": unknown point file type (expected .xyzc, .xyz, .txt, .csv, .pts, .bin, .xyzcb or .ply)"};
    case PointFileFormat::Ply: {
      Expected<Mesh> mesh = read_ply(path);
      if (!mesh) return mesh.error();
      if (mesh->V.rows() == 0) return Error{path + ": no vertices"};
      PointCloud c = to_point_cloud(*mesh);
      if (c.has_confidence()) {
        for (Eigen::Index i = 0; i < c.confidence.size(); ++i) {
          if (!std::isfinite(c.confidence(i)) || c.confidence(i) < 0.0f) {
            return Error{path + ": vertex " + std::to_string(i) + ": confidence " + std::to_string(c.confidence(i)) +
                         " is not finite and >= 0"};
          }
        }
      }
      cloud = std::move(c);
      break;
    }
    case PointFileFormat::Ascii:
    case PointFileFormat::Binary: {
      Expected<std::string> bytes = read_file_bytes(path);
      if (!bytes) return bytes.error();
      cloud = out.format == PointFileFormat::Ascii ? parse_ascii(path, *bytes) : parse_binary(path, *bytes);
      break;
    }
  }
  if (!cloud) return cloud.error();
  out.cloud = std::move(cloud).value();
  const UnitGuess guess = guess_unit(bounding_box(out.cloud.P).largest_extent());
  out.unit_was_guessed = !params.units.has_value();
  out.file_unit = params.units.value_or(guess.unit);
  const float s = float(mm_per_unit(out.file_unit));
  if (s != 1.0f) out.cloud.P *= s;
  return out;
}

Status write_point_file(const std::string& path, const PointCloud& cloud, const WritePointFileParams& params) {
  const PointFileFormat format = point_format_from_path(path);
  const float s = float(1.0 / mm_per_unit(params.units));
  const bool conf = cloud.has_confidence();
  switch (format) {
    case PointFileFormat::Unknown:
      return Error{path + ": unknown point file type (expected .xyzc, .xyz, .txt, .csv, .pts, .bin, .xyzcb or .ply)"};
    case PointFileFormat::Ply: {
      Mesh m = to_point_mesh(cloud);
      m.V *= s;
      return write_ply(path, m);
    }
    case PointFileFormat::Ascii:
      return write_file_atomically(
          path,
          [&](std::ostream& os) -> Status {
            os << "# x y z confidence\n" << std::setprecision(9);
            for (Eigen::Index i = 0; i < cloud.P.rows(); ++i) {
              os << cloud.P(i, 0) * s << ' ' << cloud.P(i, 1) * s << ' ' << cloud.P(i, 2) * s << ' '
                 << (conf ? cloud.confidence(i) : 1.0f) << '\n';
            }
            return Status::Ok();
          },
          false);
    case PointFileFormat::Binary:
      return write_file_atomically(path, [&](std::ostream& os) -> Status {
        std::vector<char> buf(size_t(cloud.P.rows()) * kRecordBytes);
        for (Eigen::Index i = 0; i < cloud.P.rows(); ++i) {
          char* rec = buf.data() + size_t(i) * kRecordBytes;
          for (int c = 0; c < 3; ++c) write_f32_le(rec + 4 * c, cloud.P(i, c) * s);
          write_f32_le(rec + 12, conf ? cloud.confidence(i) : 1.0f);
        }
        os.write(buf.data(), std::streamsize(buf.size()));
        return Status::Ok();
      });
  }
  return Error{path + ": unsupported point format"};
}

}  // namespace meshreel
