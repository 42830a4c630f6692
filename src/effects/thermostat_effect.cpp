// Langevin thermostat: translational and rotational, with noise from a
// counter-based hash (kernels/langevin.hpp, kernels/counter_rng.hpp; stage:
// src/run/thermostat_stage.hpp). A stage may set its own temperature, or a
// ramp, in [stage.thermostat] (src/scene/scene_parser.cpp).
#include "effects/effect_catalog.hpp"

namespace cntdem {

EffectSchema thermostat_effect_schema() {
  EffectSchema e;
  e.name = "thermostat";
  e.description =
      "Langevin thermostat: friction m/tau and matching random forces (and torques) on every element, "
      "the exact Ornstein-Uhlenbeck step of the velocities each step";
  e.section = "thermostat";
  e.keys = {KeySchema::quantity("temperature", Dimension::Temperature, "K", 0, 1e5, "300 K",
                                "the bath's temperature; a stage may set its own or a ramp in [stage.thermostat] "
                                "(temperature, temperature_end)",
                                300),
            KeySchema::quantity("damping_time", Dimension::Time, "ps", 1e-3, 1e6, "1 ps",
                                "tau: the velocities relax as exp(-t/tau), friction m/tau; diffusion kT tau/m", 1),
            KeySchema::choice("rotational", {"yes", "no"}, "yes",
                              "also thermostat the rotations (friction I/tau, random torques)"),
            KeySchema::number("seed", 0, 1e15, "1", "seed of the noise (a whole number): the same on every backend", 1),
            KeySchema::choice("allow_damping", {"no", "yes"}, "no",
                              "yes: allow local or viscous damping alongside (their friction has no noise, so the "
                              "temperature comes out below the bath's)")};
  e.point = EffectSchema::Point::Forces;
  e.order = 90;  // last: it reads only velocities, and its sum order stays fixed
  e.energies = {};
  e.state = "none: the noise is a function of (seed, element, step, component)";
  e.needs = "the leapfrog integrator; dynamics stages (no FIRE)";
  return e;
}

}  // namespace cntdem
