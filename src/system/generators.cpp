// Seeded generators of large systems of straight tubes, for scenes with a
// [generator] section (configs/film.toml, bundle.toml, agglomerate.toml).
// Each scales with one number, generator.elements, at fixed density: the
// generator picks the tube count and the box. Work and memory are O(N):
// overlaps are rejected through a uniform grid, never pair by pair.
//
//   film        x, y periodic; `layers` layers spaced L0 (the Eq. (1)
//               equilibrium centre distance) in z; in each layer tubes of
//               random in-plane direction and position, placed one by one
//               (random sequential adsorption) and rejected when an element
//               comes closer than L0 to an element of another tube of the
//               same layer. Tubes of different layers cross (the physics of a
//               film), at centre distance >= L0.
//   bundle      x, y, z periodic: the interior of an infinite bundle, tubes
//               along z on a hexagonal lattice of spacing L0; each lattice
//               column holds one tube, its ends L0 from its own periodic
//               image, shifted along z by a random offset (staggered ends).
//               Every element has 18 neighbouring tubes within the cutoff:
//               the worst case for vdW neighbour counts.
//   agglomerate open box: tube centres uniform in a sphere, isotropic random
//               directions, rejected when an element comes closer than L0 to
//               an element of another tube; the sphere's volume makes the
//               tube volume (pi r^2 T per element) `volume_fraction` of it.
//
// Random numbers: std::mt19937_64 (its sequence is fixed by the standard)
// turned into doubles by hand, so a seed gives the same system everywhere.
#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <random>
#include <sstream>
#include <stdexcept>

#include "system/host_system.hpp"

namespace cntdem {
namespace {

struct Random {
  explicit Random(unsigned long long seed) : engine(seed) {}
  double uniform() { return static_cast<double>(engine() >> 11) * 0x1.0p-53; }  // [0, 1)
  std::mt19937_64 engine;
};

// Writes straight tubes into a host system sized for them up front, folding
// positions into the box along its periodic directions.
class TubeWriter {
 public:
  TubeWriter(HostSystem& s, const TubeParams& p, long elements, long tubes) : s_(s), p_(p) {
    const auto n = static_cast<std::size_t>(elements), nb = static_cast<std::size_t>(elements - tubes);
    s_.types = {p};
    s_.x.resize(3 * n);
    s_.q.resize(4 * n);
    s_.v.assign(3 * n, 0.0);
    s_.omega.assign(3 * n, 0.0);
    s_.mass.assign(n, p.mass);
    s_.inertia.assign(n, p.inertia);
    s_.radius.assign(n, p.radius);
    s_.tube_radius.assign(n, p.tube_radius);
    s_.tube.resize(n);
    s_.index.resize(n);
    s_.bonds.resize(nb);
    s_.bond_tube.resize(nb);
    s_.tubes.reserve(static_cast<std::size_t>(tubes));
  }

  // Element e of a tube of `count` centred at c along unit d.
  static Eigen::Vector3d element(const Eigen::Vector3d& c, const Eigen::Vector3d& d, int e, int count, double T) {
    return c + d * ((e - 0.5 * (count - 1)) * T);
  }

  void add(const Eigen::Vector3d& center, const Eigen::Vector3d& dir, int count) {
    const int k = static_cast<int>(s_.tubes.size());
    const Eigen::Quaterniond frame = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitX(), dir);
    TubeLayout lay;
    lay.name = "t" + std::to_string(k);
    lay.first = s_.n;
    lay.count = count;
    lay.type = 0;
    const Eigen::Vector3d cw = fold(center);
    lay.center = {cw[0], cw[1], cw[2]};
    lay.direction = {dir[0], dir[1], dir[2]};
    lay.frame = {frame.w(), frame.x(), frame.y(), frame.z()};
    s_.tubes.push_back(lay);
    for (int e = 0; e < count; ++e) {
      const std::size_t i = static_cast<std::size_t>(s_.n);
      const Eigen::Vector3d x = fold(element(center, dir, e, count, p_.spacing));
      for (int c = 0; c < 3; ++c) s_.x[3 * i + c] = x[c];
      s_.q[4 * i + 0] = frame.w();
      s_.q[4 * i + 1] = frame.x();
      s_.q[4 * i + 2] = frame.y();
      s_.q[4 * i + 3] = frame.z();
      s_.tube[i] = k;
      s_.index[i] = e;
      if (e > 0) {
        s_.bonds[bonds_] = {s_.n - 1, s_.n};
        s_.bond_tube[bonds_++] = k;
      }
      ++s_.n;
    }
  }

