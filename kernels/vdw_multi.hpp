#pragma once
// vdW forces with the `multi` (multiple-neighbour) pair rule; the derivation is in
// docs/vdw_pair_rules.md. Each element j of a chain stands for the piece of tube around it:
// the line through x_j along its chain tangent tau_j, seen through a window w(t) of the axial
// coordinate t = (x_i - x_j).tau_j / |tau_j|^2 (in element spacings) of the other element i
// projected on that line. w is the cubic B-spline, so sum_j w(t - j) = 1 along a uniform
// straight chain: element i then sees one continuous line, whatever its axial offset. The
// energy of the term (i; j) is
//   E_ij = 1/2 w(t_ij) V(h_ij),   h_ij = |(x_i - x_j) - t_ij tau_j|  (distance to j's line),
// V the contact law as a function of centre distance (Eq. (1) or tabulated Eq. (2), hard or
// tapered cut on h). The 1/2 counts both directions (i sees j's tube, j sees i's tube), so two
// aligned parallel tubes get exactly one V(L) per element, as with the `nearest` rule, and two
// crossing tubes get the continuum line-line result, proportional to 1/sin(theta).
//
// tau_j = (x_{j+1} - x_{j-1}) / 2 inside a chain, x_{j+1} - x_j or x_j - x_{j-1} at its ends, so a
// term moves four elements: i, j and the two that define tau_j. Here j +- 1 are j's bonded chain
// neighbours (SystemState::chain_next / chain_prev, from the bonds), so a broken bond ends a chain;
// the chain exclusion is by the tube as built (SystemState::tube_loop). Forces are exactly -grad E
// (gradients of the weight and of the tangent included) and sum to zero term by term.
//
// No atomics, no stored pair data, each term evaluated twice (not four times): element k walks
// its neighbour row once and, per neighbour i, evaluates the term (k; i), where it is the
// observer (its own force), and the term (i; k), where its line is observed (the force on k
// through d, and dE/dtau_k, kept per element). A second pass hands each dE/dtau_j to the two
// elements that define tau_j. Every sum runs in a fixed order (row order, then the chain), so
// Serial and OpenMP give the same bits per element, for any thread count; a GPU's lanes split a
// row's sum in a fixed tree (kernels/row_policy.hpp), deterministic too; the observer's and the line's threads
// compute the same term from the same bits (d = x_obs - x_line, exact under negation), so
// Newton's third law holds to round-off. A term needs only its observer and its line element in
// each other's rows: the list's reach list_cutoff() covers |d| < sqrt(rc^2 + 4 |tau|^2) for
// tangents up to 75% longer than the spacing, checked at run time.
#include "neighbor_list.hpp"
#include "row_policy.hpp"
#include "virial.hpp"

#include <cmath>
#include <stdexcept>

