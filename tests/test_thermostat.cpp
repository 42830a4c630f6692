// The Langevin thermostat (kernels/langevin.hpp), on every backend:
//  - a thermalised chain (total bonds, the default with a bath; 300 K) has translational and
//    rotational kinetic temperatures within 1% of the bath's, and bond bending, twisting and
//    stretching variances at their equipartition values kT / stiffness within 3%
//    (configurational: the harmonic bond energies factorise, so each relative angle is
//    Boltzmann-distributed on its own);
//  - free elements diffuse and turn with the discrete Ornstein-Uhlenbeck mean square
//    displacement of the scheme (its long-time slope 6 kT tau / m, 6 kT tau / I) within 3%;
//  - every backend gives Serial's bits (OpenMP exactly: per-element noise keyed by element and
//    step; other backends within 1e-9 A after 400 steps, the rounding of contracted multiply-adds);
//  - a restart continues bit for bit (the noise has no state to lose);
//  - the scenes where a bath makes no sense are refused, naming the key.
// The tolerances hold with margin: the statistical errors of these run lengths are 0.2-0.4%
// (temperatures) and 0.8-1.2% (variances, diffusion), the step's own bias at time.safety 0.1
// below 0.3% (docs/model.md, Thermostat).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "backend_harness.hpp"
#include "paper_scene.hpp"
#include "params/constants.hpp"
#include "scene_fixtures.hpp"
#include "units.hpp"

using namespace cntdem;

