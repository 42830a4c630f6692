#include "io/lammps_dump.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace cntdem::io {

namespace {
std::FILE* create_dump_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error(path + ": cannot create file: " + std::strerror(errno));
  return f;
}
}  // namespace

LammpsDump::LammpsDump(const std::string& path, const StaticData& data)
    : LammpsDump(create_dump_file(path), path, data) {}

LammpsDump::LammpsDump(std::FILE* file, const std::string& path, const StaticData& data)
    : path_(path),
      id_(data.id),
      tube_(data.tube),
      radius_(data.radius),
      lo_(data.box_lo),
      hi_(data.box_hi),
      periodic_(data.periodic),
      file_(file) {
  if (!file_) throw std::invalid_argument("LammpsDump: no stream for " + path);
  if (id_.size() != data.n || tube_.size() != data.n || radius_.size() != data.n)
    throw std::invalid_argument("LammpsDump: StaticData arrays do not have n entries");
}

void LammpsDump::frame_box(const double* x, std::array<double, 3>& lo, std::array<double, 3>& hi) const {
  lo = lo_;
  hi = hi_;
  if (periodic_[0] && periodic_[1] && periodic_[2]) return;
  std::array<double, 3> a{HUGE_VAL, HUGE_VAL, HUGE_VAL}, b{-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (std::size_t i = 0; i < id_.size(); ++i) {
    const double r = radius_[i];
    for (int k = 0; k < 3; ++k) {
      const double c = x[3 * i + k];
      if (!std::isfinite(c)) continue;
      a[k] = std::min(a[k], c - r);
      b[k] = std::max(b[k], c + r);
    }
  }
  for (int k = 0; k < 3; ++k)
    if (!periodic_[k] && a[k] <= b[k]) {
      lo[k] = a[k];
      hi[k] = b[k];
    }
}

void LammpsDump::write_frame(const Frame& f) {
  if (!f.position || !f.velocity || !f.orientation)
    throw std::invalid_argument("LammpsDump: Frame.position, velocity and orientation must be set");
  std::FILE* out = file_.get();
  std::array<double, 3> lo, hi;
  frame_box(f.position, lo, hi);
  if (f.box_length)  // a strained box: its periodic edges now
    for (int k = 0; k < 3; ++k)
      if (periodic_[k]) hi[k] = lo[k] + f.box_length[k];
  // pp: periodic; ss: shrink-wrapped, the bounding box of this frame (LAMMPS boundary flags)
  std::fprintf(out, "ITEM: TIMESTEP\n%ld\nITEM: NUMBER OF ATOMS\n%zu\nITEM: BOX BOUNDS %s %s %s\n", f.step, id_.size(),
               periodic_[0] ? "pp" : "ss", periodic_[1] ? "pp" : "ss", periodic_[2] ? "pp" : "ss");
  for (int k = 0; k < 3; ++k) std::fprintf(out, "%.17g %.17g\n", lo[k], hi[k]);
  std::fputs("ITEM: ATOMS id type mol x y z vx vy vz quatw quati quatj quatk radius\n", out);
  for (std::size_t i = 0; i < id_.size(); ++i) {
    const double* x = f.position + 3 * i;
    const double* v = f.velocity + 3 * i;
    const double* q = f.orientation + 4 * i;
    std::fprintf(out, "%ld %d %d %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g %.10g\n", id_[i] + 1,
                 tube_[i] + 1, tube_[i] + 1, x[0], x[1], x[2], v[0], v[1], v[2], q[0], q[1], q[2], q[3], radius_[i]);
  }
  if (std::fflush(out) != 0 || std::ferror(out))
    throw std::runtime_error(path_ + ": cannot write frame: " + std::strerror(errno));
}

}  // namespace cntdem::io
