#pragma once
// Wall time per labelled kernel group. Each measurement fences the execution
// space so asynchronous backends are timed honestly.
#include <Kokkos_Core.hpp>
#include <chrono>
#include <map>
#include <string>

namespace cntdem {

class KernelTimers {
 public:
  template <class F>
  void time(const std::string& label, F&& f) {
    Kokkos::fence();
    const auto t0 = std::chrono::steady_clock::now();
    f();
    Kokkos::fence();
    auto& e = entries_[label];
    e.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++e.calls;
  }
  struct Entry {
    double seconds = 0;
    long calls = 0;
  };
  const std::map<std::string, Entry>& entries() const { return entries_; }
  bool ran(const std::string& label) const { return entries_.count(label) > 0; }
  double total() const {
    double t = 0;
    for (const auto& [k, e] : entries_) t += e.seconds;
    return t;
  }

 private:
  std::map<std::string, Entry> entries_;
};

}  // namespace cntdem
