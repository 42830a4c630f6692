// A bonded chain behaves as the elastic beam it represents (k_n = E/T,
// k_s = G/T): static axial stretch, cantilever tip deflection and torsion
// within 2% of beam theory after damped relaxation under a constant load.
#include <gtest/gtest.h>

#include <cmath>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "params/tube_params.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

// A 41-element tube clamped at element 0 with `load` on the last element.
std::string beam_scene(const std::string& load_type, const std::string& value) {
  return cntdem::testing::straight_tube_toml(41, "\"bonds\", \"local_damping\"",
                                             "[[group]]\nname = \"clamp\"\ntube = \"t\"\nelements = [0, 0]\n"
                                             "[[group]]\nname = \"tip\"\ntube = \"t\"\nelements = [-1, -1]\n"
                                             "[[stage]]\nname = \"load\"\nsteps = 200000\nmin_steps = 2000\n"
                                             "until_max_force = \"1e-7 eV/A\"\n"
                                             "  [[stage.action]]\n  type = \"fix\"\n  group = \"clamp\"\n"
                                             "  [[stage.action]]\n  type = \"" +
                                                 load_type +
                                                 "\"\n  group = \"tip\"\n"
                                                 "  value = " +
                                                 value + "\n");
}

template <class E>
HostState relax(const Scene& sc, const HostSystem& h) {
  Simulation<E> sim(sc, h);
  cntdem::testing::run_stages(sim);
  EXPECT_LT(sim.thermo().residual(), 1e-6) << "not converged";
  return sim.download();
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(BeamTheory);

TYPED_TEST(BeamTheory, AxialStretch) {
  const double F = 10.0;  // eV/A
  const Scene sc = parse_paper_scene(beam_scene("force", "[\"10 eV/A\", \"0 eV/A\", \"0 eV/A\"]"), "test");
  const HostSystem h = build_system(sc);
  const HostState s = relax<TypeParam>(sc, h);
  const TubeParams p = paper_mwcnt();
  const double L = 40 * p.spacing;
  const double expected = F * L / (p.youngs * p.area);  // F L / (E A)
  const double got = s.x[3 * 40] - h.x[3 * 40];
  EXPECT_NEAR(got, expected, 0.02 * expected);
}

TYPED_TEST(BeamTheory, CantileverTipDeflection) {
  const double F = 0.05;  // eV/A, deflection ~1% of the length
  const Scene sc = parse_paper_scene(beam_scene("force", "[\"0 eV/A\", \"0.05 eV/A\", \"0 eV/A\"]"), "test");
  const HostSystem h = build_system(sc);
  const HostState s = relax<TypeParam>(sc, h);
  const TubeParams p = paper_mwcnt();
  const double L = 40 * p.spacing;
  const double euler_bernoulli = F * L * L * L / (3 * p.youngs * p.bend_inertia);
  const double timoshenko = euler_bernoulli + F * L / (p.shear * p.area);  // + shear deflection
  const double got = s.x[3 * 40 + 1] - h.x[3 * 40 + 1];
  EXPECT_NEAR(got, euler_bernoulli, 0.02 * euler_bernoulli);
  // the chain has shear springs, so it should match Timoshenko even closer
  EXPECT_NEAR(got, timoshenko, 0.005 * timoshenko);
}

TYPED_TEST(BeamTheory, Torsion) {
  const double M = 10.0;  // eV
  const Scene sc = parse_paper_scene(beam_scene("moment", "[\"10 eV\", \"0 eV\", \"0 eV\"]"), "test");
  const HostSystem h = build_system(sc);
  const HostState s = relax<TypeParam>(sc, h);
  const TubeParams p = paper_mwcnt();
  const double L = 40 * p.spacing;
  const double expected = M * L / (p.shear * p.polar_inertia);  // M L / (G J)
  // twist of the tip element about the tube axis x from its quaternion
  const double* q = &s.q[4 * 40];
  const double got = 2 * std::atan2(q[1], q[0]);
  EXPECT_NEAR(got, expected, 0.02 * expected);
}
