// [precision] forces = "mixed": the force laws in float, everything else double
// (kernels/force_precision.hpp). Tolerances come from the float law's error
// budget gamma = FloatLawBudget::law_relative_error (24 rounded operations,
// 1.4e-6): every float-evaluated load is within gamma of the magnitude of the
// partial terms it is made of.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "paper_scene.hpp"
#include "analysis/vdw_probe.hpp"
#include "backend_harness.hpp"
#include "bond_forces.hpp"
#include "bond_forces_total.hpp"
#include "force_precision.hpp"
#include "params/tube_params.hpp"
#include "run/vdw_laws.hpp"
#include "scene_fixtures.hpp"
#include "stability_cases.hpp"

using namespace cntdem;
using cntdem::testing::straight_tube_toml;

namespace {

constexpr double kGamma = FloatLawBudget::law_relative_error;

const char* kMixed = "\n[precision]\nforces = \"mixed\"\n";

std::string error_of(const std::string& text) {
  try {
    parse_paper_scene(text, "prec.toml");
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}

double max_abs_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (std::size_t k = 0; k < a.size(); ++k) m = std::max(m, std::fabs(a[k] - b[k]));
  return m;
}
double max_norm3(const std::vector<double>& v) {
  double m = 0;
  for (std::size_t i = 0; i + 2 < v.size(); i += 3)
    m = std::max(m, std::sqrt(v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2]));
  return m;
}
template <class V>
std::vector<double> host_copy(const V& view) {
  auto m = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), view);
  std::vector<double> out(view.extent(0) * 3);
  for (std::size_t i = 0; i < view.extent(0); ++i)
    for (int c = 0; c < 3; ++c) out[3 * i + c] = m(i, c);
  return out;
}

// A 12-element tube, its state deformed after the bonds were formed: positions by
// ~0.05 A (1% strain, ~1e-2 rad shear angles), orientations by ~0.02 rad.
template <class E>
void deform(const SystemState<E>& s, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0, 1);
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.x);
  auto q = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.q);
  for (int i = 0; i < s.n; ++i) {
    for (int c = 0; c < 3; ++c) x(i, c) += 0.05 * nd(rng);
    const Quat<double> qi{q(i, 0), q(i, 1), q(i, 2), q(i, 3)};
    const Quat<double> t =
        normalized(quat_from_rotation_vector(Vec3<double>{0.02 * nd(rng), 0.02 * nd(rng), 0.02 * nd(rng)}) * qi);
    q(i, 0) = t.w, q(i, 1) = t.x, q(i, 2) = t.y, q(i, 3) = t.z;
  }
  auto xd = Kokkos::create_mirror_view(s.x);
  auto qd = Kokkos::create_mirror_view(s.q);
  Kokkos::deep_copy(xd, x);
  Kokkos::deep_copy(qd, q);
  Kokkos::deep_copy(s.x, xd);
  Kokkos::deep_copy(s.q, qd);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// The scene key

TEST(PrecisionScene, DefaultIsDoubleAndMixedIsRead) {
  const std::string base = straight_tube_toml(4, "\"bonds\"", "[[stage]]\nsteps = 1\n");
  EXPECT_EQ(parse_paper_scene(base, "t").precision.forces, ForcePrecision::Double);
  EXPECT_EQ(parse_paper_scene(base + kMixed, "t").precision.forces, ForcePrecision::Mixed);
  EXPECT_EQ(parse_paper_scene(base + "[precision]\nforces = \"double\"\n", "t").precision.forces,
            ForcePrecision::Double);
  EXPECT_EQ(parse_paper_scene(base, "t", {"precision.forces=\"mixed\""}).precision.forces, ForcePrecision::Mixed);
}

