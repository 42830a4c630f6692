#include "params/fig3.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>

#include "params/chirality.hpp"
#include "params/tube_params.hpp"
#include "params/vdw_integrals.hpp"

namespace cntdem {

std::vector<double> fig3_D_grid() {
  // Geometric in D (constant dD/D = 4.6%): the well of a tube of radius r sits at D0 ~ gap/r
  // and is ~D0 wide, so every radius gets the same resolution near its minimum
  // (D0 = 0.35, 0.53, 1.06 for r = 10.17, 6.78, 3.39 A).
  constexpr int n = 60;
  constexpr double D_min = 0.2, D_max = 3.0;  // D = 3: the paper tube's cutoff 2R
  std::vector<double> D;
  for (int i = 0; i < n; ++i) D.push_back(D_min * std::pow(D_max / D_min, i / double(n - 1)));
  return D;
}

std::vector<double> fig3_radii() {
  return {make_wall(5, 5).radius, make_wall(10, 10).radius, make_wall(15, 15).radius};
}

std::vector<Fig3Row> fig3_data() {
  const TubeParams base = paper_mwcnt();
  std::vector<Fig3Row> rows;
  Eq2Options seg;
  seg.x_range = Eq2XRange::Segment;
  for (double r : fig3_radii()) {
    TubeParams p = base;  // same T, sigma, eps, rho_c; eps' and A follow r
    p.tube_radius = r;
    finalize_tube_params(p);
    const size_t first = rows.size();
    double depth = 0;
    for (double D : fig3_D_grid()) {
      Fig3Row row;
      row.r = r;
      row.D = D;
      row.L = r * (D + 2.0);
      row.V_eq1 = vdw_energy_eq1(p, D);
      const Eq2Result e = vdw_eq2(p, row.L), s = vdw_eq2(p, row.L, seg);
      if (!e.converged || !s.converged) throw std::runtime_error("fig3_data: Eq. (2) quadrature did not converge");
      row.V_eq2 = e.value;
      row.V_eq2_segment = s.value;
      row.rel_err = (row.V_eq1 - row.V_eq2) / std::abs(row.V_eq2);
      row.rel_err_segment = (row.V_eq1 - row.V_eq2_segment) / std::abs(row.V_eq2_segment);
      depth = std::min(depth, row.V_eq2);
      rows.push_back(row);
    }
    for (size_t i = first; i < rows.size(); ++i)
      rows[i].err_over_depth = (rows[i].V_eq1 - rows[i].V_eq2) / std::abs(depth);
  }
  return rows;
}

void write_fig3_csv(const std::string& path) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("write_fig3_csv: cannot open " + path);
  f << "r,D,L,V_eq1,V_eq2,rel_err,V_eq2_segment,rel_err_segment,err_over_depth\n";
  char buf[512];
  for (const Fig3Row& w : fig3_data()) {
    std::snprintf(buf, sizeof buf, "%.6f,%.6f,%.6f,%.10g,%.10g,%.6g,%.10g,%.6g,%.6g\n", w.r, w.D, w.L, w.V_eq1, w.V_eq2,
                  w.rel_err, w.V_eq2_segment, w.rel_err_segment, w.err_over_depth);
    f << buf;
  }
  if (!f) throw std::runtime_error("write_fig3_csv: write failed for " + path);
}

}  // namespace cntdem
