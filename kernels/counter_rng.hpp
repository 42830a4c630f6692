#pragma once
// A counter-based random stream: each number is a pure function of its key
// (seed, element, step, component), a SplitMix64 finaliser over the key's
// words. No generator state exists, so every backend and thread count draws
// the same numbers in any order, and a restart needs nothing saved.
//
// unit_noise() is uniform on [-sqrt 3, sqrt 3): mean 0, variance 1, formed
// from the integer hash by exact operations and one multiplication (no
// transcendental function, whose last bit differs between CPU and GPU
// libraries). A Langevin thermostat needs only the noise's first two moments:
// summed over many steps it is Gaussian (Duenweg and Paul 1991, as LAMMPS
// fix langevin does by default).
#include <Kokkos_Core.hpp>

#include <cstdint>

namespace cntdem {

KOKKOS_INLINE_FUNCTION std::uint64_t splitmix64(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

KOKKOS_INLINE_FUNCTION std::uint64_t counter_hash(const std::uint64_t seed, const std::uint64_t element,
                                                  const std::uint64_t step, const std::uint64_t component) {
  return splitmix64(splitmix64(splitmix64(splitmix64(seed) ^ element) ^ step) ^ component);
}

// Uniform in (0, 1): the hash's top 53 bits, centred in their interval (exact).
KOKKOS_INLINE_FUNCTION double unit_uniform(const std::uint64_t h) {
  return (static_cast<double>(h >> 11) + 0.5) * 0x1.0p-53;
}

// Mean 0, variance 1: uniform on [-sqrt 3, sqrt 3).
KOKKOS_INLINE_FUNCTION double unit_noise(const std::uint64_t h) {
  constexpr double two_sqrt3 = 3.4641016151377545870548926830117;  // 2 sqrt(3)
  return (unit_uniform(h) - 0.5) * two_sqrt3;
}

}  // namespace cntdem
