// The fracture effect: the strength law against a hand calculation; a tube
// pulled until a bond breaks fails at sigma_c A to what one step of loading
// adds, in tension, releasing the energy the bond held, and splits into two
// pieces (chain topology, no load across the break) for both bond
// formulations; a restart across a break continues bit for bit; the strength
// scatter is a Weibull distribution, the same for the same seed; a scene with
// fracture but no bonds is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "backend_harness.hpp"
#include "bond_strength.hpp"
#include "h5_read.hpp"
#include "paper_scene.hpp"
#include "params/constants.hpp"
#include "run/fracture_stage.hpp"
#include "run_fixtures.hpp"
#include "scene_fixtures.hpp"
#include "scratch_path.hpp"

using namespace cntdem;

namespace {

constexpr double kGPa = constants::eV_A3_per_GPa;

// A clamped tube pulled at its last element at `speed` A/ps with local damping.
std::string pulled_tube(const std::string& formulation, double speed, const std::string& extra = "") {
  return "[scene]\nname = \"pull\"\neffects = [\"bonds\", \"fracture\", \"local_damping\"]\n"
         "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 11\n"
         "[[group]]\nname = \"clamp\"\ntube = \"t\"\nelements = [0, 0]\n"
         "[[group]]\nname = \"grip\"\ntube = \"t\"\nelements = [-1, -1]\n"
         "[bonds]\nformulation = \"" +
         formulation +
         "\"\n"
         "[fracture]\ntensile_strength = \"20 GPa\"\nshear_strength = \"20 GPa\"\nweibull_modulus = 8\n" +
         extra +
         "[damping]\nlocal_alpha = 0.7\n"
         "[[stage]]\nsteps = 3000\n"
         "[[stage.action]]\ntype = \"fix\"\ngroup = \"clamp\"\n"
         "[[stage.action]]\ntype = \"velocity\"\ngroup = \"grip\"\nvalue = [\"" +
         std::to_string(speed) + " A/ps\", \"0 A/ps\", \"0 A/ps\"]\n";
}

template <class E>
std::vector<int> host_ints(const Kokkos::View<int*, DeviceOf<E>>& v) {
  auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  return std::vector<int>(m.data(), m.data() + m.extent(0));
}

}  // namespace

// sigma = -F_n/A + |M_b| rb/I, tau = |F_s|/A + |M_t| rb/J for a bond along x
// with a tension of 3, a shear of (0, 4, 0), a twist of 2 and a bending moment
// (0, 0, 5); disk rb = 2, A = 4 pi, I = 4 pi, J = 8 pi.
TEST(BondStrength, StressesAndModeMatchAHandCalculation) {
  const double pi = M_PI;
  const BondStrengthLaw law{4 * pi, 4 * pi, 8 * pi, 2.0};
  const Vec3<double> n{1, 0, 0};
  const Vec3<double> F{-3, 4, 0};  // on end j: pulled back towards i = tension 3
  const Vec3<double> M{2, 0, 5};
  const BondStresses s = law.stresses(F, M, n);
  EXPECT_NEAR(s.sigma, 3 / (4 * pi) + 5 * 2 / (4 * pi), 1e-14);
  EXPECT_NEAR(s.tau, 4 / (4 * pi) + 2 * 2 / (8 * pi), 1e-14);
  EXPECT_EQ(BondStrengthLaw::mode(s, s.sigma, 1e9), kBondTension);  // at the strength: breaks
  EXPECT_EQ(BondStrengthLaw::mode(s, s.sigma * 1.0001, s.tau), kBondShear);
  EXPECT_EQ(BondStrengthLaw::mode(s, s.sigma * 1.0001, s.tau * 1.0001), kBondIntact);
  // compression lowers sigma
  EXPECT_LT(law.stresses(Vec3<double>{3, 0, 0}, Vec3<double>{}, n).sigma, 0);
  // energy 1/2 (Fn^2/knA + Fs^2/ksA + Mt^2/ksJ + Mb^2/knI)
  EXPECT_NEAR(BondStrengthLaw::energy(F, M, n, 2, 4, 8, 10), 0.5 * (9.0 / 2 + 16.0 / 4 + 4.0 / 8 + 25.0 / 10), 1e-14);
}

// (-ln(1-u))^(1/m) with u uniform: x^m is exponential with mean 1, variance 1.
TEST(BondStrength, WeibullScatterIsSeededAndHasTheWeibullLaw) {
  EXPECT_EQ(weibull_factor(7, 3, 0), 1.0);
  EXPECT_EQ(weibull_factor(7, 3, 6), weibull_factor(7, 3, 6));
  EXPECT_NE(weibull_factor(7, 3, 6), weibull_factor(8, 3, 6));
  const int n = 40000;
  const double m = 6;
  double mean = 0, below_median = 0;
  for (int k = 0; k < n; ++k) {
    const double x = weibull_factor(11, k, m);
    mean += std::pow(x, m) / n;
    below_median += x < std::pow(std::log(2.0), 1 / m) ? 1.0 / n : 0;
  }
  EXPECT_NEAR(mean, 1.0, 4.0 / std::sqrt(n));  // 4 standard errors
  EXPECT_NEAR(below_median, 0.5, 4 * 0.5 / std::sqrt(n));
}

