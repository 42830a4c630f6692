#pragma once
// Unit conversion needed inside kernels (LAMMPS "metal" units: A, eV, ps, amu),
// from the one table of constants (src/params/constants.hpp).
#include "params/constants.hpp"

namespace cntdem {
// 1 eV/(A amu) expressed in A/ps^2: converts force/mass to acceleration.
inline constexpr double kAccel = constants::accel_A_ps2_per_eV_A_amu;
}  // namespace cntdem
