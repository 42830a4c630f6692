#pragma once
// Candidate pairs for the vdW contact model: a cell list built as a counting
// sort (count per cell, exclusive scan, place with an atomic fetch-add), then a
// full (both directions) neighbour list in CSR form with each row sorted by
// element id, so that runs of consecutive elements of one chain are contiguous.
// Chain neighbours, pieces and positions come from the bonds (SystemState's
// chain topology, kernels/chain_topology.hpp), not from (tube, index).
// Rows hold pairs within cutoff + skin; the list is rebuilt when some element
// has moved more than half the skin since the last build.
//
// Periodic directions: positions are folded into the box at every build, the
// cells tile the box exactly (edge L/n >= cutoff + skin) and the neighbour
// cells wrap around. With fewer than 3 cells along a periodic direction the
// walk visits each of them once (not the same cell twice), so with an edge
// longer than 2 (cutoff + skin) -- required, and checked -- every pair is
// found exactly once, at its minimum image.
//
// Row offsets are 64-bit: a dense bundle at 10^7 elements holds ~3.3e9 pairs
// within cutoff + skin (docs/scene_reference.md, "Neighbour list size"), beyond int's 2^31.
#include "chain_topology.hpp"
#include "motion_watch.hpp"
#include "system_state.hpp"
#include "vec3.hpp"
#include "wrap_positions.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace cntdem {

using NeighborOffset = std::int64_t;  // index into the neighbour array

struct NeighborParams {
  double cutoff = 0;        // interaction cutoff, A
  double skin = 0;          // Verlet skin, A
  int exclusion_index = 0;  // same-tube pairs fewer than this many elements apart (as built) are excluded
  bool pair_info = false;   // also build pair_info() (the nearest vdW rule asks for it)
};

// Per neighbour-list entry k (i -> j = neighbors(k)), built with the list when asked for:
//   bit 0       the entry continues a chain run: neighbors(k-1) is a bonded chain neighbour of
//               neighbors(k) (chain_prev or chain_next; for an intact tube: neighbors(k) ==
//               neighbors(k-1) + 1, same tube) -- a property of the sorted row and the topology
//               at the build, which the vdW pair rule's runs need; for the row's first entry,
//               the row's last entry in that role (a closed loop's run across its id seam);
//   bits 1..30  the position of i in row j, counted from the start of row j (the reverse entry:
//               rows are symmetric). Lets a rule mark "i chose j" in j's own row, so that j finds
//               the neighbours that chose it in one pass over its row, without atomics.
struct NeighborPairInfo {
  // Where a scan of row [row, end) must start so that no run is cut in two: the first entry
  // that does not continue from the one before it (cyclically), or the row's start if every
  // entry does (one run) or the first entry does not (every open chain's row).
  template <class InfoView>
  KOKKOS_INLINE_FUNCTION static NeighborOffset first_run_start(const InfoView& info, const NeighborOffset row,
                                                               const NeighborOffset end) {
    for (NeighborOffset k = row; k < end; ++k)
      if (!continues_run(info(k))) return k;
    return row;
  }
  KOKKOS_INLINE_FUNCTION static int no_reverse() { return (1 << 30) - 1; }  // i missing from row j
  KOKKOS_INLINE_FUNCTION static int make(const int reverse_position, const bool continues_run) {
    return (reverse_position << 1) | (continues_run ? 1 : 0);
  }
  KOKKOS_INLINE_FUNCTION static bool continues_run(const int info) { return info & 1; }
  KOKKOS_INLINE_FUNCTION static int reverse_position(const int info) { return info >> 1; }
};

// Where no neighbour row can cross a periodic edge, so a pair loop may skip the minimum image.
// Positions are folded into [lo, lo + L) at each build and move less than skin/2 before the
// next one (the rebuild criterion). An element i at least D = (cutoff + skin) + 2 skin from
// both edges of every periodic direction then has each listed j within cutoff + 2 skin
// (< D), so x_j - x_i is shorter than L/2 and needs no image: the image would subtract L * 0,
// so skipping it gives the same bits. Valid between a build and the next rebuild check.
struct ImageFreeRegion {
  double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
  int periodic[3] = {0, 0, 0};
  KOKKOS_INLINE_FUNCTION bool contains(const double x, const double y, const double z) const {
    return (!periodic[0] || (x >= lo[0] && x <= hi[0])) && (!periodic[1] || (y >= lo[1] && y <= hi[1])) &&
           (!periodic[2] || (z >= lo[2] && z <= hi[2]));
  }
};

