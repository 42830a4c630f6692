// The `nearest` vdW pair rule on Views: forces are -grad E by central finite
// differences away from pair-switching points, Newton's third law holds, and
// two aligned parallel tubes get exactly one Eq. (1) pair energy per element.
#include <gtest/gtest.h>

#include <cmath>

#include "backend_harness.hpp"
#include "params/tube_params.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

std::string two_tubes(double distance_A, double angle_deg, double shift_A) {
  const double a = angle_deg * M_PI / 180;
  return "[scene]\nname = \"pair\"\neffects = [\"vdw\"]\n"
         "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 30\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 30\n"
         "center = [\"" + std::to_string(shift_A) + " A\", \"" + std::to_string(distance_A) + " A\", \"0 A\"]\n"
         "direction = [" + std::to_string(std::cos(a)) + ", 0.0, " + std::to_string(std::sin(a)) + "]\n"
         "[[stage]]\nsteps = 1\n";
}

template <class E>
void set_positions(Simulation<E>& sim, const std::vector<double>& x) {
  auto m = Kokkos::create_mirror_view(sim.state().x);
  for (std::size_t i = 0; i < m.extent(0); ++i)
    for (int c = 0; c < 3; ++c) m(i, c) = x[3 * i + c];
  Kokkos::deep_copy(sim.state().x, m);
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(VdwNearestRule);

TYPED_TEST(VdwNearestRule, AlignedTubesOnePairPerElement) {
  using E = TypeParam;
  const double L = 25.0;
  const Scene sc = parse_scene(two_tubes(L, 0, 0), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  double V, g;
  make_vdw_law(paper_mwcnt(), 0.25).pair(L * L, V, g);
  EXPECT_NEAR(sim.thermo().vdw_energy, 30 * V, 1e-12 * std::fabs(30 * V));
}

TYPED_TEST(VdwNearestRule, ForcesAreMinusGradientAndBalance) {
  using E = TypeParam;
  // crossing tubes at 35 degrees, offset so no pair sits at a switching tie
  const Scene sc = parse_scene(two_tubes(24.3, 35, 1.37), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  const HostState s0 = sim.download();
  double fsum[3] = {0, 0, 0}, fmax = 0;
  for (int i = 0; i < h.n; ++i) {
    for (int c = 0; c < 3; ++c) fsum[c] += s0.force[3 * i + c];
    fmax = std::max(fmax, std::hypot(std::hypot(s0.force[3 * i], s0.force[3 * i + 1]), s0.force[3 * i + 2]));
  }
  ASSERT_GT(fmax, 1e-3);
  for (int c = 0; c < 3; ++c) EXPECT_LT(std::fabs(fsum[c]), 1e-12 * fmax * h.n);

  // finite differences need a fresh evaluation per displaced configuration
  auto energy_at = [&](const std::vector<double>& x) {
    Simulation<E> probe(sc, h);
    set_positions(probe, x);
    probe.compute_forces();
    return probe.thermo().vdw_energy;
  };
  int checked = 0;
  for (int i = 0; i < h.n; i += 7) {
    for (int c = 0; c < 3; ++c) {
      const double f = s0.force[3 * i + c];
      std::vector<double> xp = h.x, xm = h.x;
      const double d = 1e-5;
      xp[3 * i + c] += d;
      xm[3 * i + c] -= d;
      const double fd = -(energy_at(xp) - energy_at(xm)) / (2 * d);
      EXPECT_NEAR(f, fd, 1e-6 * fmax) << "element " << i << " component " << c;
      ++checked;
    }
  }
  EXPECT_GE(checked, 24);
}
