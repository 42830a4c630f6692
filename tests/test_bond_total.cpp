// The total (objective) parallel bond: forces and torques are -dE by central
// differences (torques by rotation perturbations q -> exp(h e_k) q) from the
// stress-free state to bends and twists beyond 90 degrees; rigid rotations
// leave energy and load magnitudes unchanged; in small strain it has the
// paper's stiffnesses and agrees with the incremental formulation.
#include <gtest/gtest.h>

#include <random>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "params/tube_params.hpp"
#include "parallel_bond_total.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

BondStiffness paper_stiffness() {
  const TubeParams p = paper_mwcnt();
  return {p.kn * p.area, p.ks * p.area, p.ks * p.polar_inertia, p.kn * p.bend_inertia};
}

Vec3<double> unit(int k) { return {k == 0 ? 1.0 : 0.0, k == 1 ? 1.0 : 0.0, k == 2 ? 1.0 : 0.0}; }
double comp(const Vec3<double>& v, int k) { return k == 0 ? v.x : k == 1 ? v.y : v.z; }
Quat<double> turn(const Vec3<double>& phi, const Quat<double>& q) {
  return normalized(quat_from_rotation_vector(phi) * q);
}

// A bond formed along a random direction with random body orientations, then
// deformed: end j displaced by u, ends turned by phi_i, phi_j (lab).
struct BondCase {
  Vec3<double> xi, xj;
  Quat<double> qi, qj;
  BondReference ref;
  BendingLaw bending;  // linear unless a test sets rippling
};

BondCase make_case(std::mt19937& rng, const Vec3<double>& u, const Vec3<double>& phi_i, const Vec3<double>& phi_j) {
  std::normal_distribution<double> nd(0, 1);
  const double T = paper_mwcnt().spacing;
  Vec3<double> n{nd(rng), nd(rng), nd(rng)};
  n = n * (1.0 / norm(n));
  BondCase c;
  c.xi = {nd(rng), nd(rng), nd(rng)};
  c.xj = c.xi + n * T;
  c.qi = normalized(Quat<double>{nd(rng), nd(rng), nd(rng), nd(rng)});
  c.qj = normalized(Quat<double>{nd(rng), nd(rng), nd(rng), nd(rng)});
  c.ref = ParallelBondTotal::form(c.xi, c.xj, c.qi, c.qj);
  c.xj += u;
  c.qi = turn(phi_i, c.qi);
  c.qj = turn(phi_j, c.qj);
  return c;
}

BondResponse eval(const BondCase& c) {
  return ParallelBondTotal::evaluate(c.xi, c.xj, c.qi, c.qj, c.ref, paper_stiffness(), c.bending);
}

// Central differences of E against every load component; tolerance relative
// to the largest load.
void expect_minus_gradient(const BondCase& c, double rel, const char* what) {
  const BondResponse r = eval(c);
  const double scale = std::max({norm(r.force_j) * paper_mwcnt().spacing, norm(r.torque_i), norm(r.torque_j), 1e-30});
  const double hx = 1e-5, hr = 1e-6;
  for (int k = 0; k < 3; ++k) {
    auto energy_with = [&](auto change) {
      BondCase d = c;
      change(d);
      return eval(d).energy;
    };
    const double dEdxj = (energy_with([&](BondCase& d) { d.xj += unit(k) * hx; }) -
                          energy_with([&](BondCase& d) { d.xj -= unit(k) * hx; })) /
                         (2 * hx);
    const double dEdxi = (energy_with([&](BondCase& d) { d.xi += unit(k) * hx; }) -
                          energy_with([&](BondCase& d) { d.xi -= unit(k) * hx; })) /
                         (2 * hx);
    const double dEdpi = (energy_with([&](BondCase& d) { d.qi = turn(unit(k) * hr, d.qi); }) -
                          energy_with([&](BondCase& d) { d.qi = turn(unit(k) * -hr, d.qi); })) /
                         (2 * hr);
    const double dEdpj = (energy_with([&](BondCase& d) { d.qj = turn(unit(k) * hr, d.qj); }) -
                          energy_with([&](BondCase& d) { d.qj = turn(unit(k) * -hr, d.qj); })) /
                         (2 * hr);
    const double T = paper_mwcnt().spacing;  // forces compared as force x bond length
    EXPECT_NEAR(comp(r.force_j, k) * T, -dEdxj * T, rel * scale) << what << ": force on j, component " << k;
    EXPECT_NEAR(-comp(r.force_j, k) * T, -dEdxi * T, rel * scale) << what << ": force on i, component " << k;
    EXPECT_NEAR(comp(r.torque_i, k), -dEdpi, rel * scale) << what << ": torque on i, component " << k;
    EXPECT_NEAR(comp(r.torque_j, k), -dEdpj, rel * scale) << what << ": torque on j, component " << k;
  }
}

}  // namespace