TEST(PrecisionScene, BadValuesNameFileKeyAndAllowedValues) {
  const std::string base = straight_tube_toml(4, "\"bonds\"", "[[stage]]\nsteps = 1\n");
  const std::string quad = error_of(base + "[precision]\nforces = \"quad\"\n");
  EXPECT_NE(quad.find("prec.toml"), std::string::npos) << quad;
  EXPECT_NE(quad.find("'precision.forces'"), std::string::npos) << quad;
  EXPECT_NE(quad.find("\"quad\" is not one of: double, mixed"), std::string::npos) << quad;
  const std::string single = error_of(base + "[precision]\nforces = \"single\"\n");
  EXPECT_NE(single.find("'precision.forces'"), std::string::npos) << single;
  EXPECT_NE(single.find("\"single\" is not offered"), std::string::npos) << single;
  EXPECT_NE(single.find("allowed: double, mixed"), std::string::npos) << single;
  EXPECT_NE(error_of(base + "[precision]\nforces = 32\n").find("expected a string"), std::string::npos);
  const std::string unknown = error_of(base + "[precision]\nvdw = \"mixed\"\n");
  EXPECT_NE(unknown.find("'precision.vdw': unknown key (known here: forces)"), std::string::npos) << unknown;
}

// ---------------------------------------------------------------------------------------------
// Float laws against their own energies: central differences with a float budget.
// Rounding: each energy is off by <= gamma * (sum of its partial terms), so the
// difference quotient by <= gamma * (P(+) + P(-)) / (2h); the truncation error is
// the double law's own |F - FD| at the same step (measured alongside), and the float
// force itself may be off by gamma * (its partial terms).

TEST(PrecisionFloatLaws, VdwForceIsMinusDerivativeOfItsEnergy) {
  const TubeParams p = paper_mwcnt();
  const double r = p.tube_radius, h = 2e-3;
  const double D_cut = p.cutoff / r - 2.0;
  for (bool eq2 : {false, true})
    for (double width : {0.0, 0.2 * p.cutoff}) {
      const auto lf = make_vdw_law_float<Kokkos::HostSpace>(p, 0.25, eq2, width);
      // the double law of the same setting, for the truncation part
      const auto l1 = make_vdw_law(p, 0.25);
      const auto l2 = make_vdw_eq2_law<Kokkos::HostSpace>(p, 0.25);
      auto vd = [&](double L, double& V, double& dVdL) {
        if (eq2)
          l2.energy_at(L, V, dVdL);
        else
          l1.energy_at(L, V, dVdL);
        if (width > 0 && L > p.cutoff - width) apply_taper((L - (p.cutoff - width)) / width, 1.0 / width, V, dVdL);
      };
      auto vf = [&](double L) {
        double V, g;
        lf.energy_at(L, V, g);
        return V;
      };
      // partial-term magnitudes of V and dV/dL: the repulsive and attractive parts separately
      // (times the Eq. (2) factors and their slopes), the taper's V dS/dL with |dS/dx| <= 30/16
      auto terms = [&](double L, double& P, double& dP) {
        const double D = L / r - 2.0, d35 = std::pow(D, -3.5), d95 = std::pow(D, -9.5);
        double rr = 1, ra = 1, dr = 0, da = 0;
        if (eq2) {
          const double u = (D - l2.D_switch) * l2.inv_h;
          const int i = std::min(static_cast<int>(u), l2.intervals - 1);
          const double t = u - i;
          auto c = [&](int j) { return l2.coef(i, j); };
          rr = c(0) + t * (c(1) + t * (c(2) + t * c(3)));
          ra = c(4) + t * (c(5) + t * (c(6) + t * c(7)));
          dr = (c(1) + t * (2 * c(2) + 3 * t * c(3))) * l2.inv_h;
          da = (c(5) + t * (2 * c(6) + 3 * t * c(7))) * l2.inv_h;
        }
        P = l1.four_eps * (l1.A * d95 * std::fabs(rr) + l1.B * d35 * std::fabs(ra));
        dP = l1.four_eps *
             (l1.A * d95 * (std::fabs(dr) + 9.5 * std::fabs(rr) / D) +
              l1.B * d35 * (std::fabs(da) + 3.5 * std::fabs(ra) / D)) /
             r;
        if (width > 0) dP += P * 30.0 / 16.0 / width;
      };
      auto P = [&](double L) {
        double a, b;
        terms(L, a, b);
        return a;
      };
      auto dP = [&](double L) {
        double a, b;
        terms(L, a, b);
        return b;
      };
      double worst = 0;
      for (int k = 1; k < 60; ++k) {
        const double D = 0.26 + (D_cut - 0.27) * k / 60.0, L = r * (D + 2.0);
        double V, dVf;
        lf.energy_at(L, V, dVf);
        double Vd, dVd, Vp, dVp, Vm, dVm;
        vd(L, Vd, dVd);
        vd(L + h, Vp, dVp);
        vd(L - h, Vm, dVm);
        const double trunc = std::fabs(dVd - (Vp - Vm) / (2 * h));
        const double fd = (vf(L + h) - vf(L - h)) / (2 * h);
        const double tol = 1.01 * trunc + kGamma * (P(L + h) + P(L - h)) / (2 * h) + kGamma * dP(L) + 1e-15;
        EXPECT_NEAR(dVf, fd, tol) << (eq2 ? "eq2" : "eq1") << " width " << width << " D = " << D;
        worst = std::max(worst, std::fabs(dVf - fd) / tol);
      }
      std::printf("float vdW law %s %s: worst |dV/dL - FD| / tolerance = %.2f\n", eq2 ? "eq2" : "eq1",
                  width > 0 ? "tapered" : "hard", worst);
    }
}

