// Tests of src/params: quadrature, Appendix constants, chirality, the paper's Tables 1-3,
// Eq. (1) equilibrium, Eq. (2) vs Eq. (1), builders and the report. Every tolerance says why.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include "paper_scene.hpp"
#include "system/host_system.hpp"
#include "params/chirality.hpp"
#include "params/constants.hpp"
#include "params/fig3.hpp"
#include "params/params_report.hpp"
#include "params/quadrature.hpp"
#include "params/tube_params.hpp"
#include "params/vdw_integrals.hpp"
#include "scene/scene.hpp"

using namespace cntdem;
namespace c = cntdem::constants;

namespace {
double rel(double v, double ref) { return std::abs(v - ref) / std::abs(ref); }
const double kInf = std::numeric_limits<double>::infinity();
}  // namespace

// ---------------------------------------------------------------- constants
TEST(Constants, UnitConversionsAreConsistent) {
  // The hard-coded time unit must equal 1/sqrt(accel) to double precision.
  EXPECT_NEAR(c::ps_per_sqrt_amu_A2_per_eV, 1.0 / std::sqrt(c::accel_A_ps2_per_eV_A_amu), 1e-15);
  EXPECT_NEAR(c::eV_A2_per_N_m, 0.0624150907, 1e-10);                       // 1 N/m in eV/A^2
  EXPECT_NEAR(c::graphene_surface_shear / c::eV_A2_per_N_m, 156.06, 1e-9);  // 459 GPa * 3.4 A
}

// ---------------------------------------------------------------- quadrature
TEST(Quadrature, Kronrod21IsExactToDegree31) {
  // G10/K21: Kronrod exact to degree 3*10+1 = 31, Gauss to 19. Exactness to round-off (1e-14)
  // verifies every digit of the tabulated nodes and weights.
  for (int k = 0; k <= 31; ++k) {
    double g = 0;
    const double v = kronrod21_panel([k](double x) { return std::pow(x, k); }, -1.0, 1.0, &g);
    const double exact = (k % 2) ? 0.0 : 2.0 / (k + 1);
    EXPECT_NEAR(v, exact, 1e-14) << "degree " << k;
    if (k <= 19) {
      EXPECT_NEAR(g, exact, 1e-14) << "Gauss degree " << k;
    }
  }
}

TEST(Quadrature, AdaptiveFiniteInfiniteAndNested) {
  QuadOptions o;
  o.rel_tol = 1e-12;
  auto r1 = integrate([](double x) { return std::exp(-x) * std::sin(5 * x); }, 0.0, 10.0, o);
  EXPECT_TRUE(r1.converged);
  const double ex1 = (5.0 - std::exp(-10.0) * (std::sin(50.0) + 5 * std::cos(50.0))) / 26.0;
  EXPECT_NEAR(r1.value, ex1, 1e-12);
  // Endpoint singularity x^-1/2 (adaptivity must bisect towards 0).
  auto r2 = integrate([](double x) { return 1.0 / std::sqrt(x); }, 0.0, 1.0, o);
  EXPECT_NEAR(r2.value, 2.0, 1e-9);
  auto r3 = integrate([](double x) { return 1.0 / (1.0 + x * x); }, -kInf, kInf, o);
  EXPECT_NEAR(r3.value, c::pi, 1e-11);
  auto r4 = integrate([](double x) { return std::exp(-x); }, 1.0, kInf, o);
  EXPECT_NEAR(r4.value, std::exp(-1.0), 1e-12);
  auto r5 = integrate([](double x) { return std::exp(x); }, -kInf, 0.0, o);
  EXPECT_NEAR(r5.value, 1.0, 1e-12);
  auto r6 = integrate([](double x) { return x; }, 1.0, 0.0, o);  // reversed limits
  EXPECT_NEAR(r6.value, -0.5, 1e-15);
  // Nested 2-D: int_R^2 exp(-x^2-y^2) = pi.
  auto r7 = integrate_2d([](double x, double y) { return std::exp(-x * x - y * y); }, -kInf, kInf, -kInf, kInf, o);
  EXPECT_TRUE(r7.converged);
  EXPECT_NEAR(r7.value, c::pi, 1e-10);
}

