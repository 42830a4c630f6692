#include "scene/quantity.hpp"

#include "params/constants.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <utility>

namespace cntdem {
namespace {

using UnitTable = std::vector<std::pair<const char*, double>>;

// factor = size of one unit in internal units
const UnitTable& table(Dimension d) {
  static const UnitTable length{{"A", 1.0}, {"Å", 1.0}, {"angstrom", 1.0}, {"nm", 10.0}, {"um", 1e4}, {"µm", 1e4}};
  static const UnitTable time{{"fs", 1e-3}, {"ps", 1.0}, {"ns", 1e3}};
  static const UnitTable energy{{"eV", 1.0}, {"meV", 1e-3}};
  // 1 eV/A = 1.602176634 nN
  constexpr double nN = 1e-9 / (constants::elementary_charge_C * 1e10);  // 1 nN in eV/A
  static const UnitTable force{{"eV/A", 1.0}, {"eV/Å", 1.0}, {"nN", nN}, {"pN", 1e-3 * nN}};
  static const UnitTable velocity{{"A/ps", 1.0}, {"Å/ps", 1.0}, {"nm/ps", 10.0}, {"m/s", 0.01}};
  static const UnitTable angular{{"rad/ps", 1.0}, {"rad/ns", 1e-3}, {"deg/ps", M_PI / 180.0}};
  static const UnitTable moment{{"eV", 1.0}, {"nN*nm", 10.0 * nN}};
  static const UnitTable rate{{"1/ps", 1.0}, {"1/ns", 1e-3}, {"1/fs", 1e3}};
  // stress: internal eV/A^3; 1 GPa = 1e9 J/m^3 = 1e9 / (e * 1e30) eV/A^3 (1 eV/A^3 = 160.2 GPa)
  constexpr double GPa = constants::eV_A3_per_GPa;
  static const UnitTable pressure{{"GPa", GPa}, {"MPa", 1e-3 * GPa}, {"eV/A^3", 1.0}, {"eV/Å^3", 1.0}};
  // curvature: internal 1/A
  static const UnitTable curvature{{"1/A", 1.0}, {"1/Å", 1.0}, {"1/nm", 0.1}, {"1/um", 1e-4}, {"1/µm", 1e-4}};
  static const UnitTable temperature{{"K", 1.0}};  // internal: kelvin
  switch (d) {
    case Dimension::Length: return length;
    case Dimension::Time: return time;
    case Dimension::Energy: return energy;
    case Dimension::Force: return force;
    case Dimension::Velocity: return velocity;
    case Dimension::AngularVelocity: return angular;
    case Dimension::Moment: return moment;
    case Dimension::Rate: return rate;
    case Dimension::Pressure: return pressure;
    case Dimension::Curvature: return curvature;
    case Dimension::Temperature: return temperature;
  }
  return length;
}

std::string trim(const std::string& s) {
  std::size_t a = 0, b = s.size();
  while (a < b && std::isspace(static_cast<unsigned char>(s[a]))) ++a;
  while (b > a && std::isspace(static_cast<unsigned char>(s[b - 1]))) --b;
  return s.substr(a, b - a);
}

}  // namespace

const char* dimension_name(Dimension d) {
  switch (d) {
    case Dimension::Length: return "length";
    case Dimension::Time: return "time";
    case Dimension::Energy: return "energy";
    case Dimension::Force: return "force";
    case Dimension::Velocity: return "velocity";
    case Dimension::AngularVelocity: return "angular velocity";
    case Dimension::Moment: return "moment";
    case Dimension::Rate: return "rate";
    case Dimension::Pressure: return "stress";
    case Dimension::Curvature: return "curvature";
    case Dimension::Temperature: return "temperature";
  }
  return "quantity";
}

std::string allowed_units(Dimension d) {
  std::string out;
  for (const auto& [name, f] : table(d)) {
    if (!out.empty()) out += ", ";
    out += name;
  }
  return out;
}

double parse_quantity(const std::string& text, Dimension d) {
  const std::string t = trim(text);
  const char* begin = t.c_str();
  char* end = nullptr;
  const double value = std::strtod(begin, &end);
  const std::string unit = trim(std::string(end));
  const std::string expect = std::string("a ") + dimension_name(d) + " like \"" +
                             (d == Dimension::Length ? "25.4 A" : "1.0 " + std::string(table(d)[0].first)) +
                             "\" (units: " + allowed_units(d) + ")";
  if (end == begin || !std::isfinite(value))
    throw std::invalid_argument("expected " + expect + ", got \"" + text + "\"");
  if (unit.empty()) throw std::invalid_argument("missing unit: expected " + expect + ", got \"" + text + "\"");
  for (const auto& [name, factor] : table(d))
    if (unit == name) return value * factor;
  throw std::invalid_argument("unknown unit \"" + unit + "\": expected " + expect);
}

}  // namespace cntdem
