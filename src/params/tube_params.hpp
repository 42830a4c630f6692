// Every parameter of one tube type for the DEM model (paper Tables 1-3 plus derived values),
// built from chirality and the paper's recipe: nothing below is typed in except the inputs.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "params/chirality.hpp"

namespace cntdem {

enum class ModuliSource {
  PaperAtomistic,  // EI = 12.0 eV*um from the atomistic study the paper cites (ref. [5]); G = 459 GPa
  ShellTheory,     // EI = C pi sum r_i^3 (C = 345 N/m); G = G_surface / 3.4 A (paper's recipe)
};

struct TubeParams {
  std::string name;  // "paper-mwcnt" or e.g. "(5,5)@(10,10)"
  std::vector<Wall> walls;
  int cells_per_element = 2;
  std::string moduli_source;  // text saying where E and G came from
  // Table 1: element
  double mass = 0;     // amu
  double radius = 0;   // element radius R, A (half the vdW cutoff)
  double inertia = 0;  // (2/5) m R^2, amu A^2
  int atoms_per_element = 0;
  // Table 2: parallel bond
  double spacing = 0;                                    // T, element spacing = bond length, A
  double bond_radius = 0;                                // r-bar, A
  double youngs = 0, shear = 0;                          // E, G in eV/A^3
  double bending_stiffness = 0;                          // EI, eV*A
  double kn = 0, ks = 0;                                 // eV/A^4 (kn = E/T, ks = G/T)
  double area = 0, bend_inertia = 0, polar_inertia = 0;  // pi rb^2, pi rb^4/4, pi rb^4/2
  // Table 3: vdW contact, Eq. (1)
  double tube_radius = 0;         // r used in D = L/r - 2, A (outer wall radius)
  double sigma = 0, epsilon = 0;  // LJ, A and eV
  double a_cc = 0, rho_c = 0;     // A, atoms/A^2
  double eps_prime = 0;           // eV
  double A = 0, B = 0, a_const = 0;
  double cutoff = 0;  // 2R, A
  // derived
  double D0 = 0, L0 = 0, V0 = 0;  // Eq.(1) equilibrium D, centre distance (A), V(D0) (eV, per element pair)
  double V_cutoff = 0;            // V at the cutoff, eV
  double dt_critical = 0;         // ps, min(sqrt(m/(kn A)), sqrt(m/(ks A)), sqrt(I/(kn Ib)), sqrt(I/(ks J)))
};

// The paper's (5,5)@(10,10)@(15,15) MWCNT, Tables 1-3 at 2 cells per element (the paper's
// choice). Other coarse-graining levels keep the paper's cell length (5.06/2 A), EI, G and R:
// mass and T scale with the cells, so k_n = E/T, k_s = G/T and eps' (proportional to T) follow.
TubeParams paper_mwcnt(int cells_per_element = 2);

// Any commensurate wall set (all walls must share one translational period), any number of
// cells per element. PaperAtomistic is accepted only for {(5,5),(10,10),(15,15)}.
TubeParams tube_from_walls(const std::vector<std::pair<int, int>>& walls, int cells_per_element, ModuliSource src);

// Named presets: "paper-mwcnt", at any number of cells per element. Throws
// std::invalid_argument listing the known names.
TubeParams tube_preset(const std::string& name, int cells_per_element = 2);
std::vector<std::string> tube_preset_names();

// Recompute every derived field from the inputs (mass, radius, spacing, bond_radius,
// bending_stiffness, shear, tube_radius, sigma, epsilon, a_cc). Lets callers vary one input
// (e.g. Fig. 3 varies tube_radius) and stay consistent.
void finalize_tube_params(TubeParams& p);

}  // namespace cntdem
