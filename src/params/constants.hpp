// Physical constants, material inputs and unit conversions for cntdem.
// Units are LAMMPS "metal": length Angstrom, energy eV, time ps, mass amu.
// Everything here is constexpr so the builders and tests share one source of truth.
#pragma once

namespace cntdem::constants {

inline constexpr double pi = 3.14159265358979323846;

// ---- unit conversions (exact CODATA 2018 / SI definitions) ----
inline constexpr double elementary_charge_C = 1.602176634e-19;  // J per eV
inline constexpr double GPa_per_eV_A3 = 160.2176634;            // 1 eV/A^3 = 1.602176634e-19 J / 1e-30 m^3
inline constexpr double eV_A3_per_GPa = 1.0 / GPa_per_eV_A3;
// 1 N/m = 1 J/m^2 = (1/1.602176634e-19) eV / 1e20 A^2
inline constexpr double eV_A2_per_N_m = 1.0 / (elementary_charge_C * 1.0e20);
inline constexpr double A_per_um = 1.0e4;
inline constexpr double fs_per_ps = 1.0e3;
// F/m: 1 eV/(A amu) = e/amu * 1e-4 A/ps^2 = 9648.5332157 A/ps^2 with the CODATA 2018
// amu = 1.66053906660e-27 kg (the often quoted 9648.533212 is F/(1 g/mol), 3.5e-10 off).
// Used by the kernels (kernels/units.hpp).
inline constexpr double amu_kg = 1.66053906660e-27;
inline constexpr double accel_A_ps2_per_eV_A_amu = elementary_charge_C / amu_kg * 1.0e-4;
// Time unit implied by (amu, A, eV): sqrt(amu A^2 / eV) = 1/sqrt(9648.5332157) ps ~ 10.18 fs.
// (Not constexpr-computable via std::sqrt in C++17; tested against 1/sqrt(accel).)
inline constexpr double ps_per_sqrt_amu_A2_per_eV = 0.010180505710759414;

// Boltzmann constant, eV/K (exact SI: 1.380649e-23 J/K over the elementary charge)
inline constexpr double boltzmann_eV_K = 1.380649e-23 / elementary_charge_C;

// ---- carbon / graphene ----
// The paper counts 12 amu per atom (240 atoms -> 2880 amu); natural carbon (12.011) would give 2882.6.
inline constexpr double carbon_mass_amu = 12.0;
inline constexpr double carbon_mass_natural_amu = 12.011;
inline constexpr double a_cc = 1.42;  // A, C-C bond length in graphene (paper)
// LJ carbon-carbon parameters used by the paper (footnote 1).
inline constexpr double lj_sigma = 3.851;     // A
inline constexpr double lj_epsilon = 4.0e-3;  // eV
// Graphite inter-wall spacing, used by the paper to turn a surface modulus into a bulk one.
inline constexpr double interwall_spacing = 3.4;  // A
// Graphene in-plane stiffness C = Y*h (shell theory), 345 N/m (Kudin, Scuseria & Yakobson 2001).
inline constexpr double graphene_in_plane_stiffness_N_m = 345.0;
inline constexpr double graphene_in_plane_stiffness = graphene_in_plane_stiffness_N_m * eV_A2_per_N_m;  // eV/A^2
// Graphene surface shear modulus, backed out of the paper's recipe G = G_s / 3.4 A with
// G = 459 GPa: G_s = 459 GPa * 3.4 A = 156.06 N/m.
inline constexpr double paper_shear_modulus_GPa = 459.0;
inline constexpr double graphene_surface_shear = paper_shear_modulus_GPa * eV_A3_per_GPa * interwall_spacing;  // eV/A^2

}  // namespace cntdem::constants
