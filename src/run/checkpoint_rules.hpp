#pragma once
// Value rules for the arrays a checkpoint restores. The Fletcher32 checksums
// and the content hash of a checkpoint catch accidental damage, not a file
// edited with its hash recomputed: that could hold a bond end past the last
// element (an out-of-bounds read on every step) or a NaN position (another
// run, without a word). So every array the state registry restores carries
// rules, checked on the host before anything is uploaded; the first entry that
// breaks one is reported with its dataset, index and value, e.g.
//   /views/bond.ends[17,1] = 5000 is not an element index (0 <= i < 1000)
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>

#include "io/checkpoint_file.hpp"

namespace cntdem {

// A number as the shortest text that reads back to the same value
// (nan and inf as such), so a message shows exactly what the file holds.
inline std::string exact_number_text(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// Where entry k (row-major) of a stored array is: "/views/NAME[i]" or "/views/NAME[i,j]".
inline std::string entry_path(const io::CheckpointArray& a, std::size_t k) {
  if (a.shape.size() == 2)
    return "/views/" + a.name + "[" + std::to_string(k / a.shape[1]) + "," + std::to_string(k % a.shape[1]) + "]";
  return "/views/" + a.name + "[" + std::to_string(k) + "]";
}

class ValueRule {
 public:
  // Every value finite.
  static ValueRule finite() { return ValueRule(Kind::Finite, "finite"); }
  // Every value finite and > 0.
  static ValueRule positive() { return ValueRule(Kind::Positive, "a positive finite number"); }
  // Integers in [lo, hi]; `what` names one, e.g. "a DOF mask" (and says the
  // value itself when lo == hi).
  static ValueRule integers_in(std::int64_t lo, std::int64_t hi, const std::string& what) {
    ValueRule r(Kind::IntegerRange,
                lo == hi ? what : what + " (" + std::to_string(lo) + " <= v <= " + std::to_string(hi) + ")");
    r.lo_ = lo;
    r.hi_ = hi;
    return r;
  }
  // Integers >= lo (counters).
  static ValueRule integers_from(std::int64_t lo, const std::string& what) {
    ValueRule r = integers_in(lo, std::numeric_limits<std::int64_t>::max(), what);
    r.what_ = what + " (v >= " + std::to_string(lo) + ")";
    return r;
  }
  // Integers in [0, count): indices into something of `count` entries.
  static ValueRule index_below(std::int64_t count, const std::string& what, char symbol = 'i') {
    ValueRule r = integers_in(0, count - 1, what);
    r.what_ = what + " (0 <= " + std::string(1, symbol) + " < " + std::to_string(count) + ")";
    return r;
  }
  // Each row (the last dimension) a finite vector of length 1 within
  // `tolerance`: orientations and bond normals, which live runs keep unit
  // (quaternions are renormalised every step).
  static ValueRule unit_rows(const std::string& what, double tolerance = 1e-6) {
    ValueRule r(Kind::UnitRows, what);
    r.tolerance_ = tolerance;
    return r;
  }
  // Equal to what this run built from its scene (integers exactly, reals to a
  // relative 1e-12): the static data a restart must share with its scene.
  static ValueRule as_built() { return ValueRule(Kind::AsBuilt, "what this scene builds"); }

  bool applies_to(bool is_integer) const {
    switch (kind_) {
      case Kind::Finite:
      case Kind::Positive:
      case Kind::UnitRows: return !is_integer;
      case Kind::IntegerRange: return is_integer;
      case Kind::AsBuilt: return true;
    }
    return false;
  }
  bool needs_built() const { return kind_ == Kind::AsBuilt; }
  const std::string& what() const { return what_; }

  // Empty when every entry of `a` keeps the rule; else the first that does
  // not, as "/views/NAME[i,j] = v is not WHAT". `built` is this run's own
  // copy of the array (as_built rules only; same shape and kind).
  std::string first_violation(const io::CheckpointArray& a, const io::CheckpointArray* built = nullptr) const {
    const std::size_t n = a.size();
    const std::size_t width = a.shape.size() == 2 ? a.shape[1] : 1;
    if (kind_ == Kind::UnitRows) {
      for (std::size_t row = 0; row * width < n; ++row) {
        double norm2 = 0;
        std::string values;
        for (std::size_t c = 0; c < width; ++c) {
          const double v = a.real[row * width + c];
          norm2 += v * v;
          values += (c ? ", " : "") + exact_number_text(v);
        }
        const double norm = std::sqrt(norm2);
        if (!(std::fabs(norm - 1.0) <= tolerance_))  // (a NaN fails too)
          return "/views/" + a.name + "[" + std::to_string(row) + "] = (" + values + ") is not " + what_ + " (norm " +
                 exact_number_text(norm) + ", must be 1 within " + exact_number_text(tolerance_) + ")";
      }
      return "";
    }
    for (std::size_t k = 0; k < n; ++k) {
      if (keeps(a, k, built)) continue;
      std::string msg = entry_path(a, k) + " = " + value_text(a, k) + " is not " + what_;
      if (kind_ == Kind::AsBuilt)
        msg += " (" + value_text(*built, k) + (a.is_integer ? "" : " to a relative 1e-12") +
               "): a restart needs the scene the checkpoint was written with";
      return msg;
    }
    return "";
  }

 private:
  enum class Kind { Finite, Positive, IntegerRange, UnitRows, AsBuilt };
  ValueRule(Kind k, std::string what) : kind_(k), what_(std::move(what)) {}

  bool keeps(const io::CheckpointArray& a, std::size_t k, const io::CheckpointArray* built) const {
    switch (kind_) {
      case Kind::Finite: return std::isfinite(a.real[k]);
      case Kind::Positive: return std::isfinite(a.real[k]) && a.real[k] > 0;
      case Kind::IntegerRange: return a.integer[k] >= lo_ && a.integer[k] <= hi_;
      case Kind::AsBuilt: {
        if (a.is_integer) return a.integer[k] == built->integer[k];
        const double x = a.real[k], y = built->real[k];
        return std::fabs(x - y) <= 1e-12 * std::max(std::fabs(x), std::fabs(y));  // (false for NaN)
      }
      case Kind::UnitRows: break;
    }
    return true;
  }
  static std::string value_text(const io::CheckpointArray& a, std::size_t k) {
    return a.is_integer ? std::to_string(a.integer[k]) : exact_number_text(a.real[k]);
  }

  Kind kind_;
  std::string what_;
  std::int64_t lo_ = 0, hi_ = 0;
  double tolerance_ = 0;
};

}  // namespace cntdem