TEST(ParallelBondTotal, StressFreeWhenFormed) {
  std::mt19937 rng(1);
  for (int t = 0; t < 20; ++t) {
    const BondResponse r = eval(make_case(rng, {}, {}, {}));
    EXPECT_LT(r.energy, 1e-20);
    EXPECT_LT(norm(r.force_j), 1e-10);
    EXPECT_LT(norm(r.torque_i) + norm(r.torque_j), 1e-9);
  }
}

TEST(ParallelBondTotal, ForcesAndTorquesAreMinusGradient) {
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0, 1);
  auto rnd = [&](double s) { return Vec3<double>{s * nd(rng), s * nd(rng), s * nd(rng)}; };
  // small strain (the series branch of log), moderate, and large rotations
  for (int t = 0; t < 5; ++t) expect_minus_gradient(make_case(rng, rnd(1e-3), rnd(1e-4), rnd(1e-4)), 1e-6, "small");
  for (int t = 0; t < 5; ++t) expect_minus_gradient(make_case(rng, rnd(0.2), rnd(0.2), rnd(0.2)), 1e-6, "moderate");
  for (int t = 0; t < 5; ++t) expect_minus_gradient(make_case(rng, rnd(1.0), rnd(0.8), rnd(0.8)), 1e-6, "large");
  // one end bent by 100 degrees and twisted by 100 degrees (|theta| = 141 deg)
  BondCase c = make_case(rng, {}, {}, {});
  const Vec3<double> n = (c.xj - c.xi) * (1.0 / norm(c.xj - c.xi));
  Vec3<double> b = cross(n, Vec3<double>{0.3, -0.5, 0.8});
  b = b * (1.0 / norm(b));
  const double a = 100.0 * M_PI / 180.0;
  c.qj = turn(n * a + b * a, c.qj);
  expect_minus_gradient(c, 1e-6, "bent and twisted 100 degrees");
}

// With rippling (critical angle 0.05 rad, 40% of the stiffness past it) the
// loads are still -dE, below and beyond the critical angle; below it they are
// the linear law's to the bit.
TEST(ParallelBondTotal, RipplingLoadsAreMinusGradient) {
  std::mt19937 rng(23);
  std::normal_distribution<double> nd(0, 1);
  auto rnd = [&](double s) { return Vec3<double>{s * nd(rng), s * nd(rng), s * nd(rng)}; };
  BendingLaw law;
  law.critical_curvature = 0.05 / paper_mwcnt().spacing;
  law.ratio = 0.4;
  int rippled = 0;
  for (int t = 0; t < 12; ++t) {
    BondCase c = make_case(rng, rnd(0.05), rnd(t < 4 ? 0.01 : 0.3), rnd(t < 4 ? 0.01 : 0.3));
    const BondResponse linear = eval(c);
    c.bending = law;
    const BondResponse r = eval(c);
    const double bend = std::hypot(r.rotation.y, r.rotation.z);
    if (bend > 0.05) {
      ++rippled;
      EXPECT_LT(r.energy, linear.energy) << "softer past the critical angle";
    } else {
      EXPECT_EQ(r.energy, linear.energy);
      EXPECT_EQ(r.torque_j.x, linear.torque_j.x);
    }
    expect_minus_gradient(c, 1e-6, bend > 0.05 ? "rippled" : "below the critical angle");
  }
  EXPECT_GE(rippled, 6);
}

