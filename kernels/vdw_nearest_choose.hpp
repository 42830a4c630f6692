#pragma once
// Pass 1 of the nearest rule (vdw_nearest.hpp), one neighbour row at a time: walk the row in run
// order, take the nearest element of each run of in-range candidates as a choice, evaluate the
// law there, sum the choices' forces, energy and virial in choice order, and mark each choice in
// the chosen element's row (on a GPU with the factor h beside the mark).
//
// Three walks, the same choices and bits:
//  - direct: a GPU with one lane per row (large systems). A range kernel whose thread walks its
//    row and keeps the run's nearest j and d in registers: no team, no scratch, and none of the
//    other walks' code in the kernel (at 10^7 rows on an H200 the team kernel that also held the
//    lane walks ran the choice 1.46x slower than a plain range kernel);
//  - stashed: a GPU's lanes sharing a row (small systems). For each chunk of the row the lanes
//    write every entry's distance and run bit to shared memory and, for candidates, the law's h
//    and V, d and the mark's position; one lane then walks the chunk reading nothing else;
//  - chunked: the host. A chunk of distances only (its loop runs ahead of the walk's branches),
//    and the walk visits the in-range entries alone; the law is evaluated for the choices only.
// Which team walk a kernel holds is a template switch (LaneStash), so the tests run the stash on
// the host too.
#include "neighbor_list.hpp"
#include "periodic_box.hpp"
#include "row_policy.hpp"
#include "system_state.hpp"

#include <cstdint>

namespace cntdem {

// Skips the minimum image (a row that cannot cross a periodic edge, see ImageFreeRegion).
struct NoImage {
  KOKKOS_INLINE_FUNCTION void minimum_image(double&, double&, double&) const {}
};

// Whether pass 1 stores each choice's factor h beside its mark for pass 2 to read: on a GPU (8
// bytes per list entry), so the gather does not evaluate the law again; there a thread's law is
// long serial arithmetic (ncu at 10^7 rows: a gather that evaluates the law 4.5 ms, one that reads
// a table of factors 2.2 ms). A CPU core evaluates it faster than it takes the scattered writes
// (the step on the film 3.7%, and again 2.5%, slower).
template <class ExecSpace>
inline constexpr bool kNearestStoresFactor = !RowPolicy<ExecSpace>::on_host;

template <class ExecSpace, class Law, bool LaneStash>
struct NearestChoose {
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using Rows = RowPolicy<ExecSpace>;
  using member = typename Rows::member;
  struct Direct {};  // the range kernel's tag

  // the chunked walk's chunk; the host walk keeps a chunk's in-range entries as the bits of a word
  static constexpr int kChunk = 64;
  static_assert(kChunk <= 64, "the host walk keeps a chunk's in-range entries as the bits of one word");
  // the stash's chunk: this many entries per lane (shared memory per block: 128 lanes x 2 x 57 B)
  static constexpr int kStashPerLane = 2;
  static constexpr bool kStoreFactor = kNearestStoresFactor<ExecSpace>;

  using ChunkView = Kokkos::View<double*, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  using ChunkBits = Kokkos::View<unsigned char*, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  // the stash, per entry of a chunk: r^2, h, V, d (one column each: consecutive lanes write
  // consecutive words), the mark's position in the chosen element's row (-1: none) and the run bit
  using StashReals =
      Kokkos::View<double* [6], Kokkos::LayoutLeft, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  using StashOffsets = Kokkos::View<NeighborOffset*, typename ExecSpace::scratch_memory_space, Kokkos::MemoryUnmanaged>;
  enum StashColumn { kR2 = 0, kH, kV, kDx, kDy, kDz };

  // what a walk keeps of a run's nearest entry besides its position and r^2
  enum Kept { kKeptPosition, kKeptDisplacement, kKeptEverything };

  typename S::Vec x;
  Kokkos::View<NeighborOffset*, mem> offsets;
  Kokkos::View<int*, mem> nb, info;
  Kokkos::View<int*, mem> n_choice;
  Kokkos::View<double* [3], mem> own;
  Kokkos::View<double*, mem> energy;
  Kokkos::View<unsigned char*, mem> mark;
  Kokkos::View<double*, mem> factor;  // on a GPU
  Kokkos::View<double* [9], mem> vir;
  bool want_virial = false;
  Law law;
  BoxImage box;
  ImageFreeRegion image_free;
  int n = 0;
  int stash_chunk = 0;

  // The walk's state along one row (on a GPU's team, only the walking lane changes it): the open
  // run's nearest entry so far, and the row's sums.
  struct Walk {
    int nc = 0;
    double e = 0, fx = 0, fy = 0, fz = 0;
    double w[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};  // the choices' virial, -h d (x) d
    NeighborOffset best_k = -1;                 // -1: no open run
    double best_r2 = 0;
    int best_j = 0;
    double best_dx = 0, best_dy = 0, best_dz = 0, best_h = 0, best_V = 0;  // d = x_j - x_i
    NeighborOffset best_pos = -1;
  };