TEST(Quadrature, ReportsNonConvergence) {
  QuadOptions o;
  o.rel_tol = 1e-14;
  o.max_intervals = 3;
  auto r = integrate([](double x) { return std::sin(1.0 / (x + 1e-3)); }, 0.0, 1.0, o);
  EXPECT_FALSE(r.converged);
}

// ---------------------------------------------------------------- Appendix constants
TEST(Appendix, ConstantsAandB) {
  const double a = vdw_a_constant(), B = vdw_B_constant();
  // Paper prints a ~ 0.47 and B ~ 1.31: two decimals, i.e. within half a unit of the last digit.
  EXPECT_NEAR(a, 0.47, 0.005);
  EXPECT_NEAR(B, 1.31, 0.005);
  // Closed form of both dimensions (Beta functions): B = 5 pi / 12 exactly.
  EXPECT_NEAR(B, 5.0 * c::pi / 12.0, 1e-11);
  EXPECT_NEAR(a, vdw_plane_integral_closed_form(5.5), 1e-11);
  EXPECT_NEAR(B, vdw_plane_integral_closed_form(2.5), 1e-11);
}

TEST(Appendix, QuadratureConverged) {
  // Two tolerances agree far below the requested looser one: the cached values are converged.
  for (double p : {5.5, 2.5}) {
    const double loose = vdw_plane_integral(p, false, 1e-7), tight = vdw_plane_integral(p, false, 1e-13);
    EXPECT_LT(rel(loose, tight), 1e-7) << "p = " << p;
    // Fully 2-D nested quadrature (no Beta function) agrees with the semi-analytic one.
    EXPECT_LT(rel(vdw_plane_integral(p, true, 1e-10), tight), 1e-9) << "p = " << p;
  }
}

// ---------------------------------------------------------------- chirality
TEST(Chirality, KnownWalls) {
  const double a = std::sqrt(3.0) * 1.42;  // 2.4595 A
  // Armchair (n,n): r = 3 n a_CC / (2 pi), T = a, N = 4n.  Zigzag (n,0): r = n a / (2 pi), T = sqrt(3) a, N = 4n.
  Wall w55 = make_wall(5, 5), w1010 = make_wall(10, 10), w100 = make_wall(10, 0), w65 = make_wall(6, 5);
  EXPECT_NEAR(w55.radius, 15 * 1.42 / (2 * c::pi), 1e-12);
  EXPECT_NEAR(w55.radius, 3.390, 5e-4);
  EXPECT_NEAR(w55.period, a, 1e-12);
  EXPECT_EQ(w55.atoms_per_cell, 20);
  EXPECT_NEAR(w1010.radius, 6.780, 5e-4);
  EXPECT_NEAR(w1010.period, 2.4595, 1e-4);
  EXPECT_EQ(w1010.atoms_per_cell, 40);
  EXPECT_NEAR(make_wall(15, 15).radius, 10.170, 5e-4);
  EXPECT_EQ(make_wall(15, 15).atoms_per_cell, 60);
  EXPECT_NEAR(w100.radius, 10 * a / (2 * c::pi), 1e-12);  // 3.914 A
  EXPECT_NEAR(w100.period, 3 * 1.42, 1e-12);              // 4.26 A
  EXPECT_EQ(w100.atoms_per_cell, 40);
  // (6,5): n^2+nm+m^2 = 91, d_R = gcd(17,16) = 1: diameter 0.7468 nm, T = sqrt(3*91) a = 40.64 A, N = 364.
  EXPECT_NEAR(2 * w65.radius, 7.468, 1e-3);
  EXPECT_NEAR(w65.period, std::sqrt(273.0) * a, 1e-10);
  EXPECT_NEAR(w65.period, 40.64, 0.01);
  EXPECT_EQ(w65.atoms_per_cell, 364);
  EXPECT_THROW(make_wall(0, 0), std::invalid_argument);
  EXPECT_THROW(make_wall(-1, 3), std::invalid_argument);
}

