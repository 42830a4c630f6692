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
// One kernel, no atomics, no stored pair data: element k adds, in the fixed order of its
// neighbour row, every term it takes part in -- as the observer i, as the line element j, and as
// a tangent end of j = chain_next(k), chain_prev(k) -- each recomputed from the same inputs by the same function, so
// Serial, OpenMP and CUDA give the same bits per element and Newton's third law holds to
// round-off. That needs every participant of an active term in each other's rows: the neighbour
// list is built with the reach list_cutoff() (> the law's cutoff), checked at run time.
#include "neighbor_list.hpp"
#include "virial.hpp"

#include <cmath>
#include <stdexcept>

namespace cntdem {

// Cubic B-spline on [-2, 2]: C2, w(0) = 2/3, sum over integer shifts = 1.
KOKKOS_INLINE_FUNCTION void bspline3_weight(const double t, double& w, double& dw) {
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

// One term (i; j): d = x_i - x_j (minimum image), tau = tau_j. Returns false if it does not act;
// else E (eV) and the gradients gd = dE/dd, gt = dE/dtau.
template <class Law>
KOKKOS_INLINE_FUNCTION bool vdw_multi_term(const Law& law, const Vec3<double>& d, const Vec3<double>& tau,
                                           const double inv_q, double& E, Vec3<double>& gd, Vec3<double>& gt) {
  const double t = dot(d, tau) * inv_q;
  if (!(t > -2.0 && t < 2.0)) return false;
  const Vec3<double> n = d - tau * t;  // perpendicular from j's line to x_i
  const double h2 = dot(n, n);
  if (h2 >= law.cutoff2) return false;
  double w, dw, V, g;
  bspline3_weight(t, w, dw);
  law.pair(h2, V, g);  // g = -(dV/dh) / h
  E = 0.5 * w * V;
  const double a = 0.5 * dw * V * inv_q, b = 0.5 * w * g;
  gd = tau * a - n * b;                          // dt/dd = tau/q,  d(h^2)/dd = 2 n
  gt = (d - tau * (2.0 * t)) * a + n * (b * t);  // dt/dtau = (d - 2 t tau)/q,  d(h^2)/dtau = -2 t n
  return true;
}

template <class ExecSpace, class Law>
class VdwMulti {
 public:
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;

  // The neighbour-list radius the rule needs: an active term has h < rc and |t| < 2, so its
  // tangent ends sit within sqrt(rc^2 + (3 |tau|)^2); 3.5 spacings leave room for 17% stretch.
  static double list_cutoff(double rc, double spacing) { return std::sqrt(rc * rc + 12.25 * spacing * spacing); }

  // exclusion_index: the neighbour list's (same-tube pairs closer than that along the tube as built
  // are not listed); a term needs one more, so its tangent ends are never excluded from the list.
  VdwMulti(const S& s, const Law& law, int exclusion_index, double list_cutoff)
      : law_(law),
        excl_(exclusion_index + 1),
        reach2_(list_cutoff * list_cutoff),
        tau_("cntdem::vdw::multi_tangent", s.n),
        inv_q_("cntdem::vdw::multi_inv_q", s.n),
        link_("cntdem::vdw::multi_link", s.n),
        count_("cntdem::vdw::multi_count", s.n),
        energy_("cntdem::vdw::energy", s.n),
        overflow_("cntdem::vdw::overflow") {}

  // Chain tangents (and which neighbours define them) at the current positions.
  void tangents(const S& s) {
    auto x = s.x;
    auto chain_prev = s.chain_prev, chain_next = s.chain_next;
    auto tau = tau_;
    auto inv_q = inv_q_;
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
          for (int c = 0; c < 3; ++c) tau(j, c) = t[c];
          const double q = t[0] * t[0] + t[1] * t[1] + t[2] * t[2];
          inv_q(j) = q > 0 ? 1.0 / q : 0.0;  // a lone element has no line: tau = 0 never acts
          link(j) = (prev ? 1 : 0) | (next ? 2 : 0);
        });
  }