// Throws std::invalid_argument unless every periodic edge of the box exceeds
// twice the list radius, the condition for one image per pair.
inline void check_box_for_list_radius(const PeriodicBox& box, double list_radius) {
  static const char* axis = "xyz";
  for (int c = 0; c < 3; ++c)
    if (box.periodic[c] && !(box.length[c] > 2.0 * list_radius))
      throw std::invalid_argument(std::string("periodic box edge along ") + axis[c] + " is " +
                                  std::to_string(box.length[c]) + " A; it must exceed 2 (cutoff + skin) = " +
                                  std::to_string(2.0 * list_radius) + " A so that each pair has one minimum image");
}

// What the row walk reads of a candidate, copied in cell order at each build: the walk over a
// cell's candidates then reads one contiguous run instead of four scattered arrays.
struct CellCandidate {
  double x[3];
  int tube, index, id;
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
        candidate_("cntdem::nlist::cell_candidates", s.n),
        offsets_("cntdem::nlist::offsets", s.n + 1),
        row_count_("cntdem::nlist::row_count", s.n) {
    watch_.reference = x_build_;
    watch_.skin = p_.skin;
  }

  // Displacement since the build through minimum_image: folding at a build
  // moves coordinates by a box edge, which is not motion.
  bool needs_rebuild(const S& s) const {
    if (builds_ == 0 || stale_) return true;
    auto x = s.x, xb = x_build_;
    const BoxImage box(s.box);
    double max2 = 0;
    Kokkos::parallel_reduce(
        "cntdem::nlist::max_displacement", policy(0, s.n),
        KOKKOS_LAMBDA(const int i, double& m) {
          const double d2 = squared_displacement(x, xb, box, i);
          if (d2 > m) m = d2;
        },
        Kokkos::Max<double>(max2));
    return rebuild_criterion(s).exceeded(max2);
  }
  // The same decision from the move's check (motion_watch.hpp): moved_far says whether an
  // element was over rebuild_criterion(s) after the move.
  bool needs_rebuild(bool moved_far) const { return builds_ == 0 || stale_ || moved_far; }
  // When an element has moved too far for the list in this box: two elements each moved by at
  // most d approach by at most 2 d; a strained box (deform_box) changes image distances by its
  // edges' change.
  RebuildCriterion rebuild_criterion(const S& s) const {
    return RebuildCriterion::in_box(p_.skin, length_build_, s.box);
  }

  // Folds positions into the periodic box (s.x is written), then bins and
  // lists; the build positions are taken after folding.
  void build(const S& s) {
    check_box_for_list_radius(s.box, p_.cutoff + p_.skin);
    wrap_positions(s);
    build_cells(s);
    build_rows(s);
    Kokkos::deep_copy(x_build_, s.x);
    for (int c = 0; c < 3; ++c) length_build_[c] = watch_.build_length[c] = s.box.length[c];
    watch_.lower();  // the new list's moves start from here
    ++builds_;
    stale_ = false;
  }

  // The next needs_rebuild() says yes: the run info follows the chain topology
  // of the build, so a change of topology (recompute_chain_topology) must be followed by this.
  void invalidate() { stale_ = true; }

  // Positions at the last build: the rebuild criterion measures from them, so
  // a restart rebuilds the list here to continue exactly (checkpointed state).
  const typename S::Vec& build_positions() const { return x_build_; }
  // The box's edges at the last build (they change under deform_box).
  const double* build_box_length() const { return length_build_; }
  void set_build_count(long n) { builds_ = n; }

  // The watch on the motion since the last build, for the integrator to measure; each build
  // gives it the build's box and lowers its flag.
  MotionWatch<ExecSpace>& motion_watch() { return watch_; }
  const MotionWatch<ExecSpace>& motion_watch() const { return watch_; }

