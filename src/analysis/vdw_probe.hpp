#pragma once
// Cheap measurements of the vdW model alone, for tests and the accuracy study: the vdW stage
// of a scene (any [vdw] knob setting) on bare element positions, without bonds, integrator or
// outputs. One probe builds its law once (the Eq. (2) table included) and can then be
// re-evaluated at any number of configurations.
//
//   VdwProbe<Kokkos::DefaultHostExecutionSpace> probe(scene, build_system(scene));
//   double E = probe.energy(x);                  // eV, vdW energy at positions x (n*3)
//   probe.evaluate(x, &E, &F);                   // and the forces, eV/A
//
// Helpers below build the two-tube scenes the study and the tests use.
#include <string>
#include <vector>

#include "system/host_system.hpp"
#include "run/kernel_timers.hpp"
#include "run/vdw_stage.hpp"
#include "scene/scene.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
class VdwProbe {
 public:
  VdwProbe(const Scene& sc, const HostSystem& h)
      : n_(h.n), s_(make_state(h)), stage_(s_, sc, h.types.at(0), vdw_neighbor_params(sc, h.types.at(0))) {}

  int size() const { return n_; }

  // Energy (and forces, if F is given) at positions x (n*3, A).
  void evaluate(const std::vector<double>& x, double* E, std::vector<double>* F = nullptr) {
    auto xm = Kokkos::create_mirror_view(s_.x);
    for (int i = 0; i < n_; ++i)
      for (int c = 0; c < 3; ++c) xm(i, c) = x[3 * i + c];
    Kokkos::deep_copy(s_.x, xm);
    Kokkos::deep_copy(s_.force, 0.0);
    stage_.compute(s_, StepContext{}, timers_);
    stage_.check();
    if (E) *E = stage_.energies().front().second;
    if (F) {
      auto fm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s_.force);
      F->resize(3 * n_);
      for (int i = 0; i < n_; ++i)
        for (int c = 0; c < 3; ++c) (*F)[3 * i + c] = fm(i, c);
    }
  }
  double energy(const std::vector<double>& x) {
    double E = 0;
    evaluate(x, &E);
    return E;
  }
  // Per element: pairs / active terms it observes.
  std::vector<int> contacts() const {
    auto cm = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), stage_.contact_count());
    return std::vector<int>(cm.data(), cm.data() + n_);
  }
  const KernelTimers& timers() const { return timers_; }

 private:
  static SystemState<ExecSpace> make_state(const HostSystem& h) {
    auto s = allocate_state<ExecSpace>(h.n, 0);
    auto tube = Kokkos::create_mirror_view(s.tube);
    auto index = Kokkos::create_mirror_view(s.index);
    for (int i = 0; i < h.n; ++i) tube(i) = h.tube[i], index(i) = h.index[i];
    Kokkos::deep_copy(s.tube, tube);
    Kokkos::deep_copy(s.index, index);
    set_built_topology(s, chain_topology(h.n, h.bonds, h.tube));  // no bond forces, but the chains' exclusion
    return s;
  }
  int n_;
  SystemState<ExecSpace> s_;
  VdwStage<ExecSpace> stage_;
  KernelTimers timers_;
};

// The [vdw] knobs of a study setting, written as a scene's [vdw] table.
struct VdwKnobs {
  std::string rule = "nearest", energy = "eq1", cutoff = "hard";
  double taper_width = 0;  // A, 0 = default
  std::string label() const { return rule + "/" + energy + "/" + cutoff; }
  std::string toml() const;
};

// Two straight tubes of a preset: tube "a" (na elements) along x centred at the origin, tube "b"
// (nb elements) centred at (shift, distance, 0) along (cos angle, 0, sin angle): so `distance`
// is the closest approach of the two axes and `shift` slides b along a's axis.
std::string two_tube_scene(const VdwKnobs& k, int na, int nb, double distance, double shift, double angle_deg,
                           const std::string& preset = "paper-mwcnt");

// vdW energy (eV) of two parallel tubes, a short one (n_short elements) beside the middle of a long
// one (n_long), at centre distance L and each axial offset (A) in `offsets`: the sliding profile.
// The short tube stays far from the long one's ends, so with an offset-independent rule the profile
// is flat; its peak-to-peak is the artificial sliding barrier. Host backend.
std::vector<double> vdw_sliding_profile(const VdwKnobs& k, double L, const std::vector<double>& offsets,
                                        int n_short = 12, int n_long = 40);

// vdW energy (eV) of two tubes crossing at `angle_deg` with axes `distance` apart. Host backend.
double vdw_crossing_energy(const VdwKnobs& k, double distance, double angle_deg, int elements = 40);

}  // namespace cntdem
