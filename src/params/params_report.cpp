#include "params/params_report.hpp"

#include <cmath>
#include <cstdio>
#include <optional>
#include <sstream>

#include "params/constants.hpp"
#include "params/vdw_integrals.hpp"

namespace cntdem {
namespace {

using constants::GPa_per_eV_A3;

struct Reference {
  double value;
  const char* source;  // "paper" (printed in the paper) or "estimate" (a hand estimate from the paper's equations)
};

class Table {
 public:
  explicit Table(bool with_ref) : with_ref_(with_ref) {}
  void title(const std::string& t) {
    out_ << "\n" << t << "\n";
    header();
  }
  void row(const char* label, const char* symbol, double v, const char* unit,
           std::optional<Reference> ref = std::nullopt, const std::string& note = "") {
    std::ostringstream line;
    char buf[256];
    std::snprintf(buf, sizeof buf, "  %-36s %-8s %14.6g %-10s", label, symbol, v, unit);
    line << buf;
    if (with_ref_) {
      if (ref) {
        std::snprintf(buf, sizeof buf, " %12.6g %-6s %+8.3f%%", ref->value, ref->source,
                      100.0 * (v - ref->value) / std::abs(ref->value));
      } else {
        std::snprintf(buf, sizeof buf, " %12s %-6s %9s", "", "", "");
      }
      line << buf;
    }
    if (!note.empty()) line << "  " << note;
    std::string s = line.str();
    s.erase(s.find_last_not_of(' ') + 1);
    out_ << s << "\n";
  }
  void text(const std::string& t) { out_ << "  " << t << "\n"; }
  std::string str() const { return out_.str(); }

