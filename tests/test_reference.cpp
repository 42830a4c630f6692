// Short-run reference tests (after LAMMPS' force-style tests).
//  - ShortRunReference: a tiny scene with every force effect (bonds, vdW with
//    crossing and parallel tubes, damping) from seeded random velocities;
//    energies, forces and torques at step 0 and after 200 steps against
//    tests/reference/short_run.json.
//  - ModelReference: one loaded two-tube scene run with each model a user can
//    pick (the paper and recommended presets, total bonds, velocity Verlet,
//    FIRE, mixed precision), each against tests/reference/model_<name>.json.
// Regenerate the files after an intended change of the physics with
//   CNTDEM_REGENERATE_REFERENCE=1 build/tests/test_reference
// (a model alone: add --gtest_filter='ModelReference/Serial.Fire').
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <type_traits>
#include <utility>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "force_precision.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

const char* kScene =
    "[scene]\nname = \"reference\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"1.3 A\", \"24.5 A\", \"0 A\"]\n"
    "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0.7 A\", \"12 A\", \"23.6 A\"]\n"
    "direction = [0.766, 0.643, 0.0]\n"
    "[damping]\nlocal_alpha = 0.3\n"
    "[[stage]]\nsteps = 200\n";

nlohmann::json snapshot(Simulation<Kokkos::DefaultHostExecutionSpace>* /*unused tag*/, const Thermo& t,
                        const HostState& s) {
  return {{"step", t.step},
          {"bond_energy", t.energy("bond")},
          {"vdw_energy", t.energy("vdw")},
          {"kinetic_energy", t.kinetic()},
          {"force", s.force},
          {"torque", s.torque}};
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}

void compare(const nlohmann::json& ref, const nlohmann::json& got, double rel) {
  const long step = ref["step"];
  for (const char* e : {"bond_energy", "vdw_energy", "kinetic_energy"}) {
    const double r = ref[e], g = got[e];
    EXPECT_NEAR(g, r, rel * std::max(1.0, std::fabs(r))) << e << " at step " << step;
  }
  for (const char* v : {"force", "torque"}) {
    const std::vector<double> r = ref[v], g = got[v];
    ASSERT_EQ(r.size(), g.size());
    const double scale = max_abs(r);
    for (std::size_t k = 0; k < r.size(); ++k)
      ASSERT_NEAR(g[k], r[k], rel * scale) << v << "[" << k << "] at step " << step;
  }
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(ShortRunReference);

TYPED_TEST(ShortRunReference, MatchesStoredEnergiesForcesTorques) {
  const Scene sc = parse_paper_scene(kScene, "reference");
  HostSystem h = build_system(sc);
  std::mt19937 rng(2024);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);       // A/ps
  for (auto& w : h.omega) w = 0.03 * nd(rng);  // rad/ps
  Simulation<TypeParam> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  nlohmann::json got = nlohmann::json::array();
  sim.compute_forces();
  got.push_back(snapshot(nullptr, sim.thermo(), sim.download()));
  for (int k = 0; k < 200; ++k) sim.step();
  sim.compute_forces();
  got.push_back(snapshot(nullptr, sim.thermo(), sim.download()));
  ASSERT_LT(got[0]["vdw_energy"].get<double>(), -1.0);  // the scene really exercises vdW

  const std::string path = std::string(CNTDEM_SOURCE_DIR) + "/tests/reference/short_run.json";
  // Only Serial writes (a device's rounding never lands in the file); the other
  // backends then compare with what it wrote.
  if (std::is_same<TypeParam, Kokkos::Serial>::value && std::getenv("CNTDEM_REGENERATE_REFERENCE")) {
    std::ofstream(path) << got.dump(1) << "\n";
    GTEST_SKIP() << "regenerated " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << "missing " << path << " (regenerate with CNTDEM_REGENERATE_REFERENCE=1)";
  const auto ref = nlohmann::json::parse(in);
  // Step 0 is a pure force evaluation: round-off only. After 200 damped steps
  // from random velocities, different compilers (FMA contraction) and
  // backends may differ by amplified round-off; 1e-8 of the force scale
  // still catches any change of a force law.
  compare(ref[0], got[0], 1e-12);
  compare(ref[1], got[1], 1e-8);
}

#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
// Force sums are gathered per element in a fixed order (no atomics), so the
// threaded backend reproduces the serial one bit for bit, step after step.
TEST(BackendParity, OpenMPEqualsSerialBitwiseAfter200Steps) {
  const Scene sc = parse_paper_scene(kScene, "reference");
  HostSystem h = build_system(sc);
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);
  for (auto& w : h.omega) w = 0.03 * nd(rng);
  auto run = [&](auto tag) {
    using E = decltype(tag);
    Simulation<E> sim(sc, h);
    sim.begin_stage(sc.stages[0]);
    for (int k = 0; k < 200; ++k) sim.step();
    sim.compute_forces();
    return sim.download();
  };
  const HostState a = run(Kokkos::Serial{}), b = run(Kokkos::OpenMP{});
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.q, b.q);
  EXPECT_EQ(a.force, b.force);
  EXPECT_EQ(a.torque, b.torque);
}
#endif

