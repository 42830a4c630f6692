#pragma once
// Candidate pairs for the vdW contact model: a cell list built as a counting
// sort (count per cell, exclusive scan, place with an atomic fetch-add), then a
// full (both directions) neighbour list in CSR form with each row sorted by
// element id, so that runs of consecutive elements of one tube are contiguous.
// Rows hold pairs within cutoff + skin; the list is rebuilt when some element
// has moved more than half the skin since the last build.
#include "system_state.hpp"
#include "vec3.hpp"

#include <cmath>

namespace cntdem {

struct NeighborParams {
  double cutoff = 0;       // interaction cutoff, A
  double skin = 0;         // Verlet skin, A
  int exclusion_index = 0; // same-tube pairs with |index_i - index_j| < this are excluded
};

template <class ExecSpace>
class NeighborList {
 public:
  using S = SystemState<ExecSpace>;
  using mem = typename S::mem_space;
  using policy = Kokkos::RangePolicy<ExecSpace>;

  NeighborList(const S& s, NeighborParams p)
      : p_(p),
        x_build_("cntdem::nlist::x_at_build", s.n),
        cell_of_("cntdem::nlist::cell_of", s.n),
        sorted_("cntdem::nlist::sorted", s.n),
        offsets_("cntdem::nlist::offsets", s.n + 1),
        row_count_("cntdem::nlist::row_count", s.n) {}

  bool needs_rebuild(const S& s) const {
    if (builds_ == 0) return true;
    auto x = s.x, xb = x_build_;
    double max2 = 0;
    Kokkos::parallel_reduce(
        "cntdem::nlist::max_displacement", policy(0, s.n),
        KOKKOS_LAMBDA(const int i, double& m) {
          const double dx = x(i, 0) - xb(i, 0), dy = x(i, 1) - xb(i, 1), dz = x(i, 2) - xb(i, 2);
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (d2 > m) m = d2;
        },
        Kokkos::Max<double>(max2));
    return std::sqrt(max2) > 0.5 * p_.skin;
  }

  void build(const S& s) {
    build_cells(s);
    build_rows(s);
    Kokkos::deep_copy(x_build_, s.x);
    ++builds_;
  }

  const Kokkos::View<int*, mem>& offsets() const { return offsets_; }
  const Kokkos::View<int*, mem>& neighbors() const { return neighbors_; }
  long builds() const { return builds_; }
  long pairs() const { return total_; }

  // The build steps below are public only because nvcc accepts no device
  // lambda (KOKKOS_LAMBDA) in a private or protected member function.
  void build_cells(const S& s) {
    auto x = s.x;
    const int n = s.n;
    double lo[3], hi[3];
    for (int d = 0; d < 3; ++d) {
      Kokkos::MinMaxScalar<double> mm;
      Kokkos::parallel_reduce(
          "cntdem::nlist::bounding_box", policy(0, n),
          KOKKOS_LAMBDA(const int i, Kokkos::MinMaxScalar<double>& v) {
            const double c = x(i, d);
            if (c < v.min_val) v.min_val = c;
            if (c > v.max_val) v.max_val = c;
          },
          Kokkos::MinMax<double>(mm));
      lo[d] = mm.min_val;
      hi[d] = mm.max_val;
    }
    // Cells of edge >= cutoff + skin, so the 27 surrounding cells hold every
    // candidate; coarser when the box is sparse, to bound memory by ~N cells.
    double h = p_.cutoff + p_.skin;
    const double cap = 4.0 * n + 64.0;
    for (;;) {
      long total = 1;
      for (int d = 0; d < 3; ++d) {
        ncell_[d] = static_cast<int>(std::floor((hi[d] - lo[d]) / h)) + 1;
        total *= ncell_[d];
      }
      if (total <= cap) break;
      h *= 1.25;
    }
    const int nc = ncell_[0] * ncell_[1] * ncell_[2];
    if (static_cast<int>(cell_start_.extent(0)) != nc + 1) {
      cell_start_ = Kokkos::View<int*, mem>("cntdem::nlist::cell_start", nc + 1);
      cell_fill_ = Kokkos::View<int*, mem>("cntdem::nlist::cell_fill", nc);
    }
    auto start = cell_start_, fill = cell_fill_, cell_of = cell_of_, sorted = sorted_;
    Kokkos::deep_copy(fill, 0);
    const double inv_h = 1.0 / h;
    const double l0 = lo[0], l1 = lo[1], l2 = lo[2];
    const int n0 = ncell_[0], n1 = ncell_[1], n2 = ncell_[2];
    Kokkos::parallel_for(
        "cntdem::nlist::count_cells", policy(0, n), KOKKOS_LAMBDA(const int i) {
          int c0 = static_cast<int>((x(i, 0) - l0) * inv_h);
          int c1 = static_cast<int>((x(i, 1) - l1) * inv_h);
          int c2 = static_cast<int>((x(i, 2) - l2) * inv_h);
          c0 = c0 < 0 ? 0 : (c0 >= n0 ? n0 - 1 : c0);
          c1 = c1 < 0 ? 0 : (c1 >= n1 ? n1 - 1 : c1);
          c2 = c2 < 0 ? 0 : (c2 >= n2 ? n2 - 1 : c2);
          const int c = (c0 * n1 + c1) * n2 + c2;
          cell_of(i) = c;
          Kokkos::atomic_add(&fill(c), 1);
        });
    Kokkos::parallel_scan(
        "cntdem::nlist::scan_cells", policy(0, nc + 1), KOKKOS_LAMBDA(const int c, int& acc, const bool final) {
          const int cnt = c < nc ? fill(c) : 0;
          if (final) start(c) = acc;
          acc += cnt;
        });
    Kokkos::deep_copy(fill, 0);
    Kokkos::parallel_for(
        "cntdem::nlist::place_in_cells", policy(0, n), KOKKOS_LAMBDA(const int i) {
          const int c = cell_of(i);
          sorted(start(c) + Kokkos::atomic_fetch_add(&fill(c), 1)) = i;
        });
  }

