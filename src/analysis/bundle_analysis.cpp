#include "analysis/bundle_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

namespace cntdem {

namespace {

std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

struct UnionFind {
  std::vector<int> parent, size;
  explicit UnionFind(int n) : parent(n), size(n, 1) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int a) {
    int r = a;
    while (parent[r] != r) r = parent[r];
    while (parent[a] != r) {  // path compression
      const int next = parent[a];
      parent[a] = r;
      a = next;
    }
    return r;
  }
  void unite(int a, int b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (size[a] < size[b]) std::swap(a, b);
    parent[b] = a;
    size[a] += size[b];
  }
};

void check_input(const std::vector<double>& x, const std::vector<int>& tube, int n_tubes, const BundleBox& box,
                 const BundleParams& p) {
  if (x.size() != 3 * tube.size())
    throw std::invalid_argument("find_bundles: " + std::to_string(x.size()) + " coordinates for " +
                                std::to_string(tube.size()) + " elements (need 3 each)");
  if (n_tubes < 0) throw std::invalid_argument("find_bundles: negative n_tubes");
  for (std::size_t i = 0; i < tube.size(); ++i)
    if (tube[i] < 0 || tube[i] >= n_tubes)
      throw std::invalid_argument("find_bundles: element " + std::to_string(i) + " has tube id " +
                                  std::to_string(tube[i]) + ", outside [0, " + std::to_string(n_tubes) + ")");
  for (std::size_t k = 0; k < x.size(); ++k)
    if (!std::isfinite(x[k]))
      throw std::invalid_argument("find_bundles: element " + std::to_string(k / 3) + " has a non-finite position");
  if (!(p.contact_distance > 0) || !std::isfinite(p.contact_distance))
    throw std::invalid_argument("find_bundles: contact_distance must be positive and finite, got " +
                                std::to_string(p.contact_distance));
  if (!(p.min_fraction > 0 && p.min_fraction <= 1))
    throw std::invalid_argument("find_bundles: min_fraction must be in (0, 1], got " + std::to_string(p.min_fraction));
  for (int a = 0; a < 3; ++a) {
    if (!box.periodic[a]) continue;
    if (!std::isfinite(box.lo[a]) || !(box.length[a] > 0) || !std::isfinite(box.length[a]))
      throw std::invalid_argument("find_bundles: periodic axis " + std::to_string(a) +
                                  " needs a finite lo and a positive finite length");
    if (box.length[a] < 2 * p.contact_distance)
      throw std::invalid_argument("find_bundles: periodic length " + std::to_string(box.length[a]) + " along axis " +
                                  std::to_string(a) + " is below 2 * contact_distance = " +
                                  std::to_string(2 * p.contact_distance) + " (minimum image would be ambiguous)");
  }
}

}  // namespace

