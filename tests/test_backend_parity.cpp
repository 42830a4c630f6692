// Backend parity: the same scene (bonds + vdW contacts between parallel and
// crossing tubes, random velocities and spins, local damping) on every
// backend compiled in, compared with Serial.
//  - Force evaluations at step 0 (vdW only: bonds are formed stress-free) and
//    at steps 1 and 10 (every bond loaded by the motion since) agree to a
//    relative 1e-12 of the largest component: each backend evaluates the same
//    formulas (per-element gathers, no atomics), so they can differ only by the
//    rounding of contracted multiply-adds (nvcc emits FMA), of the device's
//    sin/cos/sqrt and of a GPU's lanes splitting a neighbour row's sum in a
//    fixed tree (kernels/row_policy.hpp), ~1e-16 relative per operation.
//  - After 1000 steps, the energies (bond, vdW, kinetic, total) agree to a
//    bound the test derives from the scene itself: a nonlinear many-body run
//    amplifies any difference, the kinetic energy of a damped run most. On
//    Serial the test measures that amplification with two "shadow" runs whose
//    initial velocities or spins differ by one part in 1e15 (a round-off-sized
//    kick). A backend whose every step differs by round-off receives 1000 such
//    kicks; if their effect grows with the time left (growth, not decay, is
//    what makes the bound large), the sum is at most 1000 x the effect of one
//    kick given at step 0. Bound per energy: 1000 x shadow + 1e-13 (the
//    reductions sum in a backend-dependent order: OpenMP and Serial differ by
//    ~1e-16 in the energies with bitwise equal positions). The bound must stay
//    below 1e-6, or the scene would be too chaotic for the comparison to mean
//    anything.
// Serial and OpenMP are bitwise identical (fixed-order sums), checked in
// test_reference; here every backend reports its measured differences.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

const char* kParityScene =
    "[scene]\nname = \"parity\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 80\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 80\ncenter = [\"13 A\", \"24.2 A\", \"0 A\"]\n"
    "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 60\ncenter = [\"40 A\", \"12 A\", \"23.6 A\"]\n"
    "direction = [0.766, 0.643, 0.0]\n"
    "[damping]\nlocal_alpha = 0.3\n"
    "[[stage]]\nsteps = 1000\n";

struct Snapshot {
  Thermo thermo;
  HostState state;
};

struct ParityRun {
  std::vector<Snapshot> early;  // force evaluations at steps 0, 1, 10
  Snapshot final;               // after 1000 steps
};

HostSystem parity_system(const Scene& sc, double velocity_scale = 1.0, double spin_scale = 1.0) {
  HostSystem h = build_system(sc);
  std::mt19937 rng(31);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng) * velocity_scale;   // A/ps
  for (auto& w : h.omega) w = 0.03 * nd(rng) * spin_scale;  // rad/ps
  return h;
}

template <class E>
ParityRun run_parity(const Scene& sc, const HostSystem& h) {
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  ParityRun r;
  for (long k = 0; k < 1000; ++k) {
    if (k == 0 || k == 1 || k == 10) {
      sim.compute_forces();
      r.early.push_back({sim.thermo(), sim.download()});
    }
    sim.step();
  }
  sim.compute_forces();
  r.final = {sim.thermo(), sim.download()};
  return r;
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}
// Largest component difference over the largest reference component.
double relative_difference(const std::vector<double>& ref, const std::vector<double>& got) {
  double d = 0;
  for (std::size_t k = 0; k < ref.size(); ++k) d = std::max(d, std::fabs(got[k] - ref[k]));
  const double scale = max_abs(ref);
  return scale > 0 ? d / scale : d;
}
struct EnergyDiff {
  double e[4];  // bond, vdW, kinetic, total
};
const char* kEnergyNames[4] = {"E_bond", "E_vdw", "E_kin", "E_total"};
EnergyDiff energy_difference(const Thermo& a, const Thermo& b) {
  auto rel = [](double x, double y) { return std::fabs(x - y) / std::max(std::fabs(x), 1e-300); };
  return {{rel(a.energy("bond"), b.energy("bond")), rel(a.energy("vdw"), b.energy("vdw")),
           rel(a.kinetic(), b.kinetic()), rel(a.total(), b.total())}};
}