  // Visit every candidate j of i within cutoff + skin that is not excluded.
  template <class Visit>
  struct RowWalker {
    typename S::Vec x;
    Kokkos::View<int*, mem> tube, index, cell_of, start, sorted;
    int n0, n1, n2, excl;
    double rc2;
    PeriodicBox box;
    KOKKOS_INLINE_FUNCTION void operator()(const int i, Visit& visit) const {
      const int c = cell_of(i);
      const int c0 = c / (n1 * n2), c1 = (c / n2) % n1, c2 = c % n2;
      const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
      const int ti = tube(i), ii = index(i);
      for (int a = c0 > 0 ? c0 - 1 : 0; a <= (c0 + 1 < n0 ? c0 + 1 : n0 - 1); ++a)
        for (int b = c1 > 0 ? c1 - 1 : 0; b <= (c1 + 1 < n1 ? c1 + 1 : n1 - 1); ++b)
          for (int d = c2 > 0 ? c2 - 1 : 0; d <= (c2 + 1 < n2 ? c2 + 1 : n2 - 1); ++d) {
            const int cc = (a * n1 + b) * n2 + d;
            for (int k = start(cc); k < start(cc + 1); ++k) {
              const int j = sorted(k);
              if (j == i) continue;
              if (tube(j) == ti) {
                const int di = index(j) - ii;
                if ((di < 0 ? -di : di) < excl) continue;
              }
              double dx = x(j, 0) - xi, dy = x(j, 1) - yi, dz = x(j, 2) - zi;
              box.minimum_image(dx, dy, dz);
              if (dx * dx + dy * dy + dz * dz < rc2) visit(j);
            }
          }
    }
  };
  struct Counter {
    int count = 0;
    KOKKOS_INLINE_FUNCTION void operator()(int) { ++count; }
  };
  struct Writer {
    int* row;
    int count = 0;
    KOKKOS_INLINE_FUNCTION void operator()(int j) { row[count++] = j; }
  };

  void build_rows(const S& s) {
    const int n = s.n;
    RowWalker<Counter> wc{s.x, s.tube, s.index, cell_of_, cell_start_, sorted_,
                          ncell_[0], ncell_[1], ncell_[2], p_.exclusion_index,
                          (p_.cutoff + p_.skin) * (p_.cutoff + p_.skin), s.box};
    auto row_count = row_count_;
    Kokkos::parallel_for(
        "cntdem::nlist::count_rows", policy(0, n), KOKKOS_LAMBDA(const int i) {
          Counter c;
          wc(i, c);
          row_count(i) = c.count;
        });
    auto offsets = offsets_;
    int total = 0;
    Kokkos::parallel_scan(
        "cntdem::nlist::scan_rows", policy(0, n + 1),
        KOKKOS_LAMBDA(const int i, int& acc, const bool final) {
          const int cnt = i < n ? row_count(i) : 0;
          if (final) offsets(i) = acc;
          acc += cnt;
        },
        total);
    total_ = total;
    if (static_cast<long>(neighbors_.extent(0)) < total) {
      // grow with headroom so small fluctuations do not reallocate
      neighbors_ = Kokkos::View<int*, mem>("cntdem::nlist::neighbors", static_cast<size_t>(total * 1.2) + 16);
    }
    auto nb = neighbors_;
    RowWalker<Writer> ww{s.x, s.tube, s.index, cell_of_, cell_start_, sorted_,
                         ncell_[0], ncell_[1], ncell_[2], p_.exclusion_index,
                         (p_.cutoff + p_.skin) * (p_.cutoff + p_.skin), s.box};
    Kokkos::parallel_for(
        "cntdem::nlist::fill_rows", policy(0, n), KOKKOS_LAMBDA(const int i) {
          Writer w{nb.data() + offsets(i)};
          ww(i, w);
          // insertion sort by id: rows are short, and sorted rows make the
          // vdW pair rule and the result independent of thread scheduling
          int* row = nb.data() + offsets(i);
          for (int a = 1; a < w.count; ++a) {
            const int key = row[a];
            int b = a - 1;
            while (b >= 0 && row[b] > key) {
              row[b + 1] = row[b];
              --b;
            }
            row[b + 1] = key;
          }
        });
  }

 private:
  NeighborParams p_;
  typename S::Vec x_build_;
  Kokkos::View<int*, mem> cell_of_, sorted_, cell_start_, cell_fill_;
  Kokkos::View<int*, mem> offsets_, row_count_, neighbors_;
  int ncell_[3] = {1, 1, 1};
  long builds_ = 0;
  long total_ = 0;
};

}  // namespace cntdem