TEST(ParallelBondTotal, LoadsBalanceLinearAndAngularMomentum) {
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0, 1);
  for (int t = 0; t < 20; ++t) {
    const BondCase c =
        make_case(rng, {nd(rng), nd(rng), nd(rng)}, {nd(rng), nd(rng), nd(rng)}, {nd(rng), nd(rng), nd(rng)});
    const BondResponse r = eval(c);
    // about the origin: x_i x F_i + x_j x F_j + T_i + T_j = 0 (F_i = -F_j by construction)
    const Vec3<double> L = cross(c.xj - c.xi, r.force_j) + r.torque_i + r.torque_j;
    const double scale = norm(r.force_j) * norm(c.xj - c.xi) + norm(r.torque_i) + norm(r.torque_j);
    EXPECT_LT(norm(L), 1e-13 * scale);
  }
}

TEST(ParallelBondTotal, RigidRotationLeavesEnergyAndLoadMagnitudesUnchanged) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0, 1);
  for (int t = 0; t < 20; ++t) {
    const BondCase c =
        make_case(rng, {0.3 * nd(rng), 0.3 * nd(rng), 0.3 * nd(rng)}, {0.5 * nd(rng), 0.5 * nd(rng), 0.5 * nd(rng)},
                  {0.5 * nd(rng), 0.5 * nd(rng), 0.5 * nd(rng)});
    const BondResponse r0 = eval(c);
    // any rotation, up to a full turn, about a random point
    const Vec3<double> phi = Vec3<double>{nd(rng), nd(rng), nd(rng)} * (M_PI / 1.8);
    const Quat<double> Q = quat_from_rotation_vector(phi);
    const Vec3<double> o{10 * nd(rng), 10 * nd(rng), 10 * nd(rng)};
    BondCase d = c;
    d.xi = o + rotate(Q, c.xi - o);
    d.xj = o + rotate(Q, c.xj - o);
    d.qi = normalized(Q * c.qi);
    d.qj = normalized(Q * c.qj);
    const BondResponse r1 = eval(d);
    EXPECT_NEAR(r1.energy, r0.energy, 1e-12 * r0.energy);
    EXPECT_NEAR(norm(r1.force_j), norm(r0.force_j), 1e-12 * norm(r0.force_j));
    EXPECT_NEAR(norm(r1.torque_i), norm(r0.torque_i), 1e-12 * norm(r0.torque_i));
    EXPECT_NEAR(norm(r1.torque_j), norm(r0.torque_j), 1e-12 * norm(r0.torque_j));
    // and the loads turn with the bond
    EXPECT_LT(norm(r1.force_j - rotate(Q, r0.force_j)), 1e-12 * norm(r0.force_j));
    EXPECT_LT(norm(r1.torque_j - rotate(Q, r0.torque_j)), 1e-12 * norm(r0.torque_j));
  }
}