  // Every slot written: the counts the writer was sized for were made.
  void finish() const {
    if (static_cast<std::size_t>(s_.n) != s_.tube.size() || bonds_ != s_.bonds.size())
      throw std::logic_error("generator wrote " + std::to_string(s_.n) + " of " + std::to_string(s_.tube.size()) +
                             " elements");
  }

  Eigen::Vector3d fold(Eigen::Vector3d x) const {
    for (int c = 0; c < 3; ++c)
      if (s_.box.periodic[c]) {
        const double L = s_.box.hi[c] - s_.box.lo[c];
        x[c] -= L * std::floor((x[c] - s_.box.lo[c]) / L);
        if (x[c] >= s_.box.hi[c]) x[c] = s_.box.lo[c];  // round-off at the upper face
      }
    return x;
  }

 private:
  HostSystem& s_;
  const TubeParams& p_;
  std::size_t bonds_ = 0;
};

// A uniform grid of accepted element positions (linked lists per cell) that
// answers "is any element of another tube closer than d to this point?" in
// O(1). Periodic axes wrap; an axis with fewer than 3 cells is searched whole.
class ExclusionGrid {
 public:
  ExclusionGrid(const double lo[3], const double extent[3], const bool periodic[3], double min_cell, long max_cells,
                long capacity) {
    double h = min_cell;
    for (;;) {
      long total = 1;
      for (int c = 0; c < 3; ++c) {
        n_[c] = std::max(1, static_cast<int>(std::floor(extent[c] / h)));
        total *= n_[c];
      }
      if (total <= max_cells) break;
      h *= 1.25;
    }
    for (int c = 0; c < 3; ++c) {
      lo_[c] = lo[c];
      len_[c] = extent[c];
      periodic_[c] = periodic[c];
      inv_[c] = n_[c] / extent[c];
    }
    head_.assign(static_cast<std::size_t>(n_[0]) * n_[1] * n_[2], -1);
    next_.reserve(static_cast<std::size_t>(capacity));
    x_.reserve(3 * static_cast<std::size_t>(capacity));
    owner_.reserve(static_cast<std::size_t>(capacity));
  }

  void clear() {
    std::fill(head_.begin(), head_.end(), -1);
    next_.clear();
    x_.clear();
    owner_.clear();
  }

  bool conflicts(const Eigen::Vector3d& p, int owner, double d) const {
    int cell[3];
    locate(p, cell);
    int first[3], count[3];
    for (int c = 0; c < 3; ++c) {
      if (periodic_[c] && n_[c] < 3) {
        first[c] = 0;
        count[c] = n_[c];
      } else if (periodic_[c]) {
        first[c] = cell[c] - 1;
        count[c] = 3;
      } else {
        first[c] = std::max(0, cell[c] - 1);
        count[c] = std::min(n_[c] - 1, cell[c] + 1) - first[c] + 1;
      }
    }
    const double d2 = d * d;
    for (int a = 0; a < count[0]; ++a)
      for (int b = 0; b < count[1]; ++b)
        for (int e = 0; e < count[2]; ++e) {
          const int i0 = wrap(first[0] + a, n_[0]), i1 = wrap(first[1] + b, n_[1]), i2 = wrap(first[2] + e, n_[2]);
          for (int k = head_[(static_cast<std::size_t>(i0) * n_[1] + i1) * n_[2] + i2]; k >= 0; k = next_[k]) {
            if (owner_[k] == owner) continue;
            double r2 = 0;
            for (int c = 0; c < 3; ++c) {
              double dx = x_[3 * k + c] - p[c];
              if (periodic_[c]) dx -= len_[c] * std::floor(dx / len_[c] + 0.5);
              r2 += dx * dx;
            }
            if (r2 < d2) return true;
          }
        }
    return false;
  }

  void insert(const Eigen::Vector3d& p, int owner) {
    int cell[3];
    locate(p, cell);
    const std::size_t c = (static_cast<std::size_t>(cell[0]) * n_[1] + cell[1]) * n_[2] + cell[2];
    const int k = static_cast<int>(owner_.size());
    for (int c = 0; c < 3; ++c) x_.push_back(p[c]);
    owner_.push_back(owner);
    next_.push_back(head_[c]);
    head_[c] = k;
  }

