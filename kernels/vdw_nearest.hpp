#pragma once
// vdW forces with the paper's `nearest` pair rule: each element i interacts
// only with its nearest element in each adjacent tube segment, where a segment
// is a contiguous run of in-cutoff candidates that follow each other along one
// fragment of chain (bonded neighbours, from the chain topology: the list's
// NeighborPairInfo run bit), so a broken bond ends a segment. Each directed choice
// i -> j carries weight 1/2, so for aligned parallel tubes every element gets
// exactly one pair energy, and Newton's third law holds pair by pair.
//
// Two passes, no atomics: (1) each element sums the forces its choices put on
// it, stores for each choice the law's factor h = -g/2 (force h (x_j - x_i)),
// and marks the choice i -> j in j's own row, at the reverse entry of the pair
// (NeighborPairInfo); (2) each element adds its own sum and, in one pass over
// its row, the reactions of the marked neighbours -- h (x_i - x_j) recomputed
// from the positions by the same operations as at the choice, so the same
// bits -- and clears the marks. Sums run in a fixed order (choice order, then
// row order), so results are identical on every backend and thread count.
//
// Law: the contact law evaluator (VdwEq1, VdwEq2Tabulated, VdwTapered<...>), anything with
// cutoff2 and pair(r2, V, g); the loop is the same for all of them.
#include "neighbor_list.hpp"
#include "periodic_box.hpp"
#include "vdw_law.hpp"
#include "virial.hpp"

#include <stdexcept>
#include <string>

namespace cntdem {

// Skips the minimum image (a row that cannot cross a periodic edge, see ImageFreeRegion).
struct NoImage {
  KOKKOS_INLINE_FUNCTION void minimum_image(double&, double&, double&) const {}
};

template <class ExecSpace, class Law = VdwEq1>
class VdwNearest {
 public:
  // runs per element: a hexagonal bundle needs 18, one of staggered short tubes up to 36 (two
  // tube pieces per neighbour column); fits a mark byte
  static constexpr int kMaxChoices = 64;
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;

  // The choice table holds one factor h for each of `capacity` choices per element, grown on
  // demand up to kMaxChoices (a film needs ~8, a hexagonal bundle 18 to 36): compact, so that the
  // gather's reads of the neighbours' choices mostly hit the cache (a fixed table of 32 force
  // vectors spread them over 77 MB at 10^5 elements, one cache miss per reaction).
  VdwNearest(const S& s, const Law& law)
      : law_(law),
        n_choice_("cntdem::vdw::n_choice", s.n),
        own_force_("cntdem::vdw::own_force", s.n),
        energy_("cntdem::vdw::energy", s.n),
        overflow_("cntdem::vdw::overflow"),
        needed_("cntdem::vdw::choices_needed") {
    allocate_choices(s.n, 8);
  }

  // The neighbour list must carry NeighborPairInfo (run continuation, reverse entries).
  static void require(NeighborParams& p) { p.pair_info = true; }

  // Pass 1: choose pairs, evaluate the law, mark each choice in the chosen element's row.
  // Reruns (same result) with a larger table when some element had more choices than room.
  void choose(const S& s, const NeighborList<ExecSpace>& nl) {
    if (!nl.has_pair_info()) throw std::logic_error("vdW nearest rule: the neighbour list carries no pair info");
    // One mark per list entry, all zero between steps (the gather clears what the choice set);
    // a new allocation of the list's rows gets new, zeroed marks.
    if (mark_.extent(0) != nl.neighbors().extent(0))
      mark_ = Kokkos::View<unsigned char*, mem>("cntdem::vdw::chosen_by", nl.neighbors().extent(0));
    // needed_ stays 0 between steps (the kernel raises it only past the table's capacity, and it
    // is cleared here then), so a step costs one read of it and no fill
    for (;;) {
      choose_kernel(s, nl);
      int needed = 0;
      Kokkos::deep_copy(needed, needed_);
      if (needed == 0) return;
      Kokkos::deep_copy(needed_, 0);
      if (capacity_ == kMaxChoices) {  // beyond the model: reported by check_overflow()
        Kokkos::deep_copy(overflow_, 1);
        return;
      }
      // the rerun writes the marks already set again, with the same values
      allocate_choices(s.n, needed < kMaxChoices ? needed : kMaxChoices);
    }
  }