// ---------------------------------------------------------------------------------------------
// One reference per model.
//
// The scene: two 12-element tubes crossing at 40 degrees, b lying on a 0.3 A
// inside the vdW well (a contact under load from the start); a clamped at both
// ends, b pushed onto it by a force on its two middle elements and bent by a
// moment on its last one, from seeded random velocities and spins, with
// viscous damping. Every model thus runs bonds (stretch, shear, bending,
// twist), vdW (the contact and its rule), the actions and its integrator.
// Each model changes one knob of the paper's model (the recommended preset:
// its four), so a failing model points at its knob. Stored: energies, forces
// and torques at step 0 and after 200 steps.
//
// The damping is viscous, not local: local damping's force switches sign with
// each velocity component, so two runs that differ by a little cross zero at
// different steps and part by the full damping force. Measured on this scene
// with local damping (alpha = 0.3), float laws parted from double by 3e-5 of
// the force scale after 50 steps and by 1e-2 after 100; with viscous damping
// they stay within 1e-6 for 200 steps. (short_run.json covers local damping.)
//
// Tolerances, relative to each vector's largest component (energies: to
// max(1, |E|)):
//  - double laws, step 0: 1e-12. A pure force evaluation; the backends run the
//    same formulas in the same order (per-element gathers, no atomics), so
//    they differ only by the rounding of contracted multiply-adds (nvcc emits
//    FMA) and of the device's sqrt/sin/cos, ~1e-16 per operation (an H100
//    differed from Serial by 3e-15 in test_backend_parity). The total bond
//    formulation on a device: 1e-11. Its forces come from the total rotation
//    and stretch since the bond was made, differences of terms far larger than
//    the net force at step 0, so FMA's different rounding of each term shows
//    up amplified: an H200 parted from the file by 1.02e-12 (10x margin).
//  - double laws, step 200: 200 x shadow + 1e-12. The run amplifies any
//    difference; the test measures by how much on Serial with "shadow" runs
//    whose initial velocities or spins differ by one part in 1e15 (a
//    round-off-sized kick). A backend that differs by round-off every step
//    receives 200 such kicks, each growing at most like the one given at
//    step 0. The bound must stay below 1e-6, or the run would be too chaotic
//    to compare.
//  - mixed precision on the host: as for double. The float laws use +, -, *,
//    / and sqrt only, each correctly rounded in IEEE single, and the host
//    build contracts no multiply-adds (no -march): Serial and OpenMP reproduce
//    the file bit for bit (a host build with FMA would need the device bound).
//  - mixed precision on a device: 2 x 8 gamma at both steps (gamma = 1.4e-6,
//    force_precision.hpp). nvcc contracts the float laws to FMA, so they round
//    differently from the host's; each float evaluation is within 8 gamma of
//    double (test_precision's bound), and this damped run does not amplify the
//    float error (MixedAgreesWithDouble checks the gap stays under 8 gamma at
//    step 200 too), so two float evaluations differ by at most 2 x 8 gamma.
namespace {

constexpr long kModelSteps = 200;

const char* kModelScene =
    "[scene]\nname = \"reference-models\"\neffects = [\"bonds\", \"vdw\", \"viscous_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"2.1 A\", \"1.3 A\", \"23.6 A\"]\n"
    "direction = [0.766, 0.643, 0.0]\n"
    "[[group]]\nname = \"a_left\"\ntube = \"a\"\nelements = [0, 0]\n"
    "[[group]]\nname = \"a_right\"\ntube = \"a\"\nelements = [-1, -1]\n"
    "[[group]]\nname = \"b_middle\"\ntube = \"b\"\nelements = [5, 6]\n"
    "[[group]]\nname = \"b_tip\"\ntube = \"b\"\nelements = [-1, -1]\n"
    "[damping]\nviscous_rate = \"2 1/ps\"\n";

std::string model_stage(bool fire) {
  return std::string("[[stage]]\nsteps = 200\n") + (fire ? "method = \"fire\"\n" : "") +
         "[[stage.action]]\ntype = \"fix\"\ngroup = \"a_left\"\n"
         "[[stage.action]]\ntype = \"fix\"\ngroup = \"a_right\"\n"
         "[[stage.action]]\ntype = \"force\"\ngroup = \"b_middle\"\nvalue = [\"0 eV/A\", \"0 eV/A\", \"-1.5 eV/A\"]\n"
         "[[stage.action]]\ntype = \"moment\"\ngroup = \"b_tip\"\nvalue = [\"0 eV\", \"0 eV\", \"20 eV\"]\n";
}

struct Model {
  const char* name;             // its file: tests/reference/model_<name>.json
  bool fire;                    // a FIRE stage instead of dynamics
  bool mixed;                   // float force laws
  const char* tables;           // the model's tables, after the stage
  double device_step0 = 1e-12;  // the step-0 tolerance on a device (double laws; see above)
};

const Model kPaperModel{"paper", false, false, "[model]\npreset = \"paper\"\n"};
const Model kRecommendedModel{"recommended", false, false, "[model]\npreset = \"recommended\"\n"};
const Model kTotalBondsModel{"total_bonds", false, false,
                             "[model]\npreset = \"paper\"\n[bonds]\nformulation = \"total\"\n", 1e-11};
const Model kVelocityVerletModel{"velocity_verlet", false, false,
                                 "[model]\npreset = \"paper\"\n[time]\nintegrator = \"velocity_verlet\"\n"};
const Model kFireModel{"fire", true, false, "[model]\npreset = \"paper\"\n"};
const Model kMixedModel{"mixed", false, true, "[model]\npreset = \"paper\"\n[precision]\nforces = \"mixed\"\n"};

std::string model_scene_text(const Model& m) { return kModelScene + model_stage(m.fire) + m.tables; }

constexpr double kGamma = FloatLawBudget::law_relative_error;

// Snapshots at step 0 and after kModelSteps steps; velocity and spin scales for the shadow runs.
template <class E>
nlohmann::json run_model(const Model& m, double velocity_scale = 1.0, double spin_scale = 1.0) {
  const Scene sc = parse_scene(model_scene_text(m), std::string("model_") + m.name);
  HostSystem h = build_system(sc);
  std::mt19937 rng(2025);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng) * velocity_scale;   // A/ps
  for (auto& w : h.omega) w = 0.03 * nd(rng) * spin_scale;  // rad/ps
  Simulation<E> sim(sc, h);
  sim.begin_stage(sc.stages[0]);
  nlohmann::json out = nlohmann::json::array();
  sim.compute_forces();
  out.push_back(snapshot(nullptr, sim.thermo(), sim.download()));
  for (long k = 0; k < kModelSteps; ++k) sim.step();
  sim.compute_forces();
  sim.check_health();
  out.push_back(snapshot(nullptr, sim.thermo(), sim.download()));
  return out;
}

