#pragma once
// The named Views that make up the full state of a simulation: element state,
// bond memory, the neighbour list's build positions, whatever each pipeline
// stage registers (ForceStage::checkpoint_views). A checkpoint is the list of
// these Views; restart uploads them back, refusing a file whose set of names
// or shapes differs (another build, formulation or scene), or whose values
// break the rules each View is registered with (run/checkpoint_rules.hpp).
//
// The registry also keeps two device-side copies for the NaN trap: a
// "pending" copy taken at the start of a checked step and a "good" one that a
// passed health check promotes it to. On failure, the good copy is what the
// failure checkpoint holds and where the diagnosis replay starts.
#include <Kokkos_Core.hpp>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "io/checkpoint_file.hpp"
#include "run/checkpoint_rules.hpp"

namespace cntdem {

template <class ExecSpace>
class StateRegistry {
 public:
  enum class Copy { Live, Pending, Good };

  // Registers a rank-1 or rank-2 View of doubles or integers under a unique
  // name (letters, digits, '.', '_'), with the rules its values must keep for
  // a checkpoint to be restored (at least one: there is no default). The View
  // is held by reference count: it must not be reallocated afterwards.
  template <class View>
  void add(const std::string& name, const View& view, std::vector<ValueRule> rules) {
    static_assert(View::rank == 1 || View::rank == 2, "state Views are rank 1 or 2");
    using T = typename View::non_const_value_type;
    static_assert(std::is_same<T, double>::value || std::is_integral<T>::value, "state Views hold doubles or integers");
    for (const auto& e : entries_)
      if (e.name == name) throw std::logic_error("StateRegistry: '" + name + "' registered twice");
    if (rules.empty()) throw std::logic_error("StateRegistry: '" + name + "' registered without a value rule");
    for (const auto& r : rules)
      if (!r.applies_to(std::is_integral<T>::value))
        throw std::logic_error("StateRegistry: the rule '" + r.what() + "' does not apply to the " +
                               (std::is_integral<T>::value ? "integer" : "real") + " View '" + name + "'");
    Entry e;
    e.name = name;
    e.shape = {view.extent(0)};
    if (View::rank == 2) e.shape.push_back(view.extent(1));
    e.is_integer = std::is_integral<T>::value;
    e.rules = std::move(rules);
    // the file holds int64: a value the View's type cannot hold would wrap
    static_assert(!std::is_integral<T>::value || std::is_signed<T>::value || sizeof(T) < 8,
                  "integer state Views must fit int64 (the file's type)");
    e.fits = [](std::int64_t v) {
      if constexpr (std::is_integral<T>::value)
        return v >= static_cast<std::int64_t>(std::numeric_limits<T>::min()) &&
               v <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
      else
        return true;
    };
    auto copies = std::make_shared<std::pair<View, View>>();  // pending, good
    auto pick = [view, copies](Copy c) -> const View& {
      return c == Copy::Live ? view : (c == Copy::Pending ? copies->first : copies->second);
    };
    e.allocate_copies = [view, copies, name]() {
      if (copies->first.data() || view.size() == 0) return;
      copies->first = View(Kokkos::view_alloc(Kokkos::WithoutInitializing, name + ".pending"), view.layout());
      copies->second = View(Kokkos::view_alloc(Kokkos::WithoutInitializing, name + ".good"), view.layout());
    };
    e.copy = [pick, view](Copy from, Copy to) {
      if (view.size() == 0) return;
      Kokkos::deep_copy(pick(to), pick(from));
    };
    e.swap_pending_good = [copies]() { std::swap(copies->first, copies->second); };
    e.save = [pick, name, shape = e.shape](Copy c) {
      io::CheckpointArray a;
      a.name = name;
      a.shape = shape;
      a.is_integer = std::is_integral<T>::value;
      const View& src = pick(c);
      auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), src);
      const std::size_t n0 = src.extent(0), n1 = View::rank == 2 ? src.extent(1) : 1;
      if (a.is_integer)
        a.integer.resize(n0 * n1);
      else
        a.real.resize(n0 * n1);
      for (std::size_t i = 0; i < n0; ++i)
        for (std::size_t c1 = 0; c1 < n1; ++c1) {
          const T v = element(h, i, c1);
          if (a.is_integer)
            a.integer[i * n1 + c1] = static_cast<std::int64_t>(v);
          else
            a.real[i * n1 + c1] = static_cast<double>(v);
        }
      return a;
    };
    e.load = [view](const io::CheckpointArray& a) {
      auto h = Kokkos::create_mirror_view(view);
      const std::size_t n0 = view.extent(0), n1 = View::rank == 2 ? view.extent(1) : 1;
      for (std::size_t i = 0; i < n0; ++i)
        for (std::size_t c1 = 0; c1 < n1; ++c1)
          element(h, i, c1) =
              a.is_integer ? static_cast<T>(a.integer[i * n1 + c1]) : static_cast<T>(a.real[i * n1 + c1]);
      Kokkos::deep_copy(view, h);
    };
    entries_.push_back(std::move(e));
  }

  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : entries_) out.push_back(e.name);
    return out;
  }

  // Host copies of every View (live or one of the device copies).
  std::vector<io::CheckpointArray> save(Copy c = Copy::Live) const {
    std::vector<io::CheckpointArray> out;
    for (const auto& e : entries_) out.push_back(e.save(c));
    return out;
  }

  // Uploads arrays into the live Views. The file must hold exactly the
  // registered names, with the same shapes and kinds, and values that keep
  // every View's rules: all is checked (on the host) before anything is
  // uploaded. `file` names it in errors.
  void load(const std::vector<io::CheckpointArray>& arrays, const std::string& file) const {
    for (const auto& a : arrays) {
      bool known = false;
      for (const auto& e : entries_) known = known || e.name == a.name;
      if (!known)
        throw io::CheckpointError(file, "holds state '" + a.name +
                                            "' that this run does not have (written by another build, "
                                            "bond formulation or effect set?); this run has: " +
                                            joined());
    }
    for (const auto& e : entries_) {
      const io::CheckpointArray* a = nullptr;
      for (const auto& x : arrays)
        if (x.name == e.name) a = &x;
      if (!a)
        throw io::CheckpointError(
            file, "lacks state '" + e.name + "' (written by another build, bond formulation or effect set?)");
      if (a->shape != e.shape || a->is_integer != e.is_integer)
        throw io::CheckpointError(file, "state '" + e.name + "' has shape " + shape_text(a->shape) +
                                            (a->is_integer ? " (integer)" : "") + ", this run needs " +
                                            shape_text(e.shape) + (e.is_integer ? " (integer)" : "") +
                                            " (another scene or build?)");
      check_values(e, *a, file);
    }
    for (const auto& e : entries_)
      for (const auto& x : arrays)
        if (x.name == e.name) e.load(x);
  }

  // Device copies for the NaN trap.
  void take_pending() {
    for (auto& e : entries_) {
      e.allocate_copies();
      e.copy(Copy::Live, Copy::Pending);
    }
  }
  void promote_pending() {
    for (auto& e : entries_) e.swap_pending_good();
  }
  void restore(Copy from) const {
    for (const auto& e : entries_) e.copy(from, Copy::Live);
  }

 private:
  template <class H>
  static auto& element(H& h, std::size_t i, std::size_t c) {
    if constexpr (H::rank == 1) {
      (void)c;
      return h(i);
    } else {
      return h(i, c);
    }
  }
  static std::string shape_text(const std::vector<std::size_t>& s) {
    std::string o = "[";
    for (std::size_t k = 0; k < s.size(); ++k) o += (k ? ", " : "") + std::to_string(s[k]);
    return o + "]";
  }
  std::string joined() const {
    std::string o;
    for (const auto& e : entries_) o += (o.empty() ? "" : ", ") + e.name;
    return o;
  }

  struct Entry {
    std::string name;
    std::vector<std::size_t> shape;
    bool is_integer = false;
    std::vector<ValueRule> rules;
    std::function<bool(std::int64_t)> fits;
    std::function<void()> allocate_copies, swap_pending_good;
    std::function<void(Copy, Copy)> copy;
    std::function<io::CheckpointArray(Copy)> save;
    std::function<void(const io::CheckpointArray&)> load;
  };
  // Throws naming the first value of `a` that breaks one of e's rules.
  static void check_values(const Entry& e, const io::CheckpointArray& a, const std::string& file) {
    std::optional<io::CheckpointArray> built;  // this run's own values, for as_built rules
    for (const auto& r : e.rules) {
      if (r.needs_built() && !built) built = e.save(Copy::Live);
      const std::string broken = r.first_violation(a, built ? &*built : nullptr);
      if (!broken.empty()) throw io::CheckpointError(file, broken);
    }
    if (a.is_integer)  // (a backstop: the rules of integer Views bound them already)
      for (std::size_t k = 0; k < a.integer.size(); ++k)
        if (!e.fits(a.integer[k]))
          throw io::CheckpointError(file, entry_path(a, k) + " = " + std::to_string(a.integer[k]) +
                                              " does not fit the integer type of this state");
  }
  std::vector<Entry> entries_;
};

}  // namespace cntdem
