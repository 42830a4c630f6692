// The paper's van der Waals contact model between two parallel tube segments of length T:
//  * Appendix constants a and B (plane integrals) by quadrature,
//  * Eq. (1)  V(D) = 4 eps' [A / D^9.5 - B / D^3.5],  D = L/r - 2,
//  * Eq. (2)  V(L) = rho_c^2 r^2 T  int int int v(d) dx dtheta2 dtheta1, the LJ 12-6 pair
//    potential integrated over the two (outer-wall) cylinder surfaces, by numerical quadrature.
#pragma once

#include "params/quadrature.hpp"

namespace cntdem {

struct TubeParams;

// I(p) = int_R int_R (t2^2 + (1+t1^2)^2)^(-p) dt1 dt2.  a = I(11/2), B = I(5/2).
// full_2d = false: the t2 integral in closed form, int_R (t2^2+c^2)^-p dt2 = c^(1-2p) Beta(1/2, p-1/2),
//                  and quadrature over t1.  full_2d = true: nested 2-D quadrature (a check).
double vdw_plane_integral(double p, bool full_2d = false, double rel_tol = 1e-12);
// Both dimensions in closed form: I(p) = Beta(1/2, p-1/2) Beta(1/2, 2p-3/2). Used only by tests.
double vdw_plane_integral_closed_form(double p);
double vdw_a_constant();  // ~0.4736, computed once by quadrature (static cache)
double vdw_B_constant();  // ~1.3090 (= 5 pi / 12), computed once by quadrature

// Eq. (1) with the tube's eps', A, B; D dimensionless, energy in eV per element pair.
double vdw_energy_eq1(const TubeParams& p, double D);
double vdw_dVdD_eq1(const TubeParams& p, double D);   // eV
double vdw_force_eq1(const TubeParams& p, double L);  // -(dV/dL) = -(1/r) dV/dD, eV/A (>0 repulsive)
double vdw_D0_eq1(double A, double B);                // dV/dD = 0: D0 = (9.5 A / (3.5 B))^(1/6)

// Axial range of the relative-coordinate x-integral in Eq. (2).
//  Infinite (default): x in (-inf, inf). T times the exact energy per unit length of two
//    infinitely long parallel tubes -- the energy a nearest-neighbour element pair stands for,
//    and the limit the Appendix takes in its first step (dropping the O(t/T) terms). Eq. (1)
//    differs from it only by the small-angle Taylor step (4), an O(D) relative error
//    (measured: repulsion +0.23 D, attraction +0.17 D; V(D0) 3.4% deeper for the paper tube).
//  Segment: x in [-T/2, T/2], Eq. (2) literally as printed. For the paper's T = 5.06 A the
//    surface gap at D0 (3.6 A) exceeds T/2 = 2.53 A, so t/T is not small and most of the
//    attraction is cut off: V(D0) is 55% of Eq. (1). Kept for the record, not as the reference.
enum class Eq2XRange { Infinite, Segment };

struct Eq2Options {
  Eq2XRange x_range = Eq2XRange::Infinite;
  double rel_tol = 1e-8;  // for each of the repulsive and attractive parts
};

struct Eq2Result {
  double value = 0;       // eV, repulsion - attraction
  double repulsion = 0;   // eV, >= 0
  double attraction = 0;  // eV, >= 0
  double error = 0;       // eV, estimated absolute quadrature error
  int evaluations = 0;    // x-integral (closed form) evaluations
  bool converged = false;
};

Eq2Result vdw_eq2(const TubeParams& p, double L, const Eq2Options& opt = {});
// Eq. (2) by numerical integration (default x-range Infinite, see above); eV at centre
// distance L (A). Throws std::runtime_error if the quadrature fails.
double vdw_energy_eq2(const TubeParams& p, double L, Eq2XRange x_range = Eq2XRange::Infinite);

}  // namespace cntdem