  // Row i and its walk order: from a run's start, since a closed loop's run may wrap round the
  // row's ends (its id seam).
  struct Row {
    double xi = 0, yi = 0, zi = 0;
    NeighborOffset row = 0, end = 0, k0 = 0;
    KOKKOS_INLINE_FUNCTION NeighborOffset entry(const NeighborOffset t) const {
      return t + (k0 - row) < end ? t + (k0 - row) : t + (k0 - row) - (end - row);
    }
  };

  // Runs pass 1 over every row with the walk `rows` calls for.
  void run(const Rows& rows) const {
    if constexpr (!Rows::on_host) {
      if (rows.lanes == 1) {
        Kokkos::parallel_for("cntdem::vdw::nearest_choose", Kokkos::RangePolicy<ExecSpace, Direct>(0, n), *this);
        return;
      }
    }
    auto policy = rows.make(n);
    if constexpr (LaneStash)
      policy = policy.set_scratch_size(
          0, Kokkos::PerThread(StashReals::shmem_size(stash_chunk) + StashOffsets::shmem_size(stash_chunk) +
                               ChunkBits::shmem_size(stash_chunk)));
    else
      policy = policy.set_scratch_size(0, Kokkos::PerThread(ChunkView::shmem_size(kChunk)));
    Kokkos::parallel_for("cntdem::vdw::nearest_choose", policy, *this);
  }

  KOKKOS_INLINE_FUNCTION Row row_of(const int i) const {
    Row r;
    r.xi = x(i, 0), r.yi = x(i, 1), r.zi = x(i, 2);
    r.row = offsets(i), r.end = offsets(i + 1);
    r.k0 = r.row < r.end && NeighborPairInfo::continues_run(info(r.row))
               ? NeighborPairInfo::first_run_start(info, r.row, r.end)
               : r.row;
    return r;
  }

  // d = x_j - x_i for entry k, the same operations in every walk and at the close, so the same bits
  template <class Image>
  KOKKOS_INLINE_FUNCTION int displacement(const Row& r, const NeighborOffset k, const Image& image, double& dx,
                                          double& dy, double& dz) const {
    const int j = nb(k);
    dx = x(j, 0) - r.xi, dy = x(j, 1) - r.yi, dz = x(j, 2) - r.zi;
    image.minimum_image(dx, dy, dz);
    return j;
  }

  // Closes the open run: its nearest element becomes a choice.
  template <Kept kKept, class Image>
  KOKKOS_INLINE_FUNCTION void close_run(const Row& r, Walk& s, const Image& image) const {
    int j = s.best_j;
    double dx = s.best_dx, dy = s.best_dy, dz = s.best_dz;
    if constexpr (kKept == kKeptPosition) j = displacement(r, s.best_k, image, dx, dy, dz);
    double V = s.best_V, h = s.best_h;
    if constexpr (kKept != kKeptEverything) {
      double g;
      law.pair(s.best_r2, V, g);
      h = -0.5 * g;
    }
    s.fx += h * dx;
    s.fy += h * dy;
    s.fz += h * dz;
    s.e += 0.5 * V;
    if (want_virial) {
      const double d[3] = {dx, dy, dz};
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) s.w[3 * a + b] -= h * d[a] * d[b];
    }
    NeighborOffset p = s.best_pos;
    if constexpr (kKept != kKeptEverything) {
      const int back = NeighborPairInfo::reverse_position(info(s.best_k));
      p = back != NeighborPairInfo::no_reverse() ? offsets(j) + back : -1;
    }
    if (p >= 0) {
      mark(p) = 1;
      if constexpr (kStoreFactor) factor(p) = h;
    }
    ++s.nc;
    s.best_k = -1;
  }

  // The walk's step at entry k, in row order; continues() gives k's run bit, read only where it
  // matters (most entries of a row are beyond the cutoff).
  template <Kept kKept, class Image, class Continues>
  KOKKOS_INLINE_FUNCTION void visit(const Row& r, Walk& s, const Image& image, const NeighborOffset k, const double r2,
                                    const Continues& continues) const {
    const bool in_range = r2 < law.cutoff2;
    // a run: consecutive elements along one fragment, all in range; it ends before k otherwise
    if (s.best_k >= 0 && !(in_range && continues())) close_run<kKept>(r, s, image);
    if (in_range && (s.best_k < 0 || r2 < s.best_r2)) {
      s.best_k = k;
      s.best_r2 = r2;
    }
  }

  KOKKOS_INLINE_FUNCTION void store(const int i, const Walk& s) const {
    n_choice(i) = s.nc;
    own(i, 0) = s.fx;
    own(i, 1) = s.fy;
    own(i, 2) = s.fz;
    energy(i) = s.e;
    if (want_virial)
      for (int c = 0; c < 9; ++c) vir(i, c) = s.w[c];
  }

