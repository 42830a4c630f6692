#pragma once
// The upload of a built system into the Views of an execution space: element
// state and static data, the bonds with their stiffnesses and each element's
// incident bonds, the chain topology derived from the bonds, and the box.
#include <vector>

#include "chain_topology.hpp"
#include "run/box_setup.hpp"
#include "scene/scene.hpp"
#include "system/host_system.hpp"
#include "system_state.hpp"

namespace cntdem {

template <class ExecSpace>
SystemState<ExecSpace> upload_system(const Scene& scene, const HostSystem& host) {
  SystemState<ExecSpace> s = allocate_state<ExecSpace>(host.n, static_cast<int>(host.bonds.size()));
  auto x = Kokkos::create_mirror_view(s.x);
  auto v = Kokkos::create_mirror_view(s.v);
  auto w = Kokkos::create_mirror_view(s.omega);
  auto q = Kokkos::create_mirror_view(s.q);
  auto mass = Kokkos::create_mirror_view(s.mass);
  auto inertia = Kokkos::create_mirror_view(s.inertia);
  auto radius = Kokkos::create_mirror_view(s.radius);
  auto tube = Kokkos::create_mirror_view(s.tube);
  auto index = Kokkos::create_mirror_view(s.index);
  for (int i = 0; i < host.n; ++i) {
    for (int c = 0; c < 3; ++c) {
      x(i, c) = host.x[3 * i + c];
      v(i, c) = host.v[3 * i + c];
      w(i, c) = host.omega[3 * i + c];
    }
    for (int c = 0; c < 4; ++c) q(i, c) = host.q[4 * i + c];
    mass(i) = host.mass[i];
    inertia(i) = host.inertia[i];
    radius(i) = host.radius[i];
    tube(i) = host.tube[i];
    index(i) = host.index[i];
  }
  Kokkos::deep_copy(s.x, x);
  Kokkos::deep_copy(s.v, v);
  Kokkos::deep_copy(s.omega, w);
  Kokkos::deep_copy(s.q, q);
  Kokkos::deep_copy(s.mass, mass);
  Kokkos::deep_copy(s.inertia, inertia);
  Kokkos::deep_copy(s.radius, radius);
  Kokkos::deep_copy(s.tube, tube);
  Kokkos::deep_copy(s.index, index);

  const int nb = s.n_bonds;
  auto ends = Kokkos::create_mirror_view(s.bond_ends);
  auto stiff = Kokkos::create_mirror_view(s.bond_stiffness);
  std::vector<int> deg(host.n + 1, 0);
  for (int b = 0; b < nb; ++b) {
    const auto& p = host.types.at(host.tubes.at(host.bond_tube[b]).type);
    ends(b, 0) = host.bonds[b][0];
    ends(b, 1) = host.bonds[b][1];
    stiff(b, 0) = p.kn * p.area;
    stiff(b, 1) = p.ks * p.area;
    stiff(b, 2) = p.ks * p.polar_inertia;
    stiff(b, 3) = p.kn * p.bend_inertia;
    ++deg[host.bonds[b][0] + 1];
    ++deg[host.bonds[b][1] + 1];
  }
  for (int i = 0; i < host.n; ++i) deg[i + 1] += deg[i];
  auto offs = Kokkos::create_mirror_view(s.incidence_offsets);
  auto inc = Kokkos::create_mirror_view(s.incidence);
  std::vector<int> fill(deg.begin(), deg.end() - 1);
  for (int i = 0; i <= host.n; ++i) offs(i) = deg[i];
  for (int b = 0; b < nb; ++b) {
    inc(fill[host.bonds[b][0]]++) = 2 * b + 0;
    inc(fill[host.bonds[b][1]]++) = 2 * b + 1;
  }
  Kokkos::deep_copy(s.bond_ends, ends);
  Kokkos::deep_copy(s.bond_stiffness, stiff);
  Kokkos::deep_copy(s.incidence_offsets, offs);
  Kokkos::deep_copy(s.incidence, inc);
  // chain neighbours, fragments and chain positions from the bonds (kernels/chain_topology.hpp)
  set_built_topology(s, chain_topology(host.n, host.bonds, host.tube));
  s.box = simulation_box(scene, host);  // before any stage forms bonds or lists
  return s;
}

}  // namespace cntdem