namespace {

const TubeParams& mwcnt() {
  static const TubeParams p = tube_preset("paper-mwcnt");
  return p;
}

// `bath`: the [thermostat] table's keys ("" leaves the table out).
std::string bath_scene(const std::string& effects, int elements, long steps,
                       const std::string& bath = "temperature = \"300 K\"\ndamping_time = \"0.2 ps\"\n") {
  return "[scene]\nname = \"bath\"\neffects = [" + effects +
         "]\n[model]\npreset = \"paper\"\n[time]\nsafety = 0.1\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = " +
         std::to_string(elements) + "\n" + (bath.empty() ? "" : "[thermostat]\n" + bath) +
         "[[stage]]\nsteps = " + std::to_string(steps) + "\n";
}
const std::string kBath = "temperature = \"300 K\"\ndamping_time = \"0.2 ps\"\n";

// Rotation vector of the unit quaternion (w, x, y, z).
std::array<double, 3> rotation_vector(double w, double x, double y, double z) {
  if (w < 0) w = -w, x = -x, y = -y, z = -z;
  const double s = std::sqrt(x * x + y * y + z * z);
  const double k = s > 0 ? 2.0 * std::atan2(s, w) / s : 2.0;
  return {k * x, k * y, k * z};
}

// conj(a) b: the rotation from a's body frame to b's, in a's body frame.
std::array<double, 4> relative(const double* a, const double* b) {
  const double aw = a[0], ax = -a[1], ay = -a[2], az = -a[3];
  return {aw * b[0] - ax * b[1] - ay * b[2] - az * b[3], aw * b[1] + ax * b[0] + ay * b[3] - az * b[2],
          aw * b[2] - ax * b[3] + ay * b[0] + az * b[1], aw * b[3] + ax * b[2] - ay * b[1] + az * b[0]};
}

// Mean square displacement of a stationary discrete OU velocity (variance s2, step correlation c)
// summed over n steps of dt, per dimension: dt^2 s2 [n + 2 sum_{l=1}^{n-1} (n - l) c^l].
double ou_msd(double s2, double c, double dt, long n) {
  double sum = n, cl = 1;
  for (long l = 1; l < n; ++l) {
    cl *= c;
    sum += 2.0 * (n - l) * cl;
  }
  return dt * dt * s2 * sum;
}

const double kT = constants::boltzmann_eV_K * 300.0;

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(Thermostat);

TYPED_TEST(Thermostat, ChainReachesEquipartition) {
  using E = TypeParam;
  const int n = 150;
  const long equilibrate = 5000, steps = 80000, every = 100;
  const Scene sc = parse_paper_scene(bath_scene("\"bonds\", \"thermostat\"", n, equilibrate + steps), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < equilibrate; ++k) sim.step();
  double t_trans = 0, t_rot = 0, bend = 0, twist = 0, stretch = 0;
  long samples = 0;
  for (long k = 0; k < steps; ++k) {
    sim.step();
    if ((k + 1) % every) continue;
    const Thermo t = sim.thermo();
    for (const auto& x : t.extras) {
      if (x.name == "T_trans") t_trans += x.value;
      if (x.name == "T_rot") t_rot += x.value;
    }
    const HostState s = sim.download();
    for (int b = 0; b + 1 < n; ++b) {
      const auto q = relative(&s.q[4 * b], &s.q[4 * (b + 1)]);
      const auto th = rotation_vector(q[0], q[1], q[2], q[3]);  // body x is the tube's axis
      twist += th[0] * th[0];
      bend += th[1] * th[1] + th[2] * th[2];
      double d2 = 0;
      for (int c = 0; c < 3; ++c) d2 += std::pow(s.x[3 * (b + 1) + c] - s.x[3 * b + c], 2);
      stretch += std::pow(std::sqrt(d2) - mwcnt().spacing, 2);
    }
    ++samples;
  }
  const double bonds = samples * (n - 1.0);
  const TubeParams& p = mwcnt();
  EXPECT_NEAR(t_trans / samples / 300.0, 1.0, 0.01);
  EXPECT_NEAR(t_rot / samples / 300.0, 1.0, 0.01);
  EXPECT_NEAR(bend / bonds / (2 * kT / (p.kn * p.bend_inertia)), 1.0, 0.03);
  EXPECT_NEAR(twist / bonds / (kT / (p.ks * p.polar_inertia)), 1.0, 0.03);
  EXPECT_NEAR(stretch / bonds / (kT / (p.kn * p.area)), 1.0, 0.03);
  std::printf("T_trans %.2f K, T_rot %.2f K; <bend^2> %.4f, <twist^2> %.4f, <stretch^2> %.4f of equipartition\n",
              t_trans / samples, t_rot / samples, bend / bonds / (2 * kT / (p.kn * p.bend_inertia)),
              twist / bonds / (kT / (p.ks * p.polar_inertia)), stretch / bonds / (kT / (p.kn * p.area)));
}

TYPED_TEST(Thermostat, FreeElementsDiffuseAndTurn) {
  using E = TypeParam;
  const int n = 10000;
  const long equilibrate = 400, steps = 450;
  const Scene sc = parse_paper_scene(bath_scene("\"thermostat\"", n, equilibrate + steps), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < equilibrate; ++k) sim.step();
  const double dt = sim.dt(), c = std::exp(-dt / 0.2);
  const std::vector<double> x0 = sim.download().x;
  std::vector<double> turned(3 * n, 0.0);
  for (long k = 0; k < steps; ++k) {
    sim.step();
    const HostState s = sim.download();
    for (int i = 0; i < 3 * n; ++i) turned[i] += s.omega[i] * dt;
  }
  const std::vector<double> x = sim.download().x;
  double msd = 0, msr = 0;
  for (int i = 0; i < 3 * n; ++i) msd += std::pow(x[i] - x0[i], 2), msr += turned[i] * turned[i];
  msd /= n, msr /= n;
  const TubeParams& p = mwcnt();
  const double want_x = 3 * ou_msd(kT * kAccel / p.mass, c, dt, steps);
  const double want_r = 3 * ou_msd(kT * kAccel / p.inertia, c, dt, steps);
  EXPECT_NEAR(msd / want_x, 1.0, 0.03);
  EXPECT_NEAR(msr / want_r, 1.0, 0.03);
  // the scheme's long-time diffusion, (dt/2) coth(dt / 2 tau) s2, is kT tau/m to (dt/tau)^2/12
  const double D = 0.5 * dt * (1 + c) / (1 - c) * kT * kAccel / p.mass, D_exact = kT * kAccel * 0.2 / p.mass;
  EXPECT_NEAR(D / D_exact, 1.0, std::pow(dt / 0.2, 2) / 12 * 1.01);
  std::printf("MSD %.4f, rotation %.4f of the discrete OU value; D %.6g A^2/ps (kT tau/m %.6g)\n", msd / want_x,
              msr / want_r, D, D_exact);
}

TYPED_TEST(Thermostat, EveryBackendDrawsSerialsNoise) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(bath_scene("\"bonds\", \"thermostat\"", 60, 400), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  Simulation<Kokkos::Serial> ref(sc, h);
  cntdem::testing::run_stages(sim);
  cntdem::testing::run_stages(ref);
  const HostState a = sim.download(), b = ref.download();
  if (std::is_same<E, Kokkos::Serial>::value || std::string(E::name()) == "OpenMP") {
    EXPECT_EQ(a.x, b.x);
    EXPECT_EQ(a.omega, b.omega);
  } else {
    for (std::size_t i = 0; i < a.x.size(); ++i) EXPECT_NEAR(a.x[i], b.x[i], 1e-9) << i;
  }
  double moved = 0;
  for (std::size_t i = 0; i < a.x.size(); ++i) moved = std::max(moved, std::fabs(a.x[i] - h.x[i]));
  EXPECT_GT(moved, 1e-3);  // the bath did shake it
}

TYPED_TEST(Thermostat, RestartIsBitwise) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(bath_scene("\"bonds\", \"thermostat\"", 40, 900) +
                                         "[stage.thermostat]\ntemperature = \"100 K\"\n"
                                         "temperature_end = \"500 K\"\n",
                                     "test");
  const auto run = cntdem::testing::run_straight_and_split<E>(sc, build_system(sc), 500, 900);
  EXPECT_EQ(run.resumed->download().x, run.straight->download().x);
  EXPECT_EQ(run.resumed->download().omega, run.straight->download().omega);
}