// Largest difference of two snapshots: each vector relative to its largest reference
// component, each energy relative to max(1, |E|).
double snapshot_difference(const nlohmann::json& ref, const nlohmann::json& got) {
  double d = 0;
  for (const char* e : {"bond_energy", "vdw_energy", "kinetic_energy"}) {
    const double r = ref[e], g = got[e];
    d = std::max(d, std::fabs(g - r) / std::max(1.0, std::fabs(r)));
  }
  for (const char* v : {"force", "torque"}) {
    const std::vector<double> r = ref[v], g = got[v];
    const double scale = max_abs(r) > 0 ? max_abs(r) : 1.0;
    for (std::size_t k = 0; k < r.size(); ++k) d = std::max(d, std::fabs(g[k] - r[k]) / scale);
  }
  return d;
}

// The larger effect after kModelSteps steps of the two round-off-sized kicks, on Serial
// (computed once per model).
double shadow_difference(const Model& m) {
  static std::map<std::string, double> cache;
  const auto it = cache.find(m.name);
  if (it != cache.end()) return it->second;
  const nlohmann::json base = run_model<Kokkos::Serial>(m);
  const double d = std::max(snapshot_difference(base[1], run_model<Kokkos::Serial>(m, 1.0 + 1e-15, 1.0)[1]),
                            snapshot_difference(base[1], run_model<Kokkos::Serial>(m, 1.0, 1.0 + 1e-15)[1]));
  return cache[m.name] = d;
}