// ---------------------------------------------------------------- paper Tables 1-3
TEST(PaperTables, Table1Element) {
  const TubeParams p = paper_mwcnt();
  EXPECT_EQ(p.name, "paper-mwcnt");
  EXPECT_EQ(p.atoms_per_element, 240);
  EXPECT_DOUBLE_EQ(p.mass, 2880.0);  // 240 x 12 amu, exact
  EXPECT_DOUBLE_EQ(p.radius, 25.4);
  EXPECT_DOUBLE_EQ(p.cutoff, 50.8);
  EXPECT_NEAR(p.inertia, 0.4 * 2880.0 * 25.4 * 25.4, 1e-8);
}

TEST(PaperTables, Table2ParallelBond) {
  const TubeParams p = paper_mwcnt();
  EXPECT_DOUBLE_EQ(p.spacing, 5.06);  // the paper's value (chirality would give 4.919 A, see tube_params.cpp)
  EXPECT_NEAR(p.bond_radius, 10.17, 0.01);
  EXPECT_DOUBLE_EQ(p.bond_radius, p.tube_radius);
  // E = EI/(pi r^4/4) from EI = 12.0 eV um: 2.288 TPa, paper 2.29 (3 digits: +-0.005 TPa).
  EXPECT_NEAR(p.youngs * c::GPa_per_eV_A3 / 1e3, 2.29, 0.005);
  EXPECT_NEAR(p.shear * c::GPa_per_eV_A3, 459.0, 1e-9);
  // k_n = E/T = 2.8227 vs printed 2.81 (+0.45%): not 2-digit rounding (2.29 TPa / 5.06 A is 2.825),
  // so the paper used slightly different inputs; 1% covers that, but not a wrong formula.
  EXPECT_LT(rel(p.kn, 2.81), 0.01);
  EXPECT_NEAR(p.kn, p.youngs / p.spacing, 1e-14);
  // k_s = G/T = 0.5662 vs printed 0.57: two-digit rounding (half a unit = 0.9%), so 1%.
  EXPECT_LT(rel(p.ks, 0.57), 0.01);
  EXPECT_NEAR(p.area, c::pi * p.bond_radius * p.bond_radius, 1e-10);
  EXPECT_NEAR(p.polar_inertia, 2.0 * p.bend_inertia, 1e-9);
}

TEST(PaperTables, Table3VdwContact) {
  const TubeParams p = paper_mwcnt();
  EXPECT_NEAR(p.rho_c, 4.0 / (3.0 * std::sqrt(3.0) * 1.42 * 1.42), 1e-14);
  // Printed to 4 digits: eps' = 10.7764 meV vs 10.77 (+0.06%); 0.2% allows last-digit rounding of the inputs.
  EXPECT_LT(rel(p.eps_prime * 1e3, 10.77), 0.002);
  // A = 9.161e-4 vs 9.15e-4 (+0.12%); the paper likely used a rounded a or r. 3 digits -> 0.5%.
  EXPECT_LT(rel(p.A, 9.15e-4), 0.005);
  EXPECT_LT(rel(p.B, 1.31), 0.005);
  EXPECT_DOUBLE_EQ(p.a_const, vdw_a_constant());
}

// ---------------------------------------------------------------- Eq. (1) and derived values
TEST(Eq1, EquilibriumMatchesDesignValues) {
  const TubeParams p = paper_mwcnt();
  // hand estimates: D0 ~ 0.352, L0 ~ 23.9 A, gap ~ 3.6 A, V0 ~ -1.38 eV, V_c ~ -1.2 meV, dt_c ~ 18 fs;
  // tolerances are half a unit of the quoted last digit.
  EXPECT_NEAR(p.D0, 0.352, 0.0005);
  EXPECT_NEAR(p.L0, 23.9, 0.05);
  EXPECT_NEAR(p.L0 - 2 * p.tube_radius, 3.6, 0.05);
  EXPECT_NEAR(p.V0, -1.38, 0.005);
  EXPECT_NEAR(p.V_cutoff * 1e3, -1.2, 0.05);
  EXPECT_NEAR(p.dt_critical * 1e3, 18.0, 0.5);
  // dt_c is the axial mode sqrt(m/(kn A)).
  EXPECT_NEAR(p.dt_critical, std::sqrt(p.mass / (p.kn * p.area)) * c::ps_per_sqrt_amu_A2_per_eV, 1e-15);
}