namespace cntdem {

// Cubic B-spline on [-2, 2]: C2, w(0) = 2/3, sum over integer shifts = 1. Forced inline: GCC
// called it per term.
KOKKOS_FORCEINLINE_FUNCTION void bspline3_weight(const double t, double& w, double& dw) {
  const double a = t < 0 ? -t : t;
  if (a < 1.0) {
    w = 2.0 / 3.0 - t * t + 0.5 * a * a * a;
    dw = -2.0 * t + 1.5 * t * a;
  } else if (a < 2.0) {
    const double u = 2.0 - a;
    w = u * u * u / 6.0;
    dw = (t < 0 ? 0.5 : -0.5) * u * u;
  } else {
    w = 0.0;
    dw = 0.0;
  }
}

// One term (i; j): d = x_i - x_j (minimum image), tau = tau_j. Its geometry: the axial
// coordinate t, the perpendicular n from j's line to x_i and h^2 = |n|^2; it acts when
// |t| < 2 and h^2 < rc^2 (multi_term_acts). Branch-free, so a pair loop can test both of a
// neighbour's terms with one branch.
struct MultiTermGeometry {
  double t, h2;
  Vec3<double> n;
};

KOKKOS_INLINE_FUNCTION MultiTermGeometry multi_term_geometry(const Vec3<double>& d, const Vec3<double>& tau,
                                                             const double inv_q) {
  MultiTermGeometry g;
  g.t = dot(d, tau) * inv_q;
  g.n = d - tau * g.t;
  g.h2 = dot(g.n, g.n);
  return g;
}

KOKKOS_INLINE_FUNCTION bool multi_term_acts(const MultiTermGeometry& g, const double cutoff2) {
  return (g.t > -2.0) & (g.t < 2.0) & (g.h2 < cutoff2);
}

// The energy E (eV) of an acting term and its gradients gd = dE/dd, gt = dE/dtau. Forced
// inline: inside the lanes' reduction GCC otherwise calls it (measured: 3.5% slower film).
template <class Law>
KOKKOS_FORCEINLINE_FUNCTION void multi_term_energy(const Law& law, const MultiTermGeometry& g, const Vec3<double>& d,
                                                   const Vec3<double>& tau, const double inv_q, double& E,
                                                   Vec3<double>& gd, Vec3<double>& gt) {
  double w, dw, V, gl;
  bspline3_weight(g.t, w, dw);
  law.pair(g.h2, V, gl);  // gl = -(dV/dh) / h
  E = 0.5 * w * V;
  const double a = 0.5 * dw * V * inv_q, b = 0.5 * w * gl;
  gd = tau * a - g.n * b;                              // dt/dd = tau/q,  d(h^2)/dd = 2 n
  gt = (d - tau * (2.0 * g.t)) * a + g.n * (b * g.t);  // dt/dtau = (d - 2 t tau)/q,  d(h^2)/dtau = -2 t n
}

// The term in one call: false if it does not act.
template <class Law>
KOKKOS_INLINE_FUNCTION bool vdw_multi_term(const Law& law, const Vec3<double>& d, const Vec3<double>& tau,
                                           const double inv_q, double& E, Vec3<double>& gd, Vec3<double>& gt) {
  const MultiTermGeometry g = multi_term_geometry(d, tau, inv_q);
  if (!multi_term_acts(g, law.cutoff2)) return false;
  multi_term_energy(law, g, d, tau, inv_q, E, gd, gt);
  return true;
}

// What a term reads of its line element, packed into one 64-byte record so that a neighbour
// costs one cache line (five separate arrays cost five misses per neighbour: measured 3x slower).
struct alignas(64) MultiLineRecord {
  double x[3];    // position
  double tau[3];  // chain tangent
  double inv_q;   // 1 / |tau|^2 (0 for a lone element)
  int tube, index;
};

// One row's sums in the pair pass: force and dE/dtau on the row's element, its energy, its
// acting terms (a reduction value: a GPU's lanes split the row, kernels/row_policy.hpp).
struct MultiRowSum {
  Vec3<double> f, g;
  double e = 0;
  int n = 0;
  KOKKOS_INLINE_FUNCTION MultiRowSum& operator+=(const MultiRowSum& o) {
    f += o.f;
    g += o.g;
    e += o.e;
    n += o.n;
    return *this;
  }
};

}  // namespace cntdem

namespace Kokkos {
template <>
struct reduction_identity<cntdem::MultiRowSum> {
  KOKKOS_FORCEINLINE_FUNCTION static cntdem::MultiRowSum sum() { return cntdem::MultiRowSum(); }
};
}  // namespace Kokkos

namespace cntdem {

template <class ExecSpace, class Law>
class VdwMulti {
 public:
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;

  // The neighbour-list radius the rule needs: an active term has h < rc and |t| < 2, so
  // |d|^2 = h^2 + t^2 |tau|^2 < rc^2 + 4 |tau|^2; tangents up to kMaxStretch spacings long.
  static constexpr double kMaxStretch = 1.75;
  // the fewest lanes per row a GPU gives the pair pass: its 64-byte line records coalesce
  // too little over 1 or 2 (the sweep at 10^6 and 10^7 rows)
  static constexpr int kMinLanes = 4;
  static double list_cutoff(double rc, double spacing) {
    return std::sqrt(rc * rc + 4.0 * kMaxStretch * kMaxStretch * spacing * spacing);
  }

  // exclusion_index: the neighbour list's (same-tube pairs closer than that along the tube as built
  // are not listed); a term needs one more, so its tangent ends are never excluded from the list.
  VdwMulti(const S& s, const Law& law, int exclusion_index, double list_cutoff)
      : law_(law),
        excl_(exclusion_index + 1),
        max_q_((list_cutoff * list_cutoff - law.cutoff2) / 4.0),
        line_("cntdem::vdw::multi_line", s.n),
        link_("cntdem::vdw::multi_link", s.n),
        count_("cntdem::vdw::multi_count", s.n),
        energy_("cntdem::vdw::energy", s.n),
        tangent_grad_("cntdem::vdw::multi_tangent_grad", s.n),
        overflow_("cntdem::vdw::overflow") {}