TEST(PrecisionFloatLaws, TotalBondLoadsAreMinusGradientOfItsEnergy) {
  const TubeParams p = paper_mwcnt();
  const BondStiffness k{p.kn * p.area, p.ks * p.area, p.ks * p.polar_inertia, p.kn * p.bend_inertia};
  const double T = p.spacing;
  std::mt19937 rng(21);
  std::normal_distribution<double> nd(0, 1);
  auto rnd = [&](double s) { return Vec3<double>{s * nd(rng), s * nd(rng), s * nd(rng)}; };
  auto unit = [](int c) { return Vec3<double>{c == 0 ? 1.0 : 0.0, c == 1 ? 1.0 : 0.0, c == 2 ? 1.0 : 0.0}; };
  auto comp = [](const Vec3<double>& v, int c) { return c == 0 ? v.x : c == 1 ? v.y : v.z; };
  auto turn = [](const Vec3<double>& phi, const Quat<double>& q) {
    return normalized(quat_from_rotation_vector(phi) * q);
  };
  double worst = 0;
  for (int t = 0; t < 12; ++t) {
    const double s = t < 4 ? 0.01 : t < 8 ? 0.1 : 0.5;  // small, moderate and large deformations
    Vec3<double> n = rnd(1.0);
    n = n * (1.0 / norm(n));
    const Vec3<double> xi = rnd(1.0);
    Vec3<double> xj = xi + n * T;
    Quat<double> qi = normalized(Quat<double>{nd(rng), nd(rng), nd(rng), nd(rng)});
    Quat<double> qj = normalized(Quat<double>{nd(rng), nd(rng), nd(rng), nd(rng)});
    const BondReference ref = ParallelBondTotal::form(xi, xj, qi, qj);
    xj += rnd(s);
    qi = turn(rnd(s), qi);
    qj = turn(rnd(s), qj);
    const BondResponse rf = ParallelBondTotal::evaluate<float>(xi, xj, qi, qj, ref, k);
    // partial-term scale of the loads (lever |d| times force, plus the torques' own terms)
    const double scale = 2 * norm(rf.force_j) * T + norm(rf.torque_i) + norm(rf.torque_j);
    const double hx = 1e-3, hr = 1e-4;
    for (int c = 0; c < 6; ++c) {
      auto energy = [&](bool single, double sign) {
        Vec3<double> xj2 = xj;
        Quat<double> qj2 = qj;
        if (c < 3)
          xj2 += unit(c) * (sign * hx);
        else
          qj2 = turn(unit(c - 3) * (sign * hr), qj);
        return single ? ParallelBondTotal::evaluate<float>(xi, xj2, qi, qj2, ref, k).energy
                      : ParallelBondTotal::evaluate<double>(xi, xj2, qi, qj2, ref, k).energy;
      };
      const double h = c < 3 ? hx : hr, lever = c < 3 ? T : 1.0;  // forces compared as force x bond length
      const BondResponse rd = ParallelBondTotal::evaluate<double>(xi, xj, qi, qj, ref, k);
      const double load_f = c < 3 ? comp(rf.force_j, c) : comp(rf.torque_j, c - 3);
      const double load_d = c < 3 ? comp(rd.force_j, c) : comp(rd.torque_j, c - 3);
      const double fd_d = -(energy(false, 1) - energy(false, -1)) / (2 * h);
      const double fd_f = -(energy(true, 1) - energy(true, -1)) / (2 * h);
      const double Ep = energy(true, 1), Em = energy(true, -1);
      // the energy is a sum of positive terms: its rounding is gamma * E
      const double tol = lever * (1.01 * std::fabs(load_d - fd_d) + kGamma * (Ep + Em) / (2 * h)) + kGamma * scale;
      EXPECT_NEAR(load_f * lever, fd_f * lever, tol) << "case " << t << " component " << c;
      worst = std::max(worst, std::fabs(load_f - fd_f) * lever / tol);
    }
  }
  std::printf("float total bond: worst |load - FD| / tolerance = %.2f\n", worst);
}

