#include "params/tube_params.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "params/constants.hpp"
#include "params/vdw_integrals.hpp"

namespace cntdem {
namespace {

using constants::pi;

// Inputs the paper takes from elsewhere (Section 3).
constexpr double paper_spacing = 5.06;         // A, "element spacing T is 5.06 A" (see note in paper_mwcnt)
constexpr double paper_element_radius = 25.4;  // A, R = half the vdW cutoff
constexpr double paper_EI_eV_um = 12.0;        // eV*um, atomistic bending stiffness (ref. [5])
constexpr double element_radius_over_r = 2.5;  // generic R = 2.5 r: cutoff 2R at D = 3 (paper: 25.4 ~ 2.5*10.17)

std::string walls_name(const std::vector<Wall>& w) {
  std::ostringstream s;
  for (size_t i = 0; i < w.size(); ++i) s << (i ? "@" : "") << "(" << w[i].n << "," << w[i].m << ")";
  return s.str();
}

bool is_paper_wall_set(const std::vector<std::pair<int, int>>& w) {
  std::vector<std::pair<int, int>> s = w;
  std::sort(s.begin(), s.end());
  return s == std::vector<std::pair<int, int>>{{5, 5}, {10, 10}, {15, 15}};
}

// Inputs shared by every tube: LJ carbon, graphene density, element geometry from the walls.
TubeParams from_walls_geometry(const std::vector<std::pair<int, int>>& idx, int cells) {
  if (idx.empty()) throw std::invalid_argument("tube_from_walls: need at least one wall");
  if (cells < 1) throw std::invalid_argument("tube_from_walls: cells_per_element must be >= 1");
  TubeParams p;
  for (auto [n, m] : idx) p.walls.push_back(make_wall(n, m));
  std::sort(p.walls.begin(), p.walls.end(), [](const Wall& a, const Wall& b) { return a.radius < b.radius; });
  const Wall& outer = p.walls.back();
  for (const Wall& w : p.walls) {
    // One element must be a whole number of cells of every wall, so the walls need one period.
    if (std::abs(w.period - outer.period) > 1e-9 * outer.period) {
      std::ostringstream s;
      s << "tube_from_walls: walls are not commensurate: (" << w.n << "," << w.m << ") has period " << w.period
        << " A but (" << outer.n << "," << outer.m << ") has " << outer.period
        << " A; all walls of a MWCNT element must share one translational period "
           "(e.g. all armchair (n,n): a = 2.46 A, or all zigzag (n,0): sqrt(3) a = 4.26 A)";
      throw std::invalid_argument(s.str());
    }
  }
  for (size_t i = 1; i < p.walls.size(); ++i)
    if (p.walls[i].radius - p.walls[i - 1].radius < 1e-9)
      throw std::invalid_argument("tube_from_walls: two walls with the same radius");
  p.name = walls_name(p.walls);
  p.cells_per_element = cells;
  p.atoms_per_element = 0;
  for (const Wall& w : p.walls) p.atoms_per_element += cells * w.atoms_per_cell;
  p.mass = constants::carbon_mass_amu * p.atoms_per_element;
  p.spacing = cells * outer.period;
  p.bond_radius = outer.radius;  // elastic solid cylinder of the outer wall's radius (paper)
  p.tube_radius = outer.radius;  // only the outer walls take part in the intertube vdW (paper)
  p.radius = element_radius_over_r * outer.radius;
  p.sigma = constants::lj_sigma;
  p.epsilon = constants::lj_epsilon;
  p.a_cc = constants::a_cc;
  return p;
}

}  // namespace

void finalize_tube_params(TubeParams& p) {
  // Table 1
  p.inertia = 0.4 * p.mass * p.radius * p.radius;
  p.cutoff = 2.0 * p.radius;
  // Table 2: the bond is a solid disk of radius r-bar; E follows from EI (paper), k = modulus / T.
  const double rb2 = p.bond_radius * p.bond_radius;
  p.area = pi * rb2;
  p.bend_inertia = pi * rb2 * rb2 / 4.0;
  p.polar_inertia = pi * rb2 * rb2 / 2.0;
  p.youngs = p.bending_stiffness / p.bend_inertia;
  p.kn = p.youngs / p.spacing;
  p.ks = p.shear / p.spacing;
  // Table 3: Eq. (1) constants.
  const double r = p.tube_radius, s6 = std::pow(p.sigma, 6);
  p.rho_c = 4.0 / (3.0 * std::sqrt(3.0) * p.a_cc * p.a_cc);
  p.eps_prime = (3.0 * pi * s6 / (8.0 * r * r * r)) * p.rho_c * p.rho_c * p.spacing * p.epsilon;
  p.a_const = vdw_a_constant();
  p.B = vdw_B_constant();
  p.A = 21.0 * s6 / (32.0 * std::pow(r, 6)) * p.a_const;
  // Derived: Eq. (1) minimum and the energy left at the cutoff.
  p.D0 = vdw_D0_eq1(p.A, p.B);
  p.L0 = r * (p.D0 + 2.0);
  p.V0 = vdw_energy_eq1(p, p.D0);
  p.V_cutoff = vdw_energy_eq1(p, p.cutoff / r - 2.0);
  // Stiffest bond mode (m/k or I/k per mode), in ps.
  const double t_ax = std::sqrt(p.mass / (p.kn * p.area));
  const double t_sh = std::sqrt(p.mass / (p.ks * p.area));
  const double t_bend = std::sqrt(p.inertia / (p.kn * p.bend_inertia));
  const double t_tw = std::sqrt(p.inertia / (p.ks * p.polar_inertia));
  p.dt_critical = std::min({t_ax, t_sh, t_bend, t_tw}) * constants::ps_per_sqrt_amu_A2_per_eV;
}

TubeParams tube_from_walls(const std::vector<std::pair<int, int>>& walls, int cells_per_element, ModuliSource src) {
  TubeParams p = from_walls_geometry(walls, cells_per_element);
  if (src == ModuliSource::PaperAtomistic) {
    if (!is_paper_wall_set(walls))
      throw std::invalid_argument(
          "tube_from_walls: ModuliSource::PaperAtomistic (EI = 12.0 eV*um) is "
          "only known for the (5,5)@(10,10)@(15,15) MWCNT, not " +
          p.name + "; use ModuliSource::ShellTheory");
    p.bending_stiffness = paper_EI_eV_um * constants::A_per_um;
    p.shear = constants::paper_shear_modulus_GPa * constants::eV_A3_per_GPa;
    p.moduli_source =
        "paper atomistic: EI = 12.0 eV*um (paper ref. [5]); G = 459 GPa = graphene surface "
        "shear modulus / 3.4 A inter-wall spacing";
  } else {
    double sum_r3 = 0;
    for (const Wall& w : p.walls) sum_r3 += w.radius * w.radius * w.radius;
    // Thin shells: each wall's EI = C pi r^3 with in-plane stiffness C = Y h.
    p.bending_stiffness = constants::graphene_in_plane_stiffness * pi * sum_r3;
    p.shear = constants::graphene_surface_shear / constants::interwall_spacing;
    p.moduli_source =
        "shell theory: EI = C pi sum(r_i^3), C = 345 N/m graphene in-plane stiffness; "
        "G = 156.06 N/m graphene surface shear modulus / 3.4 A (paper's recipe)";
  }
  finalize_tube_params(p);
  return p;
}

TubeParams paper_mwcnt(int cells_per_element) {
  TubeParams p = tube_from_walls({{5, 5}, {10, 10}, {15, 15}}, cells_per_element, ModuliSource::PaperAtomistic);
  p.name = "paper-mwcnt";
  // The paper states T = 5.06 A for two cells. The armchair period from a_CC = 1.42 A is
  // a = sqrt(3)*1.42 = 2.459 A, so two cells are 4.919 A; 5.06 A implies a = 2.53 A
  // (a_CC = 1.46 A). We keep the paper's 5.06 A so Tables 2-3 (k_n, k_s, eps') reproduce.
  p.spacing = paper_spacing / 2.0 * cells_per_element;
  // Paper: R = 25.4 A (2.5 r = 25.43 A, so the cutoff 2R sits at D = 2.995 ~ 3).
  p.radius = paper_element_radius;
  finalize_tube_params(p);
  return p;
}

std::vector<std::string> tube_preset_names() { return {"paper-mwcnt"}; }

TubeParams tube_preset(const std::string& name, int cells_per_element) {
  if (name == "paper-mwcnt") return paper_mwcnt(cells_per_element);
  std::string known;
  for (const auto& n : tube_preset_names()) known += (known.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown tube preset '" + name + "'; known presets: " + known);
}

}  // namespace cntdem