TEST(Eq1, DerivativeVanishesAtD0AndMatchesFiniteDifference) {
  const TubeParams p = paper_mwcnt();
  const double scale = 4.0 * p.eps_prime * 3.5 * p.B / std::pow(p.D0, 4.5);  // size of either term
  EXPECT_LT(std::abs(vdw_dVdD_eq1(p, p.D0)) / scale, 1e-13);
  EXPECT_NEAR(p.V0, vdw_energy_eq1(p, p.D0), 1e-15);
  EXPECT_GT(vdw_energy_eq1(p, p.D0 * 1.01), p.V0);  // a minimum
  EXPECT_GT(vdw_energy_eq1(p, p.D0 * 0.99), p.V0);
  for (double D : {0.3, 0.352, 0.5, 1.0, 2.5}) {
    const double h = 1e-5 * D;
    const double fd = (vdw_energy_eq1(p, D + h) - vdw_energy_eq1(p, D - h)) / (2 * h);
    // Central difference: O(h^2) truncation ~1e-10 and round-off ~1e-16/h ~ 1e-11 relative to the
    // size of the separate terms (dV/dD itself cancels to ~0 near D0).
    const double term = 4.0 * p.eps_prime * (9.5 * p.A / std::pow(D, 10.5) + 3.5 * p.B / std::pow(D, 4.5));
    EXPECT_NEAR(vdw_dVdD_eq1(p, D), fd, 1e-8 * term) << "D = " << D;
  }
  // Force along the centre line: attractive (negative) beyond L0, repulsive inside.
  EXPECT_LT(vdw_force_eq1(p, p.L0 + 1.0), 0.0);
  EXPECT_GT(vdw_force_eq1(p, p.L0 - 0.5), 0.0);
}

// ---------------------------------------------------------------- Eq. (2) by numerical integration
namespace {
// Independent brute-force Eq. (2) straight from the Appendix formula: full angular ranges
// [-pi, pi]^2 (no symmetry), x by quadrature over [-T/2, T/2]. Slow-ish, loose tolerance.
double eq2_brute_segment(const TubeParams& p, double L) {
  const double r = p.tube_radius, X = 0.5 * p.spacing;
  QuadOptions o;
  o.rel_tol = 1e-7;
  auto v = [&](double d2) {
    const double s2 = p.sigma * p.sigma / d2, s6 = s2 * s2 * s2;
    return 4.0 * p.epsilon * (s6 * s6 - s6);
  };
  auto f1 = [&](double th1) {
    const double l = std::sqrt(r * r + L * L - 2 * r * L * std::cos(th1));
    auto f2 = [&](double th2) {
      const double t2 = r * r + l * l - 2 * r * l * std::cos(th2);
      return integrate([&](double x) { return v(t2 + x * x); }, -X, X, o).value;
    };
    return integrate_split(f2, -c::pi, c::pi, {0.0}, o).value;
  };
  return p.rho_c * p.rho_c * r * r * p.spacing * integrate_split(f1, -c::pi, c::pi, {0.0}, o).value;
}
}  // namespace

TEST(Eq2, SegmentMatchesBruteForceQuadrature) {
  const TubeParams p = paper_mwcnt();
  Eq2Options seg;
  seg.x_range = Eq2XRange::Segment;
  for (double D : {0.30, p.D0, 1.0}) {
    const double L = p.tube_radius * (D + 2.0);
    // Closed-form x integral + symmetry vs plain triple quadrature at rel_tol 1e-7.
    EXPECT_LT(rel(vdw_eq2(p, L, seg).value, eq2_brute_segment(p, L)), 1e-6) << "D = " << D;
  }
}