// Serial reference and its shadow, computed once for all backends.
const ParityRun& serial_reference() {
  static const Scene sc = parse_paper_scene(kParityScene, "parity");
  static const HostSystem h = parity_system(sc);
  static const ParityRun r = run_parity<Kokkos::Serial>(sc, h);
  return r;
}
// The larger effect of the two round-off-sized kicks, per energy.
const EnergyDiff& shadow_difference() {
  static const EnergyDiff d = [] {
    const Scene sc = parse_paper_scene(kParityScene, "parity");
    const ParityRun a = run_parity<Kokkos::Serial>(sc, parity_system(sc, 1.0 + 1e-15, 1.0));
    const ParityRun b = run_parity<Kokkos::Serial>(sc, parity_system(sc, 1.0, 1.0 + 1e-15));
    const EnergyDiff da = energy_difference(serial_reference().final.thermo, a.final.thermo);
    const EnergyDiff db = energy_difference(serial_reference().final.thermo, b.final.thermo);
    EnergyDiff m;
    for (int k = 0; k < 4; ++k) m.e[k] = std::max(da.e[k], db.e[k]);
    return m;
  }();
  return d;
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(BackendParityWithSerial);

TYPED_TEST(BackendParityWithSerial, ForcesTorquesAndEnergiesAfter1000Steps) {
  const Scene sc = parse_paper_scene(kParityScene, "parity");
  const HostSystem h = parity_system(sc);
  const ParityRun& ref = serial_reference();
  const ParityRun got = run_parity<TypeParam>(sc, h);
  const std::string name = TypeParam::name();

  // the scene really has vdW contacts at step 0 and loaded bonds by step 1
  ASSERT_LT(ref.early[0].thermo.energy("vdw"), -10.0);
  ASSERT_GT(ref.early[1].thermo.energy("bond"), 0.0);
  ASSERT_GT(max_abs(ref.early[1].state.torque), 0.0);

  const int steps[3] = {0, 1, 10};
  for (int k = 0; k < 3; ++k) {
    const double df = relative_difference(ref.early[k].state.force, got.early[k].state.force);
    const double dt = relative_difference(ref.early[k].state.torque, got.early[k].state.torque);
    std::printf("[ parity   ] %s vs Serial, step %2d: force %.3e, torque %.3e (relative to the largest component)\n",
                name.c_str(), steps[k], df, dt);
    EXPECT_LE(df, 1e-12) << "forces at step " << steps[k];
    EXPECT_LE(dt, 1e-12) << "torques at step " << steps[k];
  }

  const EnergyDiff d = energy_difference(ref.final.thermo, got.final.thermo);
  const EnergyDiff s = shadow_difference();
  const Thermo& e = ref.final.thermo;
  std::printf("[ parity   ] Serial after 1000 steps: E_bond %.6e, E_vdw %.6e, E_kin %.6e, E_total %.6e eV\n",
              e.energy("bond"), e.energy("vdw"), e.kinetic(), e.total());
  for (int k = 0; k < 4; ++k) {
    const double bound = 1000.0 * s.e[k] + 1e-13;
    std::printf("[ parity   ] %s vs Serial after 1000 steps: %-7s %.3e relative (shadow %.3e, bound %.3e)\n",
                name.c_str(), kEnergyNames[k], d.e[k], s.e[k], bound);
    EXPECT_LE(d.e[k], bound) << kEnergyNames[k] << " after 1000 steps";
    EXPECT_LT(bound, 1e-6) << "the scene amplifies round-off too much for " << kEnergyNames[k] << " to be compared";
  }
  std::printf("[ parity   ] %s positions after 1000 steps: %.3e relative to the largest; bitwise identical: %s\n",
              name.c_str(), relative_difference(ref.final.state.x, got.final.state.x),
              ref.final.state.x == got.final.state.x ? "yes" : "no");
}
