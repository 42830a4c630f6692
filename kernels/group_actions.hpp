#pragma once
// Loads and kinematic constraints on groups of elements (a contiguous id
// range). Constraints mark the degrees of freedom they drive in dof_mask and
// set their velocity; the integrator then leaves those velocities alone.
// Loads add to the unbalanced force, so residual-force checks see them.
#include "system_state.hpp"
#include "vec3.hpp"

namespace cntdem {

enum class ActionKind { Fix, Velocity, AngularVelocity, Force, Moment };

struct GroupAction {
  ActionKind kind = ActionKind::Fix;
  int first = 0, count = 0;  // element id range [first, first + count)
  Vec3<double> value;        // velocity (A/ps), angular velocity (rad/ps), total force (eV/A) or moment (eV)
  int fix_mask = kDofAll;    // for Fix: which DOFs are held
};

// factor: the ramp factor of the stage at this step (0..1).
template <class ExecSpace>
void apply_group_action(const SystemState<ExecSpace>& s, const GroupAction& a, double factor) {
  auto v = s.v, w = s.omega, f = s.force, t = s.torque;
  auto mask = s.dof_mask;
  const GroupAction act = a;
  const Vec3<double> val = a.value * factor;
  const double share = 1.0 / a.count;
  Kokkos::parallel_for(
      "cntdem::actions::group", Kokkos::RangePolicy<ExecSpace>(a.first, a.first + a.count), KOKKOS_LAMBDA(const int i) {
        const double vv[3] = {val.x, val.y, val.z};
        switch (act.kind) {
          case ActionKind::Fix:
            mask(i) |= act.fix_mask;
            for (int c = 0; c < 3; ++c) {
              if (act.fix_mask & (1 << c)) v(i, c) = 0;
              if (act.fix_mask & (8 << c)) w(i, c) = 0;
            }
            break;
          case ActionKind::Velocity:
            mask(i) |= kDofX | kDofY | kDofZ;
            for (int c = 0; c < 3; ++c) v(i, c) = vv[c];
            break;
          case ActionKind::AngularVelocity:
            mask(i) |= kDofRx | kDofRy | kDofRz;
            for (int c = 0; c < 3; ++c) w(i, c) = vv[c];
            break;
          case ActionKind::Force:
            for (int c = 0; c < 3; ++c) f(i, c) += vv[c] * share;
            break;
          case ActionKind::Moment:
            for (int c = 0; c < 3; ++c) t(i, c) += vv[c] * share;
            break;
        }
      });
}

template <class ExecSpace>
void clear_dof_mask(const SystemState<ExecSpace>& s) {
  Kokkos::deep_copy(s.dof_mask, 0);
}

}  // namespace cntdem