TEST(Eq2, SegmentTendsToInfiniteForLongSegments) {
  // With T >> t the finite x-range only drops a (t/T)^5 tail: T = 400 A leaves < 1e-4.
  TubeParams p = paper_mwcnt();
  p.spacing = 400.0;
  finalize_tube_params(p);
  Eq2Options seg;
  seg.x_range = Eq2XRange::Segment;
  EXPECT_LT(rel(vdw_eq2(p, p.L0, seg).value, vdw_energy_eq2(p, p.L0)), 1e-4);
}

TEST(Eq2, QuadratureConvergedAtTwoTolerances) {
  const TubeParams p = paper_mwcnt();
  for (double D : {0.2, p.D0, 1.0, 3.0}) {
    const double L = p.tube_radius * (D + 2.0);
    Eq2Options lo, hi;
    lo.rel_tol = 1e-7;
    hi.rel_tol = 1e-11;
    const Eq2Result a = vdw_eq2(p, L, lo), b = vdw_eq2(p, L, hi);
    ASSERT_TRUE(a.converged && b.converged);
    EXPECT_LT(rel(a.repulsion, b.repulsion), 1e-7) << "D = " << D;
    EXPECT_LT(rel(a.attraction, b.attraction), 1e-7) << "D = " << D;
  }
}

TEST(Eq2, Eq1IsTheSmallDLimitWithOrderDError) {
  // Eq. (1) = Eq. (2, infinite x) with the Taylor step (4) t^2/r^2 ~ theta2^2 + (D + theta1^2)^2,
  // whose neglected terms are O(D) relative. Check each part's relative error is linear in D as
  // D -> 0 (measured slopes: repulsion 0.228, attraction 0.174), i.e. err(2D) / err(D) -> 2.
  const TubeParams p = paper_mwcnt();
  auto parts = [&](double D, double& err_rep, double& err_att) {
    const Eq2Result e = vdw_eq2(p, p.tube_radius * (D + 2.0));
    err_rep = 4 * p.eps_prime * p.A / std::pow(D, 9.5) / e.repulsion - 1.0;
    err_att = 4 * p.eps_prime * p.B / std::pow(D, 3.5) / e.attraction - 1.0;
  };
  double r1, a1, r2, a2;
  parts(0.01, r1, a1);
  parts(0.02, r2, a2);
  EXPECT_GT(r1 / 0.01, 0.1);
  EXPECT_LT(r1 / 0.01, 0.4);
  EXPECT_GT(a1 / 0.01, 0.1);
  EXPECT_LT(a1 / 0.01, 0.4);
  EXPECT_NEAR(r2 / r1, 2.0, 0.05);  // linear to within the O(D^2) remainder (~0.5% of slope per 0.01)
  EXPECT_NEAR(a2 / a1, 2.0, 0.05);
}

TEST(Eq2, AgreesWithEq1NearD0ForPaperTube) {
  // At D0 = 0.352 the O(D) errors are +7.5% (repulsion) and +4.9% (attraction); since the repulsion
  // is 3.5/9.5 of the attraction there, the well depth comes out 3.4% too deep. 5% bounds that.
  const TubeParams p = paper_mwcnt();
  const double v2 = vdw_energy_eq2(p, p.L0);
  EXPECT_LT(rel(p.V0, v2), 0.05);
  EXPECT_LT(p.V0, v2);  // Eq. (1) overbinds
  // The other two Fig. 3 radii have larger D0 (0.53, 1.06) and so larger, still few-%, errors.
  for (double r : {make_wall(5, 5).radius, make_wall(10, 10).radius}) {
    TubeParams q = p;
    q.tube_radius = r;
    finalize_tube_params(q);
    EXPECT_LT(rel(q.V0, vdw_energy_eq2(q, q.L0)), 0.06) << "r = " << r;
  }
}

