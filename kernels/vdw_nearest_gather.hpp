#pragma once
// Pass 2 of the nearest rule (vdw_nearest.hpp): force(i) += i's own choices + the reactions of the
// neighbours that chose i, in row order, clearing their marks for the next step. The reaction's
// factor h is the law's at the chooser's r^2, recomputed on the host, read from the chooser's
// stored factor on a GPU; d = x_i - x_j is the chooser's own displacement, so the same bits as at
// the choice either way.
//
// Three kernels, as for pass 1 (vdw_nearest_choose.hpp): on a GPU a range kernel where a row has
// one lane, a team kernel whose lanes split a row's sum where it has several; on the host a plain
// loop that reads a row's marks eight at a time.
#include "neighbor_list.hpp"
#include "periodic_box.hpp"
#include "row_policy.hpp"
#include "system_state.hpp"
#include "vdw_nearest_choose.hpp"
#include "vec3.hpp"

#include <cstdint>
#include <cstring>

namespace cntdem {

template <class ExecSpace, class Law>
struct NearestGather {
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using Rows = RowPolicy<ExecSpace>;
  using member = typename Rows::member;
  struct Direct {};                                                      // the range kernel's tag
  static constexpr bool kStoreFactor = kNearestStoresFactor<ExecSpace>;  // what pass 1 wrote

  typename S::Vec x, f;
  Kokkos::View<NeighborOffset*, mem> offsets;
  Kokkos::View<int*, mem> nb;
  Kokkos::View<double* [3], mem> own;
  Kokkos::View<unsigned char*, mem> mark;
  Kokkos::View<double*, mem> factor;  // on a GPU
  Law law;
  BoxImage box;
  ImageFreeRegion image_free;
  int n = 0;

  void run(const Rows& rows) const {
    if constexpr (Rows::on_host) {
      run_on_host();
    } else {
      if (rows.lanes == 1)
        Kokkos::parallel_for("cntdem::vdw::nearest_gather", Kokkos::RangePolicy<ExecSpace, Direct>(0, n), *this);
      else
        Kokkos::parallel_for("cntdem::vdw::nearest_gather", rows.make(n), *this);
    }
  }

  // Neighbour j (entry k of row i) chose i: minus the force h (x_i - x_j) it took, into acc.
  KOKKOS_INLINE_FUNCTION void react(const NeighborOffset k, const double xi, const double yi, const double zi,
                                    const bool wraps, Vec3<double>& acc) const {
    const int j = nb(k);
    double dx = xi - x(j, 0), dy = yi - x(j, 1), dz = zi - x(j, 2);
    if (wraps) box.minimum_image(dx, dy, dz);
    double h;
    if constexpr (kStoreFactor) {
      h = factor(k);
    } else {
      double V, g;
      law.pair(dx * dx + dy * dy + dz * dz, V, g);
      h = -0.5 * g;
    }
    acc.x -= h * dx;
    acc.y -= h * dy;
    acc.z -= h * dz;
  }

  // One thread, one row: the own sum, then the row's reactions in row order.
  KOKKOS_INLINE_FUNCTION void operator()(Direct, const int i) const {
    const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
    const bool wraps = !image_free.contains(xi, yi, zi);
    Vec3<double> sum(own(i, 0), own(i, 1), own(i, 2));
    const NeighborOffset end = offsets(i + 1);
    for (NeighborOffset k = offsets(i); k < end; ++k)
      if (mark(k)) {
        react(k, xi, yi, zi, wraps, sum);
        mark(k) = 0;
      }
    f(i, 0) += sum.x;
    f(i, 1) += sum.y;
    f(i, 2) += sum.z;
  }

  // A row's lanes split its sum (the own sum first: 0 + own is own).
  KOKKOS_INLINE_FUNCTION void operator()(const member& team) const {
    const int i = Rows::row(team);
    if (i >= n) return;
    const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
    const bool wraps = !image_free.contains(xi, yi, zi);
    const NeighborOffset row = offsets(i), end = offsets(i + 1);
    Vec3<double> sum;
    Kokkos::parallel_reduce(
        Kokkos::ThreadVectorRange(team, static_cast<int>(end - row)),
        [&](const int q, Vec3<double>& acc) {
          if (q == 0) acc += Vec3<double>(own(i, 0), own(i, 1), own(i, 2));
          const NeighborOffset k = row + q;
          if (mark(k)) {
            react(k, xi, yi, zi, wraps, acc);
            mark(k) = 0;
          }
        },
        sum);
    Kokkos::single(Kokkos::PerThread(team), [&]() {
      if (end == row) sum = Vec3<double>(own(i, 0), own(i, 1), own(i, 2));
      f(i, 0) += sum.x;
      f(i, 1) += sum.y;
      f(i, 2) += sum.z;
    });
  }

  // The host's loop: the same sums in the same order, but a row's marks are read eight at a time
  // and only the set ones visited (a branch per entry mispredicted on most rows: the film's step
  // 3% faster, the same bits). A plain lambda: host code only.
  void run_on_host() const {
    const NearestGather g = *this;
    unsigned char* const marks = mark.data();
    Kokkos::parallel_for("cntdem::vdw::nearest_gather", Kokkos::RangePolicy<ExecSpace>(0, n), [=](const int i) {
      const double xi = g.x(i, 0), yi = g.x(i, 1), zi = g.x(i, 2);
      const bool wraps = !g.image_free.contains(xi, yi, zi);
      Vec3<double> sum(g.own(i, 0), g.own(i, 1), g.own(i, 2));
      const NeighborOffset end = g.offsets(i + 1);
      NeighborOffset k = g.offsets(i);
      // a mark is 0 or 1, so each set byte of a word has one bit; lowest bit first is row order
      // on a little-endian host
#if defined(__BYTE_ORDER__)
      static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the marks' word order assumes a little-endian host");
#endif
      for (; k + 8 <= end; k += 8) {
        std::uint64_t word;
        std::memcpy(&word, marks + k, 8);
        if (!word) continue;
        for (; word; word &= word - 1) g.react(k + (lowest_set_bit(word) >> 3), xi, yi, zi, wraps, sum);
        std::memset(marks + k, 0, 8);
      }
      for (; k < end; ++k)
        if (marks[k]) {
          g.react(k, xi, yi, zi, wraps, sum);
          marks[k] = 0;
        }
      g.f(i, 0) += sum.x;
      g.f(i, 1) += sum.y;
      g.f(i, 2) += sum.z;
    });
  }
};

}  // namespace cntdem