  const Kokkos::View<NeighborOffset*, mem>& offsets() const { return offsets_; }
  const Kokkos::View<int*, mem>& neighbors() const { return neighbors_; }
  long builds() const { return builds_; }
  long pairs() const { return total_; }
  // The rows that need no minimum image (see ImageFreeRegion); empty where an edge is short.
  ImageFreeRegion image_free_region(const S& s) const {
    ImageFreeRegion r;
    const double margin = p_.cutoff + 3.0 * p_.skin;
    for (int c = 0; c < 3; ++c) {
      r.periodic[c] = s.box.periodic[c];
      r.lo[c] = s.box.lo[c] + margin;
      r.hi[c] = s.box.lo[c] + s.box.length[c] - margin;  // below lo[c] when the edge is short: no row
    }
    return r;
  }
  // per entry: NeighborPairInfo (only with NeighborParams::pair_info; else empty)
  const Kokkos::View<int*, mem>& pair_info() const { return pair_info_; }
  bool has_pair_info() const { return p_.pair_info; }
  // cells along x, y, z of the last build
  int cells(int axis) const { return ncell_[axis]; }
  // bytes of device memory the list holds (cells, rows, build positions)
  std::size_t memory_bytes() const {
    return x_build_.span() * sizeof(double) + candidate_.span() * sizeof(CellCandidate) +
           (cell_of_.span() + sorted_.span() + cell_start_.span() + cell_fill_.span() + row_count_.span() +
            neighbors_.span() + pair_info_.span()) *
               sizeof(int) +
           offsets_.span() * sizeof(NeighborOffset);
  }

