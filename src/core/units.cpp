#include "meshreel/units.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <string>

namespace meshreel {

double mm_per_unit(Unit unit) {
  switch (unit) {
    case Unit::Millimetre: return 1.0;
    case Unit::Centimetre: return 10.0;
    case Unit::Metre: return 1000.0;
  }
  return 1.0;
}

const char* unit_name(Unit unit) {
  switch (unit) {
    case Unit::Millimetre: return "mm";
    case Unit::Centimetre: return "cm";
    case Unit::Metre: return "m";
  }
  return "mm";
}

std::optional<Unit> parse_unit(std::string_view text) {
  std::string t(text);
  std::transform(t.begin(), t.end(), t.begin(), [](unsigned char c) { return std::tolower(c); });
  if (t == "mm" || t == "millimetre" || t == "millimetres" || t == "millimeter" || t == "millimeters")
    return Unit::Millimetre;
  if (t == "cm" || t == "centimetre" || t == "centimetres" || t == "centimeter" || t == "centimeters")
    return Unit::Centimetre;
  if (t == "m" || t == "metre" || t == "metres" || t == "meter" || t == "meters") return Unit::Metre;
  return std::nullopt;
}

UnitGuess guess_unit(double extent) {
  constexpr double kSubjectSizeMm = 250.0;
  UnitGuess best;
  best.extent_in_file_units = extent;
  if (!(extent > 0.0) || !std::isfinite(extent)) {
    best.unit = Unit::Millimetre;
    best.extent_mm = extent;
    return best;
  }
  double best_distance = 1e300;
  for (Unit u : {Unit::Millimetre, Unit::Centimetre, Unit::Metre}) {
    const double d = std::abs(std::log(extent * mm_per_unit(u) / kSubjectSizeMm));
    if (d < best_distance) {
      best_distance = d;
      best.unit = u;
    }
  }
  best.extent_mm = extent * mm_per_unit(best.unit);
  return best;
}

}  // namespace meshreel