TEST(ParallelBondTotal, PaperStiffnessesInEachMode) {
  // bond along x, both ends in the lab frame
  const TubeParams p = paper_mwcnt();
  const BondStiffness k = paper_stiffness();
  const double T = p.spacing;
  const BondReference ref = ParallelBondTotal::form({0, 0, 0}, {T, 0, 0}, {}, {});
  auto at = [&](const Vec3<double>& xj, const Quat<double>& qj) {
    return ParallelBondTotal::evaluate({0, 0, 0}, xj, {}, qj, ref, k);
  };
  // stretch: k_n A du_n, exact at any stretch (length measured along the axis)
  const BondResponse s = at({T + 0.3, 0, 0}, {});
  EXPECT_NEAR(s.force_j.x, -k.kn_area * 0.3, 1e-12 * k.kn_area);
  // shear of the contact point: k_s A du_s (no rotation of the mid frame)
  const BondResponse sh = at({T, 1e-3, 0}, {});
  EXPECT_NEAR(sh.force_j.y, -k.ks_area * 1e-3, 1e-9 * k.ks_area * 1e-3);
  // twist: k_s J dth_n, exact for any angle below pi
  for (double a : {1e-4, 0.5, 2.0}) {
    const BondResponse tw = at({T, 0, 0}, quat_from_rotation_vector(Vec3<double>{a, 0, 0}));
    EXPECT_NEAR(tw.torque_j.x, -k.ks_polar * a, 1e-12 * k.ks_polar * a) << a;
    EXPECT_NEAR(tw.rotation.x, a, 1e-14) << a;
  }
  // bend of end j by a small angle: moment k_n I_b dth_s on j; the mid frame
  // turns by a/2, so the contact point shears by a T / 2 as in PFC
  const double a = 1e-6;
  const BondResponse b = at({T, 0, 0}, quat_from_rotation_vector(Vec3<double>{0, 0, a}));
  EXPECT_NEAR(b.rotation.z, a, 1e-18);
  EXPECT_NEAR(b.strain.y, -0.5 * a * T, 1e-6 * a * T);
  EXPECT_NEAR(b.torque_j.z, -(k.kn_bend * a + k.ks_area * (0.5 * a * T) * 0.5 * T), 1e-6 * k.kn_bend * a);
}

TEST(ParallelBondTotal, SmallStrainAgreesWithIncrementalFormulation) {
  // end j displaced by u and turned by phi from the straight bond in one
  // increment, end i at rest (as in test_bond_law.cpp)
  const double T = paper_mwcnt().spacing, dt = 1e-3;
  const BondStiffness st = paper_stiffness();
  const Vec3<double> u{2e-4, -1.5e-4, 1e-4}, phi{3e-5, 2e-5, -4e-5};
  BondMemory m;
  m.normal = {1, 0, 0};
  BondKinematics kin;
  kin.xj = Vec3<double>{T, 0, 0} + u;
  kin.vj = u * (1 / dt);
  kin.wj = phi * (1 / dt);
  m = ParallelBondIncremental::update(m, kin, st, dt);
  const Vec3<double> F_inc = ParallelBondIncremental::force_on_j(m);
  const Vec3<double> M_inc = ParallelBondIncremental::moment_on_j(m) + cross(kin.xj * 0.5 - kin.xj, F_inc);
  const BondReference ref = ParallelBondTotal::form({0, 0, 0}, {T, 0, 0}, {}, {});
  const BondResponse r = ParallelBondTotal::evaluate({0, 0, 0}, kin.xj, {}, quat_from_rotation_vector(phi), ref, st);
  // same to first order in the strain (|u|/T, |phi| ~ 1e-4)
  EXPECT_LT(norm(r.force_j - F_inc), 1e-3 * norm(F_inc));
  EXPECT_LT(norm(r.torque_j - M_inc), 1e-3 * norm(M_inc));
  EXPECT_NEAR(r.energy, ParallelBondIncremental::energy(m, st), 1e-3 * r.energy);
}

CNTDEM_BACKEND_TEST_SUITE(BondTotalKernels);

