// The `nearest` vdW pair rule on Views: forces are -grad E by central finite
// differences away from pair-switching points, Newton's third law holds, and
// two aligned parallel tubes get exactly one Eq. (1) pair energy per element.
#include <gtest/gtest.h>

#include <cmath>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "params/tube_params.hpp"
#include "scene_fixtures.hpp"
#include "run/vdw_laws.hpp"
#include "run/vdw_stage.hpp"
#include "vdw_nearest.hpp"

using namespace cntdem;

namespace {

std::string two_tubes(double distance_A, double angle_deg, double shift_A) {
  const double a = angle_deg * M_PI / 180;
  return "[scene]\nname = \"pair\"\neffects = [\"vdw\"]\n"
         "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 30\n"
         "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 30\n"
         "center = [\"" +
         std::to_string(shift_A) + " A\", \"" + std::to_string(distance_A) +
         " A\", \"0 A\"]\n"
         "direction = [" +
         std::to_string(std::cos(a)) + ", 0.0, " + std::to_string(std::sin(a)) +
         "]\n"
         "[[stage]]\nsteps = 1\n";
}

template <class E>
void set_positions(Simulation<E>& sim, const std::vector<double>& x) {
  auto m = Kokkos::create_mirror_view(sim.state().x);
  for (std::size_t i = 0; i < m.extent(0); ++i)
    for (int c = 0; c < 3; ++c) m(i, c) = x[3 * i + c];
  Kokkos::deep_copy(sim.state().x, m);
}

}  // namespace

CNTDEM_BACKEND_TEST_SUITE(VdwNearestRule);

