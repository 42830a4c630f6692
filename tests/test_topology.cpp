// Chain topology from the bonds (kernels/chain_topology.hpp): for intact tubes it is the
// (tube, index) adjacency the kernels used before; a removed bond splits a tube into two
// fragments (free ends, chain positions restarting) for the runs and tangents, while the vdW
// exclusion stays that of the tube as built; a tube closed through a periodic box is a loop.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

#include "backend_harness.hpp"
#include "chain_topology.hpp"
#include "paper_scene.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

std::vector<int> to_host(const Kokkos::View<int*, Kokkos::HostSpace>& v) { return {v.data(), v.data() + v.extent(0)}; }

template <class E>
ChainTopology download_topology(const SystemState<E>& s) {
  auto get = [](const typename SystemState<E>::Int& v) {
    return to_host(Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v));
  };
  return {get(s.chain_prev), get(s.chain_next), get(s.fragment), get(s.chain_pos)};
}

// What the kernels read from (tube, index) before: the neighbours along a tube, the tube, the index.
void expect_tube_index_adjacency(const HostSystem& h, const ChainTopology& t) {
  ASSERT_EQ(static_cast<int>(t.prev.size()), h.n);
  for (int i = 0; i < h.n; ++i) {
    const bool prev = i > 0 && h.tube[i - 1] == h.tube[i] && h.index[i - 1] == h.index[i] - 1;
    const bool next = i + 1 < h.n && h.tube[i + 1] == h.tube[i] && h.index[i + 1] == h.index[i] + 1;
    ASSERT_EQ(t.prev[i], prev ? i - 1 : -1) << "element " << i;
    ASSERT_EQ(t.next[i], next ? i + 1 : -1) << "element " << i;
    ASSERT_EQ(t.fragment[i], h.tube[i]) << "element " << i;
    ASSERT_EQ(t.pos[i], h.index[i]) << "element " << i;
  }
}

std::string tubes_scene(const std::vector<int>& elements, const std::string& rule) {
  std::string s = "[scene]\nname = \"topo\"\neffects = [\"vdw\"]\n[vdw]\nrule = \"" + rule + "\"\n";
  for (std::size_t k = 0; k < elements.size(); ++k)
    s += "[[tube]]\nname = \"t" + std::to_string(k) +
         "\"\npreset = \"paper-mwcnt\"\nelements = " + std::to_string(elements[k]) + "\ncenter = [\"0 A\", \"" +
         std::to_string(200.0 * k) + " A\", \"0 A\"]\n";
  return s + "[[stage]]\nsteps = 1\n";
}

// n elements of spacing T on an arc of radius rc in the xy plane (a bent tube).
std::vector<double> arc(int n, double T, double rc) {
  std::vector<double> x(3 * n, 0.0);
  for (int e = 0; e < n; ++e) {
    const double th = (e - 0.5 * (n - 1)) * T / rc;
    x[3 * e] = rc * std::sin(th);
    x[3 * e + 1] = rc * (1 - std::cos(th));
  }
  return x;
}

template <class E>
void set_positions(const Simulation<E>& sim, const std::vector<double>& x) {
  auto m = Kokkos::create_mirror_view(sim.state().x);
  for (std::size_t i = 0; i < m.extent(0); ++i)
    for (int c = 0; c < 3; ++c) m(i, c) = x[3 * i + c];
  Kokkos::deep_copy(sim.state().x, m);
}

// Whether j is in i's neighbour row.
template <class E>
bool listed(const NeighborList<E>& nl, int i, int j) {
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.offsets());
  auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.neighbors());
  for (NeighborOffset k = off(i); k < off(i + 1); ++k)
    if (nb(k) == j) return true;
  return false;
}

template <class E>
std::vector<std::vector<int>> rows(const NeighborList<E>& nl, int n) {
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.offsets());
  auto nb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nl.neighbors());
  std::vector<std::vector<int>> r(n);
  for (int i = 0; i < n; ++i) r[i].assign(nb.data() + off(i), nb.data() + off(i + 1));
  return r;
}

