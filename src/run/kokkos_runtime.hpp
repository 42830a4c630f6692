#pragma once
// Kokkos start-up across Kokkos 3.4 and 4.x, with an explicit thread count.
namespace cntdem {
// threads <= 0: Kokkos' default (OMP_NUM_THREADS or all cores).
void initialize_kokkos(int threads);
void finalize_kokkos();
}  // namespace cntdem
