#pragma once
// Per-kernel-group timing, only when a profile is asked for ([output]
// profile = true, or `cntdem run --profile`): each group is then fenced
// before and after, so asynchronous backends are timed honestly, at the
// cost of serialising every launch. Without a profile a group costs nothing
// but the call (no fence, no clock), and the run loop times whole steps.
// Every group is also a Kokkos profiling region when a Kokkos tool is
// attached (KOKKOS_TOOLS_LIBS / KOKKOS_PROFILE_LIBRARY), profile or not.
#include <Kokkos_Core.hpp>
#include <chrono>
#include <map>
#include <string>
#include <string_view>

namespace cntdem {

class KernelTimers {
 public:
  void set_profiling(bool on) { profiling_ = on; }
  bool profiling() const { return profiling_; }

  // Called several times per step: the label is looked up without building a
  // std::string (heterogeneous lookup); only its first use allocates.
  template <class F>
  void time(std::string_view label, F&& f) {
    const bool region = Kokkos::Profiling::profileLibraryLoaded();
    if (region) Kokkos::Profiling::pushRegion(std::string(label));
    if (!profiling_) {
      f();
    } else {
      Kokkos::fence();
      const auto t0 = std::chrono::steady_clock::now();
      f();
      Kokkos::fence();
      auto it = entries_.find(label);
      if (it == entries_.end()) it = entries_.emplace(std::string(label), Entry{}).first;
      auto& e = it->second;
      e.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      ++e.calls;
    }
    if (region) Kokkos::Profiling::popRegion();
  }
  struct Entry {
    double seconds = 0;
    long calls = 0;
  };
  // Filled only while profiling.
  const std::map<std::string, Entry, std::less<>>& entries() const { return entries_; }
  bool ran(std::string_view label) const { return entries_.find(label) != entries_.end(); }
  double total() const {
    double t = 0;
    for (const auto& [k, e] : entries_) t += e.seconds;
    return t;
  }

 private:
  bool profiling_ = false;
  std::map<std::string, Entry, std::less<>> entries_;
};

}  // namespace cntdem