BundleStats find_bundles(const std::vector<double>& x, const std::vector<int>& tube, int n_tubes, const BundleBox& box,
                         const BundleParams& p) {
  check_input(x, tube, n_tubes, box, p);
  const std::size_t n = tube.size();
  const double d = p.contact_distance, d2 = d * d;

  // --- cell geometry per axis: origin, edge >= d, count ---------------------
  // The edge never grows beyond ~d (a far outlier must not merge the dense
  // part into a few cells); cell coordinates are 64-bit and, when the grid
  // would be much larger than n, hashed. The edge carries a margin, relative
  // and growing with the span, so that rounding in (x - origin) / edge never
  // puts two elements closer than d two cells apart.
  constexpr double eps = std::numeric_limits<double>::epsilon();
  constexpr double max_cell = 4e18;  // below 2^62: coordinates stay exact in int64
  std::array<double, 3> origin{}, edge{}, L{}, half{};
  std::array<std::int64_t, 3> count{};
  for (int a = 0; a < 3; ++a) {
    if (box.periodic[a]) {
      origin[a] = box.lo[a];
      L[a] = box.length[a];
      half[a] = 0.5 * L[a];
      const double edge_min = d * (1 + 1e-9) + 8 * eps * L[a];
      count[a] = static_cast<std::int64_t>(std::clamp(std::floor(L[a] / edge_min), 1.0, max_cell));
      while (count[a] > 1 && L[a] / static_cast<double>(count[a]) < edge_min) --count[a];
      edge[a] = L[a] / static_cast<double>(count[a]);
    } else {
      double lo = std::numeric_limits<double>::max(), hi = std::numeric_limits<double>::lowest();
      for (std::size_t i = 0; i < n; ++i) lo = std::min(lo, x[3 * i + a]), hi = std::max(hi, x[3 * i + a]);
      if (n == 0) lo = hi = 0;
      origin[a] = lo;
      edge[a] = d * (1 + 1e-9) + 8 * eps * (hi - lo);
      count[a] = static_cast<std::int64_t>(std::min(std::floor((hi - lo) / edge[a]), max_cell)) + 1;
    }
  }

  // Dense grid when it is not much larger than the element count, else the
  // cells are hashed into ~2n buckets: collisions only add candidates that the
  // distance test rejects, so the result is the same.
  const double n_cells = static_cast<double>(count[0]) * static_cast<double>(count[1]) * static_cast<double>(count[2]);
  const std::size_t dense_cap = std::max<std::size_t>(2 * n, 64);
  const bool dense = n_cells <= static_cast<double>(dense_cap);
  const std::size_t n_buckets = dense ? static_cast<std::size_t>(n_cells) : dense_cap;
  auto bucket_of = [&](std::int64_t cx, std::int64_t cy, std::int64_t cz) -> std::size_t {
    if (dense) return static_cast<std::size_t>((cx * count[1] + cy) * count[2] + cz);
    const std::uint64_t h =
        splitmix64(splitmix64(splitmix64(static_cast<std::uint64_t>(cx)) ^ static_cast<std::uint64_t>(cy)) ^
                   static_cast<std::uint64_t>(cz));
    return static_cast<std::size_t>(h % n_buckets);
  };

  // Position of element i as used for distances: folded into [0, L) (from lo)
  // along periodic axes, raw along open ones (no precision lost to a far
  // origin); the cell of such a position. The clamp is monotone, so elements
  // closer than d stay at most one cell apart.
  auto place = [&](std::size_t i, double* v) {
    for (int a = 0; a < 3; ++a) {
      v[a] = x[3 * i + a];
      if (!box.periodic[a]) continue;
      v[a] -= origin[a];
      v[a] -= L[a] * std::floor(v[a] / L[a]);
      if (v[a] >= L[a] || v[a] < 0) v[a] = 0;  // rounding at the upper edge: it is the lower one
    }
  };
  auto cell_of = [&](const double* v, std::int64_t* c) {
    for (int a = 0; a < 3; ++a) {
      const double rel = box.periodic[a] ? v[a] : v[a] - origin[a];
      c[a] = static_cast<std::int64_t>(std::clamp(std::floor(rel / edge[a]), 0.0, static_cast<double>(count[a] - 1)));
    }
  };

  // Counting sort of the elements by bucket (stable): the contact search runs
  // in this order so that neighbouring cells stay in cache whatever the order
  // of the input, on sorted copies of the positions and tube ids.
  std::vector<std::size_t> bucket_start(n_buckets + 1, 0), elem_bucket(n);
  for (std::size_t i = 0; i < n; ++i) {
    double v[3];
    std::int64_t c[3];
    place(i, v);
    cell_of(v, c);
    elem_bucket[i] = bucket_of(c[0], c[1], c[2]);
    ++bucket_start[elem_bucket[i] + 1];
  }
  for (std::size_t b = 0; b < n_buckets; ++b) bucket_start[b + 1] += bucket_start[b];
  std::vector<double> rs(3 * n);
  std::vector<int> tube_s(n);
  {
    std::vector<std::size_t> fill(bucket_start.begin(), bucket_start.end() - 1);
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t k = fill[elem_bucket[i]]++;
      place(i, &rs[3 * k]);
      tube_s[k] = tube[i];
    }
  }
  std::vector<std::size_t>().swap(elem_bucket);

  // --- per element (sorted order): the distinct other tubes it touches -------
  // seen[u] == k marks that element k has already found tube u.
  std::vector<std::size_t> contact_start(n + 1, 0);
  std::vector<int> contact_tube;
  contact_tube.reserve(8 * n);  // ~6 per element in a packed bundle
  std::vector<std::size_t> seen(n_tubes, std::numeric_limits<std::size_t>::max());
  std::vector<std::size_t> buckets;
  buckets.reserve(27);
  std::int64_t prev[3] = {-1, -1, -1};
  for (std::size_t k = 0; k < n; ++k) {
    // neighbour cells per axis: wrapped along periodic axes (all of them when
    // there are at most 3), clipped along open ones; reused within a cell
    std::int64_t cur[3];
    cell_of(&rs[3 * k], cur);
    if (!std::equal(cur, cur + 3, prev)) {
      std::copy(cur, cur + 3, prev);
      std::array<std::array<std::int64_t, 3>, 3> nb{};
      std::array<int, 3> nn{};
      for (int a = 0; a < 3; ++a) {
        const std::int64_t c = cur[a], m = count[a];
        if (box.periodic[a] && m <= 3) {
          for (std::int64_t o = 0; o < m; ++o) nb[a][nn[a]++] = o;
        } else if (box.periodic[a]) {
          nb[a] = {(c + m - 1) % m, c, (c + 1) % m};
          nn[a] = 3;
        } else {
          for (std::int64_t o = c - 1; o <= c + 1; ++o)
            if (o >= 0 && o < m) nb[a][nn[a]++] = o;
        }
      }
      buckets.clear();
      for (int ix = 0; ix < nn[0]; ++ix)
        for (int iy = 0; iy < nn[1]; ++iy)
          for (int iz = 0; iz < nn[2]; ++iz) buckets.push_back(bucket_of(nb[0][ix], nb[1][iy], nb[2][iz]));
      if (!dense) {  // distinct cells may share a bucket: scan it once
        std::sort(buckets.begin(), buckets.end());
        buckets.erase(std::unique(buckets.begin(), buckets.end()), buckets.end());
      }
    }
    const int t = tube_s[k];
    const double xi = rs[3 * k], yi = rs[3 * k + 1], zi = rs[3 * k + 2];
    for (const std::size_t b : buckets)
      for (std::size_t j = bucket_start[b]; j < bucket_start[b + 1]; ++j) {
        const int u = tube_s[j];
        if (u == t || seen[u] == k) continue;
        double dx = rs[3 * j] - xi, dy = rs[3 * j + 1] - yi, dz = rs[3 * j + 2] - zi;
        // folded coordinates differ by less than L: one wrap is the minimum image
        if (box.periodic[0]) dx = dx > half[0] ? dx - L[0] : dx < -half[0] ? dx + L[0] : dx;
        if (box.periodic[1]) dy = dy > half[1] ? dy - L[1] : dy < -half[1] ? dy + L[1] : dy;
        if (box.periodic[2]) dz = dz > half[2] ? dz - L[2] : dz < -half[2] ? dz + L[2] : dz;
        if (dx * dx + dy * dy + dz * dz >= d2) continue;
        seen[u] = k;
        contact_tube.push_back(u);
      }
    contact_start[k + 1] = contact_tube.size();
  }

  // --- per ordered tube pair (t, u): elements of t with a contact in u -------
  // Elements grouped by tube (counting sort) so that one tube's counts
  // accumulate in an array indexed by the other tube. Only the pairs passing
  // the fraction test from either side are kept, as (lower, higher) keys;
  // sorting them makes the edge list independent of any scan order.
  std::vector<std::size_t> tube_start(n_tubes + 1, 0), by_tube(n);
  for (std::size_t k = 0; k < n; ++k) ++tube_start[tube_s[k] + 1];
  for (int t = 0; t < n_tubes; ++t) tube_start[t + 1] += tube_start[t];
  {
    std::vector<std::size_t> fill(tube_start.begin(), tube_start.end() - 1);
    for (std::size_t k = 0; k < n; ++k) by_tube[fill[tube_s[k]]++] = k;
  }
  // Inclusive threshold with a relative slack: min_fraction is rarely exact in
  // binary (0.55 * 100 = 55.00000000000001), and 55 of 100 is meant to pass.
  std::vector<std::uint64_t> edges;
  std::vector<std::size_t> cnt(n_tubes, 0);
  std::vector<int> touched;
  for (int t = 0; t < n_tubes; ++t) {
    touched.clear();
    for (std::size_t q = tube_start[t]; q < tube_start[t + 1]; ++q) {
      const std::size_t k = by_tube[q];
      for (std::size_t c = contact_start[k]; c < contact_start[k + 1]; ++c)
        if (cnt[contact_tube[c]]++ == 0) touched.push_back(contact_tube[c]);
    }
    const double need = p.min_fraction * static_cast<double>(tube_start[t + 1] - tube_start[t]) * (1 - 1e-12);
    for (const int u : touched) {
      if (static_cast<double>(cnt[u]) >= need)
        edges.push_back(static_cast<std::uint64_t>(std::min(t, u)) << 32 | static_cast<std::uint32_t>(std::max(t, u)));
      cnt[u] = 0;
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());  // passed from both sides

  // --- components ------------------------------------------------------------
  BundleStats s;
  s.contact_pairs = static_cast<long>(edges.size());
  UnionFind uf(n_tubes);
  for (const std::uint64_t e : edges) uf.unite(static_cast<int>(e >> 32), static_cast<int>(e & 0xffffffffu));

  // --- statistics ------------------------------------------------------------
  s.bundle_of_tube.assign(n_tubes, -1);
  std::vector<int> id_of_root(n_tubes, -1);
  long in_bundles = 0;
  for (int t = 0; t < n_tubes; ++t) {  // ascending t: ids ordered by lowest tube id
    const int root = uf.find(t), size = uf.size[root];
    s.largest = std::max(s.largest, size);
    if (size < 2) continue;
    if (id_of_root[root] < 0) id_of_root[root] = s.bundles++;
    s.bundle_of_tube[t] = id_of_root[root];
    ++in_bundles;
  }
  s.size_histogram.assign(s.largest + 1, 0);
  for (int t = 0; t < n_tubes; ++t)
    if (uf.find(t) == t) ++s.size_histogram[uf.size[t]];
  s.mean_tubes_per_bundle = s.bundles ? static_cast<double>(in_bundles) / s.bundles : 0.0;
  s.fraction_in_bundles = n_tubes ? static_cast<double>(in_bundles) / n_tubes : 0.0;
  return s;
}

}  // namespace cntdem