TEST(Eq2, PrintedFiniteXRangeCutsAttraction) {
  // Eq. (2) with x in [-T/2, T/2] as printed: at D0 the gap (3.58 A) exceeds T/2 (2.53 A), so the
  // O(t/T) terms the Appendix drops are not small: it gives only about half of Eq. (1)'s well.
  const TubeParams p = paper_mwcnt();
  const double vs = vdw_energy_eq2(p, p.L0, Eq2XRange::Segment);
  EXPECT_GT(vs / p.V0, 0.4);
  EXPECT_LT(vs / p.V0, 0.7);
  EXPECT_THROW(vdw_eq2(p, 2.0 * p.tube_radius), std::invalid_argument);
}

// ---------------------------------------------------------------- builders
TEST(Builders, GenericWallsFromChirality) {
  const TubeParams q = tube_from_walls({{15, 15}, {5, 5}, {10, 10}}, 2, ModuliSource::PaperAtomistic);
  EXPECT_EQ(q.name, "(5,5)@(10,10)@(15,15)");  // sorted inner to outer
  EXPECT_EQ(q.atoms_per_element, 240);
  EXPECT_DOUBLE_EQ(q.mass, 2880.0);
  EXPECT_NEAR(q.spacing, 2 * std::sqrt(3.0) * 1.42, 1e-12);  // 4.919 A from chirality
  EXPECT_NEAR(q.radius, 2.5 * q.tube_radius, 1e-12);
  EXPECT_NEAR(q.bending_stiffness, 1.2e5, 1e-9);

  const TubeParams s = tube_from_walls({{5, 5}, {10, 10}, {15, 15}}, 3, ModuliSource::ShellTheory);
  double sum_r3 = 0;
  for (const Wall& w : s.walls) sum_r3 += std::pow(w.radius, 3);
  EXPECT_NEAR(s.bending_stiffness, 345.0 * c::eV_A2_per_N_m * c::pi * sum_r3, 1e-8);
  EXPECT_NEAR(s.bending_stiffness / c::A_per_um, 9.49, 0.01);  // shell theory: 9.49 vs atomistic 12.0 eV um
  EXPECT_NEAR(s.shear * c::GPa_per_eV_A3, 459.0, 1e-9);
  EXPECT_EQ(s.atoms_per_element, 360);
  EXPECT_NE(s.moduli_source.find("shell"), std::string::npos);

  const TubeParams z = tube_from_walls({{9, 0}, {18, 0}}, 1, ModuliSource::ShellTheory);  // zigzag DWCNT
  EXPECT_NEAR(z.spacing, 3 * 1.42, 1e-12);
  EXPECT_EQ(z.atoms_per_element, 36 + 72);
  const TubeParams sw = tube_from_walls({{6, 5}}, 1, ModuliSource::ShellTheory);  // chiral SWCNT
  EXPECT_EQ(sw.atoms_per_element, 364);
  EXPECT_GT(sw.dt_critical, 0.0);
}

TEST(Builders, Errors) {
  try {
    tube_from_walls({{10, 0}, {5, 5}}, 2, ModuliSource::ShellTheory);
    FAIL() << "incommensurate walls accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("commensurate"), std::string::npos) << e.what();
  }
  EXPECT_THROW(tube_from_walls({{5, 5}, {10, 10}}, 2, ModuliSource::PaperAtomistic), std::invalid_argument);
  EXPECT_THROW(tube_from_walls({}, 2, ModuliSource::ShellTheory), std::invalid_argument);
  EXPECT_THROW(tube_from_walls({{5, 5}}, 0, ModuliSource::ShellTheory), std::invalid_argument);
  EXPECT_THROW(tube_from_walls({{5, 5}, {5, 5}}, 1, ModuliSource::ShellTheory), std::invalid_argument);
  EXPECT_THROW(tube_from_walls({{0, 0}}, 1, ModuliSource::ShellTheory), std::invalid_argument);
  try {
    tube_preset("no-such-tube");
    FAIL() << "unknown preset accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("paper-mwcnt"), std::string::npos) << e.what();
  }
  EXPECT_EQ(tube_preset("paper-mwcnt").name, "paper-mwcnt");
}