// ---------------------------------------------------------------------------------------------
// Mixed against double on the same state, every backend. Each load is a sum of a few terms
// (two bonds per element, or a few vdW pairs), each within gamma of its partial terms, so
// 8 gamma = 1.2e-5 of the largest load bounds the difference; the difference must not be
// zero either (the float path really ran).

CNTDEM_BACKEND_TEST_SUITE(MixedPrecision);

TYPED_TEST(MixedPrecision, TotalBondLoadsAgreeWithDouble) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(
      straight_tube_toml(12, "\"bonds\"", "[bonds]\nformulation = \"total\"\n[[stage]]\nsteps = 1\n"), "t");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  const SystemState<E>& s = sim.state();
  BondForcesTotal<E> bd(s, false), bm(s, true);
  deform(s, 3);
  bd.compute(s);
  bm.compute(s);
  const auto fd = host_copy(bd.force_on_j()), fm = host_copy(bm.force_on_j());
  const auto md = host_copy(bd.moment_on_j()), mm = host_copy(bm.moment_on_j());
  const double fmax = max_norm3(fd), mscale = max_norm3(md) + h.types[0].spacing * fmax;
  ASSERT_GT(fmax, 1.0);  // the deformation really loads the bonds (eV/A)
  const double df = max_abs_diff(fd, fm), dm = max_abs_diff(md, mm);
  EXPECT_LT(df, 8 * kGamma * fmax);
  EXPECT_LT(dm, 8 * kGamma * mscale);
  EXPECT_GT(df + dm, 0.0);
  EXPECT_NEAR(bm.energy(), bd.energy(), 8 * kGamma * bd.energy());
  std::printf("total bonds: mixed vs double, force %.1e, moment %.1e of the largest load\n", df / fmax, dm / mscale);
}

