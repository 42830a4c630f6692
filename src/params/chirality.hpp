// Geometry of one (n,m) nanotube wall from its chiral indices (rolled-up graphene):
//   a = sqrt(3) a_CC, C_h = a sqrt(n^2+nm+m^2), r = C_h/(2 pi),
//   d_R = gcd(2n+m, 2m+n), T_cell = sqrt(3) C_h / d_R, N_cell = 4 (n^2+nm+m^2) / d_R.
// (Dresselhaus, Dresselhaus & Saito, "Physical properties of carbon nanotubes", ch. 3.)
#pragma once

#include "params/constants.hpp"

namespace cntdem {

struct Wall {
  int n = 0, m = 0;
  double radius = 0;  // A
  double period = 0;  // translational period, A
  int atoms_per_cell = 0;
};

// Throws std::invalid_argument for n < 0, m < 0 or n = m = 0.
Wall make_wall(int n, int m, double a_cc = constants::a_cc);

// Graphene lattice constant a = sqrt(3) a_CC (2.4595 A for a_CC = 1.42 A).
double graphene_lattice_constant(double a_cc = constants::a_cc);

}  // namespace cntdem