// The host system without the bond that joins elements a and a + 1.
HostSystem without_bond(HostSystem h, int a) {
  for (std::size_t b = 0; b < h.bonds.size(); ++b)
    if (h.bonds[b][0] == a && h.bonds[b][1] == a + 1) {
      h.bonds.erase(h.bonds.begin() + b);
      h.bond_tube.erase(h.bond_tube.begin() + b);
      return h;
    }
  throw std::logic_error("no such bond");
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(ChainTopologyTest);

// Straight tubes of the builder, a generated film and the paper ring: the topology the bonds
// give is the (tube, index) adjacency; the ring's ends are free (it closes through vdW).
TYPED_TEST(ChainTopologyTest, IntactTubesAreTheTubeIndexAdjacency) {
  using E = TypeParam;
  const std::vector<std::string> texts = {
      tubes_scene({12, 2, 30, 3}, "nearest"),
      "[scene]\nname = \"gen\"\neffects = [\"vdw\"]\n[generator]\ntype = \"film\"\nelements = 3000\nseed = 3\n"
      "preset = \"paper-mwcnt\"\ntube_elements = 50\n[[stage]]\nsteps = 1\n"};
  std::vector<Scene> scenes;
  for (const auto& t : texts) scenes.push_back(parse_paper_scene(t, "test"));
  scenes.push_back(builtin_ring_scene());
  for (const Scene& sc : scenes) {
    const HostSystem h = build_system(sc);
    Simulation<E> sim(sc, h);
    const ChainTopology t = download_topology(sim.state());
    expect_tube_index_adjacency(h, t);
    if (h.tubes.size() == 1) {  // the ring: one chain, open
      EXPECT_EQ(t.prev.front(), -1);
      EXPECT_EQ(t.next.back(), -1);
    }
  }
}

// The recompute function: a bond broken in the middle of a tube gives two fragments, free ends
// at the break, chain positions restarting; the first piece keeps the tube id, the second gets
// the next id above every tube's. Restoring the bond restores the tube.
TYPED_TEST(ChainTopologyTest, RecomputeFromBondMaskSplitsATube) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(tubes_scene({20, 8}, "nearest"), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  const auto s = sim.state();  // shares the Views
  ASSERT_EQ(s.n_bonds, 26);
  std::vector<unsigned char> mask(s.n_bonds, 1);
  mask[9] = 0;  // joins elements 9 and 10 (bond b joins b and b + 1 in tube 0)
  const ChainTopology t = recompute_chain_topology(s, mask);
  const ChainTopology d = download_topology(s);
  EXPECT_EQ(d.prev, t.prev);
  EXPECT_EQ(d.next, t.next);
  EXPECT_EQ(d.fragment, t.fragment);
  EXPECT_EQ(d.pos, t.pos);
  for (int i = 0; i < 28; ++i) {
    const int frag = i < 10 ? 0 : (i < 20 ? 2 : 1);
    const int first = i < 10 ? 0 : (i < 20 ? 10 : 20), last = i < 10 ? 9 : (i < 20 ? 19 : 27);
    EXPECT_EQ(t.fragment[i], frag) << "element " << i;
    EXPECT_EQ(t.pos[i], i - first) << "element " << i;
    EXPECT_EQ(t.prev[i], i == first ? -1 : i - 1) << "element " << i;
    EXPECT_EQ(t.next[i], i == last ? -1 : i + 1) << "element " << i;
  }
  // the same as removing the bond from the host system before the upload
  const HostSystem hs = without_bond(h, 9);  // (a Simulation keeps references to its scene and host system)
  Simulation<E> split(sc, hs);
  const ChainTopology u = download_topology(split.state());
  EXPECT_EQ(u.prev, t.prev);
  EXPECT_EQ(u.next, t.next);
  EXPECT_EQ(u.fragment, t.fragment);
  EXPECT_EQ(u.pos, t.pos);
  // every bond intact again: the tubes as built
  recompute_chain_topology(s, std::vector<unsigned char>(s.n_bonds, 1));
  expect_tube_index_adjacency(h, download_topology(s));
}

// Branching bonds and doubled bonds are refused, as are masks and ends that do not fit.
TYPED_TEST(ChainTopologyTest, RefusesBranchesDoubledBondsAndBadInput) {
  const std::vector<int> tube(4, 0);
  EXPECT_THROW(chain_topology(4, {{0, 1}, {1, 2}, {1, 3}}, tube), std::invalid_argument);  // branch
  EXPECT_THROW(chain_topology(4, {{0, 1}, {0, 1}}, tube), std::invalid_argument);          // doubled bond
  EXPECT_THROW(chain_topology(4, {{0, 4}}, tube), std::invalid_argument);
  EXPECT_THROW(chain_topology(4, {{2, 2}}, tube), std::invalid_argument);
  EXPECT_THROW(chain_topology(4, {{0, 1}}, tube, {1, 1}), std::invalid_argument);
  EXPECT_THROW(chain_topology(3, {}, tube), std::invalid_argument);
  // a loop broken by the mask is an open chain again, walked from its lower-id end
  const ChainTopology t = chain_topology(4, {{0, 1}, {1, 2}, {2, 3}, {3, 0}}, tube, {1, 0, 1, 1});
  // (chain 1-0-3-2: elements 1 and 2 are its ends)
  EXPECT_EQ(t.prev, (std::vector<int>{1, -1, 3, 0}));
  EXPECT_EQ(t.next, (std::vector<int>{3, 0, -1, 2}));
  EXPECT_EQ(t.pos, (std::vector<int>{1, 0, 3, 2}));
  EXPECT_EQ(t.fragment, (std::vector<int>(4, 0)));  // it holds tube 0's first element: that tube's id
}

// A tube with its middle bond removed keeps its vdW exclusion as built: the facing ends, one bond
// length apart (deep in the tube-tube law's core), are not listed, the split tube's rows are the
// intact tube's, while two tubes built apart at the same positions do list their facing ends.
// Both pair rules; and the recompute path (with NeighborList::invalidate) lists the same pairs.
TYPED_TEST(ChainTopologyTest, SplitTubeKeepsItsExclusion) {
  using E = TypeParam;
  for (const std::string rule : {"nearest", "multi"}) {
    SCOPED_TRACE(rule);
    const Scene one = parse_paper_scene(tubes_scene({40}, rule), "test");
    const Scene two = parse_paper_scene(tubes_scene({20, 20}, rule), "test");
    ASSERT_STREQ(name_of(one.vdw.rule), rule.c_str());
    const HostSystem h = build_system(one);
    const std::vector<double> x = arc(40, h.types.at(0).spacing, 60.0);

    const HostSystem hs = without_bond(h, 19), h2 = build_system(two);
    Simulation<E> intact(one, h), split(one, hs), pair(two, h2);
    for (auto* sim : {&intact, &split, &pair}) {
      set_positions(*sim, x);
      sim->compute_forces();
    }
    const auto& nl_intact = intact.vdw()->neighbors();
    const auto& nl_split = split.vdw()->neighbors();
    EXPECT_FALSE(listed(nl_intact, 19, 20));
    EXPECT_FALSE(listed(nl_split, 19, 20));
    EXPECT_FALSE(listed(nl_split, 18, 21));
    EXPECT_TRUE(listed(pair.vdw()->neighbors(), 19, 20));
    EXPECT_TRUE(listed(pair.vdw()->neighbors(), 20, 19));
    EXPECT_EQ(rows(nl_split, 40), rows(nl_intact, 40));
    const double e_split = split.thermo().energy("vdw");
    EXPECT_TRUE(std::isfinite(e_split));
    EXPECT_EQ(e_split, intact.thermo().energy("vdw"));
    EXPECT_GT(pair.thermo().energy("vdw"), e_split + 1.0);  // eV: the separate tubes' facing ends repel

    // the recompute path on the intact tube's state, with a list of its own
    const auto s = intact.state();
    NeighborList<E> nl(s, vdw_neighbor_params(one, h.types.at(0)));
    nl.build(s);
    const auto before = rows(nl, 40);
    std::vector<unsigned char> mask(s.n_bonds, 1);
    mask[19] = 0;
    recompute_chain_topology(s, mask);
    EXPECT_FALSE(nl.needs_rebuild(s));  // nothing moved ...
    nl.invalidate();
    EXPECT_TRUE(nl.needs_rebuild(s));  // ... but the topology changed (the runs)
    nl.build(s);
    EXPECT_FALSE(listed(nl, 19, 20));
    EXPECT_EQ(rows(nl, 40), before);
  }
}

// A closed loop (a tube closed through a periodic box: bonds 0-1, 1-2, ..., 4-0) is walked from
// its lowest id, its ends joined (prev of 0 is 4), with its length in loop; the chain distance
// goes the shorter way round, so the seam's neighbours are 1 apart, as the vdW exclusion needs.
// Breaking one bond opens it into a chain walked from its lower free end.
TYPED_TEST(ChainTopologyTest, ClosedLoopsJoinTheirEnds) {
  const std::vector<int> tube = {0, 0, 0, 0, 0, 1, 1};
  const std::vector<std::array<int, 2>> bonds = {{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 0}, {5, 6}};
  const ChainTopology t = chain_topology(7, bonds, tube);
  EXPECT_EQ(t.prev, (std::vector<int>{4, 0, 1, 2, 3, -1, 5}));
  EXPECT_EQ(t.next, (std::vector<int>{1, 2, 3, 4, 0, 6, -1}));
  EXPECT_EQ(t.pos, (std::vector<int>{0, 1, 2, 3, 4, 0, 1}));
  EXPECT_EQ(t.fragment, (std::vector<int>{0, 0, 0, 0, 0, 1, 1}));
  EXPECT_EQ(t.loop, (std::vector<int>{5, 5, 5, 5, 5, 0, 0}));
  EXPECT_EQ(chain_distance(t.pos[0], t.pos[4], t.loop[0]), 1);  // across the seam
  EXPECT_EQ(chain_distance(t.pos[1], t.pos[4], t.loop[0]), 2);
  EXPECT_EQ(chain_distance(t.pos[0], t.pos[2], t.loop[0]), 2);
  EXPECT_EQ(chain_distance(0, 4, 0), 4);  // an open chain: no way round
  // bond 2-3 broken: the open chain 2-1-0-4-3, walked from its lower free end 2
  const ChainTopology u = chain_topology(7, bonds, tube, {1, 1, 0, 1, 1, 1});
  EXPECT_EQ(u.pos, (std::vector<int>{2, 1, 0, 4, 3, 0, 1}));
  EXPECT_EQ(u.prev, (std::vector<int>{1, 2, -1, 4, 0, -1, 5}));
  EXPECT_EQ(u.next, (std::vector<int>{4, 0, 1, -1, 3, 6, -1}));
  EXPECT_EQ(u.loop, (std::vector<int>(7, 0)));
  EXPECT_EQ(u.fragment, (std::vector<int>{0, 0, 0, 0, 0, 1, 1}));
}