 private:
  void header() {
    char buf[256];
    std::snprintf(buf, sizeof buf, "  %-36s %-8s %14s %-10s", "quantity", "symbol", "value", "unit");
    out_ << buf;
    if (with_ref_) {
      std::snprintf(buf, sizeof buf, " %12s %-6s %9s", "reference", "from", "rel.diff");
      out_ << buf;
    }
    out_ << "\n";
  }
  bool with_ref_;
  std::ostringstream out_;
};

std::string fmt(const char* f, double a, double b = 0, double c = 0) {
  char buf[256];
  std::snprintf(buf, sizeof buf, f, a, b, c);
  return buf;
}

}  // namespace

std::string params_report(const TubeParams& p) {
  const bool paper = p.name == "paper-mwcnt";
  auto ref = [paper](double v, const char* src) -> std::optional<Reference> {
    if (!paper) return std::nullopt;
    return Reference{v, src};
  };
  const double r = p.tube_radius;
  Table t(paper);
  std::ostringstream head;
  head << "cntdem tube parameters: " << p.name << "\n";
  head << "  units: LAMMPS metal (A, eV, ps, amu); 1 eV/A^3 = " << GPa_per_eV_A3 << " GPa\n";
  head << "  walls (inner to outer):\n";
  for (const Wall& w : p.walls)
    head << "    (" << w.n << "," << w.m << ")" << fmt("  radius %.5f A, period %.5f A, ", w.radius, w.period)
         << w.atoms_per_cell << " atoms/cell\n";
  head << "  cells per element: " << p.cells_per_element << "\n";
  head << "  moduli: " << p.moduli_source << "\n";
  if (paper)
    head << "  reference column: 'paper' = printed in the paper (Tables 1-3, Sec. 3); "
            "'estimate' = a hand estimate from the paper's equations, to two figures\n";

  t.title("Table 1 - distinct element");
  t.row("mass", "m", p.mass, "amu", ref(2880, "paper"),
        paper ? fmt("240 atoms x 12 amu; natural C (12.011) would give %.1f", 240 * constants::carbon_mass_natural_amu)
              : "");
  t.row("radius (half the vdW cutoff)", "R", p.radius, "A", ref(25.4, "paper"),
        fmt("= %.4f r (cutoff 2R at D = %.4f)", p.radius / r, p.cutoff / r - 2.0));
  t.row("moment of inertia (2/5) m R^2", "I", p.inertia, "amu A^2");
  t.row("atoms per element", "N_a", p.atoms_per_element, "", ref(240, "paper"));

  const double T_chiral = p.cells_per_element * p.walls.back().period;
  t.title("Table 2 - parallel bond");
  std::string t_note = "= cells x wall period (chirality)";
  if (std::abs(p.spacing - T_chiral) > 1e-9) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "chirality gives %d x %.4f = %.4f A; the paper's value is kept (implies a = %.4f A, "
                  "a_CC = %.4f A)",
                  p.cells_per_element, p.walls.back().period, T_chiral, p.spacing / p.cells_per_element,
                  p.spacing / p.cells_per_element / std::sqrt(3.0));
    t_note = buf;
  }
  t.row("element spacing = bond length", "T", p.spacing, "A", ref(5.06, "paper"), t_note);
  t.row("bond radius (outer wall)", "r_bar", p.bond_radius, "A", ref(10.17, "paper"));
  t.row("normal stiffness E/T", "k_n", p.kn, "eV/A^4", ref(2.81, "paper"),
        paper ? fmt("E/T with E = %.4f TPa from EI; the printed 2.81 is not E/T of the printed "
                    "2.29 TPa / 5.06 A (= %.4f): rounding or other inputs in the paper",
                    p.youngs * GPa_per_eV_A3 / 1e3, 2290.0 / GPa_per_eV_A3 / 5.06)
              : "");
  t.row("shear stiffness G/T", "k_s", p.ks, "eV/A^4", ref(0.57, "paper"),
        paper ? "printed value is 2-digit rounding" : "");
  t.row("bond area pi r^2", "A_b", p.area, "A^2");
  t.row("bending inertia pi r^4/4", "I_b", p.bend_inertia, "A^4");
  t.row("polar inertia pi r^4/2", "J", p.polar_inertia, "A^4");
  t.row("bending stiffness", "EI", p.bending_stiffness, "eV A");
  t.row("bending stiffness", "EI", p.bending_stiffness / constants::A_per_um, "eV um", ref(12.0, "paper"));
  t.row("Young's modulus EI/I_b", "E", p.youngs, "eV/A^3");
  t.row("Young's modulus", "E", p.youngs * GPa_per_eV_A3 / 1e3, "TPa", ref(2.29, "paper"));
  t.row("shear modulus", "G", p.shear, "eV/A^3");
  t.row("shear modulus", "G", p.shear * GPa_per_eV_A3, "GPa", ref(459, "paper"));

  t.title("Table 3 - van der Waals contact, Eq. (1): V = 4 eps' [A/D^9.5 - B/D^3.5], D = L/r - 2");
  t.row("energy scale", "eps'", p.eps_prime * 1e3, "meV", ref(10.77, "paper"));
  t.row("repulsion constant 21s^6 a/(32r^6)", "A", p.A, "", ref(9.15e-4, "paper"));
  t.row("attraction constant (Appendix)", "B", p.B, "", ref(1.31, "paper"), "plane integral by quadrature (= 5 pi/12)");
  t.row("repulsion integral (Appendix)", "a", p.a_const, "", ref(0.47, "paper"),
        "plane integral by quadrature; paper prints ~0.47");
  t.row("tube radius in D", "r", r, "A");
  t.row("LJ length", "sigma", p.sigma, "A");
  t.row("LJ well depth", "eps", p.epsilon * 1e3, "meV");
  t.row("C-C bond length", "a_CC", p.a_cc, "A");
  t.row("graphene areal density", "rho_c", p.rho_c, "1/A^2");

  t.title("Derived");
  t.row("vdW cutoff 2R", "L_c", p.cutoff, "A");
  t.row("D at the cutoff", "D_c", p.cutoff / r - 2.0, "");
  t.row("equilibrium D (dV/dD = 0)", "D0", p.D0, "", ref(0.352, "estimate"));
  t.row("equilibrium centre distance", "L0", p.L0, "A", ref(23.9, "estimate"));
  t.row("equilibrium wall gap L0 - 2r", "g0", p.L0 - 2 * r, "A", ref(3.6, "estimate"));
  t.row("well depth V(D0), per element pair", "V0", p.V0, "eV", ref(-1.38, "estimate"));
  t.row("energy at the cutoff", "V_c", p.V_cutoff * 1e3, "meV", ref(-1.2, "estimate"),
        "jump when a pair leaves the cutoff (untapered)");
  const double tu = constants::ps_per_sqrt_amu_A2_per_eV * constants::fs_per_ps;
  t.row("sqrt(m/(k_n A_b))  axial", "t_ax", std::sqrt(p.mass / (p.kn * p.area)) * tu, "fs");
  t.row("sqrt(m/(k_s A_b))  shear", "t_sh", std::sqrt(p.mass / (p.ks * p.area)) * tu, "fs");
  t.row("sqrt(I/(k_n I_b))  bending", "t_bend", std::sqrt(p.inertia / (p.kn * p.bend_inertia)) * tu, "fs");
  t.row("sqrt(I/(k_s J))    twist", "t_tw", std::sqrt(p.inertia / (p.ks * p.polar_inertia)) * tu, "fs");
  t.row("critical time step (min of above)", "dt_c", p.dt_critical * constants::fs_per_ps, "fs", ref(18, "estimate"));

  // Accuracy of Eq. (1) against Eq. (2) by numerical integration at the equilibrium.
  Eq2Options inf;
  Eq2Options seg;
  seg.x_range = Eq2XRange::Segment;
  const Eq2Result e_inf = vdw_eq2(p, p.L0, inf), e_seg = vdw_eq2(p, p.L0, seg);
  t.title("Eq. (1) vs Eq. (2) (numerical surface integral) at D0");
  t.row("Eq. (2), x over the whole line", "V2(D0)", e_inf.value, "eV", std::nullopt,
        fmt("Eq.(1)/Eq.(2) - 1 = %+.2f%% (small-angle Taylor error, O(D))", 100 * (p.V0 / e_inf.value - 1)));
  const double gap = p.L0 - 2 * r;
  t.row("Eq. (2), x in [-T/2, T/2] as printed", "V2s(D0)", e_seg.value, "eV", std::nullopt,
        fmt("Eq.(1)/Eq.(2) - 1 = %+.1f%% ", 100 * (p.V0 / e_seg.value - 1)) +
            (gap > 0.5 * p.spacing
                 ? fmt("(gap %.2f A > T/2 = %.2f A: t/T not small, attraction cut off)", gap, 0.5 * p.spacing)
                 : fmt("(gap %.2f A, T/2 = %.2f A: finite-x O(t/T) terms)", gap, 0.5 * p.spacing)));
  return head.str() + t.str();
}

}  // namespace cntdem
