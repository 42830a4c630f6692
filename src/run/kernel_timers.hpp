#pragma once
// Wall time per labelled kernel group. Each measurement fences the execution
// space so asynchronous backends are timed honestly.
#include <Kokkos_Core.hpp>
#include <chrono>
#include <map>
#include <string>
#include <string_view>

namespace cntdem {

class KernelTimers {
 public:
  // Called several times per step: the label is looked up without building a
  // std::string (heterogeneous lookup); only its first use allocates.
  template <class F>
  void time(std::string_view label, F&& f) {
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
  struct Entry {
    double seconds = 0;
    long calls = 0;
  };
  const std::map<std::string, Entry, std::less<>>& entries() const { return entries_; }
  bool ran(std::string_view label) const { return entries_.find(label) != entries_.end(); }
  double total() const {
    double t = 0;
    for (const auto& [k, e] : entries_) t += e.seconds;
    return t;
  }

 private:
  std::map<std::string, Entry, std::less<>> entries_;
};

}  // namespace cntdem