TEST(FractureScene, NeedsBondsAndStrengthsWithUnits) {
  auto error = [](const std::string& text) {
    try {
      parse_paper_scene(text, "f.toml");
    } catch (const SceneError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string tube = "[[tube]]\nname = \"t\"\npreset = \"paper-mwcnt\"\nelements = 5\n[[stage]]\nsteps = 1\n";
  EXPECT_NE(error("[scene]\nname = \"f\"\neffects = [\"fracture\"]\n" + tube).find("\"fracture\" needs \"bonds\""),
            std::string::npos);
  const std::string head = "[scene]\nname = \"f\"\neffects = [\"bonds\", \"fracture\"]\n" + tube;
  EXPECT_NE(error(head + "[fracture]\ntensile_strength = 40\n").find("'fracture.tensile_strength'"), std::string::npos);
  EXPECT_NE(error(head + "[fracture]\nshear_strength = \"-1 GPa\"\n").find("'fracture.shear_strength'"),
            std::string::npos);
  const Scene ok = parse_paper_scene(head + "[fracture]\ntensile_strength = \"25000 MPa\"\n", "f.toml");
  EXPECT_NEAR(ok.effect_params.at("fracture").number("tensile_strength"), 25 * kGPa, 1e-15);
  EXPECT_NEAR(ok.effect_params.at("fracture").number("shear_strength"), 40 * kGPa, 1e-15);  // the default
}

CNTDEM_BACKEND_TEST_SUITE(Fracture);

TYPED_TEST(Fracture, PulledTubeBreaksInTensionAtTheStrength) {
  using E = TypeParam;
  for (const std::string formulation : {"incremental", "total"}) {
    SCOPED_TRACE(formulation);
    const double speed = 0.05;  // A/ps: slow enough to be close to quasi-static
    const Scene sc = parse_paper_scene(pulled_tube(formulation, speed), "test");
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    nlohmann::json rec;
    sim.begin_stage(sc.stages[0]);
    long broke_at = -1;
    for (long k = 0; k < 30000 && broke_at < 0; ++k) {
      sim.step();
      for (const auto* st : sim.force_stages()) st->record(rec);
      if (rec["fracture"]["broken_bonds"].get<long>() > 0) broke_at = sim.step_count();
    }
    ASSERT_GT(broke_at, 0) << "no bond broke";
    for (long k = 0; k < 50; ++k) sim.step();
    sim.compute_forces();
    for (const auto* st : sim.force_stages()) st->record(rec);
    const auto& f = rec["fracture"];
    // the weakest bond (strengths scattered, Weibull m = 8): one break, none after
    ASSERT_EQ(f["broken_bonds"], 1) << f.dump();
    const auto& b = f["breaks"][0];
    EXPECT_EQ(b["mode"], "tension");
    // the failure stress: at the bond's strength, plus at most what one step of
    // the pull adds to the bond (kn v dt, with twice the grip speed as the
    // bound on the bond's stretch rate in the damped transient)
    const TubeParams& p = h.types.at(0);
    const double sigma = b["sigma_GPa"].get<double>() * kGPa, strength = b["tensile_strength_GPa"].get<double>() * kGPa;
    EXPECT_LT(std::fabs(strength / (20 * kGPa) - 1), 0.5);
    EXPECT_GE(sigma, strength);
    EXPECT_LE(sigma - strength, p.kn * 2 * speed * sim.dt()) << "overshoot " << (sigma / strength - 1);
    // the energy it held: a bond in pure tension, F = sigma A
    const double F = sigma * p.area;
    EXPECT_NEAR(b["energy_eV"].get<double>(), 0.5 * F * F / (p.kn * p.area), 1e-3 * b["energy_eV"].get<double>());
    EXPECT_NEAR(sim.thermo().energy("released"), b["energy_eV"].get<double>(), 1e-12);
    // the tube is two pieces now, and nothing holds the free piece to the clamp
    const int bond = b["bond"];
    const auto frag = host_ints<E>(sim.state().fragment);
    const auto next = host_ints<E>(sim.state().chain_next);
    const int i = h.bonds[bond][0], j = h.bonds[bond][1];
    EXPECT_NE(frag[i], frag[j]);
    EXPECT_EQ(next[i], -1);
    EXPECT_EQ(host_ints<E>(sim.state().bond_intact)[bond], 0);
    const auto* bonds = sim.bonds();
    const auto loads = bonds->bond_loads();
    auto fj = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), loads->force_j);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(fj(bond, c), 0.0);
  }
}

