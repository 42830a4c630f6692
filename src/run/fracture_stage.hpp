#pragma once
// The fracture effect: after the forces of each step, every intact bond is
// tested against its tensile and shear strengths (kernels/fracture.hpp); the
// bonds that fail break for good. The energy they held is kept as released
// energy (so the total energy stays continuous across a break), each break is
// recorded (step, bond, mode, stresses), and the chain topology follows.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <vector>

#include "fracture.hpp"
#include "params/constants.hpp"
#include "run/force_stage.hpp"
#include "scene/scene.hpp"
#include "system/host_system.hpp"

namespace cntdem {

// Each bond's strength scatter: (-ln(1 - u))^(1/m) with u in (0, 1) from a
// SplitMix64 hash of (seed, 2 bond + which): computed on the host, the same
// everywhere. m = 0: no scatter (1).
inline double weibull_factor(std::uint64_t seed, std::uint64_t key, double m) {
  if (m <= 0) return 1.0;
  std::uint64_t z = seed * 0x9E3779B97F4A7C15ull + key + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  const double u = (static_cast<double>(z >> 11) + 0.5) * 0x1.0p-53;  // in (0, 1)
  return std::pow(-std::log1p(-u), 1.0 / m);
}

template <class ExecSpace>
class FractureStage final : public ForceStage<ExecSpace> {
 public:
  using S = SystemState<ExecSpace>;

  FractureStage(const S& s, const Scene& scene, const HostSystem& host, const BondLoads<ExecSpace>& loads)
      : loads_(loads) {
    const EffectParams& p = scene.effect_params.at("fracture");
    const double tensile = p.number("tensile_strength"), shear = p.number("shear_strength");
    const double m = p.number("weibull_modulus");
    const double seed_value = p.number("seed");
    if (seed_value != std::floor(seed_value))
      throw SceneError(scene.source, "fracture.seed", "must be a whole number, got " + std::to_string(seed_value));
    const auto seed = static_cast<std::uint64_t>(seed_value);
    const int nb = s.n_bonds;
    v_.strength = decltype(v_.strength)("cntdem::fracture::strength", nb);
    v_.break_step = decltype(v_.break_step)("cntdem::fracture::break_step", nb);
    v_.mode = decltype(v_.mode)("cntdem::fracture::mode", nb);
    v_.stresses = decltype(v_.stresses)("cntdem::fracture::stresses", nb);
    v_.released = decltype(v_.released)("cntdem::fracture::released", nb);
    Kokkos::deep_copy(v_.break_step, -1L);
    auto h = Kokkos::create_mirror_view(v_.strength);
    for (int b = 0; b < nb; ++b) {
      const TubeParams& t = host.types.at(host.tubes.at(host.bond_tube.at(b)).type);
      h(b, 0) = t.area;
      h(b, 1) = t.bend_inertia;
      h(b, 2) = t.polar_inertia;
      h(b, 3) = t.bond_radius;
      h(b, 4) = tensile * weibull_factor(seed, 2 * static_cast<std::uint64_t>(b), m);
      h(b, 5) = shear * weibull_factor(seed, 2 * static_cast<std::uint64_t>(b) + 1, m);
    }
    Kokkos::deep_copy(v_.strength, h);
  }

  std::string label() const override { return "fracture"; }
  void compute(const S&, const StepContext&, KernelTimers&) override {}  // works after the forces
  bool after_forces(const S& s, const StepContext& step, KernelTimers& timers) override {
    int broke = 0;
    timers.time("fracture::check", [&] {
      broke = break_overloaded_bonds(s, loads_.force_j, loads_.moment_j, loads_.energy, v_, step.step);
    });
    if (broke > 0) {
      changed_ = true;
      note_breaks(s, step.step);
    }
    return true;
  }
  std::vector<std::string> take_notes() override {
    std::vector<std::string> n;
    n.swap(notes_);
    return n;
  }
  void after_restore(const S&) override { notes_.clear(); }
  bool take_topology_change() override {
    const bool c = changed_;
    changed_ = false;
    return c;
  }
  std::vector<std::pair<std::string, double>> energies() const override {
    double e = 0;
    auto r = v_.released;
    Kokkos::parallel_reduce(
        "cntdem::fracture::released_energy", Kokkos::RangePolicy<ExecSpace>(0, static_cast<int>(r.extent(0))),
        KOKKOS_LAMBDA(const int b, double& acc) { acc += r(b); }, e);
    return {{"released", e}};
  }
  // run.json: the count and each break in order (step, then bond), stresses in GPa.
  void record(nlohmann::json& rec) const override {
    constexpr double to_GPa = constants::GPa_per_eV_A3;
    auto step = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.break_step);
    auto mode = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.mode);
    auto st = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.stresses);
    auto rel = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.released);
    auto strength = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.strength);
    std::vector<int> order;
    for (int b = 0; b < static_cast<int>(step.extent(0)); ++b)
      if (step(b) >= 0) order.push_back(b);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return step(a) < step(b); });
    nlohmann::json breaks = nlohmann::json::array();
    double released = 0;
    for (int b : order) {
      released += rel(b);
      if (breaks.size() < kMaxListed)
        breaks.push_back({{"step", step(b)},
                          {"bond", b},
                          {"mode", mode(b) == kBondTension ? "tension" : "shear"},
                          {"sigma_GPa", st(b, 0) * to_GPa},
                          {"tau_GPa", st(b, 1) * to_GPa},
                          {"tensile_strength_GPa", strength(b, 4) * to_GPa},
                          {"shear_strength_GPa", strength(b, 5) * to_GPa},
                          {"energy_eV", rel(b)}});
    }
    rec["fracture"] = {{"broken_bonds", order.size()},
                       {"released_energy_eV", released},
                       {"breaks", breaks},
                       {"breaks_listed", breaks.size()}};
  }
  void checkpoint_views(StateRegistry<ExecSpace>& r) const override {
    r.add("fracture.strength", v_.strength, {ValueRule::positive(), ValueRule::as_built()});
    r.add("fracture.break_step", v_.break_step, {ValueRule::integers_from(-1, "-1 (intact) or a step")});
    r.add("fracture.mode", v_.mode, {ValueRule::integers_in(0, 2, "0 (intact), 1 (tension) or 2 (shear)")});
    r.add("fracture.stresses", v_.stresses, {ValueRule::finite()});
    r.add("fracture.released", v_.released, {ValueRule::finite()});
  }

  static constexpr std::size_t kMaxListed = 10000;  // breaks listed in run.json (all are counted)

 private:
  // One line per bond that broke at `step` (read only on steps with breaks).
  void note_breaks(const S& s, long step) {
    constexpr double to_GPa = constants::GPa_per_eV_A3;
    auto at = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.break_step);
    auto mode = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.mode);
    auto st = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v_.stresses);
    auto ends = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.bond_ends);
    for (int b = 0; b < static_cast<int>(at.extent(0)); ++b) {
      if (at(b) != step) continue;
      char line[200];
      std::snprintf(line, sizeof line,
                    "fracture: step %ld: bond %d (elements %d-%d) broke in %s, sigma %.4g GPa, tau %.4g GPa", step, b,
                    ends(b, 0), ends(b, 1), mode(b) == kBondTension ? "tension" : "shear", st(b, 0) * to_GPa,
                    st(b, 1) * to_GPa);
      notes_.push_back(line);
    }
  }

  BondLoads<ExecSpace> loads_;
  BondFractureViews<ExecSpace> v_;
  bool changed_ = false;
  std::vector<std::string> notes_;
};

}  // namespace cntdem