// The coarse-graining knob: the preset at 1, 4, 8 cells per element is the same continuum tube
// (same mass and vdW energy per length, same EI and G), only lumped differently.
TEST(Builders, PresetAtOtherCoarseGrainingLevels) {
  const TubeParams p2 = paper_mwcnt();
  EXPECT_EQ(tube_preset("paper-mwcnt", 2).spacing, p2.spacing);
  for (int cells : {1, 4, 8}) {
    const TubeParams p = tube_preset("paper-mwcnt", cells);
    SCOPED_TRACE(cells);
    EXPECT_EQ(p.cells_per_element, cells);
    EXPECT_NEAR(p.spacing, 5.06 / 2 * cells, 1e-12);
    EXPECT_NEAR(p.mass, 1440.0 * cells, 1e-9);  // 120 atoms per cell
    EXPECT_NEAR(p.mass / p.spacing, p2.mass / p2.spacing, 1e-9);
    EXPECT_NEAR(p.bending_stiffness, p2.bending_stiffness, 1e-9 * p2.bending_stiffness);
    EXPECT_NEAR(p.kn * p.spacing, p2.kn * p2.spacing, 1e-12 * p2.kn * p2.spacing);  // E = k_n T
    EXPECT_NEAR(p.eps_prime / p.spacing, p2.eps_prime / p2.spacing, 1e-15);         // eps' ~ T
    EXPECT_NEAR(p.V0 / p.spacing, p2.V0 / p2.spacing, 1e-12);                       // adhesion per length
    EXPECT_EQ(p.radius, p2.radius);                                                 // the cutoff stays 2R
  }
}

// A scene's cells_per_element reaches the preset (it used to be ignored for presets).
TEST(Builders, SceneCellsPerElementReachesThePreset) {
  const Scene sc = parse_paper_scene(
      "[scene]\nname='cg'\neffects=['bonds']\n[[tube]]\npreset='paper-mwcnt'\ncells_per_element=4\nelements=3\n"
      "[[stage]]\nsteps=1\n",
      "cg.toml");
  const HostSystem h = build_system(sc);
  ASSERT_EQ(h.types.size(), 1u);
  EXPECT_EQ(h.types[0].cells_per_element, 4);
  EXPECT_NEAR(h.types[0].spacing, 10.12, 1e-12);
  EXPECT_NEAR(h.x[3 * 2] - h.x[0], 2 * 10.12, 1e-9);
  EXPECT_NEAR(h.mass[0], 5760.0, 1e-9);
}

// ---------------------------------------------------------------- report and Fig. 3
TEST(Report, ListsEveryTableWithPaperColumnForPreset) {
  const std::string s = params_report(paper_mwcnt());
  for (const char* key : {"Table 1", "Table 2", "Table 3", "Derived", "k_n", "k_s", "eps'", "D0", "L0", "V0", "dt_c",
                          "TPa", "GPa", "eV um", "2.81", "10.77", "paper", "estimate", "5.06"})
    EXPECT_NE(s.find(key), std::string::npos) << key;
  const std::string g = params_report(tube_from_walls({{6, 6}}, 2, ModuliSource::ShellTheory));
  EXPECT_EQ(g.find("estimate"), std::string::npos);  // no reference column for non-paper tubes
  EXPECT_NE(g.find("shell theory"), std::string::npos);
}

TEST(Fig3, DataAndCsv) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto rows = fig3_data();
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(secs, 10.0);  // budget from the brief (measured ~0.1 s)
  ASSERT_EQ(rows.size(), 3 * fig3_D_grid().size());
  EXPECT_NEAR(fig3_D_grid().front(), 0.2, 1e-12);
  EXPECT_NEAR(fig3_D_grid().back(), 3.0, 1e-12);
  for (const auto& w : rows) {
    EXPECT_TRUE(std::isfinite(w.V_eq2) && std::isfinite(w.rel_err));
    EXPECT_NEAR(w.L, w.r * (w.D + 2), 1e-9);
  }
  const std::string path = ::testing::TempDir() + "cntdem_fig3_test.csv";
  write_fig3_csv(path);
  std::ifstream f(path);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header.rfind("r,D,L,V_eq1,V_eq2,rel_err", 0), 0u) << header;
  std::remove(path.c_str());
}
