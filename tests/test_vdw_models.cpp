// The vdW accuracy knobs ([vdw] energy / cutoff / rule): the tabulated Eq. (2) law against
// direct quadrature and against Eq. (1) where the paper says they agree, the C2 taper, forces
// = -grad E by central differences for every law x cutoff x rule, Newton's third law, the
// offset independence of the `multi` rule (and the corrugation of `nearest` it removes), the
// crossing-angle dependence, backend parity, and the scene checks of the new keys.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "paper_scene.hpp"
#include "analysis/vdw_probe.hpp"
#include "backend_harness.hpp"
#include "params/vdw_integrals.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

using HostLaw = VdwEq2Tabulated<Kokkos::HostSpace>;

double law_energy(const HostLaw& law, double D) {
  double V, dV;
  law.energy(D, V, dV);
  return V;
}

std::vector<VdwKnobs> all_knobs() {
  std::vector<VdwKnobs> out;
  for (const char* rule : {"nearest", "multi"})
    for (const char* energy : {"eq1", "eq2"})
      for (const char* cutoff : {"hard", "tapered"}) {
        VdwKnobs k;
        k.rule = rule;
        k.energy = energy;
        k.cutoff = cutoff;
        out.push_back(k);
      }
  return out;
}

double max_norm(const std::vector<double>& F) {
  double m = 0;
  for (std::size_t i = 0; i < F.size(); i += 3)
    m = std::max(m, std::sqrt(F[i] * F[i] + F[i + 1] * F[i + 1] + F[i + 2] * F[i + 2]));
  return m;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Eq. (2) table (host evaluation of the device struct)

TEST(VdwEq2Table, InterpolationMatchesDirectQuadrature) {
  // Off-node points (interval midpoints and quarter points are where a cubic spline is worst)
  // over the whole table. The spline of each correction factor is accurate to O(h^4); measured
  // with 128 intervals: <= 3e-10 relative for each part. Stated tolerance: 1e-8 of each part, and
  // 1e-8 of the well depth for the total.
  const TubeParams p = paper_mwcnt();
  const HostLaw law = make_vdw_eq2_law<Kokkos::HostSpace>(p, 0.25);
  const double D_cut = p.cutoff / p.tube_radius - 2.0, h = (D_cut - 0.25) / law.intervals;
  const double depth = std::fabs(vdw_energy_eq2(p, p.L0));
  Eq2Options opt;
  opt.rel_tol = 1e-11;
  double worst_part = 0, worst_total = 0;
  for (int k = 0; k < law.intervals; k += 3) {
    for (double f : {0.25, 0.5}) {
      const double D = 0.25 + (k + f) * h;
      const Eq2Result e = vdw_eq2(p, p.tube_radius * (D + 2.0), opt);
      ASSERT_TRUE(e.converged);
      const double V = law_energy(law, D);
      worst_total = std::max(worst_total, std::fabs(V - e.value) / depth);
      // the parts: V = rep - att with rep / att exactly the tabulated factor times Eq. (1)'s term
      const double rep = e.repulsion, att = e.attraction;
      worst_part = std::max(worst_part, std::fabs(V - (rep - att)) / std::max(rep, att));
    }
  }
  std::printf("Eq. (2) table vs quadrature: worst %.2e of the larger part, %.2e of the well depth\n", worst_part,
              worst_total);
  EXPECT_LT(worst_part, 1e-8);
  EXPECT_LT(worst_total, 1e-8);
}

TEST(VdwEq2Table, ForceIsMinusDerivativeOfTheInterpolant) {
  const TubeParams p = paper_mwcnt();
  const HostLaw law = make_vdw_eq2_law<Kokkos::HostSpace>(p, 0.25);
  // across nodes, the well, the tail, the switch and the core continuation
  for (double D : {-0.5, 0.0, 0.1, 0.2499, 0.2501, 0.3, 0.352, 0.5, 1.0, 2.0, 2.9}) {
    double V, dV;
    law.energy(D, V, dV);
    const double e = 1e-6;
    const double fd = (law_energy(law, D + e) - law_energy(law, D - e)) / (2 * e);
    // truncation e^2 V'''/6 and round-off 1e-16 |V| / e are both < 1e-8 of |dV| + 1 eV here
    EXPECT_NEAR(dV, fd, 1e-7 * (std::fabs(dV) + 1.0)) << "D = " << D;
  }
  // the exact derivative too: five-point central differences of the quadrature (rel_tol 1e-12),
  // step 1e-3: truncation e^4 V^(5) / 30 and noise 1e-12 |V| / e stay below 1e-7 of the parts'
  // derivative scale 4 eps' (9.5 A D^-10.5 + 3.5 B D^-4.5), which is what the spline's O(h^3)
  // derivative error is relative to (the parts cancel near D0, where dV itself passes zero)
  Eq2Options fine;
  fine.rel_tol = 1e-12;
  auto V2 = [&](double D) { return vdw_eq2(p, p.tube_radius * (D + 2.0), fine).value; };
  for (double D : {0.3, 0.352, 0.6, 1.5, 2.5}) {
    double V, dV;
    law.energy(D, V, dV);
    const double e = 1e-3;
    const double fd = (V2(D - 2 * e) - 8 * V2(D - e) + 8 * V2(D + e) - V2(D + 2 * e)) / (12 * e);
    const double scale = 4 * p.eps_prime * (9.5 * p.A * std::pow(D, -10.5) + 3.5 * p.B * std::pow(D, -4.5));
    EXPECT_NEAR(dV, fd, 1e-6 * scale) << "D = " << D;
  }
}

TEST(VdwEq2Table, CoreContinuationIsSmoothFiniteAndRepulsive) {
  const TubeParams p = paper_mwcnt();
  const HostLaw law = make_vdw_eq2_law<Kokkos::HostSpace>(p, 0.25);
  double Va, dVa, Vb, dVb;
  law.energy(0.25 - 1e-12, Va, dVa);  // C1 across the switch: V and dV/dD continuous
  law.energy(0.25 + 1e-12, Vb, dVb);
  EXPECT_NEAR(Va, Vb, 2.5e-12 * std::fabs(dVb) + 1e-14 * std::fabs(Vb));
  EXPECT_NEAR(dVa, dVb, 1e-8 * std::fabs(dVb));
  const double f_switch = -dVb / p.tube_radius;  // the largest repulsion: constant below the switch
  EXPECT_GT(f_switch, 10.0);
  double prev = Vb;
  for (double L : {20.0, 15.0, 10.0, 5.0, 1.0, 1e-3}) {  // D from -0.03 to -2
    double V, g;
    law.pair(L * L, V, g);
    ASSERT_TRUE(std::isfinite(V) && std::isfinite(g)) << L;
    EXPECT_NEAR(g * L, f_switch, 1e-8 * f_switch) << L;  // repulsive, bounded
    EXPECT_GT(V, prev) << L;                             // the energy rises as the centres approach
    prev = V;
  }
  double V, g;
  law.pair(0.0, V, g);
  EXPECT_TRUE(std::isfinite(V));
  EXPECT_EQ(g, 0.0);
}

TEST(VdwEq2Table, Eq1IsItsSmallDLimit) {
  // The paper (Appendix): Eq. (1) is Eq. (2) for D << 1 (the small-angle step (4)); its error is
  // O(D) relative. Through the tabulated device law (switch at D = 0.05 so the table covers it):
  // the relative difference shrinks linearly as D -> 0 (halving D halves it, to the O(D^2) rest).
  const TubeParams p = paper_mwcnt();
  const HostLaw law = make_vdw_eq2_law<Kokkos::HostSpace>(p, 0.05);
  auto rel = [&](double D) { return std::fabs(law_energy(law, D) / vdw_energy_eq1(p, D) - 1.0); };
  const double e05 = rel(0.05), e10 = rel(0.10), e20 = rel(0.20);
  std::printf("|Eq2/Eq1 - 1| at D = 0.05, 0.1, 0.2: %.4f %.4f %.4f\n", e05, e10, e20);
  EXPECT_LT(e05, e10);
  EXPECT_LT(e10, e20);
  EXPECT_NEAR(e10 / e05, 2.0, 0.15);
  EXPECT_NEAR(e20 / e10, 2.0, 0.15);
  EXPECT_LT(e05, 0.015);  // repulsion-dominated there: slope ~0.23 (test_params measures the parts)
  // "works very well, even for large D values, because the exact energy at large distances is
  // negligibly small": beyond the repulsive wall the difference stays a few % of the well depth
  // (3.3% at D0, where it peaks). Fig. 3 shows no number; 5% bounds the measured maximum.
  const double depth = std::fabs(law_energy(law, p.D0));
  double worst = 0;
  for (double D = p.D0; D < 2.99; D += 0.01)
    worst = std::max(worst, std::fabs(law_energy(law, D) - vdw_energy_eq1(p, D)) / depth);
  std::printf("max |Eq2 - Eq1| / depth for D in [D0, 3]: %.4f\n", worst);
  EXPECT_LT(worst, 0.05);
}

// ---------------------------------------------------------------------------------------------
// Taper

TEST(VdwTaper, C2SwitchToZeroAtTheCutoff) {
  const TubeParams p = paper_mwcnt();
  const VdwEq1 hard = make_vdw_law(p, 0.25);
  const double w = 0.2 * p.cutoff;
  const auto tap = make_tapered(hard, p.cutoff, w);
  auto E = [&](double L) {
    double V, d;
    tap.energy_at(L, V, d);
    return V;
  };
  // unchanged (bit for bit) inside the taper start
  for (double L : {15.0, 23.9, 30.0, p.cutoff - w - 1e-9}) {
    double V1, d1, V2, d2;
    hard.energy_at(L, V1, d1);
    tap.energy_at(L, V2, d2);
    EXPECT_EQ(V1, V2);
    EXPECT_EQ(d1, d2);
  }
  // energy and force vanish at the cutoff; force = -dE/dL across the taper
  double V, dV;
  tap.energy_at(p.cutoff, V, dV);
  EXPECT_NEAR(V, 0.0, 1e-15);  // x = 1 up to round-off
  EXPECT_NEAR(dV, 0.0, 1e-15);
  for (double L = p.cutoff - w + 0.1; L < p.cutoff; L += 1.3) {
    tap.energy_at(L, V, dV);
    const double e = 1e-5;
    EXPECT_NEAR(dV, (E(L + e) - E(L - e)) / (2 * e), 1e-9) << L;
  }
  // C2 at both ends: the second difference across each end agrees from both sides
  for (double L0 : {p.cutoff - w, p.cutoff}) {
    const double e = 1e-3;
    const double left = (E(L0) - 2 * E(L0 - e) + E(L0 - 2 * e)) / (e * e);
    const double right = (E(L0 + 2 * e) - 2 * E(L0 + e) + E(L0)) / (e * e);
    EXPECT_NEAR(left, L0 >= p.cutoff ? 0.0 : right, 2e-5) << L0;
  }
}

// ---------------------------------------------------------------------------------------------
// Rules on Views, every backend

CNTDEM_BACKEND_TEST_SUITE(VdwModels);

TYPED_TEST(VdwModels, ForcesAreMinusGradientAndBalanceForEveryKnob) {
  using E = TypeParam;
  // Two tubes crossing at 35 degrees, 24.3 A apart, offset 1.37 A: no nearest-rule tie and no pair
  // (or, for multi, no perpendicular distance) within 1e-3 A of the hard cutoff.
  for (const VdwKnobs& k : all_knobs()) {
    const Scene sc = parse_paper_scene(two_tube_scene(k, 24, 24, 24.3, 1.37, 35), "test");
    const HostSystem h = build_system(sc);
    VdwProbe<E> probe(sc, h);
    double E0;
    std::vector<double> F;
    probe.evaluate(h.x, &E0, &F);
    const double fmax = max_norm(F);
    ASSERT_GT(fmax, 1e-2) << k.label();
    // Newton's third law: every term's forces sum to zero (multi: translation invariance)
    double sum[3] = {0, 0, 0}, torque[3] = {0, 0, 0}, extent = 0;
    for (int i = 0; i < h.n; ++i) {
      const double* x = &h.x[3 * i];
      const double* f = &F[3 * i];
      for (int c = 0; c < 3; ++c) sum[c] += f[c];
      torque[0] += x[1] * f[2] - x[2] * f[1];
      torque[1] += x[2] * f[0] - x[0] * f[2];
      torque[2] += x[0] * f[1] - x[1] * f[0];
      extent = std::max(extent, std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]));
    }
    for (int c = 0; c < 3; ++c) {
      EXPECT_LT(std::fabs(sum[c]), 1e-12 * fmax) << k.label() << " component " << c;
      // rotation invariance of E: zero total torque (multi's forces are not central per term)
      EXPECT_LT(std::fabs(torque[c]), 1e-11 * fmax * extent) << k.label() << " component " << c;
    }
    // central differences, step 1e-5 A: truncation d^2 F''/6 ~ 1e-10 eV/A, round-off
    // 1e-16 |E| / d ~ 1e-9 eV/A here; 1e-7 of the largest force bounds both by ~10x
    double worst = 0;
    for (int i = 1; i < h.n; i += 7) {
      for (int c = 0; c < 3; ++c) {
        std::vector<double> xp = h.x, xm = h.x;
        const double d = 1e-5;
        xp[3 * i + c] += d;
        xm[3 * i + c] -= d;
        const double fd = -(probe.energy(xp) - probe.energy(xm)) / (2 * d);
        worst = std::max(worst, std::fabs(F[3 * i + c] - fd) / fmax);
        EXPECT_NEAR(F[3 * i + c], fd, 1e-7 * fmax) << k.label() << " element " << i << " component " << c;
      }
    }
    std::printf("%-22s E = %12.6f eV, Fmax = %.4f eV/A, worst |F - FD| / Fmax = %.1e\n", k.label().c_str(), E0, fmax,
                worst);
  }
}

