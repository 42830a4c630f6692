#pragma once
// Chain topology from the bonds: per element the bonded neighbours along its chain
// (chain_prev, chain_next; -1 at a free end), the connected piece of chain it belongs to
// (fragment) and its position along that piece (chain_pos, from 0 at the piece's lower-id end).
// The multi rule's tangents and stencils and the nearest rule's runs read these, so that a broken
// bond splits a tube into two pieces for them. The vdW exclusion does not: it is by the tube as
// built (SystemState::tube_loop), so the two faces of a broken bond, one bond length apart, never
// meet in the tube-tube law's repulsive core.
//
// For open tubes as built (bonds between consecutive elements of each tube, a ring closed by vdW
// and not by a bond) this is exactly the (tube, index) adjacency: chain_prev(i) = i - 1 and
// chain_next(i) = i + 1 inside a tube, fragment = tube, chain_pos = index. A tube closed through
// a periodic box is a loop: its first and last elements are each other's prev and next.
//
// Computed on the host, serially and in a fixed order (deterministic): at upload from the host
// system's bonds, and again by recompute_chain_topology() from a mask of intact bonds (a fracture
// effect's call after breaking bonds; the neighbour list must then be rebuilt, see
// NeighborList::invalidate(), since its run info is taken at a build).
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
  std::vector<int> loop;  // per element: its piece's length if that piece is a closed loop, else 0
};

// The topology of n elements joined by the bonds whose `active` flag is set (all of them when
// `active` is empty). Each connected piece is an open chain or a closed loop (a tube closed
// through a periodic box); an element with more than two bonds is refused (std::invalid_argument).
// An open piece is walked from its lower-id end (chain_pos 0 there, prev = -1); a loop from its
// lowest id towards that element's first-bonded neighbour, with prev of the start the last
// element walked and loop = its length. Fragment ids: the piece that holds the first (lowest-id)
// element of a tube gets that tube's id; every other piece, in order of its first element, gets
// the next id above the largest tube id.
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
  t.loop.assign(n, 0);
  int next_id = max_tube + 1;
  auto id_for = [&](const int first) {
    return (tube[first] >= 0 && first_of_tube[tube[first]] == first) ? tube[first] : -1;
  };
  // Open pieces first (walked from their free ends), then loops: every element left is on one.
  // Ids of pieces that are no tube's first go in order of each piece's lowest element.
  std::vector<int> piece_min;  // lowest element of each piece that needs an id, in walk order
  std::vector<std::vector<int>> pieces;
  for (int pass = 0; pass < 2; ++pass)
    for (int head = 0; head < n; ++head) {
      if (t.fragment[head] != -1) continue;
      if (pass == 0 && adj[head][1] >= 0) continue;  // inside a chain, or on a loop
      std::vector<int> walk;
      int prev = -1, cur = head;
      for (;;) {
        walk.push_back(cur);
        t.fragment[cur] = -2;  // visited; the id follows
        // the neighbour that is not the one we came from (a head has at most one; a loop's start
        // goes to its first-bonded neighbour)
        const int step = (cur == head && pass == 1) ? adj[cur][0] : (adj[cur][0] == prev ? adj[cur][1] : adj[cur][0]);
        if (step < 0 || step == head) break;
        prev = cur;
        cur = step;
      }
      const int len = static_cast<int>(walk.size());
      if (pass == 1 && len < 3)
        throw std::invalid_argument("chain topology: elements " + std::to_string(walk[0]) + " and " +
                                    std::to_string(walk[len - 1]) + " are joined by two bonds");
      for (int p = 0; p < len; ++p) {
        const int e = walk[p];
        t.pos[e] = p;
        t.prev[e] = p > 0 ? walk[p - 1] : (pass == 1 ? walk[len - 1] : -1);
        t.next[e] = p + 1 < len ? walk[p + 1] : (pass == 1 ? walk[0] : -1);
        t.loop[e] = pass == 1 ? len : 0;
      }
      pieces.push_back(walk);
      piece_min.push_back(*std::min_element(walk.begin(), walk.end()));
    }
  // ids: a tube's first element names its piece; the others by lowest element
  std::vector<std::size_t> order(pieces.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = k;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return piece_min[a] < piece_min[b]; });
  for (const std::size_t k : order) {
    int id = -1;
    for (const int e : pieces[k])
      if (id_for(e) >= 0) id = id_for(e);
    if (id < 0) id = next_id++;
    for (const int e : pieces[k]) t.fragment[e] = id;
  }
  return t;
}

// Writes a topology into the state's Views (in place: every copy of the state sees it).
template <class ExecSpace>
void set_chain_topology(const SystemState<ExecSpace>& s, const ChainTopology& t) {
  if (static_cast<int>(t.prev.size()) != s.n || static_cast<int>(t.next.size()) != s.n ||
      static_cast<int>(t.fragment.size()) != s.n || static_cast<int>(t.pos.size()) != s.n ||
      static_cast<int>(t.loop.size()) != s.n)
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

// The topology as built (every bond intact): also sets each element's tube_loop, which stays.
template <class ExecSpace>
void set_built_topology(const SystemState<ExecSpace>& s, const ChainTopology& t) {
  set_chain_topology(s, t);
  auto m = Kokkos::create_mirror_view(s.tube_loop);
  for (int i = 0; i < s.n; ++i) m(i) = t.loop[i];
  Kokkos::deep_copy(s.tube_loop, m);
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