  // (public only because nvcc accepts no device lambda in a private member function)
  void choose_kernel(const S& s, const NeighborList<ExecSpace>& nl) {
    auto x = s.x;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto info = nl.pair_info();
    auto n_choice = n_choice_;
    auto ch = choice_h_;
    auto own = own_force_;
    auto energy = energy_;
    auto needed = needed_;
    auto mark = mark_;
    auto vir = virial_;
    const bool want_virial = virial_.extent(0) > 0;
    const int cap = capacity_;
    const Law law = law_;
    const BoxImage box(s.box);
    const ImageFreeRegion image_free = nl.image_free_region(s);
    Kokkos::parallel_for(
        "cntdem::vdw::nearest_choose", policy(0, s.n), KOKKOS_LAMBDA(const int i) {
          const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
          int nc = 0;
          double e = 0, fx = 0, fy = 0, fz = 0;
          double w[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // the choices' virial, -h d (x) d
          int best = -1;
          NeighborOffset best_k = 0;
          double best_r2 = 0, best_dx = 0, best_dy = 0, best_dz = 0;  // d = x_best - x_i
          // closes the current run: records the nearest element of it
          auto close_run = [&]() CNTDEM_INLINE_LAMBDA {
            if (nc < cap) {
              double V, g;
              law.pair(best_r2, V, g);
              const double h = -0.5 * g;
              ch(i, nc) = h;
              fx += h * best_dx;
              fy += h * best_dy;
              fz += h * best_dz;
              e += 0.5 * V;
              if (want_virial) {
                const double d[3] = {best_dx, best_dy, best_dz};
                for (int a = 0; a < 3; ++a)
                  for (int b = 0; b < 3; ++b) w[3 * a + b] -= h * d[a] * d[b];
              }
              const int back = NeighborPairInfo::reverse_position(info(best_k));
              if (back != NeighborPairInfo::no_reverse())
                mark(offsets(best) + back) = static_cast<unsigned char>(nc + 1);
            }
            ++nc;
            best = -1;
          };
          const NeighborOffset row = offsets(i), end = offsets(i + 1);
          // from a run's start: a closed loop's run may wrap round the row's ends (its id seam)
          const NeighborOffset k0 = row < end && NeighborPairInfo::continues_run(info(row))
                                        ? NeighborPairInfo::first_run_start(info, row, end)
                                        : row;
          auto scan = [&](const auto& image) CNTDEM_INLINE_LAMBDA {
            for (NeighborOffset t = row; t < end; ++t) {
              const NeighborOffset k = t + (k0 - row) < end ? t + (k0 - row) : t + (k0 - row) - (end - row);
              const int j = nb(k);
              double dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
              image.minimum_image(dx, dy, dz);
              const double r2 = dx * dx + dy * dy + dz * dz;
              const bool in_range = r2 < law.cutoff2;
              // a run: consecutive elements along one fragment, all in range; it ends before k otherwise
              if (best >= 0 && !(in_range && NeighborPairInfo::continues_run(info(k)))) close_run();
              if (in_range && (best < 0 || r2 < best_r2)) {
                best = j;
                best_k = k;
                best_r2 = r2;
                best_dx = dx;
                best_dy = dy;
                best_dz = dz;
              }
            }
          };
          if (image_free.contains(xi, yi, zi))
            scan(NoImage{});
          else
            scan(box);
          if (best >= 0) close_run();
          if (nc > cap) Kokkos::atomic_fetch_max(&needed(), nc);  // rare: the host grows the table and reruns
          n_choice(i) = nc < cap ? nc : cap;
          own(i, 0) = fx;
          own(i, 1) = fy;
          own(i, 2) = fz;
          energy(i) = e;
          if (want_virial)
            for (int c = 0; c < 9; ++c) vir(i, c) = w[c];
        });
  }

  // From now on pass 1 also keeps each element's virial (the stress).
  void enable_virial(const int n) { virial_ = Kokkos::View<double* [9], mem>("cntdem::vdw::virial", n); }
  // The virial of the last pass 1 (enable_virial() first).
  Tensor3 virial() const { return sum_virial_rows<ExecSpace>(virial_, "cntdem::vdw::virial_sum"); }

  // Pass 2: force(i) += own choices + reactions from the neighbours that chose i
  // (in row order), clearing their marks for the next step.
  void gather(const S& s, const NeighborList<ExecSpace>& nl) const {
    auto x = s.x;
    auto f = s.force;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto ch = choice_h_;
    auto own = own_force_;
    auto mark = mark_;
    const BoxImage box(s.box);
    const ImageFreeRegion image_free = nl.image_free_region(s);
    Kokkos::parallel_for(
        "cntdem::vdw::nearest_gather", policy(0, s.n), KOKKOS_LAMBDA(const int i) {
          const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
          double fx = own(i, 0), fy = own(i, 1), fz = own(i, 2);
          const bool wraps = !image_free.contains(xi, yi, zi);
          const NeighborOffset end = offsets(i + 1);
          for (NeighborOffset k = offsets(i); k < end; ++k) {
            const int m = mark(k);
            if (m) {  // neighbour j chose i as its choice m - 1: minus the force h (x_i - x_j) it took
              const int j = nb(k);
              const double h = ch(j, m - 1);
              double dx = xi - x(j, 0), dy = yi - x(j, 1), dz = zi - x(j, 2);
              if (wraps) box.minimum_image(dx, dy, dz);
              fx -= h * dx;
              fy -= h * dy;
              fz -= h * dz;
              mark(k) = 0;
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
  int capacity() const { return capacity_; }

 private:
  void allocate_choices(const int n, const int capacity) {
    capacity_ = capacity;
    choice_h_ = Kokkos::View<double**, mem>();  // free the old table first
    choice_h_ = Kokkos::View<double**, mem>("cntdem::vdw::choice_h", n, capacity);
  }

  Law law_;
  Kokkos::View<int*, mem> n_choice_;
  int capacity_ = 0;
  Kokkos::View<double**, mem> choice_h_;      // per element and choice: h = -g/2, the force is h (x_j - x_i)
  Kokkos::View<double* [3], mem> own_force_;  // per element: the sum of its choices' forces, in choice order
  Kokkos::View<double*, mem> energy_;
  Kokkos::View<int, mem> overflow_, needed_;
  Kokkos::View<double* [9], mem> virial_;  // per element, when the stress is wanted
  Kokkos::View<unsigned char*, mem>
      mark_;  // per list entry: 1 + the choice slot of the neighbour that chose this element
};

}  // namespace cntdem