  // The build steps below are public only because nvcc accepts no device
  // lambda (KOKKOS_LAMBDA) in a private or protected member function.
  void build_cells(const S& s) {
    auto x = s.x;
    const int n = s.n;
    const PeriodicBox box = s.box;
    double lo[3], extent[3];
    for (int d = 0; d < 3; ++d) {
      if (box.periodic[d]) {  // cells tile the box
        lo[d] = box.lo[d];
        extent[d] = box.length[d];
        continue;
      }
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
      extent[d] = mm.max_val - mm.min_val;
      // NaN, inf or a runaway element would overflow the cell count below
      if (!(extent[d] <= 1e9 * (p_.cutoff + p_.skin)))
        throw std::runtime_error("neighbour list: the elements span " + std::to_string(extent[d]) + " A along axis " +
                                 std::to_string(d) +
                                 " (non-finite or runaway positions); the cell list cannot cover that");
    }
    // Cells of edge >= cutoff + skin, so the 27 surrounding cells hold every
    // candidate; coarser when the box is sparse, to bound memory by ~N cells.
    // Along a periodic direction n = floor(L / h) cells of edge L / n >= h.
    double h = p_.cutoff + p_.skin;
    const double cap = 4.0 * n + 64.0;
    for (;;) {
      double total = 1;  // in double: the product of three counts can overflow a long
      for (int d = 0; d < 3; ++d) {
        const double cells = box.periodic[d] ? std::floor(extent[d] / h) : std::floor(extent[d] / h) + 1;
        ncell_[d] = cells < 1 ? 1 : static_cast<int>(cells);
        total *= ncell_[d];
      }
      if (total <= cap) break;
      h *= 1.25;
    }
    double inv_edge[3];
    for (int d = 0; d < 3; ++d) inv_edge[d] = box.periodic[d] ? ncell_[d] / extent[d] : 1.0 / h;
    const int nc = ncell_[0] * ncell_[1] * ncell_[2];
    if (static_cast<int>(cell_start_.extent(0)) != nc + 1) {
      cell_start_ = Kokkos::View<int*, mem>("cntdem::nlist::cell_start", nc + 1);
      cell_fill_ = Kokkos::View<int*, mem>("cntdem::nlist::cell_fill", nc);
    }
    auto start = cell_start_, fill = cell_fill_, cell_of = cell_of_, sorted = sorted_;
    Kokkos::deep_copy(fill, 0);
    const double l0 = lo[0], l1 = lo[1], l2 = lo[2];
    const double i0 = inv_edge[0], i1 = inv_edge[1], i2 = inv_edge[2];
    const int n0 = ncell_[0], n1 = ncell_[1], n2 = ncell_[2];
    Kokkos::parallel_for(
        "cntdem::nlist::count_cells", policy(0, n), KOKKOS_LAMBDA(const int i) {
          // clamped: round-off at a periodic edge, or the maximum of the bounding box
          int c0 = static_cast<int>((x(i, 0) - l0) * i0);
          int c1 = static_cast<int>((x(i, 1) - l1) * i1);
          int c2 = static_cast<int>((x(i, 2) - l2) * i2);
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
    auto candidate = candidate_;
    auto tube = s.tube, index = s.index;
    Kokkos::parallel_for(
        "cntdem::nlist::cell_candidates", policy(0, n), KOKKOS_LAMBDA(const int k) {
          const int j = sorted(k);
          CellCandidate& r = candidate(k);
          for (int d = 0; d < 3; ++d) r.x[d] = x(j, d);
          r.tube = tube(j);
          r.index = index(j);
          r.id = j;
        });
  }

  // The neighbour cells of cell c along one axis of n cells: `count` cells
  // from `first` on (indices to be folded by fold_cell). Periodic with n < 3:
  // all n cells once, since c - 1 and c + 1 would name the same cell.
  KOKKOS_INLINE_FUNCTION static void cell_span(const int c, const int n, const int periodic, int& first, int& count) {
    if (periodic) {
      first = n < 3 ? 0 : c - 1;
      count = n < 3 ? n : 3;
    } else {
      first = c > 0 ? c - 1 : 0;
      count = (c + 1 < n ? c + 1 : n - 1) - first + 1;
    }
  }
  KOKKOS_INLINE_FUNCTION static int fold_cell(const int a, const int n) { return a < 0 ? a + n : (a >= n ? a - n : a); }

  // Visit every candidate j of i within cutoff + skin that is not excluded.
  template <class Visit>
  struct RowWalker {
    typename S::Vec x;
    Kokkos::View<int*, mem> tube, index, tube_loop, cell_of, start;
    Kokkos::View<CellCandidate*, mem> candidate;
    int n0, n1, n2, excl;
    double rc2;
    BoxImage box;
    KOKKOS_INLINE_FUNCTION void operator()(const int i, Visit& visit) const {
      const int c = cell_of(i);
      const int c0 = c / (n1 * n2), c1 = (c / n2) % n1, c2 = c % n2;
      const double xi = x(i, 0), yi = x(i, 1), zi = x(i, 2);
      const int ti = tube(i), pi = index(i), loop_i = tube_loop(i);
      int f0, k0, f1, k1, f2, k2;
      cell_span(c0, n0, box.periodic[0], f0, k0);
      cell_span(c1, n1, box.periodic[1], f1, k1);
      cell_span(c2, n2, box.periodic[2], f2, k2);
      for (int ka = 0; ka < k0; ++ka) {
        const int a = fold_cell(f0 + ka, n0);
        for (int kb = 0; kb < k1; ++kb) {
          const int b = fold_cell(f1 + kb, n1);
          for (int kd = 0; kd < k2; ++kd) {
            const int cc = (a * n1 + b) * n2 + fold_cell(f2 + kd, n2);
            for (int k = start(cc); k < start(cc + 1); ++k) {
              const CellCandidate& cj = candidate(k);
              const int j = cj.id;
              if (j == i) continue;
              if (cj.tube == ti && chain_distance(cj.index, pi, loop_i) < excl) continue;
              double dx = cj.x[0] - xi, dy = cj.x[1] - yi, dz = cj.x[2] - zi;
              box.minimum_image(dx, dy, dz);
              if (dx * dx + dy * dy + dz * dz < rc2) visit(j);
            }
          }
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

  // Shell sort (Knuth's gaps 1, 4, 13, 40, ...): in place, about k^1.25
  // steps for the few hundred candidates of a dense row, where insertion sort
  // is k^2. Ids are unique, so the sorted row -- not the algorithm -- fixes the
  // result.
  KOKKOS_INLINE_FUNCTION static void sort_row(int* row, const int count) {
    int gap = 1;
    while (gap < count / 3) gap = 3 * gap + 1;
    for (; gap >= 1; gap /= 3) {
      for (int a = gap; a < count; ++a) {
        const int key = row[a];
        int b = a;
        while (b >= gap && row[b - gap] > key) {
          row[b] = row[b - gap];
          b -= gap;
        }
        row[b] = key;
      }
    }
  }

  // The row walker of the current cells, counting or writing each row.
  template <class Visitor>
  RowWalker<Visitor> row_walker(const S& s) const {
    return {s.x,
            s.tube,
            s.index,
            s.tube_loop,
            cell_of_,
            cell_start_,
            candidate_,
            ncell_[0],
            ncell_[1],
            ncell_[2],
            p_.exclusion_index,
            (p_.cutoff + p_.skin) * (p_.cutoff + p_.skin),
            BoxImage(s.box)};
  }

  void build_rows(const S& s) {
    const int n = s.n;
    const auto wc = row_walker<Counter>(s);
    auto row_count = row_count_;
    Kokkos::parallel_for(
        "cntdem::nlist::count_rows", policy(0, n), KOKKOS_LAMBDA(const int i) {
          Counter c;
          wc(i, c);
          row_count(i) = c.count;
        });
    auto offsets = offsets_;
    NeighborOffset total = 0;
    Kokkos::parallel_scan(
        "cntdem::nlist::scan_rows", policy(0, n + 1),
        KOKKOS_LAMBDA(const int i, NeighborOffset& acc, const bool final) {
          const NeighborOffset cnt = i < n ? row_count(i) : 0;
          if (final) offsets(i) = acc;
          acc += cnt;
        },
        total);
    total_ = total;
    if (static_cast<NeighborOffset>(neighbors_.extent(0)) < total) {
      // grow with headroom so small fluctuations do not reallocate
      const std::size_t want = static_cast<std::size_t>(1.2 * static_cast<double>(total)) + 16;
      neighbors_ = Kokkos::View<int*, mem>();  // free the old rows before allocating the new ones
      pair_info_ = Kokkos::View<int*, mem>();
      try {
        neighbors_ =
            Kokkos::View<int*, mem>(Kokkos::view_alloc("cntdem::nlist::neighbors", Kokkos::WithoutInitializing), want);
      } catch (const std::exception& e) {
        throw std::runtime_error("neighbour list: cannot allocate " + std::to_string(total) + " pairs (" +
                                 std::to_string(want * sizeof(int) / 1e9) + " GB; " + std::to_string(n) +
                                 " elements, " + std::to_string(static_cast<double>(total) / n) +
                                 " per element within cutoff + skin): the configuration is too dense for this "
                                 "device's memory (lower vdw.skin or the element count). " +
                                 e.what());
      }
    }
    auto nb = neighbors_;
    const auto ww = row_walker<Writer>(s);
    Kokkos::parallel_for(
        "cntdem::nlist::fill_rows", policy(0, n), KOKKOS_LAMBDA(const int i) {
          Writer w{nb.data() + offsets(i)};
          ww(i, w);
          // sorted by id: the vdW pair rule needs runs of one chain contiguous,
          // and sorted rows make the result independent of thread scheduling
          sort_row(nb.data() + offsets(i), w.count);
        });
    if (p_.pair_info) build_pair_info(s);
  }

  // NeighborPairInfo of every entry: run continuation from the sorted row, the reverse
  // position by binary search in the (sorted) row of the neighbour.
  void build_pair_info(const S& s) {
    if (pair_info_.extent(0) != neighbors_.extent(0))
      pair_info_ = Kokkos::View<int*, mem>(Kokkos::view_alloc("cntdem::nlist::pair_info", Kokkos::WithoutInitializing),
                                           neighbors_.extent(0));
    auto info = pair_info_, nb = neighbors_;
    auto offsets = offsets_;
    auto prev = s.chain_prev, next = s.chain_next;
    Kokkos::parallel_for(
        "cntdem::nlist::pair_info", policy(0, s.n), KOKKOS_LAMBDA(const int i) {
          const NeighborOffset row = offsets(i), end = offsets(i + 1);
          for (NeighborOffset k = row; k < end; ++k) {
            const int j = nb(k);
            // the row's first entry continues from its last where a closed loop's run wraps
            // round the ids (the seam of a tube closed through the box); see first_run_start()
            const int before = k > row ? nb(k - 1) : (end - row > 1 ? nb(end - 1) : -1);
            const bool cont = before >= 0 && (before == prev(j) || before == next(j));
            NeighborOffset lo = offsets(j), hi = offsets(j + 1);  // first entry >= i in [lo, hi)
            const NeighborOffset first = lo, last = hi;
            while (lo < hi) {
              const NeighborOffset mid = lo + (hi - lo) / 2;
              if (nb(mid) < i)
                lo = mid + 1;
              else
                hi = mid;
            }
            const int pos = lo < last && nb(lo) == i ? static_cast<int>(lo - first) : NeighborPairInfo::no_reverse();
            info(k) = NeighborPairInfo::make(pos, cont);
          }
        });
  }

 private:
  NeighborParams p_;
  double length_build_[3] = {0, 0, 0};
  typename S::Vec x_build_;
  MotionWatch<ExecSpace> watch_;  // reference: x_build_'s handle (set in the constructor)
  Kokkos::View<int*, mem> cell_of_, sorted_, cell_start_, cell_fill_;
  Kokkos::View<CellCandidate*, mem> candidate_;  // per cell-order slot, the candidate's copy
  Kokkos::View<NeighborOffset*, mem> offsets_;
  Kokkos::View<int*, mem> row_count_, neighbors_, pair_info_;
  int ncell_[3] = {1, 1, 1};
  long builds_ = 0;
  long total_ = 0;
  bool stale_ = false;  // invalidate(): rebuild at the next check
};

}  // namespace cntdem