TYPED_TEST(VdwModels, MultiRuleForcesAcrossBentAndStretchedChains) {
  using E = TypeParam;
  // Irregular geometry: every element displaced randomly by up to 1.5 A (bent, unevenly stretched
  // chains, non-parallel tangents): the tangent and weight gradients must still give -grad E.
  VdwKnobs k;
  k.rule = "multi";
  k.cutoff = "tapered";
  const Scene sc = parse_paper_scene(two_tube_scene(k, 20, 20, 23.5, 0.6, 12), "test");
  const HostSystem h = build_system(sc);
  std::vector<double> x = h.x;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (double& c : x) c += u(rng);
  VdwProbe<E> probe(sc, h);
  double E0;
  std::vector<double> F;
  probe.evaluate(x, &E0, &F);
  const double fmax = max_norm(F);
  ASSERT_GT(fmax, 1e-2);
  double sum[3] = {0, 0, 0};
  for (int i = 0; i < h.n; ++i)
    for (int c = 0; c < 3; ++c) sum[c] += F[3 * i + c];
  for (int c = 0; c < 3; ++c) EXPECT_LT(std::fabs(sum[c]), 1e-12 * fmax);
  for (int i = 0; i < h.n; i += 3)
    for (int c = 0; c < 3; ++c) {
      std::vector<double> xp = x, xm = x;
      xp[3 * i + c] += 1e-5;
      xm[3 * i + c] -= 1e-5;
      EXPECT_NEAR(F[3 * i + c], -(probe.energy(xp) - probe.energy(xm)) / 2e-5, 1e-7 * fmax) << i << " " << c;
    }
}