template <class E>
constexpr bool on_host() {
  return Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename E::memory_space>::accessible;
}

template <class E>
void check_model(const Model& m) {
  const auto t0 = std::chrono::steady_clock::now();
  const nlohmann::json got = run_model<E>(m);
  ASSERT_LT(got[0]["vdw_energy"].get<double>(), -1.0) << "the scene exercises vdW";
  ASSERT_GT(got[1]["bond_energy"].get<double>(), 1e-2) << "the scene loads the bonds";
  ASSERT_GT(max_abs(got[1]["torque"].get<std::vector<double>>()), 1.0) << "the scene loads the rotations";

  const std::string path = std::string(CNTDEM_SOURCE_DIR) + "/tests/reference/model_" + m.name + ".json";
  // Only Serial writes; the other backends then compare with what it wrote.
  if (std::is_same<E, Kokkos::Serial>::value && std::getenv("CNTDEM_REGENERATE_REFERENCE")) {
    const nlohmann::json file = {{"model", m.name}, {"scene", model_scene_text(m)}, {"snapshots", got}};
    std::ofstream(path) << file.dump(1) << "\n";
    GTEST_SKIP() << "regenerated " << path;
  }
  std::ifstream in(path);
  ASSERT_TRUE(in.good()) << "missing " << path << " (regenerate with CNTDEM_REGENERATE_REFERENCE=1)";
  const auto file = nlohmann::json::parse(in);
  ASSERT_EQ(file["scene"].get<std::string>(), model_scene_text(m))
      << path << " holds another scene: regenerate it with CNTDEM_REGENERATE_REFERENCE=1";
  const auto& ref = file["snapshots"];
  ASSERT_EQ(ref.size(), 2u);
  ASSERT_EQ(ref[1]["step"].get<long>(), kModelSteps);

  const double shadow = shadow_difference(m);
  ASSERT_LT(kModelSteps * shadow, 1e-6) << "the run amplifies round-off too much to be compared";
  double tol0 = on_host<E>() ? 1e-12 : m.device_step0, tol1 = kModelSteps * shadow + 1e-12;
  if (m.mixed && !on_host<E>()) tol0 = tol1 = 2 * 8 * kGamma;
  const double d0 = snapshot_difference(ref[0], got[0]), d1 = snapshot_difference(ref[1], got[1]);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("[ model    ] %-15s %-6s vs file: step 0 %.1e (tol %.1e), step %ld %.1e (tol %.1e); %.2f s\n", m.name,
              E::name(), d0, tol0, kModelSteps, d1, tol1, secs);
  compare(ref[0], got[0], tol0);
  compare(ref[1], got[1], tol1);
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(ModelReference);

TYPED_TEST(ModelReference, Paper) { check_model<TypeParam>(kPaperModel); }
TYPED_TEST(ModelReference, Recommended) { check_model<TypeParam>(kRecommendedModel); }
TYPED_TEST(ModelReference, TotalBonds) { check_model<TypeParam>(kTotalBondsModel); }
TYPED_TEST(ModelReference, VelocityVerlet) { check_model<TypeParam>(kVelocityVerletModel); }
TYPED_TEST(ModelReference, Fire) { check_model<TypeParam>(kFireModel); }
TYPED_TEST(ModelReference, MixedPrecision) { check_model<TypeParam>(kMixedModel); }

// The float laws within their budget of the double ones on the same run, on each
// backend: 8 gamma at step 0 (a pure force evaluation: test_precision's bound) and
// still after 200 steps (the damped run does not amplify the float error), which the
// device tolerance of MixedPrecision above relies on.
TYPED_TEST(ModelReference, MixedAgreesWithDouble) {
  const nlohmann::json mixed = run_model<TypeParam>(kMixedModel), dbl = run_model<TypeParam>(kPaperModel);
  const double d0 = snapshot_difference(dbl[0], mixed[0]), d1 = snapshot_difference(dbl[1], mixed[1]);
  std::printf("[ model    ] mixed vs double on %s: step 0 %.1e, step %ld %.1e (bound 8 gamma = %.1e)\n",
              TypeParam::name(), d0, kModelSteps, d1, 8 * kGamma);
  EXPECT_LT(d0, 8 * kGamma);
  EXPECT_GT(d0, 0.0);  // the float laws really ran
  EXPECT_LT(d1, 8 * kGamma);
}