  void compute(const S& s, const NeighborList<ExecSpace>& nl) {
    tangents(s);
    auto x = s.x;
    auto f = s.force;
    auto tube = s.tube, index = s.index, tube_loop = s.tube_loop;
    auto chain_prev = s.chain_prev, chain_next = s.chain_next;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto tau = tau_;
    auto inv_q = inv_q_;
    auto link = link_;
    auto count = count_;
    auto energy = energy_;
    auto overflow = overflow_;
    const Law law = law_;
    const PeriodicBox box = s.box;
    const int excl = excl_;
    const double reach2 = reach2_;
    Kokkos::parallel_for(
        "cntdem::vdw::multi_pairs", policy(0, s.n), KOKKOS_LAMBDA(const int k) {
          auto disp = [&](const int from, const int to) {  // minimum image of x_to - x_from
            Vec3<double> d{x(to, 0) - x(from, 0), x(to, 1) - x(from, 1), x(to, 2) - x(from, 2)};
            return box.minimum_image(d);
          };
          auto line = [&](const int j) { return Vec3<double>{tau(j, 0), tau(j, 1), tau(j, 2)}; };
          auto allowed = [&](const int i, const int j) {  // chain exclusion, one wider than the list's
            return tube(i) != tube(j) || chain_distance(index(i), index(j), tube_loop(i)) >= excl;
          };
          const int lk = link(k);
          const int k_prev = chain_prev(k), k_next = chain_next(k);  // -1 where lk says none
          const double ck = (lk == 3) ? 0.5 : 1.0;
          Vec3<double> fk;
          double e = 0;
          int nc = 0;
          for (NeighborOffset r = offsets(k); r < offsets(k + 1); ++r) {
            const int i = nb(r);
            double E;
            Vec3<double> gd, gt;
            // k observes the line of its neighbour i: term (k; i)
            if (allowed(k, i) && vdw_multi_term(law, disp(i, k), line(i), inv_q(i), E, gd, gt)) {
              e += E;
              fk -= gd;
              ++nc;
              // every participant of the term must list k (see list_cutoff)
              const int li = link(i);
              const Vec3<double> d0 = disp(k, i);
              bool far = dot(d0, d0) >= reach2;
              if (li & 1) {
                const Vec3<double> da = disp(k, chain_prev(i));
                far = far || dot(da, da) >= reach2;
              }
              if (li & 2) {
                const Vec3<double> db = disp(k, chain_next(i));
                far = far || dot(db, db) >= reach2;
              }
              if (far) overflow() = 1;
            }
            // i observes the line of k: term (i; k); k is also a tangent end of itself at a chain end
            if (allowed(i, k) && vdw_multi_term(law, disp(k, i), line(k), inv_q(k), E, gd, gt)) {
              fk += gd;
              if (!(lk & 1)) fk += gt * ck;  // tau_k = c (x_b - x_a) with a = k
              if (!(lk & 2)) fk -= gt * ck;  // b = k
            }
            // k is the lower tangent end a of j = chain_next(k), and the upper end b of j = chain_prev(k)
            if (lk & 2) {
              const int j = k_next;
              if (allowed(i, j) && vdw_multi_term(law, disp(j, i), line(j), inv_q(j), E, gd, gt))
                fk += gt * (link(j) == 3 ? 0.5 : 1.0);
            }
            if (lk & 1) {
              const int j = k_prev;
              if (allowed(i, j) && vdw_multi_term(law, disp(j, i), line(j), inv_q(j), E, gd, gt))
                fk -= gt * (link(j) == 3 ? 0.5 : 1.0);
            }
          }
          f(k, 0) += fk.x;
          f(k, 1) += fk.y;
          f(k, 2) += fk.z;
          energy(k) = e;
          count(k) = nc;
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
    auto tau = tau_;
    auto inv_q = inv_q_;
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
            const Vec3<double> t{tau(i, 0), tau(i, 1), tau(i, 2)};
            double E;
            Vec3<double> gd, gt;
            if (!vdw_multi_term(law, d, t, inv_q(i), E, gd, gt)) continue;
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
          "vdW multi rule: a neighbour tube's chain tangent reaches beyond the neighbour-list radius "
          "(a bond stretched by more than ~17% inside a vdW contact); the rule's bookkeeping would lose "
          "forces there");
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
  double reach2_;
  Kokkos::View<double* [3], mem> tau_;
  Kokkos::View<double*, mem> inv_q_;
  Kokkos::View<int*, mem> link_, count_;
  Kokkos::View<double*, mem> energy_;
  Kokkos::View<int, mem> overflow_;
};

}  // namespace cntdem