TYPED_TEST(VdwModels, MultiRuleRefusesTangentsLongerThanTheListReach) {
  using E = TypeParam;
  // The list's reach covers tangents up to 1.75 element spacings (kernels/vdw_multi.hpp): tube a
  // stretched uniformly to 1.7 T still runs, to 1.8 T beside tube b is refused by name.
  VdwKnobs k;
  k.rule = "multi";
  const Scene sc = parse_paper_scene(two_tube_scene(k, 10, 10, 23.5, 0.0, 0.0), "test");
  const HostSystem h = build_system(sc);
  VdwProbe<E> probe(sc, h);
  auto stretched = [&](const double factor) {
    std::vector<double> x = h.x;
    for (int i = 0; i < h.n; ++i)
      if (h.tube[i] == h.tube[0]) x[3 * i] *= factor;  // tube a lies along x from the origin
    return x;
  };
  double E0 = 0;
  EXPECT_NO_THROW(probe.evaluate(stretched(1.7), &E0));
  try {
    probe.evaluate(stretched(1.8), &E0);
    FAIL() << "a tangent of 1.8 spacings beside another tube must be refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("more than 75% longer than the element spacing"), std::string::npos)
        << e.what();
  }
}

TYPED_TEST(VdwModels, MultiRuleIsOffsetIndependentNearestIsCorrugated) {
  (void)sizeof(TypeParam);  // the helpers run on the host backend; the rule code is the same
  // A 12-element tube sliding beside the middle of a 40-element one at L0: multi's energy must not
  // depend on the offset (the partition of unity is exact on straight uniform chains, so only
  // round-off remains); nearest's corrugation is the artificial sliding barrier it removes.
  const TubeParams p = paper_mwcnt();
  std::vector<double> offsets;
  for (int s = 0; s <= 10; ++s) offsets.push_back(s * p.spacing / 10.0);
  for (const VdwKnobs& k : all_knobs()) {
    const std::vector<double> e = vdw_sliding_profile(k, p.L0, offsets);
    double lo = e[0], hi = e[0];
    for (double v : e) lo = std::min(lo, v), hi = std::max(hi, v);
    const double ptp = (hi - lo) / std::fabs(e[0]);
    std::printf("%-22s E(0) = %10.5f eV, sliding peak-to-peak %.3e of |E| (%.3e eV)\n", k.label().c_str(), e[0], ptp,
                hi - lo);
    if (k.rule == "multi") {
      EXPECT_LT(ptp, 1e-12) << k.label();
      // and it is 12 pair energies at L0, like nearest in register
      double V, dV;
      make_vdw_law(p, 0.25).energy_at(p.L0, V, dV);
      if (k.energy == "eq1") EXPECT_NEAR(e[0], 12 * V, 1e-12 * std::fabs(12 * V)) << k.label();
    } else {
      // corrugation from one pair's centre distance sqrt(L0^2 + (T/2)^2) at half a spacing
      EXPECT_GT(ptp, 5e-3) << k.label();
      EXPECT_LT(ptp, 0.1) << k.label();
    }
  }
}

