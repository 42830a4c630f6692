// The coarse-grained vdW law between a tube element and a flat graphite
// substrate (docs/model.md, Substrate). Derivation:
//  - one carbon atom at height h above a half-space of carbon at number
//    density rho_v, with the model's Lennard-Jones pair v(d) = 4 eps [(s/d)^12 - (s/d)^6]:
//      U(h) = 2 pi rho_v eps s^3 [ (2/45) (s/h)^9 - (1/3) (s/h)^3 ]   (the 9-3 wall)
//  - an element's atoms: its outer wall, a cylinder of radius r and length T
//    at areal density rho_c (as in Eq. (2)), parallel to the surface with its
//    axis at height H; gap g = H - r, h(phi) = g + r (1 - cos phi):
//      V(H) = rho_c r T  integral_{-pi}^{pi} U(h(phi)) dphi
//  - for g << r, h ~ g + r phi^2 / 2 gives the closed form (like Eq. (1))
//      V(D) ~ C [ a9 D^-8.5 - a3 D^-2.5 ],  D = g / r,
//    C = 2 pi rho_c rho_v eps s^3 T sqrt(2) r, a9 = (2/45) (s/r)^9 I9, a3 = (1/3) (s/r)^3 I3,
//    I_n = sqrt(pi) Gamma(n - 1/2) / Gamma(n).
// What is tabulated, as for Eq. (2): the exact integral's two parts over
// those power laws, rho_rep(D) and rho_att(D), smooth factors near 1 at small
// D, as C2 cubic splines on a uniform D grid.
#pragma once

#include "params/vdw_eq2_table.hpp"

namespace cntdem {

struct TubeParams;

// Graphite as layers of the model's graphene density rho_c, 3.35 A apart.
double graphite_atom_density(const TubeParams& p);

// U(h) of one atom, and its parts (repulsive, attractive: U = rep - att).
void wall_atom_energy(const TubeParams& p, double rho_v, double h, double& rep, double& att);

// The exact element energy's parts at gap g (periodic trapezoid rule in phi
// with `points` nodes: spectrally accurate for this smooth periodic integrand).
void substrate_element_parts(const TubeParams& p, double rho_v, double gap, double& rep, double& att,
                             int points = 4096);

// The closed-form small-gap coefficients: V ~ C (a9 D^-8.5 - a3 D^-2.5).
struct SubstrateAsymptote {
  double rep = 0, att = 0;  // C a9 and C a3, eV
};
SubstrateAsymptote substrate_asymptote(const TubeParams& p, double rho_v);

struct SubstrateTable {
  double D_lo = 0, D_hi = 0;  // tabulated range (D_lo: the core switch)
  SubstrateAsymptote power;   // the power laws the factors multiply
  UniformSpline rep, att;     // rho_rep(D), rho_att(D)
};
SubstrateTable tabulate_substrate(const TubeParams& p, double rho_v, double D_lo, double D_hi, int intervals = 128);

// Host evaluation of the tabulated law (energy and dV/dD) in [D_lo, D_hi];
// the device law (kernels/substrate_law.hpp) reproduces it.
void substrate_table_energy(const SubstrateTable& t, double D, double& V, double& dV);

}  // namespace cntdem
