#pragma once
// Chain topology from the bonds: per element the bonded neighbours along its chain
// (chain_prev, chain_next; -1 at a free end), the connected piece of chain it belongs to
// (fragment) and its position along that piece (chain_pos, from 0 at the piece's lower-id end).
// The vdW exclusion (same fragment, |chain_pos difference| < exclusion_index), the multi rule's
// tangents and stencils and the nearest rule's runs read these, so that a broken bond splits a
// tube into two pieces whose facing ends then see each other through vdW.
//
// For the tubes built today (bonds between consecutive elements of each tube, a ring closed by
// vdW and not by a bond) this is exactly the (tube, index) adjacency: chain_prev(i) = i - 1 and
// chain_next(i) = i + 1 inside a tube, fragment = tube, chain_pos = index.
//
// Computed on the host, serially and in a fixed order (deterministic): at upload from the host
// system's bonds, and again by recompute_chain_topology() from a mask of intact bonds (a fracture
// effect's call after breaking bonds; the neighbour list must then be rebuilt, see
// NeighborList::invalidate(), since its exclusion and run info are taken at a build).
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "system_state.hpp"

namespace cntdem {

struct ChainTopology {
  std::vector<int> prev, next, fragment, pos;
};

// The topology of n elements joined by the bonds whose `active` flag is set (all of them when
// `active` is empty). Each connected piece must be an open chain: an element with more than two
// bonds, or a closed loop of bonds, is refused (std::invalid_argument). A piece is walked from
// its lower-id end (chain_pos 0 there, prev = -1). Fragment ids: the piece that holds the first
// (lowest-id) element of a tube gets that tube's id; every other piece, in order of its first
// element, gets the next id above the largest tube id.
inline ChainTopology chain_topology(const int n, const std::vector<std::array<int, 2>>& bonds,
                                    const std::vector<int>& tube, const std::vector<unsigned char>& active = {}) {
  if (static_cast<int>(tube.size()) != n)
    throw std::invalid_argument("chain topology: " + std::to_string(tube.size()) + " tube ids for " +
                                std::to_string(n) + " elements");
  if (!active.empty() && active.size() != bonds.size())
    throw std::invalid_argument("chain topology: a bond mask of " + std::to_string(active.size()) + " for " +
                                std::to_string(bonds.size()) + " bonds");
  // up to two bonded neighbours per element, in bond order
  std::vector<std::array<int, 2>> adj(n, {-1, -1});
  for (std::size_t b = 0; b < bonds.size(); ++b) {
    if (!active.empty() && !active[b]) continue;
    const int e[2] = {bonds[b][0], bonds[b][1]};
    if (e[0] < 0 || e[0] >= n || e[1] < 0 || e[1] >= n || e[0] == e[1])
      throw std::invalid_argument("chain topology: bond " + std::to_string(b) + " joins elements " +
                                  std::to_string(e[0]) + " and " + std::to_string(e[1]) + " (of " + std::to_string(n) +
                                  ")");
    for (int end = 0; end < 2; ++end) {
      auto& a = adj[e[end]];
      const int other = e[1 - end];
      if (a[0] < 0)
        a[0] = other;
      else if (a[1] < 0)
        a[1] = other;
      else
        throw std::invalid_argument("chain topology: element " + std::to_string(e[end]) +
                                    " has more than two bonds (a chain branches there)");
    }
  }
  int max_tube = -1;
  for (const int t : tube) max_tube = std::max(max_tube, t);
  std::vector<int> first_of_tube(max_tube + 1, -1);
  for (int i = n - 1; i >= 0; --i)
    if (tube[i] >= 0) first_of_tube[tube[i]] = i;

  ChainTopology t;
  t.prev.assign(n, -1);
  t.next.assign(n, -1);
  t.fragment.assign(n, -1);
  t.pos.assign(n, 0);
  int next_id = max_tube + 1;
  for (int head = 0; head < n; ++head) {
    if (t.fragment[head] >= 0 || adj[head][1] >= 0) continue;  // visited, or inside a chain
    const int id = (tube[head] >= 0 && first_of_tube[tube[head]] == head) ? tube[head] : next_id++;
    int prev = -1, cur = head, pos = 0;
    for (;;) {
      t.fragment[cur] = id;
      t.pos[cur] = pos++;
      t.prev[cur] = prev;
      // the neighbour that is not the one we came from (a head has at most one)
      const int step = adj[cur][0] == prev ? adj[cur][1] : adj[cur][0];
      t.next[cur] = step;
      if (step < 0) break;
      prev = cur;
      cur = step;
    }
  }
  for (int i = 0; i < n; ++i)
    if (t.fragment[i] < 0)
      throw std::invalid_argument("chain topology: element " + std::to_string(i) +
                                  " lies on a closed loop of bonds (a chain must have two free ends)");
  return t;
}

// Writes a topology into the state's Views (in place: every copy of the state sees it).
template <class ExecSpace>
void set_chain_topology(const SystemState<ExecSpace>& s, const ChainTopology& t) {
  if (static_cast<int>(t.prev.size()) != s.n || static_cast<int>(t.next.size()) != s.n ||
      static_cast<int>(t.fragment.size()) != s.n || static_cast<int>(t.pos.size()) != s.n)
    throw std::invalid_argument("set_chain_topology: the topology does not match the state's " + std::to_string(s.n) +
                                " elements");
  auto put = [](const typename SystemState<ExecSpace>::Int& v, const std::vector<int>& h) {
    auto m = Kokkos::create_mirror_view(v);
    for (std::size_t i = 0; i < h.size(); ++i) m(i) = h[i];
    Kokkos::deep_copy(v, m);
  };
  put(s.chain_prev, t.prev);
  put(s.chain_next, t.next);
  put(s.fragment, t.fragment);
  put(s.chain_pos, t.pos);
}

// Recomputes the topology from the state's own bonds (s.bond_ends, s.tube), keeping those whose
// flag in `bond_active` (one per bond) is set, and writes it into the state; returns it.
template <class ExecSpace>
ChainTopology recompute_chain_topology(const SystemState<ExecSpace>& s, const std::vector<unsigned char>& bond_active) {
  if (static_cast<int>(bond_active.size()) != s.n_bonds)
    throw std::invalid_argument("recompute_chain_topology: a bond mask of " + std::to_string(bond_active.size()) +
                                " for " + std::to_string(s.n_bonds) + " bonds");
  auto ends = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.bond_ends);
  auto tube = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.tube);
  std::vector<std::array<int, 2>> bonds(s.n_bonds);
  for (int b = 0; b < s.n_bonds; ++b) bonds[b] = {ends(b, 0), ends(b, 1)};
  const ChainTopology t = chain_topology(s.n, bonds, std::vector<int>(tube.data(), tube.data() + s.n), bond_active);
  set_chain_topology(s, t);
  return t;
}

}  // namespace cntdem