// A stage's ramp: the bath's temperature goes linearly from temperature to temperature_end.
TYPED_TEST(Thermostat, StageRampsTheBath) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(bath_scene("\"bonds\", \"thermostat\"", 10, 1000) +
                                         "[stage.thermostat]\ntemperature = \"100 K\"\ntemperature_end = \"500 K\"\n",
                                     "test");
  Simulation<E> sim(sc, build_system(sc));
  sim.begin_stage(sc.stages[0]);
  for (long k = 0; k < 250; ++k) sim.step();
  sim.compute_forces();
  double bath = -1;
  for (const auto& x : sim.thermo().extras)
    if (x.name == "T_bath") bath = x.value;
  EXPECT_NEAR(bath, 200.0, 1e-9);
}

TEST(ThermostatScene, RefusesWhereABathMakesNoSense) {
  const auto refused = cntdem::testing::expect_scene_refused;
  const std::string base = bath_scene("\"bonds\", \"thermostat\"", 10, 10);
  refused(base + "method = \"fire\"\n", "stage[0].method", "minimises");
  std::string vv = base;
  vv.replace(vv.find("safety = 0.1"), 12, "safety = 0.1\nintegrator = \"velocity_verlet\"");
  refused(vv, "time.integrator", "leapfrog");
  refused(bath_scene("\"bonds\", \"thermostat\", \"local_damping\"", 10, 10), "scene.effects", "allow_damping");
  EXPECT_NO_THROW(parse_paper_scene(
      bath_scene("\"bonds\", \"thermostat\", \"local_damping\"", 10, 10, kBath + "allow_damping = \"yes\"\n"),
      "t.toml"));
  refused(bath_scene("\"bonds\"", 10, 10, "") + "[stage.thermostat]\ntemperature = \"10 K\"\n", "thermostat",
          "not in scene.effects");
  refused(base + "[stage.thermostat]\ntemperature_end = \"10 K\"\n", "temperature_end", "needs 'temperature'");
  refused(bath_scene("\"bonds\", \"thermostat\"", 10, 10, "temperature = \"-1 K\"\n"), "thermostat.temperature", " K");
  refused(base + "[bonds]\nformulation = \"incremental\"\n", "bonds.formulation", "drift");
  EXPECT_EQ(parse_paper_scene(base, "t.toml").bonds.formulation, BondFormulation::Total);  // the default with a bath
}