TYPED_TEST(VdwNearestRule, AlignedTubesOnePairPerElement) {
  using E = TypeParam;
  const double L = 25.0;
  const Scene sc = parse_paper_scene(two_tubes(L, 0, 0), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  double V, g;
  make_vdw_law(paper_mwcnt(), 0.25).pair(L * L, V, g);
  EXPECT_NEAR(sim.thermo().energy("vdw"), 30 * V, 1e-12 * std::fabs(30 * V));
}

TYPED_TEST(VdwNearestRule, ForcesAreMinusGradientAndBalance) {
  using E = TypeParam;
  // crossing tubes at 35 degrees, offset so no pair sits at a switching tie
  const Scene sc = parse_paper_scene(two_tubes(24.3, 35, 1.37), "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  const HostState s0 = sim.download();
  double fsum[3] = {0, 0, 0}, fmax = 0;
  for (int i = 0; i < h.n; ++i) {
    for (int c = 0; c < 3; ++c) fsum[c] += s0.force[3 * i + c];
    fmax = std::max(fmax, std::hypot(std::hypot(s0.force[3 * i], s0.force[3 * i + 1]), s0.force[3 * i + 2]));
  }
  ASSERT_GT(fmax, 1e-3);
  for (int c = 0; c < 3; ++c) EXPECT_LT(std::fabs(fsum[c]), 1e-12 * fmax * h.n);

  // finite differences need a fresh evaluation per displaced configuration
  auto energy_at = [&](const std::vector<double>& x) {
    Simulation<E> probe(sc, h);
    set_positions(probe, x);
    probe.compute_forces();
    return probe.thermo().energy("vdw");
  };
  int checked = 0;
  for (int i = 0; i < h.n; i += 7) {
    for (int c = 0; c < 3; ++c) {
      const double f = s0.force[3 * i + c];
      std::vector<double> xp = h.x, xm = h.x;
      const double d = 1e-5;
      xp[3 * i + c] += d;
      xm[3 * i + c] -= d;
      const double fd = -(energy_at(xp) - energy_at(xm)) / (2 * d);
      EXPECT_NEAR(f, fd, 1e-6 * fmax) << "element " << i << " component " << c;
      ++checked;
    }
  }
  EXPECT_GE(checked, 24);
}

namespace {

// The nearest rule straight from its definition, on the host, with no neighbour list: for each
// i, every other element in id order (chain exclusion as the list's), runs of consecutive
// elements of one tube within the cutoff, the nearest of each run chosen with weight 1/2, the
// reaction on the chosen element. Returns the forces and fills the choice count per element.
std::vector<double> host_nearest_forces(const HostSystem& h, const PeriodicBox& box, const std::vector<double>& x,
                                        const VdwEq1& law, int exclusion, std::vector<int>& count, double& energy) {
  const int n = h.n;
  std::vector<double> f(3 * n, 0.0);
  count.assign(n, 0);
  energy = 0;
  for (int i = 0; i < n; ++i) {
    int best = -1, prev = -2;
    double best_r2 = 0, bd[3] = {0, 0, 0};
    auto close = [&]() {
      if (best < 0) return;
      double V, g;
      law.pair(best_r2, V, g);
      for (int c = 0; c < 3; ++c) {
        f[3 * i + c] += -0.5 * g * bd[c];
        f[3 * best + c] -= -0.5 * g * bd[c];
      }
      energy += 0.5 * V;
      ++count[i];
      best = -1;
    };
    for (int j = 0; j < n; ++j) {
      if (j == i || (h.tube[j] == h.tube[i] && std::abs(h.index[j] - h.index[i]) < exclusion)) continue;
      double d[3] = {x[3 * j] - x[3 * i], x[3 * j + 1] - x[3 * i + 1], x[3 * j + 2] - x[3 * i + 2]};
      box.minimum_image(d[0], d[1], d[2]);
      const double r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
      if (r2 >= law.cutoff2) {
        close();
        prev = -2;
        continue;
      }
      if (j != prev + 1 || h.tube[j] != h.tube[prev]) close();
      if (best < 0 || r2 < best_r2) {
        best = j;
        best_r2 = r2;
        for (int c = 0; c < 3; ++c) bd[c] = d[c];
      }
      prev = j;
    }
    close();
  }
  return f;
}

std::string generated_vdw_scene(const std::string& type, int elements, int tube_elements) {
  return "[scene]\nname = \"gen\"\neffects = [\"vdw\"]\n"
         "[generator]\ntype = \"" +
         type + "\"\nelements = " + std::to_string(elements) +
         "\nseed = 3\npreset = \"paper-mwcnt\"\ntube_elements = " + std::to_string(tube_elements) +
         "\n[vdw]\nskin = \"10 A\"\n[[stage]]\nsteps = 1\n";
}

// The kernels (neighbour list with reverse entries, marks, growing choice table, rows that skip
// the minimum image) against the definition: same choices, forces to round-off.
template <class E>
void expect_matches_host_definition(const std::string& text, int min_choices_seen) {
  const Scene sc = parse_paper_scene(text, "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();
  const HostState s = sim.download();  // positions folded into the box by the list build
  const TubeParams& p = h.types.at(0);
  const VdwEq1 law = make_vdw_law(p, sc.vdw.core_switch_D);
  std::vector<int> count;
  double energy = 0;
  const std::vector<double> f =
      host_nearest_forces(h, sim.state().box, s.x, law, vdw_neighbor_params(sc, p).exclusion_index, count, energy);
  double fmax = 0;
  for (double v : f) fmax = std::max(fmax, std::fabs(v));
  ASSERT_GT(fmax, 1e-3);
  int most = 0, mismatched = 0;
  for (int i = 0; i < h.n; ++i) {
    most = std::max(most, count[i]);
    if (count[i] != s.vdw_choice_count[i]) ++mismatched;
    for (int c = 0; c < 3; ++c) ASSERT_NEAR(s.force[3 * i + c], f[3 * i + c], 1e-12 * fmax) << "element " << i;
  }
  EXPECT_EQ(mismatched, 0);
  EXPECT_GE(most, min_choices_seen);  // the scene exercises what it is meant to
  EXPECT_NEAR(sim.thermo().energy("vdw"), energy, 1e-12 * std::fabs(energy));
}

}  // namespace

// A periodic film: rows across the x and y edges need the minimum image, interior rows skip it.
TYPED_TEST(VdwNearestRule, PeriodicFilmMatchesTheDefinition) {
  expect_matches_host_definition<TypeParam>(generated_vdw_scene("film", 3000, 50), 4);
}

// A dense hexagonal bundle: up to 18 choices per element, beyond the first table's 8 slots.
TYPED_TEST(VdwNearestRule, DenseBundleMatchesTheDefinition) {
  expect_matches_host_definition<TypeParam>(generated_vdw_scene("bundle", 1000, 25), 9);
}

namespace {

// The rule's passes with LaneStash on and off, on one state and list: the same choices, the same
// energy, the same virial and the same forces (bit for bit on the host, where the walk order and
// the operations are the same; on a GPU the stashed law may be contracted differently, so to
// round-off there). The host's lanes = 1 gives the stash 2 entries per chunk, so most runs cross
// a chunk's end, where the walk must keep its nearest's data.
struct NearestPass {
  std::vector<double> force, virial;
  std::vector<int> choices;
  double energy = 0;
};

template <class E, bool Stash>
NearestPass nearest_pass(const Simulation<E>& sim, const VdwEq1& law) {
  SystemState<E> s = sim.state();
  s.force = typename SystemState<E>::Vec("test::force", s.n);  // the gather adds here, not to sim's
  const NeighborList<E>& nl = sim.vdw()->neighbors();
  VdwNearest<E, VdwEq1, Stash> rule(s, law);
  rule.enable_virial(s.n);
  rule.choose(s, nl);
  rule.gather(s, nl);
  NearestPass out;
  auto f = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.force);
  auto c = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), rule.choice_count());
  for (int i = 0; i < s.n; ++i) {
    for (int k = 0; k < 3; ++k) out.force.push_back(f(i, k));
    out.choices.push_back(c(i));
  }
  const Tensor3 w = rule.virial();
  out.virial.assign(w.v, w.v + 9);
  out.energy = rule.energy();
  return out;
}

template <class E>
void expect_stash_walk_agrees(const std::string& text) {
  const Scene sc = parse_paper_scene(text, "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  sim.compute_forces();  // builds the list
  const VdwEq1 law = make_vdw_law(h.types.at(0), sc.vdw.core_switch_D);
  const auto plain = nearest_pass<E, false>(sim, law);
  const auto stash = nearest_pass<E, true>(sim, law);
  const bool host = RowPolicy<E>::on_host;
  double fmax = 0;
  for (double v : plain.force) fmax = std::max(fmax, std::fabs(v));
  ASSERT_GT(fmax, 1e-3);
  EXPECT_EQ(plain.choices, stash.choices);
  for (std::size_t k = 0; k < plain.force.size(); ++k) {
    if (host)
      ASSERT_EQ(plain.force[k], stash.force[k]) << "element " << k / 3;
    else
      ASSERT_NEAR(plain.force[k], stash.force[k], 1e-12 * fmax) << "element " << k / 3;
  }
  EXPECT_NEAR(plain.energy, stash.energy, (host ? 0.0 : 1e-12) * std::fabs(plain.energy));
  for (int k = 0; k < 9; ++k)
    EXPECT_NEAR(plain.virial[k], stash.virial[k], (host ? 0.0 : 1e-12) * (std::fabs(plain.virial[k]) + 1e-300));
}

}  // namespace

// The GPU's stashed walk (lanes read and evaluate, one lane walks shared memory) against the
// host's walk, on a periodic film and on a dense bundle.
TYPED_TEST(VdwNearestRule, StashedWalkMatchesThePlainWalk) {
  expect_stash_walk_agrees<TypeParam>(generated_vdw_scene("film", 3000, 50));
  expect_stash_walk_agrees<TypeParam>(generated_vdw_scene("bundle", 1000, 25));
}
