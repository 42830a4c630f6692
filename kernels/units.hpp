#pragma once
// Unit conversion needed inside kernels (LAMMPS "metal" units: A, eV, ps, amu).
namespace cntdem {
// 1 eV/(A amu) expressed in A/ps^2: converts force/mass to acceleration.
inline constexpr double kAccel = 9648.533212331002;
}  // namespace cntdem