TYPED_TEST(VdwModels, CrossingTubesScaleAsOneOverSinTheta) {
  (void)sizeof(TypeParam);
  // Continuum line-line result for straight tubes crossing at theta with axes L apart:
  //   E = (1 / (T sin theta)) int V(sqrt(L^2 + a^2)) da
  // (each element sees its perpendicular distance to the other axis; derivation in
  // docs/vdw_pair_rules.md). multi must give it to sampling accuracy: the elements sample the
  // crossing coordinate a at spacing T sin(theta), which resolves V's well (width ~8 A) but not
  // the non-smooth points exactly: the -1.2 meV step at a hard cut, the C2 joints of the taper.
  // Measured worst: 0.09% (both, at 90 degrees); tolerances 0.5% (hard) and 0.2% (tapered).
  // So E sin(theta) is angle independent. Finite, and symmetric under theta -> 180 - theta.
  const TubeParams p = paper_mwcnt();
  const double L = 24.0;
  for (const char* cut : {"hard", "tapered"}) {
    VdwKnobs k;
    k.rule = "multi";
    k.cutoff = cut;
    const VdwEq1 hard = make_vdw_law(p, 0.25);
    const auto tap = make_tapered(hard, p.cutoff, 0.2 * p.cutoff);
    const double amax = std::sqrt(p.cutoff * p.cutoff - L * L);
    double integral = 0;  // int V(sqrt(L^2 + a^2)) da by the midpoint rule on 20000 panels
    for (int m = 0; m < 20000; ++m) {
      const double a = -amax + (m + 0.5) * (2 * amax / 20000), Lh = std::sqrt(L * L + a * a);
      double V, dV;
      if (k.cutoff == "hard")
        hard.energy_at(Lh, V, dV);
      else
        tap.energy_at(Lh, V, dV);
      integral += V * (2 * amax / 20000);
    }
    const double tol = k.cutoff == "hard" ? 5e-3 : 2e-3;
    for (double th : {30.0, 45.0, 60.0, 75.0, 90.0}) {
      const double e = vdw_crossing_energy(k, L, th, 60);
      const double cont = integral / (p.spacing * std::sin(th * M_PI / 180));
      std::printf("multi/%-7s theta = %4.0f: E = %9.5f eV, continuum %9.5f eV, E sin(theta) = %8.5f eV\n", cut, th, e,
                  cont, e * std::sin(th * M_PI / 180));
      ASSERT_TRUE(std::isfinite(e));
      EXPECT_NEAR(e / cont, 1.0, tol) << cut << " theta = " << th;
      if (th < 90) EXPECT_NEAR(vdw_crossing_energy(k, L, 180 - th, 60), e, 1e-9 * std::fabs(e)) << th;
    }
  }
  // nearest: finite and within a few % of the same scaling (its corrugation is not removed)
  VdwKnobs nearest;
  for (double th : {30.0, 60.0, 90.0}) {
    const double e = vdw_crossing_energy(nearest, L, th, 60);
    ASSERT_TRUE(std::isfinite(e));
    std::printf("nearest/hard theta = %4.0f: E sin(theta) = %8.5f eV\n", th, e * std::sin(th * M_PI / 180));
  }
}

