// Stability case 6: tubes created crossing through each other (D <= 0) and
// tubes thrown at each other at 10x the thermal speed give finite forces,
// separate, and never produce NaN or inf. Below D_switch = 0.25 Eq. (1)
// continues with the force it has there, so the repulsion is large but
// finite and bounded at any distance, including coincident centres.
#include <gtest/gtest.h>

#include <cmath>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

constexpr double kBoltzmann_eV_K = 8.617333262e-5;  // CODATA 2018 (exact)

// 1-D thermal speed sqrt(kB T / m) of an element, A/ps.
double thermal_speed(double mass_amu, double T) { return std::sqrt(kBoltzmann_eV_K * T / mass_amu * kAccel); }

std::string two_tubes(const std::string& b_center, const std::string& b_direction, const std::string& damping = "") {
  return "[scene]\nname = \"case6\"\neffects = [\"bonds\", \"vdw\"" +
         std::string(damping.empty() ? "" : ", \"local_damping\"") +
         "]\n[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 21\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 21\ncenter = " +
         b_center + "\ndirection = " + b_direction + "\n" + damping + "[[stage]]\nsteps = 1000000\n";
}

// Smallest centre distance between an element of tube a and one of tube b.
double min_gap(const HostState& s, int n) {
  double m2 = 1e300;
  for (int i = 0; i < n; ++i)
    for (int j = n; j < 2 * n; ++j) {
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += (s.x[3 * i + c] - s.x[3 * j + c]) * (s.x[3 * i + c] - s.x[3 * j + c]);
      m2 = std::min(m2, d2);
    }
  return std::sqrt(m2);
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

// Mean z velocity of tube b minus that of tube a.
double relative_vz(const HostState& s, int n) {
  double a = 0, b = 0;
  for (int i = 0; i < n; ++i) a += s.v[3 * i + 2];
  for (int j = n; j < 2 * n; ++j) b += s.v[3 * j + 2];
  return (b - a) / n;
}

struct Track {
  double min_gap = 1e300, max_force = 0;
  long steps = 0;
  bool finite = true;
};

// Runs up to `steps` steps, checking the state every `every` steps; stops
// early once `done(state)` holds at a check.
template <class E, class Done>
Track run(Simulation<E>& sim, int n, long steps, long every, Done done) {
  Track t;
  sim.begin_stage(sim.scene().stages[0]);
  for (long k = 0; k < steps; ++k) {
    sim.compute_forces();
    if (k % every == 0) {
      if (first_non_finite(sim.state()) >= 0) {
        t.finite = false;
        return t;
      }
      const HostState s = sim.download();
      t.min_gap = std::min(t.min_gap, min_gap(s, n));
      t.max_force = std::max(t.max_force, max_abs(s.force));
      t.steps = k;
      if (done(sim, s)) break;
    }
    sim.advance();
  }
  sim.compute_forces();
  t.finite = t.finite && first_non_finite(sim.state()) < 0;
  return t;
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(Interpenetration);

// Tubes created crossing at right angles with their axes 5 A apart: the
// crossing elements start at D = 5/10.17 - 2 = -1.51, deep inside each other.
// Relaxed with PFC local damping (how a scene with created overlaps is
// settled), they are pushed out of each other into adhesive contact.
TYPED_TEST(Interpenetration, CrossingTubesArePushedApartWithFiniteForces) {
  const Scene sc = parse_paper_scene(
      two_tubes("[\"0 A\", \"0 A\", \"5 A\"]", "[0.0, 1.0, 0.0]", "[damping]\nlocal_alpha = 0.7\n"), "crossing");
  const HostSystem h = build_system(sc);
  const double r = h.types[0].tube_radius;
  Simulation<TypeParam> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  sim.compute_forces();
  const HostState s0 = sim.download();
  ASSERT_LT(min_gap(s0, 21) / r - 2.0, -1.4);  // really interpenetrating
  ASSERT_LT(first_non_finite(sim.state()), 0);
  // each pair pushes with at most the force at D_switch; an element has a
  // few pairs (one per adjacent run of the other tube, as partner and as chosen)
  const VdwEq1 law = make_vdw_law(h.types[0], sc.vdw.core_switch_D);
  const double f_core = std::fabs(law.dV_sw) / r;
  EXPECT_GT(max_abs(s0.force), 0.5 * f_core);
  EXPECT_LE(max_abs(s0.force), 4.0 * f_core);

  // until out of the core and in adhesive contact (checked every 20 steps)
  const Track t = run(sim, 21, 3000, 20, [&](auto& sm, const HostState& s) {
    return min_gap(s, 21) / r - 2.0 > 0.25 && sm.thermo().energy("vdw") < 0.0 && max_abs(s.v) < 0.5;
  });
  ASSERT_TRUE(t.finite) << "NaN or inf";
  EXPECT_LE(t.max_force, 4.0 * f_core);
  const HostState s = sim.download();
  const double D_end = min_gap(s, 21) / r - 2.0;
  EXPECT_GT(D_end, 0.25) << "still overlapping";  // out of the core
  EXPECT_LT(sim.thermo().energy("vdw"), 0.0);     // and held in adhesive contact
  std::printf(
      "crossing, damped: start D = %.3f, max |F| = %.3g eV/A (core %.3g per pair), after %ld steps D = %.3f, "
      "E_vdw %.3f eV\n",
      min_gap(s0, 21) / r - 2.0, t.max_force, f_core, t.steps, D_end, sim.thermo().energy("vdw"));
}

// The same crossing undamped, at three depths: the overlap energy (bounded
// by the constant-force core) throws the tubes apart; they must leave each
// other's range finite.
TYPED_TEST(Interpenetration, UndampedCrossingSeparatesFinite) {
  for (const char* z : {"5 A", "10 A", "18 A"}) {
    const Scene sc =
        parse_paper_scene(two_tubes(std::string("[\"0 A\", \"0 A\", \"") + z + "\"]", "[0.0, 1.0, 0.0]"), z);
    const HostSystem h = build_system(sc);
    const double cutoff = h.types[0].cutoff;
    Simulation<TypeParam> sim(sc, h);
    sim.begin_stage(sc.stages[0]);
    double gap = 0, e0 = 0;
    long k = 0;
    for (; k < 3000 && gap < cutoff; ++k) {
      sim.compute_forces();
      ASSERT_LT(first_non_finite(sim.state()), 0) << z << ": non-finite at step " << k;
      if (k == 0) e0 = sim.thermo().total();
      if (k % 5 == 0) gap = min_gap(sim.download(), 21);
      sim.advance();
    }
    EXPECT_GE(gap, cutoff) << z << ": did not separate in " << k << " steps";
    const double e1 = sim.thermo().total();
    std::printf("crossing at z = %s, undamped: separated beyond the cutoff after %ld steps, E %.4g -> %.4g eV\n", z, k,
                e0, e1);
  }
}

// Coincident centres: the pair direction is undefined; the law gives zero
// force for that pair, never NaN (by symmetry these tubes cannot separate
// along z, so only finiteness is asserted).
TYPED_TEST(Interpenetration, CoincidentCentresGiveFiniteForces) {
  const Scene sc = parse_paper_scene(two_tubes("[\"0 A\", \"0 A\", \"0 A\"]", "[0.0, 1.0, 0.0]"), "coincident");
  const HostSystem h = build_system(sc);
  Simulation<TypeParam> sim(sc, h);
  const Track t = run(sim, 21, 500, 10, [](auto&, const HostState&) { return false; });
  EXPECT_TRUE(t.finite);
  EXPECT_GT(t.max_force, 0.0);
}

// Head-on impacts at 10x the 300 K thermal speed (each tube; 20x relative):
// (a) crossed tubes, the whole momentum of tube b taken by the crossing
// contact; (b) parallel tubes side by side; and (c) crossed at 100x, which
// drives the contact below D_switch into the core continuation. The tubes
// must rebound without passing through each other (D stays > -1: the centres
// never come closer than r) and without NaN or inf.
TYPED_TEST(Interpenetration, HeadOnImpactAtTenTimesThermalSpeed) {
  struct Case {
    const char* name;
    const char* direction;
    double times_thermal;
  } cases[] = {{"crossed", "[0.0, 1.0, 0.0]", 10},
               {"parallel", "[1.0, 0.0, 0.0]", 10},
               {"crossed-fast", "[0.0, 1.0, 0.0]", 100}};
  for (const Case& c : cases) {
    const Scene sc = parse_paper_scene(two_tubes("[\"0 A\", \"0 A\", \"60 A\"]", c.direction), c.name);
    HostSystem h = build_system(sc);
    const double r = h.types[0].tube_radius, cutoff = h.types[0].cutoff;
    const double v = c.times_thermal * thermal_speed(h.types[0].mass, 300.0);
    if (c.times_thermal == 10) ASSERT_NEAR(v, 2.943, 0.01);  // A/ps (294 m/s)
    for (int i = 0; i < 21; ++i) h.v[3 * i + 2] = +v;        // a moves up
    for (int j = 21; j < 42; ++j) h.v[3 * j + 2] = -v;       // b moves down
    Simulation<TypeParam> sim(sc, h);
    sim.begin_stage(sc.stages[0]);
    double gap_min = 1e300, fmax = 0, gap = 60;
    bool contact = false;
    long k = 0;
    // until the tubes have met and left each other's range again
    for (; k < 20000 && !(contact && gap > cutoff); ++k) {
      sim.compute_forces();
      ASSERT_LT(first_non_finite(sim.state()), 0) << c.name << ": non-finite at step " << k;
      if (k % 5 == 0) {
        const HostState s = sim.download();
        gap = min_gap(s, 21);
        gap_min = std::min(gap_min, gap);
        fmax = std::max(fmax, max_abs(s.force));
        contact = contact || gap < r * (2 + h.types[0].D0);
      }
      sim.advance();
    }
    const double D_min = gap_min / r - 2.0;
    EXPECT_TRUE(contact) << c.name;
    EXPECT_GT(gap, cutoff) << c.name << ": no rebound within " << k << " steps";
    EXPECT_GT(D_min, -1.0) << c.name << ": the tubes passed through each other";
    const HostState s = sim.download();
    EXPECT_GT(relative_vz(s, 21), 0.0) << c.name << ": not moving apart";
    if (c.times_thermal > 10) EXPECT_LT(D_min, sc.vdw.core_switch_D) << "the fast impact should reach the core";
    std::printf(
        "%s impact at %.3f A/ps each: min D = %.3f (core below %.2f), max |F| = %.3g eV/A, rebound after %ld steps, "
        "relative v_z %.3f A/ps\n",
        c.name, v, D_min, sc.vdw.core_switch_D, fmax, k, relative_vz(s, 21));
  }
}
