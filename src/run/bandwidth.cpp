#include "run/bandwidth.hpp"

#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

#include "run/device_info.hpp"
#include "run/runner.hpp"

namespace cntdem {

// Kernels in named functions (nvcc accepts no device lambda inside a lambda).
namespace bandwidth_detail {

template <class ExecSpace, class V>
void fill(const V& a) {
  // distinct, non-zero values: an unwritten or misplaced element shows
  Kokkos::parallel_for(
      "cntdem::bandwidth::fill", Kokkos::RangePolicy<ExecSpace>(0, a.extent(0)),
      KOKKOS_LAMBDA(const std::size_t i) { a(i) = 1.0 + 0.5 * static_cast<double>(i); });
}
template <class ExecSpace, class V>
void copy_kernel(const V& b, const V& a) {
  Kokkos::parallel_for(
      "cntdem::bandwidth::copy_kernel", Kokkos::RangePolicy<ExecSpace>(0, a.extent(0)),
      KOKKOS_LAMBDA(const std::size_t i) { b(i) = a(i); });
}
template <class ExecSpace, class V>
long mismatches(const V& b, const V& a) {
  long bad = 0;
  Kokkos::parallel_reduce(
      "cntdem::bandwidth::check", Kokkos::RangePolicy<ExecSpace>(0, a.extent(0)),
      KOKKOS_LAMBDA(const std::size_t i, long& m) { m += (b(i) != a(i)) ? 1 : 0; }, bad);
  return bad;
}

template <class ExecSpace>
nlohmann::json copy_bandwidth(const std::string& backend, std::size_t n, int reps) {
  using V = Kokkos::View<double*, Kokkos::Device<ExecSpace, typename ExecSpace::memory_space>>;
  V a(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string("cntdem::bandwidth::a")), n);
  V b(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string("cntdem::bandwidth::b")), n);
  fill<ExecSpace>(a);
  auto poison = [&]() { Kokkos::deep_copy(b, -1.0); };
  auto copy_deep = [&]() { Kokkos::deep_copy(ExecSpace(), b, a); };
  auto copy_kern = [&]() { copy_kernel<ExecSpace>(b, a); };
  const double bytes = 2.0 * sizeof(double) * static_cast<double>(n);  // read a + write b
  nlohmann::json methods = nlohmann::json::object();
  auto time_method = [&](const char* name, auto&& copy) {
    poison();
    copy();
    ExecSpace().fence();
    const long bad = mismatches<ExecSpace>(b, a);
    if (bad != 0)
      throw std::runtime_error(std::string("bandwidth: ") + name + " copy wrong in " + std::to_string(bad) +
                               " elements");
    for (int w = 0; w < 3; ++w) copy();  // warm-up
    ExecSpace().fence();
    std::vector<double> t;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      copy();
      ExecSpace().fence();
      t.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(t.begin(), t.end());
    const double med = t[t.size() / 2];
    methods[name] = {{"median_s", med},
                     {"min_s", t.front()},
                     {"max_s", t.back()},
                     {"GB_per_s_median", bytes / med / 1e9},
                     {"GB_per_s_best", bytes / t.front() / 1e9}};
  };
  time_method("deep_copy", copy_deep);
  time_method("kernel_copy", copy_kern);
  nlohmann::json rec = {{"benchmark", "copy_bandwidth"},
                        {"backend", backend},
                        {"threads", ExecSpace().concurrency()},
                        {"view_bytes", static_cast<double>(n * sizeof(double))},
                        {"bytes_moved_per_copy", bytes},
                        {"bytes_counted", "read + written (2 x view size)"},
                        {"repetitions", reps},
                        {"methods", methods}};
  describe_device(rec, backend);
  return rec;
}

}  // namespace bandwidth_detail

nlohmann::json measure_copy_bandwidth(const std::string& backend_requested, double mib, int reps) {
  const std::string backend = resolve_backend(backend_requested);
  if (!(mib > 0) || reps < 1) throw std::invalid_argument("bandwidth: size and repetitions must be positive");
  const std::size_t n = static_cast<std::size_t>(mib * 1024.0 * 1024.0 / sizeof(double));
  // Both Views must fit before either is allocated: a host allocation larger
  // than the memory left is granted (overcommit) and the process is killed
  // when the copy touches it; a GPU one fails deep inside Kokkos.
  std::string where;
  const double free_b = free_memory_bytes(backend, &where);
  const double need_b = 2.0 * mib * 1024.0 * 1024.0;
  if (free_b >= 0 && need_b > free_b) {
    char buf[320];
    std::snprintf(buf, sizeof buf,
                  "--mib %.0f: two Views of %.0f MiB each need %.0f MiB, but only %.0f MiB of %s are free; "
                  "choose --mib %.0f or less",
                  mib, mib, need_b / 1048576.0, free_b / 1048576.0, where.c_str(),
                  std::floor(free_b / 1048576.0 / 2.0));
    throw std::invalid_argument(buf);
  }
#if defined(KOKKOS_ENABLE_CUDA)
  if (backend == "cuda") return bandwidth_detail::copy_bandwidth<Kokkos::Cuda>(backend, n, reps);
#endif
#if defined(KOKKOS_ENABLE_OPENMP)
  if (backend == "openmp") return bandwidth_detail::copy_bandwidth<Kokkos::OpenMP>(backend, n, reps);
#endif
#if defined(KOKKOS_ENABLE_SERIAL)
  if (backend == "serial") return bandwidth_detail::copy_bandwidth<Kokkos::Serial>(backend, n, reps);
#endif
  throw std::invalid_argument("bandwidth: backend " + backend + " not compiled in");
}

}  // namespace cntdem