TYPED_TEST(VdwModels, MultiRuleSymmetricUnderTubeExchange) {
  using E = TypeParam;
  // The same geometry with the tubes' roles (and element ids) swapped: the same energy.
  VdwKnobs k;
  k.rule = "multi";
  k.energy = "eq2";
  const Scene sc = parse_paper_scene(two_tube_scene(k, 18, 26, 24.0, 2.1, 40), "test");
  const HostSystem h = build_system(sc);
  // swap: elements of b first, then a
  std::string text =
      "[scene]\nname = \"x\"\neffects = [\"vdw\"]\n"
      "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 26\n"
      "center = [\"2.1 A\", \"24.0 A\", \"0 A\"]\ndirection = [" +
      std::to_string(std::cos(40 * M_PI / 180)) + ", 0.0, " + std::to_string(std::sin(40 * M_PI / 180)) +
      "]\n[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 18\n" + k.toml() + "[[stage]]\nsteps = 1\n";
  const Scene sw = parse_paper_scene(text, "test");
  const HostSystem hs = build_system(sw);
  // use exactly the same coordinates, reordered
  std::vector<double> xs;
  xs.insert(xs.end(), h.x.begin() + 3 * 18, h.x.end());
  xs.insert(xs.end(), h.x.begin(), h.x.begin() + 3 * 18);
  VdwProbe<E> a(sc, h), b(sw, hs);
  const double ea = a.energy(h.x), eb = b.energy(xs);
  EXPECT_LT(ea, -1.0);
  EXPECT_NEAR(ea, eb, 1e-12 * std::fabs(ea));
}

