#include "meshreel/units.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace meshreel {
namespace {

TEST(MmPerUnit, KnownFactors) {
  EXPECT_EQ(mm_per_unit(Unit::Millimetre), 1.0);
  EXPECT_EQ(mm_per_unit(Unit::Centimetre), 10.0);
  EXPECT_EQ(mm_per_unit(Unit::Metre), 1000.0);
}

TEST(UnitName, ShortNames) {
  EXPECT_STREQ(unit_name(Unit::Millimetre), "mm");
  EXPECT_STREQ(unit_name(Unit::Centimetre), "cm");
  EXPECT_STREQ(unit_name(Unit::Metre), "m");
}

TEST(ParseUnit, ShortAndLongSpellings) {
  EXPECT_EQ(parse_unit("mm"), Unit::Millimetre);
  EXPECT_EQ(parse_unit("cm"), Unit::Centimetre);
  EXPECT_EQ(parse_unit("m"), Unit::Metre);
  EXPECT_EQ(parse_unit("millimetre"), Unit::Millimetre);
  EXPECT_EQ(parse_unit("millimetres"), Unit::Millimetre);
  EXPECT_EQ(parse_unit("centimetre"), Unit::Centimetre);
  EXPECT_EQ(parse_unit("centimetres"), Unit::Centimetre);
  EXPECT_EQ(parse_unit("metre"), Unit::Metre);
  EXPECT_EQ(parse_unit("metres"), Unit::Metre);
  EXPECT_EQ(parse_unit("meter"), Unit::Metre);
  EXPECT_EQ(parse_unit("meters"), Unit::Metre);
}

TEST(ParseUnit, RejectsUnknownText) {
  EXPECT_FALSE(parse_unit("").has_value());
  EXPECT_FALSE(parse_unit("inch").has_value());
  EXPECT_FALSE(parse_unit("km").has_value());
  EXPECT_FALSE(parse_unit("mmm").has_value());
  EXPECT_FALSE(parse_unit("metres!").has_value());
}

TEST(ParseUnit, RoundTripsUnitName) {
  for (Unit u : {Unit::Millimetre, Unit::Centimetre, Unit::Metre}) {
    SCOPED_TRACE(unit_name(u));
    EXPECT_EQ(parse_unit(unit_name(u)), u);
  }
}

TEST(GuessUnit, HeadInMetres) {
  const UnitGuess g = guess_unit(0.25);
  EXPECT_EQ(g.unit, Unit::Metre);
  EXPECT_DOUBLE_EQ(g.extent_in_file_units, 0.25);
  EXPECT_DOUBLE_EQ(g.extent_mm, 250.0);
}

TEST(GuessUnit, HeadInCentimetres) {
  const UnitGuess g = guess_unit(25.0);
  EXPECT_EQ(g.unit, Unit::Centimetre);
  EXPECT_DOUBLE_EQ(g.extent_in_file_units, 25.0);
  EXPECT_DOUBLE_EQ(g.extent_mm, 250.0);
}

TEST(GuessUnit, HeadInMillimetres) {
  const UnitGuess g = guess_unit(250.0);
  EXPECT_EQ(g.unit, Unit::Millimetre);
  EXPECT_DOUBLE_EQ(g.extent_mm, 250.0);
}

// The ICT head is 33.8 cm across (see shared/data/README.md); a bunny scan is 0.15 m.
TEST(GuessUnit, RealSubjectSizes) {
  EXPECT_EQ(guess_unit(33.8).unit, Unit::Centimetre);
  EXPECT_EQ(guess_unit(0.155).unit, Unit::Metre);
  EXPECT_EQ(guess_unit(180.0).unit, Unit::Millimetre);
  EXPECT_EQ(guess_unit(600.0).unit, Unit::Millimetre);
}

// On a log scale mm and cm tie where e * 10e = 250^2 (e = 79.06), cm and m where 10e * 1000e = 250^2
// (e = 2.5).
TEST(GuessUnit, SwitchesAtLogMidpoints) {
  EXPECT_EQ(guess_unit(80.0).unit, Unit::Millimetre);
  EXPECT_EQ(guess_unit(78.0).unit, Unit::Centimetre);
  EXPECT_EQ(guess_unit(2.6).unit, Unit::Centimetre);
  EXPECT_EQ(guess_unit(2.4).unit, Unit::Metre);
}

TEST(GuessUnit, DegenerateExtentsDoNotPickAScale) {
  EXPECT_EQ(guess_unit(0.0).unit, Unit::Millimetre);
  EXPECT_EQ(guess_unit(-3.0).unit, Unit::Millimetre);
  EXPECT_EQ(guess_unit(std::numeric_limits<double>::quiet_NaN()).unit, Unit::Millimetre);
  EXPECT_EQ(guess_unit(std::numeric_limits<double>::infinity()).unit, Unit::Millimetre);
}

}  // namespace
}  // namespace meshreel