  // Chain tangents (and which neighbours define them) at the current positions.
  void tangents(const S& s) {
    auto x = s.x;
    auto chain_prev = s.chain_prev, chain_next = s.chain_next;
    auto tube = s.tube, index = s.index;
    auto line = line_;
    auto link = link_;
    const PeriodicBox box = s.box;
    const int n = s.n;
    Kokkos::parallel_for(
        "cntdem::vdw::multi_tangents", policy(0, n), KOKKOS_LAMBDA(const int j) {
          const int a = chain_prev(j), b = chain_next(j);
          const bool prev = a >= 0, next = b >= 0;
          double t[3] = {0, 0, 0};
          for (int c = 0; c < 3; ++c) {
            const double eb = next ? box.image(c, x(b, c) - x(j, c)) : 0.0;
            const double ea = prev ? box.image(c, x(j, c) - x(a, c)) : 0.0;
            t[c] = (prev && next ? 0.5 : 1.0) * (eb + ea);
          }
          MultiLineRecord& rec = line(j);
          for (int c = 0; c < 3; ++c) {
            rec.x[c] = x(j, c);
            rec.tau[c] = t[c];
          }
          const double q = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
          rec.inv_q = q > 0 ? 1.0 / q : 0.0;
          rec.tube = tube(j);
          rec.index = index(j);
          link(j) = (prev ? 1 : 0) | (next ? 2 : 0);
        });
  }

  void compute(const S& s, const NeighborList<ExecSpace>& nl) {
    tangents(s);
    pairs(s, nl);
    tangent_ends(s);
  }

