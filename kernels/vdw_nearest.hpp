#pragma once
// vdW forces with the paper's `nearest` pair rule: each element i interacts
// only with its nearest element in each adjacent tube segment, where a segment
// is a contiguous run of in-cutoff candidates of one tube. Each directed choice
// i -> j carries weight 1/2, so for aligned parallel tubes every element gets
// exactly one pair energy, and Newton's third law holds pair by pair.
//
// Two passes, no atomics: (1) each element records its choices and the force
// they put on it; (2) each element adds its own choices and the reactions of
// the neighbours that chose it (rows are symmetric). Sums run in a fixed
// order, so results are identical on every backend and thread count.
//
// Law: the contact law evaluator (VdwEq1, VdwEq2Tabulated, VdwTapered<...>), anything with
// cutoff2 and pair(r2, V, g); the loop is the same for all of them.
#include "neighbor_list.hpp"
#include "vdw_law.hpp"

#include <stdexcept>
#include <string>

namespace cntdem {

template <class ExecSpace, class Law = VdwEq1>
class VdwNearest {
 public:
  static constexpr int kMaxChoices = 32;  // runs per element; a hexagonal bundle needs 18
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;

  VdwNearest(const S& s, const Law& law)
      : law_(law),
        n_choice_("cntdem::vdw::n_choice", s.n),
        choice_j_("cntdem::vdw::choice_j", s.n),
        choice_f_("cntdem::vdw::choice_f", s.n),
        energy_("cntdem::vdw::energy", s.n),
        overflow_("cntdem::vdw::overflow") {}

  // Pass 1: choose pairs and evaluate the law.
  void choose(const S& s, const NeighborList<ExecSpace>& nl) {
    auto x = s.x;
    auto tube = s.tube;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto n_choice = n_choice_;
    auto cj = choice_j_;
    auto cf = choice_f_;
    auto energy = energy_;
    auto overflow = overflow_;
    const Law law = law_;
    const PeriodicBox box = s.box;
    Kokkos::parallel_for(
        "cntdem::vdw::nearest_choose", policy(0, s.n), KOKKOS_LAMBDA(const int i) {
          const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
          int nc = 0;
          double e = 0;
          int best = -1, prev = -2;
          double best_r2 = 0, best_dx = 0, best_dy = 0, best_dz = 0;  // d = x_best - x_i
          // closes the current run: records the nearest element of it
          auto close_run = [&]() {
            if (best < 0) return;
            if (nc < kMaxChoices) {
              double V, g;
              law.pair(best_r2, V, g);
              cj(i, nc) = best;
              cf(i, nc, 0) = -0.5 * g * best_dx;
              cf(i, nc, 1) = -0.5 * g * best_dy;
              cf(i, nc, 2) = -0.5 * g * best_dz;
              e += 0.5 * V;
              ++nc;
            } else {
              overflow() = 1;
            }
            best = -1;
          };
          for (NeighborOffset k = offsets(i); k < offsets(i + 1); ++k) {
            const int j = nb(k);
            double dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
            box.minimum_image(dx, dy, dz);
            const double r2 = dx * dx + dy * dy + dz * dz;
            if (r2 >= law.cutoff2) {  // out of range: ends the run
              close_run();
              prev = -2;
              continue;
            }
            if (j != prev + 1 || tube(j) != tube(prev)) close_run();
            if (best < 0 || r2 < best_r2) {
              best = j;
              best_r2 = r2;
              best_dx = dx;
              best_dy = dy;
              best_dz = dz;
            }
            prev = j;
          }
          close_run();
          n_choice(i) = nc;
          energy(i) = e;
        });
  }

  // Pass 2: force(i) += own choices + reactions from neighbours that chose i.
  void gather(const S& s, const NeighborList<ExecSpace>& nl) const {
    auto f = s.force;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto n_choice = n_choice_;
    auto cj = choice_j_;
    auto cf = choice_f_;
    Kokkos::parallel_for(
        "cntdem::vdw::nearest_gather", policy(0, s.n), KOKKOS_LAMBDA(const int i) {
          double fx = 0, fy = 0, fz = 0;
          for (int c = 0; c < n_choice(i); ++c) {
            fx += cf(i, c, 0);
            fy += cf(i, c, 1);
            fz += cf(i, c, 2);
          }
          for (NeighborOffset k = offsets(i); k < offsets(i + 1); ++k) {
            const int j = nb(k);
            for (int c = 0; c < n_choice(j); ++c)
              if (cj(j, c) == i) {
                fx -= cf(j, c, 0);
                fy -= cf(j, c, 1);
                fz -= cf(j, c, 2);
              }
          }
          f(i, 0) += fx;
          f(i, 1) += fy;
          f(i, 2) += fz;
        });
  }

  void check_overflow() const {
    int o = 0;
    Kokkos::deep_copy(o, overflow_);
    if (o)
      throw std::runtime_error("vdW nearest rule: an element found more than " + std::to_string(kMaxChoices) +
                               " adjacent tube segments within the cutoff; the configuration is denser than "
                               "the model supports");
  }

  double energy() const {
    double e = 0;
    auto en = energy_;
    Kokkos::parallel_reduce(
        "cntdem::vdw::energy", policy(0, static_cast<int>(en.extent(0))),
        KOKKOS_LAMBDA(const int i, double& acc) { acc += en(i); }, e);
    return e;
  }
  const Kokkos::View<int*, mem>& choice_count() const { return n_choice_; }
  const Kokkos::View<int*, mem>& contact_count() const { return n_choice_; }

 private:
  Law law_;
  Kokkos::View<int*, mem> n_choice_;
  Kokkos::View<int* [kMaxChoices], mem> choice_j_;
  Kokkos::View<double* [kMaxChoices][3], mem> choice_f_;
  Kokkos::View<double*, mem> energy_;
  Kokkos::View<int, mem> overflow_;
};

}  // namespace cntdem
