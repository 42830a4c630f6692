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
// it (force h (x_j - x_i), h = -g/2 of the law) and marks the choice i -> j in
// j's own row, at the reverse entry of the pair (NeighborPairInfo); (2) each
// element adds its own sum and, in one pass over its row, the reactions of the
// marked neighbours -- d and h recomputed from the positions by the same
// operations as at the choice, so the same bits -- and clears the marks (on a
// GPU the chooser stores h beside its mark, so the gather reads it instead of
// evaluating the law again; the same bits either way). Sums
// run in a fixed order (choice order, then row order), so results are identical
// for every thread count; a GPU's lanes split a row's sum (kernels/row_policy.hpp),
// which changes its rounding only.
//
// Law: the contact law evaluator (VdwEq1, VdwEq2Tabulated, VdwTapered<...>), anything with
// cutoff2 and pair(r2, V, g); the loop is the same for all of them.
#include "neighbor_list.hpp"
#include "periodic_box.hpp"
#include "row_policy.hpp"
#include "vdw_law.hpp"
#include "virial.hpp"

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace cntdem {

// Skips the minimum image (a row that cannot cross a periodic edge, see ImageFreeRegion).
struct NoImage {
  KOKKOS_INLINE_FUNCTION void minimum_image(double&, double&, double&) const {}
};

// LaneStash: how several lanes share a row's walk. On a GPU (the default there) the lanes do all of
// an entry's reads and its law, so that the walking lane reads only shared memory; on the host
// (where lanes = 1) the walk reads the list itself. Both give the same choices and bits; the
// tests run the stash on the host too.
template <class ExecSpace, class Law = VdwEq1, bool LaneStash = !RowPolicy<ExecSpace>::on_host>
class VdwNearest {
 public:
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;
  using Rows = RowPolicy<ExecSpace>;
  using member = typename Rows::member;
  // with several lanes, pass 1 reads a row in chunks: the lanes compute the chunk's distances,
  // then one lane walks them in row order (the choice is a scan along the row's runs); with one
  // lane on a GPU it walks the row directly
  static constexpr int kChunk = 64;
  static_assert(kChunk <= 64, "the host walk keeps a chunk's in-range entries as the bits of one word");
  // the stash's chunk: this many entries per lane (shared memory per block: 128 lanes x 2 x 57 B)
  static constexpr int kStashPerLane = 2;
  // the fewest lanes per row a GPU gives both passes: one, since a lane walks a row directly (at
  // 10^7 rows on an H200 1 lane ran 5% faster than 2:
  // perf/results/gpu/h200_42a8d59_vs_f16b285/row_lanes_42a8d59.md)
  static constexpr int kMinLanes = 1;
  using ChunkView = Kokkos::View<double*, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  using ChunkBits = Kokkos::View<unsigned char*, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  // the stash, per entry of a chunk: r^2, h, V, d (one column each: consecutive lanes write
  // consecutive words), the mark's position in the chosen element's row (-1: none) and the run bit
  using StashReals =
      Kokkos::View<double* [6], Kokkos::LayoutLeft, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  using StashOffsets = Kokkos::View<NeighborOffset*, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  enum StashColumn { kR2 = 0, kH, kV, kDx, kDy, kDz };
  // A GPU stores each choice's factor h beside its mark (8 bytes per list entry), so the gather
  // does not evaluate the law again: there a thread's law is long serial arithmetic (ncu at 10^7
  // rows: a gather that evaluates the law 4.5 ms, one that reads a table of factors 2.2 ms). A CPU
  // core evaluates it faster than it takes the scattered writes (3.7% slower step on the film).
  static constexpr bool kStoreFactor = !Rows::on_host;

  VdwNearest(const S& s, const Law& law)
      : law_(law),
        n_choice_("cntdem::vdw::n_choice", s.n),
        own_force_("cntdem::vdw::own_force", s.n),
        energy_("cntdem::vdw::energy", s.n) {}

  // The neighbour list must carry NeighborPairInfo (run continuation, reverse entries).
  static void require(NeighborParams& p) { p.pair_info = true; }

  // Pass 1: choose pairs, evaluate the law, mark each choice in the chosen element's row.
  void choose(const S& s, const NeighborList<ExecSpace>& nl) {
    if (!nl.has_pair_info()) throw std::logic_error("vdW nearest rule: the neighbour list carries no pair info");
    // One mark per list entry, all zero between steps (the gather clears what the choice set);
    // a new allocation of the list's rows gets new, zeroed marks.
    // A factor is read only where its mark is set, so it needs no initial value.
    if (mark_.extent(0) != nl.neighbors().extent(0)) {
      mark_ = Kokkos::View<unsigned char*, mem>("cntdem::vdw::chosen_by", nl.neighbors().extent(0));
      if constexpr (kStoreFactor) {
        factor_ = Kokkos::View<double*, mem>();  // free the old one first
        factor_ = Kokkos::View<double*, mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "cntdem::vdw::chosen_h"),
                                             nl.neighbors().extent(0));
      }
    }
    choose_kernel(s, nl);
  }

  // (public only because nvcc accepts no device lambda in a private member function)
  void choose_kernel(const S& s, const NeighborList<ExecSpace>& nl) {
    auto x = s.x;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto info = nl.pair_info();
    auto n_choice = n_choice_;
    auto own = own_force_;
    auto energy = energy_;
    auto mark = mark_;
    auto factor = factor_;
    auto vir = virial_;
    const bool want_virial = virial_.extent(0) > 0;
    const Law law = law_;
    const BoxImage box(s.box);
    const ImageFreeRegion image_free = nl.image_free_region(s);
    const int n = s.n;
    const Rows rows = Rows::for_rows(n, kMinLanes);
    // Three walks, the same choices and bits. With one lane on a GPU (about 4e6 rows or more, or
    // CNTDEM_ROW_LANES=1) the thread walks its row directly: a chunk in scratch would only cost
    // shared memory. With more lanes on a GPU they stash, for each entry of a chunk, its distance,
    // run bit, law and mark position, so the walking lane reads nothing from memory (each of its
    // reads stalled the serial walk: at 10^3 rows the choice was the step's longest kernel). A CPU
    // core fills a chunk of distances only: its distance loop runs ahead of the walk's branches
    // (the direct walk measured 4% slower on the film), and the law is cheaper evaluated for the
    // choices alone. On the host `direct` and `stashed` are constants, so its kernel keeps no
    // trace of the GPU's walks.
    const bool direct = !Rows::on_host && rows.lanes == 1;
    const bool stashed = LaneStash && !direct;
    const int stash_chunk = rows.lanes * kStashPerLane;
    auto team_policy = rows.make(n);
    if (stashed)
      team_policy = team_policy.set_scratch_size(
          0, Kokkos::PerThread(StashReals::shmem_size(stash_chunk) + StashOffsets::shmem_size(stash_chunk) +
                               ChunkBits::shmem_size(stash_chunk)));
    else if (!direct)
      team_policy = team_policy.set_scratch_size(0, Kokkos::PerThread(ChunkView::shmem_size(kChunk)));
    Kokkos::parallel_for(
        "cntdem::vdw::nearest_choose", team_policy, KOKKOS_LAMBDA(const member& team) {
          const int i = Rows::row(team);
          if (i >= n) return;
          const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
          // the walk's state: only the walking lane changes it
          int nc = 0;
          double e = 0, fx = 0, fy = 0, fz = 0;
          double w[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // the choices' virial, -h d (x) d
          NeighborOffset best_k = -1;                 // the current run's nearest entry
          double best_r2 = 0;
          // the direct and the stashed walks keep the nearest's j and d = x_j - x_i (the host's
          // chunked walk computes them again), the stashed one also its h, V and mark position
          int best_j = 0;
          double best_dx = 0, best_dy = 0, best_dz = 0, best_h = 0, best_V = 0;
          NeighborOffset best_pos = -1;
          const NeighborOffset row = offsets(i), end = offsets(i + 1);
          // from a run's start: a closed loop's run may wrap round the row's ends (its id seam)
          const NeighborOffset k0 = row < end && NeighborPairInfo::continues_run(info(row))
                                        ? NeighborPairInfo::first_run_start(info, row, end)
                                        : row;
          auto entry = [&](const NeighborOffset t) {
            return t + (k0 - row) < end ? t + (k0 - row) : t + (k0 - row) - (end - row);
          };
          auto walk = [&](const auto& image) CNTDEM_INLINE_LAMBDA {
            // closes the current run: its nearest element becomes a choice; d = x_j - x_i by the
            // same operations as in the distance pass, so the same bits
            auto close_run = [&]() CNTDEM_INLINE_LAMBDA {
              int j = best_j;
              double dx = best_dx, dy = best_dy, dz = best_dz;
              if (!direct && !stashed) {
                j = nb(best_k);
                dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
                image.minimum_image(dx, dy, dz);
              }
              double V = best_V, h = best_h;
              if (!stashed) {
                double g;
                law.pair(best_r2, V, g);
                h = -0.5 * g;
              }
              fx += h * dx;
              fy += h * dy;
              fz += h * dz;
              e += 0.5 * V;
              if (want_virial) {
                const double d[3] = {dx, dy, dz};
                for (int a = 0; a < 3; ++a)
                  for (int b = 0; b < 3; ++b) w[3 * a + b] -= h * d[a] * d[b];
              }
              NeighborOffset r = best_pos;
              if (!stashed) {
                const int back = NeighborPairInfo::reverse_position(info(best_k));
                r = back != NeighborPairInfo::no_reverse() ? offsets(j) + back : -1;
              }
              if (r >= 0) {
                mark(r) = 1;
                if (kStoreFactor) factor(r) = h;  // (plain if: nvcc refuses a first capture under if constexpr)
              }
              ++nc;
              best_k = -1;
            };
            // the walk's step at entry k, in row order; continues() gives k's run bit, read only where
            // it matters (most entries of a row are beyond the cutoff)
            auto visit = [&](const NeighborOffset k, const double r2, const auto& continues) CNTDEM_INLINE_LAMBDA {
              const bool in_range = r2 < law.cutoff2;
              // a run: consecutive elements along one fragment, all in range; it ends before k otherwise
              if (best_k >= 0 && !(in_range && continues())) close_run();
              if (in_range && (best_k < 0 || r2 < best_r2)) {
                best_k = k;
                best_r2 = r2;
              }
            };
            // d = x_j - x_i, the same operations in every pass, so the same bits
            auto distance2 = [&](const NeighborOffset k) CNTDEM_INLINE_LAMBDA {
              const int j = nb(k);
              double dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
              image.minimum_image(dx, dy, dz);
              return dx * dx + dy * dy + dz * dz;
            };
            if (direct) {
              for (NeighborOffset t = row; t < end; ++t) {
                const NeighborOffset k = entry(t);
                const int j = nb(k);
                double dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
                image.minimum_image(dx, dy, dz);
                visit(k, dx * dx + dy * dy + dz * dz,
                      [&]() CNTDEM_INLINE_LAMBDA { return NeighborPairInfo::continues_run(info(k)); });
                if (best_k == k) {  // k is the run's nearest so far
                  best_j = j;
                  best_dx = dx;
                  best_dy = dy;
                  best_dz = dz;
                }
              }
            } else if (stashed) {
              const StashReals st(team.thread_scratch(0), stash_chunk);
              const StashOffsets pos(team.thread_scratch(0), stash_chunk);
              const ChunkBits runs(team.thread_scratch(0), stash_chunk);
              for (NeighborOffset c0 = row; c0 < end; c0 += stash_chunk) {
                const int len = end - c0 < stash_chunk ? static_cast<int>(end - c0) : stash_chunk;
                Kokkos::parallel_for(Kokkos::ThreadVectorRange(team, len), [&](const int q) CNTDEM_INLINE_LAMBDA {
                  const NeighborOffset k = entry(c0 + q);
                  const int j = nb(k);
                  double dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
                  image.minimum_image(dx, dy, dz);
                  const double r2 = dx * dx + dy * dy + dz * dz;
                  st(q, kR2) = r2;
                  runs(q) = NeighborPairInfo::continues_run(info(k));
                  if (r2 < law.cutoff2) {  // a candidate: all a choice of it needs
                    double V, g;
                    law.pair(r2, V, g);
                    st(q, kH) = -0.5 * g;
                    st(q, kV) = V;
                    st(q, kDx) = dx;
                    st(q, kDy) = dy;
                    st(q, kDz) = dz;
                    const int back = NeighborPairInfo::reverse_position(info(k));
                    pos(q) = back != NeighborPairInfo::no_reverse() ? offsets(j) + back : -1;
                  }
                });
                Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
                  for (int q = 0; q < len; ++q) {
                    const NeighborOffset k = entry(c0 + q);
                    visit(k, st(q, kR2), [&]() CNTDEM_INLINE_LAMBDA { return runs(q) != 0; });
                    if (best_k == k) {  // k is the run's nearest so far: keep what closing it needs
                      best_dx = st(q, kDx);
                      best_dy = st(q, kDy);
                      best_dz = st(q, kDz);
                      best_h = st(q, kH);
                      best_V = st(q, kV);
                      best_pos = pos(q);
                    }
                  }
                });
              }
            } else {
              ChunkView r2c(team.thread_scratch(0), kChunk);
              NeighborOffset last_in = row - 2;  // the walk position of the last in-range entry
              for (NeighborOffset c0 = row; c0 < end; c0 += kChunk) {
                const int len = end - c0 < kChunk ? static_cast<int>(end - c0) : kChunk;
                Kokkos::parallel_for(Kokkos::ThreadVectorRange(team, len),
                                     [&](const int q) CNTDEM_INLINE_LAMBDA { r2c(q) = distance2(entry(c0 + q)); });
                Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
                  // the walk visits the in-range entries only (a bit each, found without a branch per
                  // entry); an entry out of range between two of them ends the run, as in visit()
                  std::uint64_t in = 0;
                  for (int q = 0; q < len; ++q) in |= static_cast<std::uint64_t>(r2c(q) < law.cutoff2) << q;
                  for (; in; in &= in - 1) {
                    const int q = lowest_set_bit(in);
                    const NeighborOffset t = c0 + q, k = entry(t);
                    if (best_k >= 0 && (t != last_in + 1 || !NeighborPairInfo::continues_run(info(k)))) close_run();
                    if (best_k < 0 || r2c(q) < best_r2) {
                      best_k = k;
                      best_r2 = r2c(q);
                    }
                    last_in = t;
                  }
                });
              }
            }
            Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
              if (best_k >= 0) close_run();
            });
          };
          if (image_free.contains(xi, yi, zi))
            walk(NoImage{});
          else
            walk(box);
          Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
            n_choice(i) = nc;
            own(i, 0) = fx;
            own(i, 1) = fy;
            own(i, 2) = fz;
            energy(i) = e;
            if (want_virial)
              for (int c = 0; c < 9; ++c) vir(i, c) = w[c];
          });
        });
  }

  // From now on pass 1 also keeps each element's virial (the stress).
  void enable_virial(const int n) { virial_ = Kokkos::View<double* [9], mem>("cntdem::vdw::virial", n); }
  // The virial of the last pass 1 (enable_virial() first).
  Tensor3 virial() const { return sum_virial_rows<ExecSpace>(virial_, "cntdem::vdw::virial_sum"); }

  // Pass 2: force(i) += own choices + reactions from the neighbours that chose i (in row
  // order), clearing their marks for the next step. The reaction's factor h is the law's at
  // the chooser's r^2, recomputed on the host, read from the chooser's stored factor on a GPU;
  // d = x_i - x_j is the chooser's own displacement, so the same bits as at the choice either
  // way (one slot per list entry: no limit on choices per element).
  void gather(const S& s, const NeighborList<ExecSpace>& nl) const {
    if constexpr (Rows::on_host) {
      gather_on_host(s, nl);
      return;
    }
    auto x = s.x;
    auto f = s.force;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto own = own_force_;
    auto mark = mark_;
    auto factor = factor_;
    const Law law = law_;
    const BoxImage box(s.box);
    const ImageFreeRegion image_free = nl.image_free_region(s);
    const int n = s.n;
    const Rows rows = Rows::for_rows(n, kMinLanes);
    Kokkos::parallel_for(
        "cntdem::vdw::nearest_gather", rows.make(n), KOKKOS_LAMBDA(const member& team) {
          const int i = Rows::row(team);
          if (i >= n) return;
          const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
          const bool wraps = !image_free.contains(xi, yi, zi);
          const NeighborOffset row = offsets(i), end = offsets(i + 1);
          Vec3<double> sum;
          // the own sum first (0 + own is own, so on the host the order is own, then the row's)
          Kokkos::parallel_reduce(
              Kokkos::ThreadVectorRange(team, static_cast<int>(end - row)),
              [&](const int q, Vec3<double>& acc) CNTDEM_INLINE_LAMBDA {
                if (q == 0) acc += Vec3<double>(own(i, 0), own(i, 1), own(i, 2));
                const NeighborOffset k = row + q;
                if (mark(k)) {  // neighbour j chose i: minus the force h (x_i - x_j) it took
                  const int j = nb(k);
                  double dx = xi - x(j, 0), dy = yi - x(j, 1), dz = zi - x(j, 2);
                  if (wraps) box.minimum_image(dx, dy, dz);
                  double h;
                  if (kStoreFactor) {
                    h = factor(k);
                  } else {
                    double V, g;
                    law.pair(dx * dx + dy * dy + dz * dz, V, g);
                    h = -0.5 * g;
                  }
                  acc.x -= h * dx;
                  acc.y -= h * dy;
                  acc.z -= h * dz;
                  mark(k) = 0;
                }
              },
              sum);
          Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
            if (end == row) sum = Vec3<double>(own(i, 0), own(i, 1), own(i, 2));
            f(i, 0) += sum.x;
            f(i, 1) += sum.y;
            f(i, 2) += sum.z;
          });
        });
  }

  // The host's pass 2: the same sums in the same order, but the row's marks are read eight at a
  // time and only the set ones visited (a branch per entry mispredicted on most rows: the film's
  // step 3% faster, the same bits). A plain lambda: host code only.
  void gather_on_host(const S& s, const NeighborList<ExecSpace>& nl) const {
    auto x = s.x;
    auto f = s.force;
    auto offsets = nl.offsets();
    auto nb = nl.neighbors();
    auto own = own_force_;
    unsigned char* const marks = mark_.data();
    const Law law = law_;
    const BoxImage box(s.box);
    const ImageFreeRegion image_free = nl.image_free_region(s);
    Kokkos::parallel_for("cntdem::vdw::nearest_gather", policy(0, s.n), [=](const int i) {
      const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
      const bool wraps = !image_free.contains(xi, yi, zi);
      double fx = own(i, 0), fy = own(i, 1), fz = own(i, 2);
      // neighbour j chose i: minus the force h (x_i - x_j) it took
      auto react = [&](const NeighborOffset k) CNTDEM_INLINE_LAMBDA {
        const int j = nb(k);
        double dx = xi - x(j, 0), dy = yi - x(j, 1), dz = zi - x(j, 2);
        if (wraps) box.minimum_image(dx, dy, dz);
        double V, g;
        law.pair(dx * dx + dy * dy + dz * dz, V, g);
        const double h = -0.5 * g;
        fx -= h * dx;
        fy -= h * dy;
        fz -= h * dz;
      };
      const NeighborOffset end = offsets(i + 1);
      NeighborOffset k = offsets(i);
      // a mark is 0 or 1, so each set byte of a word has one bit; lowest bit first is row order
      // on a little-endian host
#if defined(__BYTE_ORDER__)
      static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the marks' word order assumes a little-endian host");
#endif
      for (; k + 8 <= end; k += 8) {
        std::uint64_t word;
        std::memcpy(&word, marks + k, 8);
        if (!word) continue;
        for (; word; word &= word - 1) react(k + (lowest_set_bit(word) >> 3));
        std::memset(marks + k, 0, 8);
      }
      for (; k < end; ++k)
        if (marks[k]) {
          react(k);
          marks[k] = 0;
        }
      f(i, 0) += fx;
      f(i, 1) += fy;
      f(i, 2) += fz;
    });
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
  Kokkos::View<double* [3], mem> own_force_;  // per element: the sum of its choices' forces, in choice order
  Kokkos::View<double*, mem> energy_;
  Kokkos::View<double* [9], mem> virial_;   // per element, when the stress is wanted
  Kokkos::View<unsigned char*, mem> mark_;  // per list entry: 1 where the neighbour chose this element
  Kokkos::View<double*, mem> factor_;       // per list entry, where marked, on a GPU: the chooser's h
};

}  // namespace cntdem
