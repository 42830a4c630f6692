// The incremental parallel bond: in small deformation its forces and torques
// are the gradient of its spring energy; every bond obeys Newton's third law
// for forces and moments (total force and angular momentum conserved).
#include <gtest/gtest.h>

#include <random>

#include "paper_scene.hpp"
#include "backend_harness.hpp"
#include "params/tube_params.hpp"
#include "scene_fixtures.hpp"

using namespace cntdem;

namespace {

BondStiffness paper_stiffness() {
  const TubeParams p = paper_mwcnt();
  return {p.kn * p.area, p.ks * p.area, p.ks * p.polar_inertia, p.kn * p.bend_inertia};
}

// One increment from the stress-free straight bond: element j displaced by u
// and rotated by phi, element i at rest. Returns the bond after the update.
BondMemory deform(const Vec3<double>& u, const Vec3<double>& phi, double T) {
  const double dt = 1e-3;
  BondMemory m;
  m.normal = {1, 0, 0};
  BondKinematics k;
  k.xi = {0, 0, 0};
  k.xj = Vec3<double>{T, 0, 0} + u;
  k.vj = u * (1 / dt);
  k.wj = phi * (1 / dt);
  return ParallelBondIncremental::update(m, k, paper_stiffness(), dt);
}

}  // namespace

TEST(ParallelBond, SmallDeformationForcesAreMinusGradient) {
  const double T = paper_mwcnt().spacing;
  const BondStiffness st = paper_stiffness();
  const Vec3<double> u{2e-4, -1.5e-4, 1e-4}, phi{3e-5, 2e-5, -4e-5};
  const BondMemory m = deform(u, phi, T);
  const Vec3<double> F = ParallelBondIncremental::force_on_j(m);
  const Vec3<double> xj = Vec3<double>{T, 0, 0} + u, xc = xj * 0.5;
  const Vec3<double> M = ParallelBondIncremental::moment_on_j(m) + cross(xc - xj, F);
  const double h = 1e-7;
  const double fF[3] = {F.x, F.y, F.z}, fM[3] = {M.x, M.y, M.z};
  for (int c = 0; c < 3; ++c) {
    Vec3<double> e;
    (c == 0 ? e.x : c == 1 ? e.y : e.z) = h;
    const double dEdu = (ParallelBondIncremental::energy(deform(u + e, phi, T), st) -
                         ParallelBondIncremental::energy(deform(u - e, phi, T), st)) /
                        (2 * h);
    const double dEdp = (ParallelBondIncremental::energy(deform(u, phi + e, T), st) -
                         ParallelBondIncremental::energy(deform(u, phi - e, T), st)) /
                        (2 * h);
    // linear springs: exact up to the geometric nonlinearity, O(|u|/T) ~ 1e-4
    EXPECT_NEAR(fF[c], -dEdu, 1e-3 * norm(F)) << "force component " << c;
    EXPECT_NEAR(fM[c], -dEdp, 1e-3 * norm(M)) << "torque component " << c;
  }
}

CNTDEM_BACKEND_TEST_SUITE(BondNewton);

TYPED_TEST(BondNewton, ForcesAndTorquesBalance) {
  using E = TypeParam;
  const Scene sc =
      parse_paper_scene(cntdem::testing::straight_tube_toml(40, "\"bonds\"", "[[stage]]\nsteps = 1\n"), "test");
  HostSystem h = build_system(sc);
  // random velocities and spins: after some steps the bonds carry every
  // kind of load (stretch, shear, twist, bend)
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0, 1);
  for (auto& v : h.v) v = 2.0 * nd(rng);
  for (auto& w : h.omega) w = 0.05 * nd(rng);
  Simulation<E> sim(sc, h);
  for (int k = 0; k < 200; ++k) sim.step();
  sim.compute_forces();
  const HostState s = sim.download();
  double F[3] = {0, 0, 0}, L[3] = {0, 0, 0}, fmax = 0, lmax = 0;
  for (int i = 0; i < h.n; ++i) {
    const Vec3<double> x{s.x[3 * i], s.x[3 * i + 1], s.x[3 * i + 2]};
    const Vec3<double> f{s.force[3 * i], s.force[3 * i + 1], s.force[3 * i + 2]};
    const Vec3<double> t{s.torque[3 * i], s.torque[3 * i + 1], s.torque[3 * i + 2]};
    const Vec3<double> l = cross(x, f) + t;
    F[0] += f.x;
    F[1] += f.y;
    F[2] += f.z;
    L[0] += l.x;
    L[1] += l.y;
    L[2] += l.z;
    fmax = std::max(fmax, norm(f));
    lmax = std::max(lmax, norm(l));
  }
  ASSERT_GT(fmax, 1e-3);
  for (int c = 0; c < 3; ++c) {
    EXPECT_LT(std::fabs(F[c]), 1e-12 * fmax * h.n);
    EXPECT_LT(std::fabs(L[c]), 1e-12 * lmax * h.n);
  }
}
