#pragma once
// Physical quantities in scene files: "<number> <unit>", converted to the
// internal LAMMPS "metal" units (A, ps, eV, amu). Every dimensional scene
// value must carry its unit; a bare number is refused.
#include <string>
#include <vector>

namespace cntdem {

enum class Dimension {
  Length,
  Time,
  Energy,
  Force,
  Velocity,
  AngularVelocity,
  Moment,
  Rate,
  Pressure,
  Curvature,
  Temperature
};

// Units accepted for a dimension, e.g. "A, nm, um" (for error messages).
std::string allowed_units(Dimension d);
const char* dimension_name(Dimension d);

// Parses "25.4 A" into internal units. Throws std::invalid_argument with a
// message naming the accepted units when the text is malformed.
double parse_quantity(const std::string& text, Dimension d);

}  // namespace cntdem
