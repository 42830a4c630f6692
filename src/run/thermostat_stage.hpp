#pragma once
// The thermostat effect: a Langevin bath at the stage's temperature
// (kernels/langevin.hpp), and the system's translational and rotational
// temperatures for the thermo log, H5MD observables and run record.
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "langevin.hpp"
#include "params/constants.hpp"
#include "run/force_stage.hpp"
#include "scene/scene.hpp"

namespace cntdem {

// The bath's temperature at a stage's progress: its own ramp, or the scene's value.
struct BathSchedule {
  double scene_temperature = 0;                   // K
  std::vector<std::pair<double, double>> stages;  // per stage: start, end (K; < 0: the scene's)
  double at(const int stage, const double progress) const {
    if (stage < 0 || stage >= static_cast<int>(stages.size())) return scene_temperature;
    const double a = stages[stage].first < 0 ? scene_temperature : stages[stage].first;
    const double b = stages[stage].second < 0 ? a : stages[stage].second;
    return a + (b - a) * progress;
  }
};

// Kinetic temperatures over the free degrees of freedom (held ones excluded).
struct KineticTemperatures {
  double translational = 0, rotational = 0;  // K
  long dof_translational = 0, dof_rotational = 0;
};

template <class ExecSpace>
KineticTemperatures kinetic_temperatures(const SystemState<ExecSpace>& s) {
  auto v = s.v, w = s.omega;
  auto mass = s.mass, inertia = s.inertia;
  auto mask = s.dof_mask;
  double kt = 0, kr = 0, nt = 0, nr = 0;
  Kokkos::parallel_reduce(
      "cntdem::thermostat::temperatures", Kokkos::RangePolicy<ExecSpace>(0, s.n),
      KOKKOS_LAMBDA(const int i, double& a, double& b, double& c, double& d) {
        const int m = mask(i);
        for (int k = 0; k < 3; ++k) {
          if (!(m & (1 << k))) a += mass(i) * v(i, k) * v(i, k), c += 1;
          if (!(m & (8 << k))) b += inertia(i) * w(i, k) * w(i, k), d += 1;
        }
      },
      kt, kr, nt, nr);
  KineticTemperatures T;
  T.dof_translational = static_cast<long>(nt);
  T.dof_rotational = static_cast<long>(nr);
  const double to_eV = 1.0 / kAccel;  // amu A^2/ps^2 -> eV
  if (nt > 0) T.translational = kt * to_eV / (nt * constants::boltzmann_eV_K);
  if (nr > 0) T.rotational = kr * to_eV / (nr * constants::boltzmann_eV_K);
  return T;
}

template <class ExecSpace>
class ThermostatStage final : public ForceStage<ExecSpace> {
 public:
  using S = SystemState<ExecSpace>;
  explicit ThermostatStage(const Scene& scene) {
    const EffectParams& p = scene.effect_params.at("thermostat");
    schedule_.scene_temperature = p.number("temperature");
    for (const auto& st : scene.stages) schedule_.stages.push_back({st.temperature, st.temperature_end});
    tau_ = p.number("damping_time");
    rotational_ = p.choice("rotational") == "yes";
    seed_ = static_cast<std::uint64_t>(p.number("seed"));
  }
  std::string label() const override { return "thermostat"; }
  void compute(const S& s, const StepContext& step, KernelTimers& timers) override {
    LangevinParams lp;
    lp.dt = step.dt;
    bath_ = schedule_.at(step.stage, step.progress);
    lp.kT = constants::boltzmann_eV_K * bath_;
    lp.c_trans = std::exp(-step.dt / tau_);
    lp.c_rot = rotational_ ? lp.c_trans : 1.0;
    lp.seed = seed_;
    lp.step = step.step;
    if (step.stage != stage_) {  // the means restart with each stage, once it has settled
      stage_ = step.stage;
      settled_from_ = step.time + 5 * tau_;
      sum_trans_ = sum_rot_ = 0;
      samples_ = 0;
    }
    time_ = step.time;
    timers.time("thermostat::langevin", [&] { apply_langevin(s, lp); });
  }
  std::vector<std::pair<std::string, double>> energies() const override { return {}; }
  std::vector<ThermoExtra> thermo_extras(const S& s, bool measure) override {
    if (!measure) return {{"T_bath", "K", 0}, {"T_trans", "K", 0}, {"T_rot", "K", 0}};
    const KineticTemperatures T = kinetic_temperatures(s);
    if (time_ >= settled_from_) sum_trans_ += T.translational, sum_rot_ += T.rotational, ++samples_;
    last_ = T;
    return {{"T_bath", "K", bath_}, {"T_trans", "K", T.translational}, {"T_rot", "K", T.rotational}};
  }
  void record(nlohmann::json& rec) const override {
    rec["thermostat"] = {
        {"scheme",
         "Langevin, exact Ornstein-Uhlenbeck velocity step as a force before the leapfrog kick (O-B-A); "
         "uniform noise of unit variance from a SplitMix64 hash of (seed, element, step, component)"},
        {"temperature_K", schedule_.scene_temperature},
        {"damping_time_ps", tau_},
        {"rotational", rotational_},
        {"seed", seed_},
        {"last_bath_K", bath_},
        {"final_translational_K", last_.translational},
        {"final_rotational_K", last_.rotational},
        {"degrees_of_freedom_translational", last_.dof_translational},
        {"degrees_of_freedom_rotational", last_.dof_rotational},
        // over the thermo samples of the last stage from 5 damping times after its start
        {"mean_from_time_ps", settled_from_},
        {"samples", samples_},
        {"mean_translational_K", samples_ ? sum_trans_ / samples_ : 0.0},
        {"mean_rotational_K", samples_ ? sum_rot_ / samples_ : 0.0}};
  }

 private:
  BathSchedule schedule_;
  double tau_ = 1;
  bool rotational_ = true;
  std::uint64_t seed_ = 1;
  double bath_ = 0;  // K, at the last compute
  KineticTemperatures last_;
  double sum_trans_ = 0, sum_rot_ = 0;
  long samples_ = 0;
  int stage_ = -2;           // of the last compute
  double time_ = 0;          // ps, of the last compute
  double settled_from_ = 0;  // ps: samples from here on enter the means
};

}  // namespace cntdem
