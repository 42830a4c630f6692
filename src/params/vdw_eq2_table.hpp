// Eq. (2) (the exact surface integral, x over the whole line: see vdw_integrals.hpp for why
// that range) tabulated once per tube type on the host, for a cheap device evaluation.
//
// What is tabulated: not V itself but the two smooth correction factors of Eq. (2) over
// Eq. (1)'s terms,
//     rho_rep(D) = V2_rep(D) / (4 eps' A D^-9.5),   rho_att(D) = V2_att(D) / (4 eps' B D^-3.5),
// so that  V2(D) = 4 eps' [A D^-9.5 rho_rep(D) - B D^-3.5 rho_att(D)].
// The power laws carry the steep D^-9.5 wall exactly; the factors are smooth and slowly varying
// (1 - 0.23 D ... near D = 0, 0.70 / 0.79 at D = 3), so a modest uniform grid in D interpolated
// by a C2 cubic spline is accurate to ~1e-9 relative (tests/test_vdw_tabulated.cpp measures it).
// Both factors depend on D alone: at fixed D every length in Eq. (2) scales with r, and each
// part carries the same power of r, sigma, eps, rho_c and T as its Eq. (1) term. The table is
// still built per tube type (its D range comes from that type's cutoff and core switch).
#pragma once

#include <vector>

namespace cntdem {

struct TubeParams;

// C2 cubic spline on a uniform grid, per interval k the cubic a + b s + c s^2 + d s^3 in the
// local coordinate s = (x - x0)/h - k in [0, 1].
struct UniformSpline {
  double x0 = 0, h = 0;
  std::vector<double> a, b, c, d;  // one entry per interval
  int intervals() const { return static_cast<int>(a.size()); }
  // value and first/second derivative in x (host; the device twin is in kernels/vdw_tabulated.hpp)
  void eval(double x, double& f, double& df, double& d2f) const;
};

// Clamped cubic spline through f(x0 + k h), k = 0..n, end slopes from fourth-order one-sided
// differences of the node values (so only values are needed; error O(h^4) everywhere).
UniformSpline fit_uniform_spline(double x0, double h, const std::vector<double>& f);

struct VdwEq2Table {
  double D_lo = 0, D_hi = 0;  // tabulated range (D_lo = the core switch distance)
  UniformSpline rep, att;     // rho_rep(D), rho_att(D)
  int quadratures = 0;        // Eq. (2) evaluations it took
};

// Tabulates Eq. (2) for tube p over [D_lo, D_hi] with `intervals` uniform intervals
// (quadrature tolerance 1e-11 per part). D_lo > 0. Throws if a quadrature fails.
VdwEq2Table tabulate_vdw_eq2(const TubeParams& p, double D_lo, double D_hi, int intervals = 96);

// Host evaluation of the tabulated law (energy, dV/dD, d2V/dD2) for D in [D_lo, D_hi]; the
// device evaluator reproduces it. Used for the core continuation and by tests.
void vdw_eq2_table_energy(const TubeParams& p, const VdwEq2Table& t, double D, double& V, double& dV, double& d2V);

}  // namespace cntdem