TYPED_TEST(VdwModels, ParallelTubesBalanceAtTheLawsEquilibrium) {
  using E = TypeParam;
  // With the multi rule every element sees V(h) of the other tube's line at h = L, so the tubes are
  // in equilibrium exactly where the law's dV/dL = 0: Eq. (2)'s L0 (bisection on the table),
  // 0.017 A closer than Eq. (1)'s. The net force pulling the short tube towards the long one
  // vanishes there (to the bisection's 1e-12 A times the ~40 eV/A^2 stiffness of 12 pairs) and
  // not at Eq. (1)'s L0, where it is ~12 x 3.6 eV/A^2 x 0.017 A.
  const TubeParams p = paper_mwcnt();
  const HostLaw law = make_vdw_eq2_law<Kokkos::HostSpace>(p, 0.25);
  double lo = 0.3, hi = 0.45;
  for (int it = 0; it < 60; ++it) {
    const double m = 0.5 * (lo + hi);
    double V, dV;
    law.energy(m, V, dV);
    (dV < 0 ? lo : hi) = m;
  }
  const double L0_eq2 = p.tube_radius * (2.0 + 0.5 * (lo + hi));
  VdwKnobs k;
  k.rule = "multi";
  k.energy = "eq2";
  auto pull = [&](double L) {  // y force on the short tube (elements [0, 12)), eV/A
    const Scene sc = parse_paper_scene(two_tube_scene(k, 12, 40, L, 0.8, 0), "test");
    const HostSystem h = build_system(sc);
    VdwProbe<E> probe(sc, h);
    std::vector<double> F;
    probe.evaluate(h.x, nullptr, &F);
    double fy = 0;
    for (int i = 0; i < 12; ++i) fy += F[3 * i + 1];
    return fy;
  };
  const double at_eq2 = pull(L0_eq2), at_eq1 = pull(p.L0);
  std::printf("pull on the short tube: %.3e eV/A at Eq. (2)'s L0 = %.4f A, %.3e eV/A at Eq. (1)'s L0 = %.4f A\n",
              at_eq2, L0_eq2, at_eq1, p.L0);
  EXPECT_LT(std::fabs(at_eq2), 1e-8);
  EXPECT_GT(std::fabs(at_eq1), 0.3);
}

