#pragma once
// Element, bond and drive state as structure-of-arrays Kokkos Views in the
// memory space of the execution space the simulation runs on.
#include <Kokkos_Core.hpp>

#include "dof_bits.hpp"
#include "periodic_box.hpp"

namespace cntdem {

// Where a backend's Views live *and run*: their allocation, fills and copies
// execute on ExecSpace. With the memory space alone, a Serial run's Views
// would belong to the host's default space (OpenMP) and wake its threads.
template <class ExecSpace>
using DeviceOf = Kokkos::Device<ExecSpace, typename ExecSpace::memory_space>;

template <class ExecSpace>
struct SystemState {
  using exec_space = ExecSpace;
  using mem_space = DeviceOf<ExecSpace>;
  using Vec = Kokkos::View<double* [3], mem_space>;
  using Quat = Kokkos::View<double* [4], mem_space>;
  using Scalar = Kokkos::View<double*, mem_space>;
  using Int = Kokkos::View<int*, mem_space>;

  int n = 0;        // elements
  int n_bonds = 0;  // parallel bonds
  PeriodicBox box;  // pair displacements go through box.minimum_image

  // element state
  Vec x, v, omega, force, torque;
  Quat q;
  Scalar mass, inertia, radius;
  Int tube, index, dof_mask;
  // Chain topology from the bonds (kernels/chain_topology.hpp): the bonded neighbours along the
  // chain (-1 at a free end), the connected piece of chain (initially the tube id) and the
  // position along it (initially the index). The multi rule's tangents and the nearest rule's
  // runs read these, not (tube, index), so a broken bond splits a tube for them.
  Int chain_prev, chain_next, fragment, chain_pos;
  // The length of the element's tube if it was built closed through a periodic box, else 0; set
  // once. The vdW exclusion is by the tube as built: same tube and chain_distance(index, index,
  // tube_loop) below the exclusion index, broken bonds or not -- the two faces of a broken bond
  // sit one bond length apart, deep in the tube-tube law's repulsive core, which has no meaning
  // for them (measured: a film's first break sent E_vdW from -1882 to +308 eV and shattered it).
  Int tube_loop;

  // bonds: ends (i = end 0, j = end 1) and per-bond stiffnesses
  Kokkos::View<int* [2], mem_space> bond_ends;
  Kokkos::View<double* [4], mem_space> bond_stiffness;  // kn*A, ks*A, ks*J, kn*Ib
  // 1 while a bond holds, 0 once it broke (the fracture effect): a broken bond carries no load
  Int bond_intact;
  // element -> bond incidence (CSR); entry = 2*bond + end
  Int incidence_offsets, incidence;
};

// Elements apart along their chain (chain_pos difference), the shorter way round a closed loop
// of `loop` elements (loop = 0: an open chain). The vdW exclusion compares this with its index.
KOKKOS_INLINE_FUNCTION int chain_distance(const int pos_a, const int pos_b, const int loop) {
  const int d = pos_a > pos_b ? pos_a - pos_b : pos_b - pos_a;
  return (loop > 0 && loop - d < d) ? loop - d : d;
}

template <class ExecSpace>
SystemState<ExecSpace> allocate_state(int n, int n_bonds) {
  SystemState<ExecSpace> s;
  s.n = n;
  s.n_bonds = n_bonds;
  using S = SystemState<ExecSpace>;
  s.x = typename S::Vec("cntdem::x", n);
  s.v = typename S::Vec("cntdem::v", n);
  s.omega = typename S::Vec("cntdem::omega", n);
  s.force = typename S::Vec("cntdem::force", n);
  s.torque = typename S::Vec("cntdem::torque", n);
  s.q = typename S::Quat("cntdem::q", n);
  s.mass = typename S::Scalar("cntdem::mass", n);
  s.inertia = typename S::Scalar("cntdem::inertia", n);
  s.radius = typename S::Scalar("cntdem::radius", n);
  s.tube = typename S::Int("cntdem::tube", n);
  s.index = typename S::Int("cntdem::index", n);
  s.dof_mask = typename S::Int("cntdem::dof_mask", n);
  s.chain_prev = typename S::Int("cntdem::chain_prev", n);
  s.chain_next = typename S::Int("cntdem::chain_next", n);
  s.fragment = typename S::Int("cntdem::fragment", n);
  s.chain_pos = typename S::Int("cntdem::chain_pos", n);
  s.tube_loop = typename S::Int("cntdem::tube_loop", n);
  {  // no bonds yet: every element a chain of its own (set_chain_topology replaces this)
    auto frag = Kokkos::create_mirror_view(s.fragment);
    for (int i = 0; i < n; ++i) frag(i) = i;
    Kokkos::deep_copy(s.fragment, frag);
    Kokkos::deep_copy(s.chain_prev, -1);
    Kokkos::deep_copy(s.chain_next, -1);
  }
  s.bond_ends = Kokkos::View<int* [2], typename S::mem_space>("cntdem::bond_ends", n_bonds);
  s.bond_stiffness = Kokkos::View<double* [4], typename S::mem_space>("cntdem::bond_stiffness", n_bonds);
  s.bond_intact = typename S::Int("cntdem::bond_intact", n_bonds);
  Kokkos::deep_copy(s.bond_intact, 1);
  s.incidence_offsets = typename S::Int("cntdem::incidence_offsets", n + 1);
  s.incidence = typename S::Int("cntdem::incidence", 2 * n_bonds);
  return s;
}

}  // namespace cntdem
