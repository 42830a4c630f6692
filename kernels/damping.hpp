#pragma once
// Damping force laws, applied to the unbalanced force of each free degree of
// freedom just before it is integrated.
//  - local (non-viscous) damping as in PFC: each component reduced by
//    alpha*|F| against the sign of its velocity; it removes energy without
//    biasing the static solution;
//  - global viscous damping at a rate gamma (1/ps): F -= gamma * m * v.
#include "kokkos_compat.hpp"
#include "units.hpp"

namespace cntdem {

struct Damping {
  double local_alpha = 0;   // dimensionless, 0..1
  double viscous_rate = 0;  // 1/ps

  // f: force component (eV/A, or torque eV); v: velocity component;
  // inertia: mass (amu) or moment of inertia (amu A^2).
  KOKKOS_INLINE_FUNCTION double apply(double f, double v, double inertia) const {
    const double sgn = v > 0 ? 1.0 : (v < 0 ? -1.0 : 0.0);
    const double local = f - local_alpha * math::fabs(f) * sgn;
    // the viscous term costs a division: skipped when off (subtracting 0 * m v / kAccel gives
    // the same value for any finite velocity, up to the sign of a zero force)
    return viscous_rate != 0 ? local - viscous_rate * inertia * v / kAccel : local;
  }
};

}  // namespace cntdem
