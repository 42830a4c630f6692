#include "run/device_info.hpp"

#include <sys/sysinfo.h>

#include <Kokkos_Core.hpp>
#include <fstream>
#include <sstream>

#include "run/run_environment.hpp"

#if defined(KOKKOS_ENABLE_CUDA)
#include <cuda_runtime_api.h>
#endif

namespace cntdem {

#if defined(KOKKOS_ENABLE_CUDA)
namespace {
// The architecture Kokkos compiled the kernels for (its KOKKOS_ARCH_* macro).
const char* compiled_arch() {
#if defined(KOKKOS_ARCH_HOPPER90)
  return "sm_90";
#elif defined(KOKKOS_ARCH_AMPERE86)
  return "sm_86";
#elif defined(KOKKOS_ARCH_AMPERE80)
  return "sm_80";
#elif defined(KOKKOS_ARCH_TURING75)
  return "sm_75";
#elif defined(KOKKOS_ARCH_VOLTA70)
  return "sm_70";
#else
  return "unknown";
#endif
}
std::string version_string(int v) {  // CUDA encodes 13.0 as 13000
  return std::to_string(v / 1000) + "." + std::to_string(v % 1000 / 10);
}
nlohmann::json properties_json(int dev) {
  cudaDeviceProp p{};
  if (cudaGetDeviceProperties(&p, dev) != cudaSuccess) return {{"error", "cudaGetDeviceProperties failed"}};
  int runtime = 0, driver = 0;
  cudaRuntimeGetVersion(&runtime);
  cudaDriverGetVersion(&driver);
  char bus[32] = "";
  cudaDeviceGetPCIBusId(bus, sizeof bus, dev);
  return {{"name", p.name},
          {"index", dev},
          {"compute_capability", std::to_string(p.major) + "." + std::to_string(p.minor)},
          {"memory_bytes", static_cast<double>(p.totalGlobalMem)},
          {"memory_GiB", static_cast<double>(p.totalGlobalMem) / (1024.0 * 1024.0 * 1024.0)},
          {"multiprocessors", p.multiProcessorCount},
          {"l2_cache_bytes", p.l2CacheSize},
          {"memory_bus_width_bits", p.memoryBusWidth},
          {"pci_bus_id", bus},
          {"cuda_runtime_version", version_string(runtime)},
          {"cuda_driver_version", version_string(driver)},
          {"kernels_compiled_for", compiled_arch()}};
}
}  // namespace
#endif

int cuda_device_count(std::string* why) {
#if defined(KOKKOS_ENABLE_CUDA)
  int n = 0;
  const cudaError_t e = cudaGetDeviceCount(&n);
  if (e != cudaSuccess || n <= 0) {
    if (why) *why = std::string("CUDA finds no usable GPU (cudaGetDeviceCount: ") + cudaGetErrorString(e) + ")";
    return 0;
  }
  return n;
#else
  if (why) *why = "CUDA is not compiled into this binary";
  return 0;
#endif
}

nlohmann::json cuda_device_record() {
#if defined(KOKKOS_ENABLE_CUDA)
  return properties_json(Kokkos::Cuda().cuda_device());
#else
  return nlohmann::json::object();
#endif
}

double free_memory_bytes(const std::string& backend, std::string* where) {
#if defined(KOKKOS_ENABLE_CUDA)
  if (backend == "cuda") {
    const int dev = Kokkos::Cuda().cuda_device();
    if (where) *where = "GPU memory of " + properties_json(dev).value("name", std::string("the GPU"));
    std::size_t free_b = 0, total_b = 0;
    if (cudaMemGetInfo(&free_b, &total_b) != cudaSuccess) return -1;
    return static_cast<double>(free_b);
  }
#endif
  (void)backend;
  if (where) *where = "host memory";
  // MemAvailable counts the page cache that can be given back; sysinfo's
  // freeram does not, and is the fallback for kernels without the line
  std::ifstream f("/proc/meminfo");
  std::string line;
  while (std::getline(f, line)) {
    std::istringstream in(line);
    std::string key;
    double kib = 0;
    if (in >> key >> kib && key == "MemAvailable:") return kib * 1024.0;
  }
  struct sysinfo si {};
  if (::sysinfo(&si) != 0) return -1;
  return (static_cast<double>(si.freeram) + static_cast<double>(si.bufferram)) * si.mem_unit;
}

std::string describe_backend(const std::string& backend) {
#if defined(KOKKOS_ENABLE_CUDA)
  if (backend == "cuda") {
    std::string why;
    if (cuda_device_count(&why) == 0) return "cuda    (" + why + ")";
    const auto p = properties_json(0);
    return "cuda    (" + p.value("name", std::string("?")) + ", compute capability " +
           p.value("compute_capability", std::string("?")) + ")";
  }
#endif
  return backend + (backend.size() < 8 ? std::string(8 - backend.size(), ' ') : " ") + "(" + cpu_model() + ")";
}

void describe_device(nlohmann::json& rec, const std::string& backend) {
  if (backend == "cuda") {
    rec["gpu"] = cuda_device_record();
    rec["device"] = rec["gpu"].value("name", std::string("unknown GPU"));
    rec["host_cpu"] = cpu_model();
  } else {
    rec["device"] = cpu_model();
  }
}

}  // namespace cntdem