// A checkpoint before the break, restored, continues through the break and
// the vdW rebuild it causes to the same bits (and the same break record).
TYPED_TEST(Fracture, RestartAcrossABreakIsBitwise) {
  using E = TypeParam;
  const std::string text = pulled_tube("incremental", 0.5, "[vdw]\nskin = \"2 A\"\n");
  std::string with_vdw = text;
  with_vdw.replace(with_vdw.find("\"local_damping\"]"), 16, "\"local_damping\", \"vdw\"]");
  const Scene sc = parse_paper_scene(with_vdw, "test");
  const HostSystem h = build_system(sc);
  Simulation<E> straight(sc, h), first(sc, h);
  straight.begin_stage(sc.stages[0]);
  first.begin_stage(sc.stages[0]);
  nlohmann::json rec;
  long broke_at = -1;
  for (long k = 0; k < 30000 && broke_at < 0; ++k) {
    straight.step();
    for (const auto* st : straight.force_stages()) st->record(rec);
    if (rec["fracture"]["broken_bonds"].get<long>() > 0) broke_at = straight.step_count();
  }
  ASSERT_GT(broke_at, 20);
  const long split = broke_at - 10, end = broke_at + 40;
  for (long k = straight.step_count(); k < end; ++k) straight.step();
  for (long k = 0; k < split; ++k) first.step();
  const io::CheckpointData c = first.checkpoint();
  Simulation<E> resumed(sc, h);
  resumed.restore(c, "memory");
  for (long k = split; k < end; ++k) resumed.step();
  EXPECT_EQ(resumed.download().x, straight.download().x);
  EXPECT_EQ(resumed.download().v, straight.download().v);
  EXPECT_EQ(host_ints<E>(resumed.state().bond_intact), host_ints<E>(straight.state().bond_intact));
  EXPECT_EQ(host_ints<E>(resumed.state().fragment), host_ints<E>(straight.state().fragment));
  nlohmann::json a, b;
  for (const auto* st : straight.force_stages()) st->record(a);
  for (const auto* st : resumed.force_stages()) st->record(b);
  EXPECT_EQ(a["fracture"], b["fracture"]);
  EXPECT_EQ(a["neighbor_list"]["builds"], b["neighbor_list"]["builds"]);
}

// The program's record of a break: a comment line in thermo.log and the
// entry in run.json name the same step, bond and mode.
TEST(FractureRun, BreakIsLoggedInThermoLogAndRunRecord) {
  const Scene sc = parse_paper_scene(pulled_tube("incremental", 0.05), "test");
  const std::string dir = testing_support::scratch_path("fracture_run");
  std::filesystem::remove_all(dir);
  run_scene(sc, cntdem::testing::quiet_run(dir));
  const nlohmann::json rec = cntdem::testing::read_json(dir + "/run.json");
  ASSERT_EQ(rec["fracture"]["broken_bonds"], 1) << rec["fracture"].dump();
  const auto& b = rec["fracture"]["breaks"][0];
  const std::string want = "# fracture: step " + std::to_string(b["step"].get<long>()) + ": bond " +
                           std::to_string(b["bond"].get<int>()) + " (elements ";
  const std::string log = cntdem::testing::read_text(dir + "/thermo.log");
  const auto at = log.find(want);
  ASSERT_NE(at, std::string::npos) << log.substr(0, 2000);
  EXPECT_NE(log.find("broke in tension", at), std::string::npos);
  EXPECT_EQ(log.find("# fracture:", at + 1), std::string::npos) << "one break, one line";
  EXPECT_GT(rec["final"]["released_energy_eV"].get<double>(), 0);
  // the trajectory's connectivity loses the bond from the frame of its step on (a frame at
  // step S holds the forces of x(S), whose evaluation tested the bonds)
  using cntdem::testing::Id;
  Id file{H5Fopen((dir + "/trajectory.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT)};
  ASSERT_GE(file, 0);
  const auto steps = cntdem::testing::read<long>(file, "/connectivity/bonds/step", H5T_NATIVE_LONG);
  const auto v = cntdem::testing::read<long>(file, "/connectivity/bonds/value", H5T_NATIVE_LONG);
  const std::size_t nb = v.size() / steps.size() / 2, bond = b["bond"].get<std::size_t>();
  for (std::size_t f = 0; f < steps.size(); ++f)
    EXPECT_EQ(v[2 * (f * nb + bond)], steps[f] >= b["step"].get<long>() ? -1 : static_cast<long>(bond))
        << "frame at step " << steps[f];
}