  // Pass 1 (public only because nvcc accepts no device lambda in a private member function):
  // per element k, its observer terms and its line's terms; dE/dtau_k kept for pass 2.
  void pairs(const S& s, const NeighborList<ExecSpace>& nl) {
    auto f = s.force;
    auto tube_loop = s.tube_loop;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto line = line_;
    auto count = count_;
    auto energy = energy_;
    auto grad = tangent_grad_;
    auto overflow = overflow_;
    const Law law = law_;
    const BoxImage box(s.box);
    const ImageFreeRegion image_free = nl.image_free_region(s);
    const int excl = excl_;
    const double max_q = max_q_;
    const int n = s.n;
    using Rows = RowPolicy<ExecSpace>;
    Kokkos::parallel_for(
        "cntdem::vdw::multi_pairs", Rows::for_rows(n, kMinLanes).make(n),
        KOKKOS_LAMBDA(const typename Rows::member& team) {
          const int k = Rows::row(team);
          if (k >= n) return;
          const MultiLineRecord lk = line(k);
          const double xk = lk.x[0], yk = lk.x[1], zk = lk.x[2];
          const Vec3<double> tk{lk.tau[0], lk.tau[1], lk.tau[2]};
          const double qk = dot(tk, tk);  // |tau_k|^2
          const int loop_k = tube_loop(k);
          const bool wraps = !image_free.contains(xk, yk, zk);
          const NeighborOffset row = offsets(k), end = offsets(k + 1);
          MultiRowSum sum;
          Kokkos::parallel_reduce(
              Kokkos::ThreadVectorRange(team, static_cast<int>(end - row)),
              [&](const int q, MultiRowSum& acc) CNTDEM_INLINE_LAMBDA {
                const MultiLineRecord& li = line(nb(row + q));
                double dx = xk - li.x[0], dy = yk - li.x[1], dz = zk - li.x[2];  // d = x_k - x_i
                if (wraps) box.minimum_image(dx, dy, dz);
                const Vec3<double> ti{li.tau[0], li.tau[1], li.tau[2]};
                // neither term acts unless |d|^2 < rc^2 + 4 |tau|^2 for its line
                const double r2 = dx * dx + dy * dy + dz * dz, qi = dot(ti, ti);
                if (r2 >= law.cutoff2 + 4.0 * (qi > qk ? qi : qk)) return;
                const Vec3<double> d{dx, dy, dz}, dm{-dx, -dy, -dz};
                // (k; i): k observes i's line; (i; k): i observes k's line. One branch for both.
                const MultiTermGeometry g1 = multi_term_geometry(d, ti, li.inv_q);
                const MultiTermGeometry g2 = multi_term_geometry(dm, tk, lk.inv_q);
                // chain exclusion, one wider than the list's (symmetric in k and i)
                const bool allowed = (li.tube != lk.tube) | (chain_distance(li.index, lk.index, loop_k) >= excl);
                const bool act1 = allowed & multi_term_acts(g1, law.cutoff2);
                const bool act2 = allowed & multi_term_acts(g2, law.cutoff2);
                if (!(act1 | act2)) return;
                double E;
                Vec3<double> gd, gt;
                if (act1) {
                  multi_term_energy(law, g1, d, ti, li.inv_q, E, gd, gt);
                  acc.e += E;
                  acc.f -= gd;
                  ++acc.n;
                }
                if (act2) {
                  multi_term_energy(law, g2, dm, tk, lk.inv_q, E, gd, gt);
                  acc.f += gd;
                  acc.g += gt;
                }
              },
              sum);
          Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
            // a tangent longer than the list's reach allows could hide a term beyond the row
            if (qk > max_q && end > row) overflow() = 1;
            f(k, 0) += sum.f.x;
            f(k, 1) += sum.f.y;
            f(k, 2) += sum.f.z;
            grad(k, 0) = sum.g.x;
            grad(k, 1) = sum.g.y;
            grad(k, 2) = sum.g.z;
            energy(k) = sum.e;
            count(k) = sum.n;
          });
        });
  }

  // Pass 2: tau_j = c (x_b - x_a) (c = 1/2 inside a chain, a = j or b = j at its ends), so
  // dE/dtau_j pushes a by +c and b by -c; k is a of chain_next(k) and b of chain_prev(k).
  void tangent_ends(const S& s) {
    auto f = s.force;
    auto chain_prev = s.chain_prev, chain_next = s.chain_next;
    auto link = link_;
    auto grad = tangent_grad_;
    Kokkos::parallel_for(
        "cntdem::vdw::multi_tangent_ends", policy(0, s.n), KOKKOS_LAMBDA(const int k) {
          const int lk = link(k);
          const double ck = lk == 3 ? 0.5 : 1.0;
          double fk[3] = {0, 0, 0};
          for (int c = 0; c < 3; ++c) {
            if (!(lk & 1)) fk[c] += ck * grad(k, c);  // a = k
            if (!(lk & 2)) fk[c] -= ck * grad(k, c);  // b = k
          }
          if (lk & 2) {
            const int j = chain_next(k);
            const double cj = link(j) == 3 ? 0.5 : 1.0;
            for (int c = 0; c < 3; ++c) fk[c] += cj * grad(j, c);
          }
          if (lk & 1) {
            const int j = chain_prev(k);
            const double cj = link(j) == 3 ? 0.5 : 1.0;
            for (int c = 0; c < 3; ++c) fk[c] -= cj * grad(j, c);
          }
          for (int c = 0; c < 3; ++c) f(k, c) += fk[c];
        });
  }

  // The virial of the terms at the current positions (after compute(), whose
  // tangents it reuses): for the term (k; i) with d = x_k - x_i and the line
  // tau_i, -(dE/dd (x) d + dE/dtau (x) tau), each term once, as its observer k.
  Tensor3 virial(const S& s, const NeighborList<ExecSpace>& nl) const {
    Kokkos::View<double* [9], mem> w("cntdem::vdw::virial", s.n);
    auto x = s.x;
    auto tube = s.tube, index = s.index, tube_loop = s.tube_loop;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto line = line_;
    const Law law = law_;
    const PeriodicBox box = s.box;
    const int excl = excl_;
    Kokkos::parallel_for(
        "cntdem::vdw::multi_virial", policy(0, s.n), KOKKOS_LAMBDA(const int k) {
          for (NeighborOffset r = offsets(k); r < offsets(k + 1); ++r) {
            const int i = nb(r);
            if (tube(i) == tube(k) && chain_distance(index(i), index(k), tube_loop(i)) < excl) continue;
            const Vec3<double> d =
                box.minimum_image(Vec3<double>{x(k, 0) - x(i, 0), x(k, 1) - x(i, 1), x(k, 2) - x(i, 2)});
            const MultiLineRecord& li = line(i);
            const Vec3<double> t{li.tau[0], li.tau[1], li.tau[2]};
            double E;
            Vec3<double> gd, gt;
            if (!vdw_multi_term(law, d, t, li.inv_q, E, gd, gt)) continue;
            add_virial_row(w, k, gd * -1.0, d);
            add_virial_row(w, k, gt * -1.0, t);
          }
        });
    return sum_virial_rows<ExecSpace>(w, "cntdem::vdw::virial_sum");
  }

  void check_overflow() const {
    int o = 0;
    Kokkos::deep_copy(o, overflow_);
    if (o)
      throw std::runtime_error(
          "vdW multi rule: a chain tangent is more than 75% longer than the element spacing (stretched "
          "bonds) next to vdW neighbours; the neighbour list's reach would then miss terms of its line");
  }

  double energy() const {
    double e = 0;
    auto en = energy_;
    Kokkos::parallel_reduce(
        "cntdem::vdw::energy", policy(0, static_cast<int>(en.extent(0))),
        KOKKOS_LAMBDA(const int i, double& acc) { acc += en(i); }, e);
    return e;
  }
  // Active terms per element (as the observer); > 0 means in vdW contact.
  const Kokkos::View<int*, mem>& contact_count() const { return count_; }

 private:
  Law law_;
  int excl_;
  double max_q_;                              // the longest tangent, squared, that the list's reach covers
  Kokkos::View<MultiLineRecord*, mem> line_;  // per element, refreshed by tangents()
  Kokkos::View<int*, mem> link_, count_;
  Kokkos::View<double*, mem> energy_;
  Kokkos::View<double* [3], mem> tangent_grad_;  // per element: dE/dtau summed over its line's terms
  Kokkos::View<int, mem> overflow_;
};

}  // namespace cntdem