  // The direct walk: one thread, one row.
  template <class Image>
  KOKKOS_INLINE_FUNCTION void walk_direct(const Row& r, Walk& s, const Image& image) const {
    for (NeighborOffset t = r.row; t < r.end; ++t) {
      const NeighborOffset k = r.entry(t);
      double dx, dy, dz;
      const int j = displacement(r, k, image, dx, dy, dz);
      visit<kKeptDisplacement>(r, s, image, k, dx * dx + dy * dy + dz * dz,
                               [&]() CNTDEM_INLINE_LAMBDA { return NeighborPairInfo::continues_run(info(k)); });
      if (s.best_k == k) {  // k is the run's nearest so far
        s.best_j = j;
        s.best_dx = dx;
        s.best_dy = dy;
        s.best_dz = dz;
      }
    }
    if (s.best_k >= 0) close_run<kKeptDisplacement>(r, s, image);
  }

  KOKKOS_INLINE_FUNCTION void operator()(Direct, const int i) const {
    const Row r = row_of(i);
    Walk s;
    if (image_free.contains(r.xi, r.yi, r.zi))
      walk_direct(r, s, NoImage{});
    else
      walk_direct(r, s, box);
    store(i, s);
  }

  // The stashed walk: the lanes fill a chunk, one lane walks it.
  template <class Image>
  KOKKOS_INLINE_FUNCTION void walk_stashed(const member& team, const Row& r, Walk& s, const Image& image) const {
    const StashReals st(team.thread_scratch(0), stash_chunk);
    const StashOffsets pos(team.thread_scratch(0), stash_chunk);
    const ChunkBits runs(team.thread_scratch(0), stash_chunk);
    for (NeighborOffset c0 = r.row; c0 < r.end; c0 += stash_chunk) {
      const int len = r.end - c0 < stash_chunk ? static_cast<int>(r.end - c0) : stash_chunk;
      Kokkos::parallel_for(Kokkos::ThreadVectorRange(team, len), [&](const int q) CNTDEM_INLINE_LAMBDA {
        const NeighborOffset k = r.entry(c0 + q);
        double dx, dy, dz;
        const int j = displacement(r, k, image, dx, dy, dz);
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
          const NeighborOffset k = r.entry(c0 + q);
          visit<kKeptEverything>(r, s, image, k, st(q, kR2), [&]() CNTDEM_INLINE_LAMBDA { return runs(q) != 0; });
          if (s.best_k == k) {  // k is the run's nearest so far: keep what closing it needs
            s.best_dx = st(q, kDx);
            s.best_dy = st(q, kDy);
            s.best_dz = st(q, kDz);
            s.best_h = st(q, kH);
            s.best_V = st(q, kV);
            s.best_pos = pos(q);
          }
        }
      });
    }
    Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
      if (s.best_k >= 0) close_run<kKeptEverything>(r, s, image);
    });
  }

  // The chunked walk: the lanes fill a chunk of distances, the walk visits its in-range entries
  // only (a bit each, found without a branch per entry); an entry out of range between two of
  // them ends the run, as in visit().
  template <class Image>
  KOKKOS_INLINE_FUNCTION void walk_chunked(const member& team, const Row& r, Walk& s, const Image& image) const {
    const ChunkView r2c(team.thread_scratch(0), kChunk);
    NeighborOffset last_in = r.row - 2;  // the walk position of the last in-range entry
    for (NeighborOffset c0 = r.row; c0 < r.end; c0 += kChunk) {
      const int len = r.end - c0 < kChunk ? static_cast<int>(r.end - c0) : kChunk;
      Kokkos::parallel_for(Kokkos::ThreadVectorRange(team, len), [&](const int q) CNTDEM_INLINE_LAMBDA {
        double dx, dy, dz;
        displacement(r, r.entry(c0 + q), image, dx, dy, dz);
        r2c(q) = dx * dx + dy * dy + dz * dz;
      });
      Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
        std::uint64_t in = 0;
        for (int q = 0; q < len; ++q) in |= static_cast<std::uint64_t>(r2c(q) < law.cutoff2) << q;
        for (; in; in &= in - 1) {
          const int q = lowest_set_bit(in);
          const NeighborOffset t = c0 + q, k = r.entry(t);
          if (s.best_k >= 0 && (t != last_in + 1 || !NeighborPairInfo::continues_run(info(k))))
            close_run<kKeptPosition>(r, s, image);
          if (s.best_k < 0 || r2c(q) < s.best_r2) {
            s.best_k = k;
            s.best_r2 = r2c(q);
          }
          last_in = t;
        }
      });
    }
    Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA {
      if (s.best_k >= 0) close_run<kKeptPosition>(r, s, image);
    });
  }

  template <class Image>
  KOKKOS_INLINE_FUNCTION void walk_team(const member& team, const Row& r, Walk& s, const Image& image) const {
    if constexpr (LaneStash)
      walk_stashed(team, r, s, image);
    else
      walk_chunked(team, r, s, image);
  }

  KOKKOS_INLINE_FUNCTION void operator()(const member& team) const {
    const int i = Rows::row(team);
    if (i >= n) return;
    const Row r = row_of(i);
    Walk s;
    if (image_free.contains(r.xi, r.yi, r.zi))
      walk_team(team, r, s, NoImage{});
    else
      walk_team(team, r, s, box);
    Kokkos::single(Kokkos::PerThread(team), [&]() CNTDEM_INLINE_LAMBDA { store(i, s); });
  }
};

}  // namespace cntdem
