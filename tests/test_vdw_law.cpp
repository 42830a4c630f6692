// The vdW contact law, Eq. (1) with its core continuation: force = -dV/dL,
// equilibrium where the paper's parameters put it, smooth and finite below
// the switch distance (D <= 0 included).
#include <gtest/gtest.h>

#include <cmath>

#include "params/tube_params.hpp"
#include "run/simulation.hpp"

using namespace cntdem;

namespace {
VdwEq1 paper_law() { return make_vdw_law(paper_mwcnt(), 0.25); }
double energy_at(const VdwEq1& law, double L) {
  double V, g;
  law.pair(L * L, V, g);
  return V;
}
}  // namespace

TEST(VdwLaw, ForceIsMinusEnergyGradient) {
  const VdwEq1 law = paper_law();
  // across the repulsive wall, the well, the tail, and inside the continuation
  for (double L : {12.0, 20.0, 22.9, 23.5, 23.9, 25.0, 30.0, 40.0, 50.0, 10.0, 2.0}) {
    double V, g;
    law.pair(L * L, V, g);
    const double h = 1e-6 * L;
    const double dVdL = (energy_at(law, L + h) - energy_at(law, L - h)) / (2 * h);
    const double f = g * L;  // force on i along (x_i - x_j)/L
    // central differences: truncation ~ h^2 V'''/6 and round-off ~ 1e-16 V/h, both
    // below 1e-7 of the force here
    EXPECT_NEAR(f, -dVdL, 1e-6 * (std::fabs(dVdL) + 1e-3)) << "L = " << L;
  }
}

TEST(VdwLaw, EquilibriumMatchesEq1) {
  const TubeParams p = paper_mwcnt();
  const VdwEq1 law = paper_law();
  double V, g;
  law.pair(p.L0 * p.L0, V, g);
  // the well depth is 1.38 eV per element pair (hand estimate), force ~0 at L0
  EXPECT_NEAR(V, -1.38, 0.01);
  EXPECT_LT(std::fabs(g * p.L0), 1e-9);
  EXPECT_NEAR(p.L0, 23.9, 0.05);
}

TEST(VdwLaw, ContinuationIsSmoothAtSwitch) {
  const VdwEq1 law = paper_law();
  const double Ls = law.r * (2 + law.D_switch);
  const double e = 1e-7;
  double Va, ga, Vb, gb;
  law.pair((Ls - e) * (Ls - e), Va, ga);
  law.pair((Ls + e) * (Ls + e), Vb, gb);
  EXPECT_NEAR(Va, Vb, 1e-5 * std::fabs(Va));
  EXPECT_NEAR(ga * (Ls - e), gb * (Ls + e), 1e-5 * std::fabs(gb * Ls));
}

TEST(VdwLaw, FiniteRepulsionWhenTubesInterpenetrate) {
  const VdwEq1 law = paper_law();
  const double Ls = law.r * (2 + law.D_switch);
  double Vs, gs;
  law.pair(Ls * Ls, Vs, gs);
  const double f_switch = gs * Ls;  // the largest repulsion the law gives
  EXPECT_GT(f_switch, 10.0);        // eV/A: strongly repulsive
  double prev_energy = Vs;
  for (double L : {22.0, 15.0, 10.0, 5.0, 1.0, 1e-3}) {  // D from -0.05 to ~-2
    double V, g;
    law.pair(L * L, V, g);
    ASSERT_TRUE(std::isfinite(V) && std::isfinite(g)) << L;
    // repulsive, bounded by the force at the switch (constant-force core)
    EXPECT_NEAR(g * L, f_switch, 1e-9 * f_switch) << "L = " << L;
    EXPECT_GT(V, prev_energy);  // energy keeps rising as the centres approach
    prev_energy = V;
  }
  // the energy of any overlap is bounded: V_sw + |dV_sw| (2 + D_switch)
  EXPECT_LT(prev_energy, law.V_sw + std::fabs(law.dV_sw) * (2 + law.D_switch) + 1e-9);
  double V, g;
  law.pair(0.0, V, g);  // coincident centres: finite energy, no direction, no force
  EXPECT_TRUE(std::isfinite(V));
  EXPECT_EQ(g, 0.0);
}
