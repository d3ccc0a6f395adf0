// Length units. Inside MeshReel every length is in millimetres; importers convert from the file's unit,
// which is guessed from the bounding box (a head is about 200 mm across) unless the user says otherwise.
#pragma once

#include <optional>
#include <string>
#include <string_view>

namespace meshreel {

enum class Unit { Millimetre, Centimetre, Metre };

// Millimetres per one file unit: 1, 10 or 1000.
double mm_per_unit(Unit unit);
// "mm", "cm" or "m".
const char* unit_name(Unit unit);
// Parses "mm", "cm", "m" (also "millimetre(s)", "centimetre(s)", "metre(s)", "meter(s)").
std::optional<Unit> parse_unit(std::string_view text);

struct UnitGuess {
  Unit unit = Unit::Millimetre;
  double extent_in_file_units = 0.0;  // largest bounding-box side as stored in the file
  double extent_mm = 0.0;             // the same side in millimetres under the guessed unit
};

// Picks the unit under which the largest bounding-box side is closest (on a log scale) to the size of a
// human head with shoulders, 250 mm: the subjects MeshReel scans. Scans of a room would fool it, hence
// the override everywhere.
UnitGuess guess_unit(double largest_extent_in_file_units);

}  // namespace meshreel