 private:
  static int wrap(int a, int n) { return a < 0 ? a + n : (a >= n ? a - n : a); }
  void locate(const Eigen::Vector3d& p, int cell[3]) const {
    for (int c = 0; c < 3; ++c) cell[c] = std::min(n_[c] - 1, std::max(0, static_cast<int>((p[c] - lo_[c]) * inv_[c])));
  }

  int n_[3];
  double lo_[3], len_[3], inv_[3];
  bool periodic_[3];
  std::vector<int> head_, next_, owner_;
  std::vector<double> x_;
};

[[noreturn]] void fail(const Scene& sc, const std::string& key, const std::string& what) {
  throw SceneError(sc.source, "generator." + key, what);
}

std::string fmt(double v, int digits = 4) {
  std::ostringstream o;
  o.precision(digits);
  o << v;
  return o.str();
}

// The shortest periodic edge the run will accept (see run/box_setup.hpp).
double min_periodic_edge(const Scene& sc, const TubeParams& p) {
  const double bonds = 4.0 * p.spacing;
  return sc.has("vdw") ? std::max(bonds, 2.0 * (p.cutoff + sc.vdw.skin)) : bonds;
}

constexpr long kMaxAttempts = 100000;  // per tube, before the density is declared unreachable

// The order in which a candidate tube's elements are tested: every 8th, then
// the ones between (every 4th, 2nd, then the rest). A conflict spans several
// consecutive elements (the exclusion distance L0 is ~5 bond lengths), so the
// coarse pass finds most of them after a few tests.
std::vector<int> coarse_to_fine(int n) {
  std::vector<int> order;
  std::vector<char> taken(n, 0);
  for (int stride = 8; stride >= 1; stride /= 2)
    for (int e = 0; e < n; e += stride)
      if (!taken[e]) {
        taken[e] = 1;
        order.push_back(e);
      }
  return order;
}

void generate_film(const Scene& sc, const TubeParams& p, HostSystem& s) {
  const GeneratorSpec& g = sc.generator;
  const int nt = g.tube_elements, layers = g.layers;
  const double T = p.spacing, L0 = p.L0;
  // the tube count nearest the target, spread over the layers (the first
  // `extra` layers hold one tube more)
  const long tubes = std::lround(static_cast<double>(g.elements) / nt);
  const long per_layer = tubes / layers, extra = tubes % layers;
  if (per_layer < 1)
    fail(sc, "elements",
         std::to_string(g.elements) + " elements make " + std::to_string(tubes) + " tubes of " + std::to_string(nt) +
             ", fewer than generator.layers = " + std::to_string(layers));
  // each tube covers a strip of width L0 and length nt T
  const double side = std::sqrt(static_cast<double>(tubes) / layers * nt * T * L0 / g.coverage);
  const double length = (nt - 1) * T;
  // a tube and its own periodic image stay L0 apart when side >= length + L0
  const double need = std::max(length + L0, min_periodic_edge(sc, p));
  if (side < need)
    fail(sc, "elements",
         std::to_string(g.elements) + " elements give a film box side of " + fmt(side) + " A, below the " + fmt(need) +
             " A needed (tube length + L0, and 2 (cutoff + skin) for vdW); "
             "raise generator.elements or lower generator.layers or generator.tube_elements");
  s.box.given = true;
  s.box.lo = {0, 0, -0.5 * layers * L0};
  s.box.hi = {side, side, 0.5 * layers * L0};
  s.box.periodic = {true, true, false};

  TubeWriter out(s, p, tubes * nt, tubes);
  Random rng(g.seed);
  const double lo[3] = {0, 0, 0}, extent[3] = {side, side, 1};
  const bool periodic[3] = {true, true, false};
  ExclusionGrid grid(lo, extent, periodic, L0, 2 * (per_layer + 1) * nt + 64, (per_layer + 1) * nt);
  long attempts = 0;
  std::vector<Eigen::Vector3d> candidate(nt);
  const std::vector<int> order = coarse_to_fine(nt);
  for (int layer = 0; layer < layers; ++layer) {
    const double z = (layer - 0.5 * (layers - 1)) * L0;
    grid.clear();
    for (long t = 0; t < per_layer + (layer < extra ? 1 : 0); ++t) {
      const int id = static_cast<int>(s.tubes.size());
      for (long attempt = 0;; ++attempt) {
        if (attempt == kMaxAttempts)
          fail(sc, "coverage",
               "could not place tube " + std::to_string(t + 1) + " of layer " + std::to_string(layer) + " in " +
                   std::to_string(kMaxAttempts) + " tries: coverage " + fmt(g.coverage) +
                   " is too close to jamming for tubes of " + std::to_string(nt) +
                   " elements; lower generator.coverage");
        ++attempts;
        const Eigen::Vector3d c(rng.uniform() * side, rng.uniform() * side, 0.0);
        const double phi = rng.uniform() * M_PI;
        const Eigen::Vector3d d(std::cos(phi), std::sin(phi), 0.0);
        bool ok = true;
        for (int k = 0; k < nt && ok; ++k) {
          const int e = order[k];
          candidate[e] = out.fold(TubeWriter::element(c, d, e, nt, T));
          ok = !grid.conflicts(candidate[e], id, L0);
        }
        if (!ok) continue;
        for (int e = 0; e < nt; ++e) grid.insert(candidate[e], id);
        out.add(Eigen::Vector3d(c[0], c[1], z), d, nt);
        break;
      }
    }
  }
  out.finish();
  s.generated.notes = std::to_string(layers) + " layers of " + std::to_string(per_layer) +
                      (extra ? "-" + std::to_string(per_layer + 1) : std::string()) + " tubes, side " + fmt(side, 6) +
                      " A, layer spacing L0 = " + fmt(L0, 6) + " A, coverage " + fmt(g.coverage) + ", " +
                      fmt(static_cast<double>(attempts) / tubes) + " placement tries per tube";
}

void generate_bundle(const Scene& sc, const TubeParams& p, HostSystem& s) {
  const GeneratorSpec& g = sc.generator;
  const int nt = g.tube_elements;
  const double T = p.spacing, a = p.L0, row = a * std::sqrt(3.0) / 2.0;
  const double edge = min_periodic_edge(sc, p);
  const double Lz = (nt - 1) * T + a;  // a tube's end is L0 from its own image's start
  if (Lz <= edge)
    fail(sc, "tube_elements",
         std::to_string(nt) + " elements per tube give a periodic z edge of " + fmt(Lz) + " A; it must exceed " +
             fmt(edge) + " A (2 (cutoff + skin) for vdW): raise generator.tube_elements");
  const long columns = std::max(1L, std::lround(static_cast<double>(g.elements) / nt));
  // nx columns per row, ny rows (even, for the staggered rows to tile):
  // the count nearest the target, then the squarest cross-section
  const int nx_min = static_cast<int>(std::floor(edge / a)) + 1;
  const int ny_min = 2 * (static_cast<int>(std::floor(edge / (2 * row))) + 1);
  long best_err = -1;
  double best_aspect = 0;
  int nx = 0, ny = 0;
  for (int y = ny_min; static_cast<long>(y) * nx_min <= 2 * columns; y += 2) {
    const int x = std::max(nx_min, static_cast<int>(std::lround(static_cast<double>(columns) / y)));
    const double aspect = std::fabs(std::log((x * a) / (y * row)));
    if (aspect > std::log(2.0)) continue;  // within 1:2 and 2:1
    const long err = std::labs(static_cast<long>(x) * y - columns);
    if (best_err < 0 || err < best_err || (err == best_err && aspect < best_aspect)) {
      best_err = err;
      best_aspect = aspect;
      nx = x;
      ny = y;
    }
  }
  if (best_err < 0)
    fail(sc, "elements",
         std::to_string(g.elements) + " elements make " + std::to_string(columns) +
             " tube columns; the periodic cross-section needs at least " + std::to_string(nx_min) + " x " +
             std::to_string(ny_min) + " (edges above " + fmt(edge) +
             " A): raise generator.elements or lower generator.tube_elements");
  const double Lx = nx * a, Ly = ny * row;
  s.box.given = true;
  s.box.lo = {0, 0, 0};
  s.box.hi = {Lx, Ly, Lz};
  s.box.periodic = {true, true, true};
  TubeWriter out(s, p, static_cast<long>(nx) * ny * nt, static_cast<long>(nx) * ny);
  Random rng(g.seed);
  const Eigen::Vector3d d = Eigen::Vector3d::UnitZ();
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const Eigen::Vector3d c((i + 0.5 * (j % 2) + 0.25) * a, (j + 0.5) * row, rng.uniform() * Lz);
      out.add(c, d, nt);
    }
  out.finish();
  s.generated.notes = std::to_string(nx) + " x " + std::to_string(ny) + " hexagonal columns at L0 = " + fmt(a, 6) +
                      " A, box " + fmt(Lx, 6) + " x " + fmt(Ly, 6) + " x " + fmt(Lz, 6) + " A, ends staggered";
}