TYPED_TEST(MixedPrecision, IncrementalBondLoadsAgreeWithDouble) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(straight_tube_toml(12, "\"bonds\"", "[[stage]]\nsteps = 1\n"), "t");
  HostSystem h = build_system(sc);
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 3.0 * nd(rng);       // A/ps
  for (auto& w : h.omega) w = 0.03 * nd(rng);  // rad/ps
  Simulation<E> sim(sc, h);
  const SystemState<E>& s = sim.state();
  BondForces<E> bd(s, false), bm(s, true);
  // ten increments of 1 fs from the same motion (the stored loads grow, the frame spins)
  for (int k = 0; k < 10; ++k) {
    bd.compute(s, 1e-3);
    bm.compute(s, 1e-3);
  }
  const auto fd = host_copy(bd.force_on_j()), fm = host_copy(bm.force_on_j());
  const auto md = host_copy(bd.moment_on_j()), mm = host_copy(bm.moment_on_j());
  const double fmax = max_norm3(fd), mmax = max_norm3(md);
  ASSERT_GT(fmax, 0.1);
  // the increments carry gamma each and add up: 10 steps of <= gamma |increment| <= gamma |load|
  const double df = max_abs_diff(fd, fm), dm = max_abs_diff(md, mm);
  EXPECT_LT(df, 8 * kGamma * fmax);
  EXPECT_LT(dm, 8 * kGamma * mmax);
  EXPECT_GT(df + dm, 0.0);
  EXPECT_NEAR(bm.energy(), bd.energy(), 8 * kGamma * bd.energy());
  std::printf("incremental bonds: mixed vs double, force %.1e, moment %.1e of the largest load\n", df / fmax,
              dm / mmax);
}

TYPED_TEST(MixedPrecision, VdwForcesAgreeWithDoubleForEveryKnob) {
  using E = TypeParam;
  for (const char* rule : {"nearest", "multi"})
    for (const char* energy : {"eq1", "eq2"})
      for (const char* cutoff : {"hard", "tapered"}) {
        VdwKnobs k;
        k.rule = rule, k.energy = energy, k.cutoff = cutoff;
        // crossing at 35 degrees, 23.5 A apart (inside the well's repulsive side), offset 1.37 A
        const std::string text = two_tube_scene(k, 24, 24, 23.5, 1.37, 35);
        const Scene sd = parse_paper_scene(text, "t"), sm = parse_paper_scene(text + kMixed, "t");
        const HostSystem h = build_system(sd);
        VdwProbe<E> pd(sd, h), pm(sm, h);
        double Ed, Em;
        std::vector<double> Fd, Fm;
        pd.evaluate(h.x, &Ed, &Fd);
        pm.evaluate(h.x, &Em, &Fm);
        const double fmax = max_norm3(Fd), df = max_abs_diff(Fd, Fm);
        ASSERT_GT(fmax, 1e-2) << k.label();
        EXPECT_LT(df, 8 * kGamma * fmax) << k.label();
        EXPECT_GT(df, 0.0) << k.label();
        EXPECT_EQ(pd.contacts(), pm.contacts()) << k.label();  // same pairs: selection is in double
        EXPECT_NEAR(Em, Ed, 8 * kGamma * std::fabs(Ed)) << k.label();
        std::printf("%-22s mixed vs double: force %.1e of the largest, energy %.1e\n", k.label().c_str(), df / fmax,
                    std::fabs(Em - Ed) / std::fabs(Ed));
      }
}

// A short undamped run of the bending tube (stability case 2, 20 elements, 2000 steps at
// 0.2 of the critical step): the energy of the mixed run follows the double run's. Bound: the
// float loads are off by <= gamma times their partial terms, so they do work at a rate of at
// most gamma * sum_e (S_F |v_e| + S_T |w_e|), S_F = 2 F_b and S_T = 2 (M_b + 1.5 T F_b) (two
// bonds per element; F_b, M_b the largest bond force and moment, the lever and the law's
// d x f terms ~T F_b); the energies themselves are off by <= gamma E_bond. Summed over the
// run (sampled every 10 steps) that bounds |E_mixed - E_double|; the measured gap is far
// below it (the rounding errors of successive steps do not add up coherently).
template <class E>
std::pair<double, double> largest_bond_loads(const Simulation<E>& sim) {
  std::vector<double> f, m;
  if (const auto* inc = dynamic_cast<const BondStage<E>*>(sim.bonds())) {
    f = host_copy(inc->forces().force_on_j());
    m = host_copy(inc->forces().moment_on_j());
  } else if (const auto* tot = dynamic_cast<const TotalBondStage<E>*>(sim.bonds())) {
    f = host_copy(tot->forces().force_on_j());
    m = host_copy(tot->forces().moment_on_j());
  }
  return {max_norm3(f), max_norm3(m)};
}

