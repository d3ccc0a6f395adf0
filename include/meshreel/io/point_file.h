// Point dumps with a confidence per point, as the phone capture app wrote them, plus PLY point sets.
//
// Formats (chosen by extension, case-insensitive):
//  ascii  (.xyzc .xyz .txt .csv .pts): one point per line, `x y z confidence` separated by spaces, tabs or
//         commas. Empty lines and lines starting with '#' or "//" are skipped. Every data line must have the
//         same number of values as the first one: 4 (x y z confidence) or 3 (x y z, no confidence).
//  binary (.bin .xyzcb): no header; consecutive 16-byte records of four little-endian IEEE float32
//         [x, y, z, confidence]. The file size must be a multiple of 16.
//  PLY    (.ply): vertices of any PLY the mesh reader takes; `confidence`/`quality`/`intensity` becomes the
//         confidence, normals are kept; faces are ignored.
// Confidence must be finite and >= 0 (larger is more trusted). Positions are converted to millimetres from
// the file's unit, guessed from the size unless given (see units.h).
#pragma once

#include <optional>
#include <string>

#include "meshreel/point_cloud.h"
#include "meshreel/status.h"
#include "meshreel/units.h"

namespace meshreel {

enum class PointFileFormat { Unknown, Ascii, Binary, Ply };

// By extension; Unknown for anything else.
PointFileFormat point_format_from_path(const std::string& path);

struct ReadPointFileParams {
  std::optional<Unit> units;  // the file's unit; guessed from the bounding box when empty
};

struct ImportedPoints {
  PointCloud cloud;  // in millimetres
  PointFileFormat format = PointFileFormat::Unknown;
  Unit file_unit = Unit::Millimetre;
  bool unit_was_guessed = false;
};

// Errors name the file and the line (ascii), byte offset (binary) or PLY position, and the problem.
Expected<ImportedPoints> read_point_file(const std::string& path, const ReadPointFileParams& params = {});

struct WritePointFileParams {
  Unit units = Unit::Millimetre;  // unit of the written positions
};

// Writes the ascii or binary layout by extension (confidence 1 where the cloud has none); .ply through the
// PLY writer with confidence as `quality`.
Status write_point_file(const std::string& path, const PointCloud& cloud, const WritePointFileParams& params = {});

}  // namespace meshreel