// The loop: a chain with random positions and orientations gives, per
// element, the sum of the per-bond responses, and total force and angular
// momentum balance to round-off.
TYPED_TEST(BondTotalKernels, ChainLoadsBalanceAndMatchTheLaw) {
  using E = TypeParam;
  const Scene sc = parse_paper_scene(cntdem::testing::straight_tube_toml(30, "\"bonds\"",
                                                                         "[bonds]\nformulation = \"total\"\n"
                                                                         "[[stage]]\nsteps = 1\n"),
                                     "test");
  const HostSystem h = build_system(sc);
  Simulation<E> sim(sc, h);
  ASSERT_EQ(sim.pipeline(), std::vector<std::string>{"bonds"});
  // deform: random displacements and rotations of every element
  std::mt19937 rng(9);
  std::normal_distribution<double> nd(0, 1);
  auto x = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.state().x);
  auto q = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), sim.state().q);
  for (int i = 0; i < h.n; ++i) {
    for (int c = 0; c < 3; ++c) x(i, c) += 0.3 * nd(rng);
    const Quat<double> qn = turn({0.3 * nd(rng), 0.3 * nd(rng), 0.3 * nd(rng)}, {q(i, 0), q(i, 1), q(i, 2), q(i, 3)});
    q(i, 0) = qn.w;
    q(i, 1) = qn.x;
    q(i, 2) = qn.y;
    q(i, 3) = qn.z;
  }
  Kokkos::deep_copy(sim.state().x, x);
  Kokkos::deep_copy(sim.state().q, q);
  sim.compute_forces();
  const HostState s = sim.download();
  // per-bond law on the host, summed per element
  const TubeParams& p = h.types[0];
  const BondStiffness st{p.kn * p.area, p.ks * p.area, p.ks * p.polar_inertia, p.kn * p.bend_inertia};
  std::vector<double> F(3 * h.n, 0.0), Tq(3 * h.n, 0.0);
  double energy = 0;
  for (const auto& b : h.bonds) {
    const int i = b[0], j = b[1];
    auto X = [&](const std::vector<double>& v, int e) { return Vec3<double>{v[3 * e], v[3 * e + 1], v[3 * e + 2]}; };
    auto Q = [&](const std::vector<double>& v, int e) {
      return Quat<double>{v[4 * e], v[4 * e + 1], v[4 * e + 2], v[4 * e + 3]};
    };
    const BondReference ref = ParallelBondTotal::form(X(h.x, i), X(h.x, j), Q(h.q, i), Q(h.q, j));
    const BondResponse r = ParallelBondTotal::evaluate(X(s.x, i), X(s.x, j), Q(s.q, i), Q(s.q, j), ref, st);
    energy += r.energy;
    for (int c = 0; c < 3; ++c) {
      F[3 * j + c] += comp(r.force_j, c);
      F[3 * i + c] -= comp(r.force_j, c);
      Tq[3 * i + c] += comp(r.torque_i, c);
      Tq[3 * j + c] += comp(r.torque_j, c);
    }
  }
  EXPECT_NEAR(sim.thermo().energy("bond"), energy, 1e-12 * energy);
  double fmax = 0, tmax = 0;
  for (int k = 0; k < 3 * h.n; ++k) {
    fmax = std::max(fmax, std::fabs(F[k]));
    tmax = std::max(tmax, std::fabs(Tq[k]));
  }
  ASSERT_GT(fmax, 1.0);
  for (int k = 0; k < 3 * h.n; ++k) {
    EXPECT_NEAR(s.force[k], F[k], 1e-12 * fmax) << k;
    EXPECT_NEAR(s.torque[k], Tq[k], 1e-11 * tmax) << k;
  }
  // sums: forces, and torques including r x F, vanish to round-off
  double sf[3] = {0, 0, 0}, sl[3] = {0, 0, 0}, lmax = 0;
  for (int e = 0; e < h.n; ++e) {
    const Vec3<double> xe{s.x[3 * e], s.x[3 * e + 1], s.x[3 * e + 2]};
    const Vec3<double> fe{s.force[3 * e], s.force[3 * e + 1], s.force[3 * e + 2]};
    const Vec3<double> l = cross(xe, fe) + Vec3<double>{s.torque[3 * e], s.torque[3 * e + 1], s.torque[3 * e + 2]};
    for (int c = 0; c < 3; ++c) {
      sf[c] += comp(fe, c);
      sl[c] += comp(l, c);
    }
    lmax = std::max(lmax, norm(l));
  }
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(std::fabs(sf[c]), 1e-12 * fmax) << c;
    EXPECT_LT(std::fabs(sl[c]), 1e-12 * lmax) << c;
  }
}