TYPED_TEST(MixedPrecision, UndampedRunEnergyFollowsDouble) {
  using E = TypeParam;
  for (const char* formulation : {"incremental", "total"}) {
    auto run = [&](const char* precision, double* work_bound) {
      const std::string extra =
          std::string("safety = 0.2\nintegrator = \"velocity_verlet\"\n[precision]\nforces = \"") + precision + "\"";
      const Scene sc = cntdem::testing::free_tube_scene(20, formulation, extra, 100000);
      HostSystem h = build_system(sc);
      cntdem::testing::set_bending_velocity(h, 60.0);
      Simulation<E> sim(sc, h);
      sim.begin_stage(sc.stages[0]);
      const double T = h.types[0].spacing;
      std::vector<double> e;
      double work = 0, bond_max = 0;
      const long steps = 2000, every = 10;
      for (long k = 0; k <= steps; ++k) {
        sim.compute_forces();
        const Thermo t = sim.thermo();
        e.push_back(t.total());
        bond_max = std::max(bond_max, t.energy("bond"));
        if (k % every == 0) {
          const HostState st = sim.download();
          const auto [Fb, Mb] = largest_bond_loads(sim);
          double vsum = 0, wsum = 0;
          for (int i = 0; i < h.n; ++i) {
            vsum += cntdem::testing::norm3(&st.v[3 * i]);
            wsum += cntdem::testing::norm3(&st.omega[3 * i]);
          }
          work += (2 * Fb * vsum + 2 * (Mb + 1.5 * T * Fb) * wsum) * every * sim.dt();
        }
        if (k < steps) sim.advance();
      }
      sim.check_health();
      if (work_bound) *work_bound = kGamma * (bond_max + work);
      return e;
    };
    double bound = 0;
    const std::vector<double> ed = run("double", &bound), em = run("mixed", nullptr);
    double gap = 0, lo = ed[0], hi = ed[0], mlo = em[0], mhi = em[0];
    for (std::size_t k = 0; k < ed.size(); ++k) {
      gap = std::max(gap, std::fabs(em[k] - ed[k]));
      lo = std::min(lo, ed[k]), hi = std::max(hi, ed[k]);
      mlo = std::min(mlo, em[k]), mhi = std::max(mhi, em[k]);
    }
    ASSERT_GT(hi - lo, 0.0);
    EXPECT_LT(gap, bound) << formulation;
    EXPECT_GT(gap, 0.0) << formulation;
    // so the mixed run's fluctuation is the integrator's (double's) to within twice the bound
    EXPECT_NEAR(mhi - mlo, hi - lo, 2 * bound) << formulation;
    std::printf("%s: double fluctuation %.3e eV, mixed %.3e eV, max |E_mixed - E_double| %.3e eV (bound %.3e eV)\n",
                formulation, hi - lo, mhi - mlo, gap, bound);
  }
}

