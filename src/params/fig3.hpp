// Data of the paper's Fig. 3(b): vdW energy V(D) of two parallel tube segments, Eq. (2) by
// numerical integration vs the approximate Eq. (1), for three tube radii (the (5,5), (10,10)
// and (15,15) wall radii) with the paper tube's T, sigma, eps and rho_c.
#pragma once

#include <string>
#include <vector>

namespace cntdem {

struct Fig3Row {
  double r = 0, D = 0, L = 0;  // A, -, A
  double V_eq1 = 0;            // eV, Eq. (1)
  double V_eq2 = 0;            // eV, Eq. (2), x over the whole line (the reference; see vdw_integrals.hpp)
  double rel_err = 0;          // (V_eq1 - V_eq2) / |V_eq2|
  double V_eq2_segment = 0;    // eV, Eq. (2) with x in [-T/2, T/2] as printed
  double rel_err_segment = 0;  // (V_eq1 - V_eq2_segment) / |V_eq2_segment|
  double err_over_depth = 0;   // (V_eq1 - V_eq2) / |min V_eq2| (finite where V_eq2 crosses zero)
};

std::vector<double> fig3_D_grid();  // 60 points in [0.2, 3], geometric (denser at small D)
std::vector<double> fig3_radii();   // (5,5), (10,10), (15,15) wall radii, A
std::vector<Fig3Row> fig3_data();   // radii x grid, about 0.1 s

// CSV with header: r,D,L,V_eq1,V_eq2,rel_err,V_eq2_segment,rel_err_segment,err_over_depth
void write_fig3_csv(const std::string& path);

}  // namespace cntdem
