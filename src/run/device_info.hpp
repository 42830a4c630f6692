#pragma once
// What a run executes on, for run records and start-up checks. The CUDA
// runtime is queried here, in host code only; physics code never calls it.
#include <nlohmann/json.hpp>
#include <string>

namespace cntdem {

// Usable CUDA devices: 0 when CUDA is not compiled in or the runtime finds
// none; `why` (optional) then says what the runtime reported.
int cuda_device_count(std::string* why = nullptr);

// The device Kokkos::Cuda runs on (Kokkos must be initialised): name,
// compute capability, memory, multiprocessors, runtime and driver versions.
nlohmann::json cuda_device_record();

// The memory a backend can still allocate, in bytes: for cuda the free memory
// of the device Kokkos::Cuda runs on (Kokkos must be initialised), for the CPU
// backends MemAvailable of /proc/meminfo (else free + buffer RAM by sysinfo).
// Returns a negative value when it cannot be found; `where` (optional) names
// the memory ("GPU memory of NAME", "host memory").
double free_memory_bytes(const std::string& backend, std::string* where = nullptr);

// One line per compiled-in backend with the hardware it would use.
std::string describe_backend(const std::string& backend);

// Fills rec["device"] (CPU model, or GPU name for cuda) and, for cuda,
// rec["gpu"] (cuda_device_record()) and rec["host_cpu"].
void describe_device(nlohmann::json& rec, const std::string& backend);

}  // namespace cntdem