#if defined(KOKKOS_ENABLE_SERIAL) && defined(KOKKOS_ENABLE_OPENMP)
// The float path keeps the fixed-order, atomic-free sums: OpenMP = Serial bit for bit.
TEST(MixedPrecisionParity, OpenMPEqualsSerialBitwiseAfter200Steps) {
  const std::string three_tubes =
      "[scene]\nname = \"parity\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
      "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
      "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"1.3 A\", \"24.5 A\", \"0 A\"]\n"
      "[[tube]]\nname = \"c\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0.7 A\", \"12 A\", \"23.6 A\"]\n"
      "direction = [0.766, 0.643, 0.0]\n[damping]\nlocal_alpha = 0.3\n[[stage]]\nsteps = 200\n";
  for (const char* models :
       {"", "[bonds]\nformulation = \"total\"\n[vdw]\nrule = \"multi\"\nenergy = \"eq2\"\ncutoff = \"tapered\"\n"}) {
    const Scene sc = parse_paper_scene(three_tubes + models + kMixed, "parity");
    HostSystem h = build_system(sc);
    std::mt19937 rng(7);
    std::normal_distribution<double> nd(0, 1);
    for (auto& v : h.v) v = 3.0 * nd(rng);
    for (auto& w : h.omega) w = 0.03 * nd(rng);
    auto run = [&](auto tag) {
      using E = decltype(tag);
      Simulation<E> sim(sc, h);
      sim.begin_stage(sc.stages[0]);
      for (int k = 0; k < 200; ++k) sim.step();
      sim.compute_forces();
      return sim.download();
    };
    const HostState a = run(Kokkos::Serial{}), b = run(Kokkos::OpenMP{});
    EXPECT_EQ(a.x, b.x) << models;
    EXPECT_EQ(a.q, b.q) << models;
    EXPECT_EQ(a.force, b.force) << models;
    EXPECT_EQ(a.torque, b.torque) << models;
  }
}
#endif

// ---------------------------------------------------------------------------------------------
// Where mixed is refused (src/run/precision_policy.hpp)

namespace {
std::string refusal(const Scene& sc) {
  const HostSystem h = build_system(sc);
  const double dtc = h.types[0].dt_critical;
  try {
    check_mixed_precision(sc, h, choose_time_step(sc, h), dtc);
  } catch (const SceneError& e) {
    return e.what();
  }
  return "";
}
const char* kTwoTubesRelax =
    "[scene]\nname = \"adhesion\"\neffects = [\"bonds\", \"vdw\", \"local_damping\"]\n"
    "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
    "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\ncenter = [\"0 A\", \"25 A\", \"0 A\"]\n";
}  // namespace

