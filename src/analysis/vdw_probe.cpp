#include "analysis/vdw_probe.hpp"

#include <cmath>
#include <cstdio>

namespace cntdem {
namespace {
std::string num(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}
}  // namespace

std::string VdwKnobs::toml() const {
  std::string t = "[vdw]\nrule = \"" + rule + "\"\nenergy = \"" + energy + "\"\ncutoff = \"" + cutoff + "\"\n";
  if (cutoff == "tapered" && taper_width > 0) t += "taper_width = \"" + num(taper_width) + " A\"\n";
  return t;
}

std::string two_tube_scene(const VdwKnobs& k, int na, int nb, double distance, double shift, double angle_deg,
                           const std::string& preset) {
  const double a = angle_deg * M_PI / 180.0;
  return "[scene]\nname = \"vdw_probe\"\neffects = [\"vdw\"]\n"
         "[[tube]]\nname = \"a\"\npreset = \"" +
         preset + "\"\nelements = " + std::to_string(na) +
         "\n"
         "[[tube]]\nname = \"b\"\npreset = \"" +
         preset + "\"\nelements = " + std::to_string(nb) +
         "\n"
         "center = [\"" +
         num(shift) + " A\", \"" + num(distance) +
         " A\", \"0 A\"]\n"
         "direction = [" +
         num(std::cos(a)) + ", 0.0, " + num(std::sin(a)) + "]\n" + k.toml() + "[[stage]]\nsteps = 1\n";
}

std::vector<double> vdw_sliding_profile(const VdwKnobs& k, double L, const std::vector<double>& offsets, int n_short,
                                        int n_long) {
  const Scene sc = parse_scene(two_tube_scene(k, n_short, n_long, L, 0.0, 0.0), "vdw_sliding_profile");
  const HostSystem h = build_system(sc);
  VdwProbe<Kokkos::DefaultHostExecutionSpace> probe(sc, h);
  std::vector<double> out;
  for (double s : offsets) {
    std::vector<double> x = h.x;
    for (int i = 0; i < n_short; ++i) x[3 * i] += s;  // tube a is elements [0, n_short)
    out.push_back(probe.energy(x));
  }
  return out;
}

double vdw_crossing_energy(const VdwKnobs& k, double distance, double angle_deg, int elements) {
  const Scene sc = parse_scene(two_tube_scene(k, elements, elements, distance, 0.0, angle_deg), "vdw_crossing_energy");
  const HostSystem h = build_system(sc);
  VdwProbe<Kokkos::DefaultHostExecutionSpace> probe(sc, h);
  return probe.energy(h.x);
}

}  // namespace cntdem