void generate_agglomerate(const Scene& sc, const TubeParams& p, HostSystem& s) {
  const GeneratorSpec& g = sc.generator;
  const int nt = g.tube_elements;
  const double T = p.spacing, L0 = p.L0, length = (nt - 1) * T;
  const long tubes = std::max(1L, std::lround(static_cast<double>(g.elements) / nt));
  const double volume = tubes * nt * M_PI * p.tube_radius * p.tube_radius * T / g.volume_fraction;
  const double R = std::cbrt(3.0 * volume / (4.0 * M_PI));
  const double half = R + 0.5 * length + L0;  // every element lies inside the cube [-half, half]^3
  s.box.given = true;
  s.box.lo = {-half, -half, -half};
  s.box.hi = {half, half, half};
  s.box.periodic = {false, false, false};
  TubeWriter out(s, p, tubes * nt, tubes);
  Random rng(g.seed);
  const double lo[3] = {-half, -half, -half}, extent[3] = {2 * half, 2 * half, 2 * half};
  const bool periodic[3] = {false, false, false};
  ExclusionGrid grid(lo, extent, periodic, L0, 2 * tubes * nt + 64, tubes * nt);
  std::vector<Eigen::Vector3d> candidate(nt);
  const std::vector<int> order = coarse_to_fine(nt);
  long attempts = 0;
  for (long t = 0; t < tubes; ++t) {
    const int id = static_cast<int>(t);
    for (long attempt = 0;; ++attempt) {
      if (attempt == kMaxAttempts)
        fail(sc, "volume_fraction",
             "could not place tube " + std::to_string(t + 1) + " in " + std::to_string(kMaxAttempts) +
                 " tries: volume fraction " + fmt(g.volume_fraction) + " is too dense for tubes of " +
                 std::to_string(nt) + " elements; lower it");
      ++attempts;
      Eigen::Vector3d c;
      do {
        c = Eigen::Vector3d(2 * rng.uniform() - 1, 2 * rng.uniform() - 1, 2 * rng.uniform() - 1);
      } while (c.squaredNorm() > 1.0);
      c *= R;
      const double cz = 2 * rng.uniform() - 1, phi = 2 * M_PI * rng.uniform(), sz = std::sqrt(1 - cz * cz);
      const Eigen::Vector3d d(sz * std::cos(phi), sz * std::sin(phi), cz);
      bool ok = true;
      for (int k = 0; k < nt && ok; ++k) {
        const int e = order[k];
        candidate[e] = TubeWriter::element(c, d, e, nt, T);
        ok = !grid.conflicts(candidate[e], id, L0);
      }
      if (!ok) continue;
      for (int e = 0; e < nt; ++e) grid.insert(candidate[e], id);
      out.add(c, d, nt);
      break;
    }
  }
  out.finish();
  s.generated.notes = std::to_string(tubes) + " tubes in a sphere of radius " + fmt(R, 6) + " A, volume fraction " +
                      fmt(g.volume_fraction) + ", " + fmt(static_cast<double>(attempts) / tubes) +
                      " placement tries per tube";
}

}  // namespace

HostSystem generate_system(const Scene& sc) {
  const auto t0 = std::chrono::steady_clock::now();
  const GeneratorSpec& g = sc.generator;
  const TubeParams p = tube_params_for(g.tube);
  if (g.tube_elements > g.elements)
    fail(sc, "tube_elements",
         std::to_string(g.tube_elements) +
             " elements per tube exceed generator.elements = " + std::to_string(g.elements));
  HostSystem s;
  if (g.type == GeneratorType::Film)
    generate_film(sc, p, s);
  else if (g.type == GeneratorType::Bundle)
    generate_bundle(sc, p, s);
  else
    generate_agglomerate(sc, p, s);
  GeneratorReport& r = s.generated;
  r.type = name_of(g.type);
  r.requested = g.elements;
  r.elements = s.n;
  r.tubes = static_cast<long>(s.tubes.size());
  r.tube_elements = g.tube_elements;
  r.seed = g.seed;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return s;
}

}  // namespace cntdem