TEST(MixedPrecisionRefusal, RelaxationToleranceBelowTheFloatFloor) {
  const Scene probe = parse_paper_scene(std::string(kTwoTubesRelax) + "[[stage]]\nsteps = 10\n" + kMixed, "relax.toml");
  const double floor = mixed_residual_floor(probe, build_system(probe), 0);
  // vdW pair parts at the well dominate here: gamma * 2 S_vdw, of order 1e-6 eV/A
  EXPECT_GT(floor, 1e-7);
  EXPECT_LT(floor, 1e-4);
  auto scene = [&](double tol, const char* precision) {
    char stage[160];
    std::snprintf(stage, sizeof stage, "[[stage]]\nsteps = 10\nuntil_max_force = \"%.6g eV/A\"\n", tol);
    return parse_paper_scene(std::string(kTwoTubesRelax) + stage + "\n[precision]\nforces = \"" + precision + "\"\n",
                             "relax.toml");
  };
  const std::string e = refusal(scene(0.5 * floor, "mixed"));
  EXPECT_NE(e.find("relax.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("'stage[0].until_max_force'"), std::string::npos) << e;
  EXPECT_NE(e.find("below what the float force laws of [precision] forces = \"mixed\" resolve"), std::string::npos)
      << e;
  EXPECT_EQ(refusal(scene(2 * floor, "mixed")), "");
  EXPECT_EQ(refusal(scene(0.5 * floor, "double")), "");
  // through the Simulation, as `cntdem run` meets it
  const Scene bad = scene(0.5 * floor, "mixed");
  const HostSystem h = build_system(bad);
  EXPECT_THROW({ Simulation<Kokkos::DefaultHostExecutionSpace> sim(bad, h); }, SceneError);
  // applied loads raise the floor: a moment on a tube end (the twisted beam's FIRE case)
  const Scene twisted =
      load_scene_file(std::string(CNTDEM_CONFIGS_DIR) + "/twisted_beam.toml", {"precision.forces=\"mixed\""});
  EXPECT_NE(refusal(twisted).find("until_max_force"), std::string::npos);
  const Scene ring = load_scene_file(std::string(CNTDEM_CONFIGS_DIR) + "/ring.toml", {"precision.forces=\"mixed\""});
  EXPECT_EQ(refusal(ring), "");  // its 1e-3 eV/A is far above the floor
}

// The floor is a bound: two tubes relaxed at the vdW well, the float residual stays within it of
// the double one.
CNTDEM_BACKEND_TEST_SUITE(MixedPrecisionFloor);

TYPED_TEST(MixedPrecisionFloor, ResidualAtAContactIsResolvedToTheFloor) {
  using E = TypeParam;
  const TubeParams p = paper_mwcnt();
  double worst = 0, floor = 0;
  // distances across the well (L0 +- 0.4 A) and axial offsets: the float error depends on how
  // each pair's D rounds, so one configuration alone would understate it
  for (int k = 0; k < 40; ++k) {
    char centre[96];
    std::snprintf(centre, sizeof centre, "center = [\"%.17g A\", \"%.17g A\", \"0 A\"]\n", 0.37 + 0.113 * k,
                  p.L0 - 0.4 + 0.8 * k / 39.0);
    const std::string text =
        "[scene]\nname = \"contact\"\neffects = [\"bonds\", \"vdw\"]\n"
        "[[tube]]\nname = \"a\"\npreset = \"paper-mwcnt\"\nelements = 12\n"
        "[[tube]]\nname = \"b\"\npreset = \"paper-mwcnt\"\nelements = 12\n" +
        std::string(centre) + "[[stage]]\nsteps = 1\n";
    const Scene sd = parse_paper_scene(text, "t"), sm = parse_paper_scene(text + kMixed, "t");
    const HostSystem h = build_system(sd);
    Simulation<E> a(sd, h), b(sm, h);
    a.compute_forces();
    b.compute_forces();
    const HostState x = a.download(), y = b.download();
    for (std::size_t c = 0; c < x.force.size(); ++c)
      worst = std::max({worst, std::fabs(x.force[c] - y.force[c]), std::fabs(x.torque[c] - y.torque[c]) / p.radius});
    floor = mixed_residual_floor(sm, h, 0);
  }
  EXPECT_LT(worst, floor);
  EXPECT_GT(worst, 0.0);
  std::printf("contact near the well: |residual_mixed - residual_double| <= %.2e eV/A, floor %.2e eV/A\n", worst,
              floor);
}

TEST(MixedPrecisionRefusal, UndampedStepFarBelowCritical) {
  // safety has a floor of 0.01, so only an explicit dt can go below sqrt(gamma) = 1.2e-3 dt_c
  const double dtc = paper_mwcnt().dt_critical;
  auto scene = [&](double fraction, const char* effects) {
    char time[96];
    std::snprintf(time, sizeof time, "[time]\ndt = \"%.17g ps\"\n", fraction * dtc);
    return parse_paper_scene(straight_tube_toml(8, effects, std::string(time) + "[[stage]]\nsteps = 10\n") + kMixed,
                             "tiny_dt.toml");
  };
  EXPECT_NEAR(mixed_min_step_fraction(), 1.2e-3, 1e-4);
  const std::string e = refusal(scene(1e-3, "\"bonds\""));
  EXPECT_NE(e.find("tiny_dt.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("'precision.forces'"), std::string::npos) << e;
  EXPECT_NE(e.find("undamped stage (stage[0])"), std::string::npos) << e;
  EXPECT_EQ(refusal(scene(1.5e-3, "\"bonds\"")), "");
  EXPECT_EQ(refusal(scene(1e-3, "\"bonds\", \"local_damping\"")), "");  // damped: no energy record to spoil
}