#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
// The multi rule gathers per element in a fixed order, so threads reproduce serial bit for bit.
TEST(VdwModelsParity, MultiRuleOpenMPEqualsSerialBitwise) {
  const std::string text =
      "[scene]\nname = \"parity\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
      "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
      "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"1.3 A\", \"24.5 A\", \"0 A\"]\n"
      "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0.7 A\", \"12 A\", \"23.6 A\"]\n"
      "direction = [0.766, 0.643, 0.0]\n"
      "[vdw]\nrule = \"multi\"\nenergy = \"eq2\"\ncutoff = \"tapered\"\n"
      "[damping]\nlocal_alpha = 0.3\n[[stage]]\nsteps = 100\n";
  const Scene sc = parse_paper_scene(text, "parity");
  HostSystem h = build_system(sc);
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);
  auto run = [&](auto tag) {
    using E = decltype(tag);
    Simulation<E> sim(sc, h);
    sim.begin_stage(sc.stages[0]);
    for (int k = 0; k < 100; ++k) sim.step();
    sim.compute_forces();
    return std::make_pair(sim.download(), sim.thermo().energy("vdw"));
  };
  const auto a = run(Kokkos::Serial{}), b = run(Kokkos::OpenMP{});
  EXPECT_LT(a.second, -1.0);
  EXPECT_EQ(a.first.x, b.first.x);
  EXPECT_EQ(a.first.force, b.first.force);
  EXPECT_NEAR(a.second, b.second, 1e-12 * std::fabs(a.second));  // a reduction: order may differ
}
#endif

// ---------------------------------------------------------------------------------------------
// Scene keys

TEST(VdwModelsScene, KeysAreValidated) {
  auto scene = [](const std::string& vdw) {
    return "[scene]\nname = \"t\"\neffects = [\"vdw\"]\n[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = "
           "4\n"
           "[vdw]\n" +
           vdw + "[[stage]]\nsteps = 1\n";
  };
  const Scene d = parse_paper_scene(scene(""), "ok.toml");
  EXPECT_EQ(d.vdw.rule, VdwRule::Nearest);  // the paper's choices are the defaults
  EXPECT_EQ(d.vdw.energy, VdwEnergy::Eq1);
  EXPECT_EQ(d.vdw.cutoff, VdwCutoff::Hard);
  const Scene t = parse_paper_scene(
      scene("rule = \"multi\"\nenergy = \"eq2\"\ncutoff = \"tapered\"\ntaper_width = \"8 A\"\n"), "ok.toml");
  EXPECT_EQ(t.vdw.rule, VdwRule::Multi);
  EXPECT_DOUBLE_EQ(t.vdw.taper_width, 8.0);
  auto fails_with = [&](const std::string& vdw, const std::string& what) {
    try {
      parse_paper_scene(scene(vdw), "bad.toml");
      ADD_FAILURE() << "accepted: " << vdw;
    } catch (const SceneError& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  fails_with("rule = \"smooth\"\n", "'vdw.rule': \"smooth\" is not one of: nearest, multi");
  fails_with("energy = \"eq3\"\n", "'vdw.energy'");
  fails_with("cutoff = \"soft\"\n", "'vdw.cutoff'");
  fails_with("taper_width = \"5 A\"\n", "'vdw.taper_width': given but cutoff is not \"tapered\"");
  fails_with("cutoff = \"tapered\"\ntaper_width = 5\n", "needs a unit");
  // the upper end depends on the tube: checked when the model is built
  const Scene wide = parse_paper_scene(scene("cutoff = \"tapered\"\ntaper_width = \"30 A\"\n"), "wide.toml");
  const HostSystem h = build_system(wide);
  try {
    Simulation<Kokkos::DefaultHostExecutionSpace> sim(wide, h);
    ADD_FAILURE() << "accepted a taper reaching into the well";
  } catch (const SceneError& e) {
    EXPECT_NE(std::string(e.what()).find("wide.toml: 'vdw.taper_width': must be below cutoff - L0"), std::string::npos)
        << e.what();
  }
}
