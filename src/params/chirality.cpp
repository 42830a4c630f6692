#include "params/chirality.hpp"

#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cntdem {

double graphene_lattice_constant(double a_cc) { return std::sqrt(3.0) * a_cc; }

Wall make_wall(int n, int m, double a_cc) {
  if (n < 0 || m < 0 || (n == 0 && m == 0))
    throw std::invalid_argument("make_wall: chiral indices (" + std::to_string(n) + "," + std::to_string(m) +
                                ") must be non-negative and not both zero");
  const long q = static_cast<long>(n) * n + static_cast<long>(n) * m + static_cast<long>(m) * m;
  const int dR = std::gcd(2 * n + m, 2 * m + n);
  const double Ch = graphene_lattice_constant(a_cc) * std::sqrt(static_cast<double>(q));
  Wall w;
  w.n = n;
  w.m = m;
  w.radius = Ch / (2.0 * constants::pi);
  w.period = std::sqrt(3.0) * Ch / dR;
  w.atoms_per_cell = static_cast<int>(4 * q / dR);
  return w;
}

}  // namespace cntdem
