#pragma once
// How the pair kernels walk the neighbour list: one element's row per team thread, the row's
// entries spread over `lanes` vector lanes.
//
// A thread per row is right on a CPU core. On a GPU it is wrong for a small system: the 32 threads
// of a warp then read 32 different rows (32 cache lines per load instead of one or two), and too
// few rows hide the latency of each thread's long serial loop (a 10^3 film filled 8 of 132 SMs).
// With lanes per row, consecutive lanes read consecutive entries of one row, and a block holds
// 128 lanes. A large system fills the card with rows alone, and there lanes that wait (the
// nearest rule's walk is serial) cost more than the reads they coalesce: for_rows() picks.
// On the host lanes = 1 and a team is one row, so every loop runs in row order and gives the
// same bits as a plain loop over the row.
#include "kokkos_compat.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

namespace cntdem {

// CNTDEM_ROW_LANES: 0 where unset, else the lanes it forces; any value but 1, 2, 4, 8, 16 or 32
// is refused (the run command checks it before it writes anything).
inline int row_lanes_from_environment() {
  const char* env = std::getenv("CNTDEM_ROW_LANES");
  if (!env || !*env) return 0;
  const std::string v(env);
  if (v == "1" || v == "2" || v == "4" || v == "8" || v == "16" || v == "32") return std::stoi(v);
  throw std::invalid_argument("environment variable CNTDEM_ROW_LANES = '" + v +
                              "': allowed 1, 2, 4, 8, 16 or 32 (vector lanes per neighbour row on a GPU), or unset");
}

template <class ExecSpace>
struct RowPolicy {
  using policy_type = Kokkos::TeamPolicy<ExecSpace>;
  using member = typename policy_type::member_type;
  static constexpr bool on_host =
      Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename ExecSpace::memory_space>::accessible;
  static constexpr int kBlockLanes = 128;  // lanes per team on a GPU

  int lanes = 1;          // vector lanes per row (a power of two, at most 32)
  int rows_per_team = 1;  // team threads

  // Lanes for this many rows: enough threads (lanes x rows) to reach about fill_threads, so a
  // small system spreads each row over up to 32 lanes and a large one walks its rows with few:
  // past that, idle lanes only cost. min_lanes: the kernel's own floor. Each pair rule passes
  // the fill its sweep (perf/row_lanes.py on an H200) measured best: the multi rule the default
  // here (32 lanes at 10^3 rows, 4 at 10^6, its floor of 4 at 10^7: 1 or 2 lanes read its 64-byte
  // records with too little coalescing); the nearest rule its own (VdwNearest::kFillThreads).
  // CNTDEM_ROW_LANES (1, 2, 4, 8, 16 or 32) overrides it, for tuning on a new card; it changes
  // the order of a row's sums on a GPU, never on the host.
  static constexpr double kFillThreads = 4.0e6;
  static RowPolicy for_rows(const int rows, const int min_lanes = 1, const double fill_threads = kFillThreads) {
    RowPolicy p;
    if (on_host) return p;
    static const int forced = row_lanes_from_environment();
    p.lanes = forced > 0 ? forced : gpu_lanes(rows, min_lanes, fill_threads);
    p.rows_per_team = kBlockLanes / p.lanes;
    return p;
  }
  // The lanes a GPU gets for this many rows (a power of two from min_lanes to 32).
  static int gpu_lanes(const int rows, const int min_lanes, const double fill_threads = kFillThreads) {
    int l = 1;
    while (l < 32 && (l * 2) * static_cast<double>(rows) <= fill_threads) l *= 2;
    return l < min_lanes ? min_lanes : l;
  }
  policy_type make(const int rows) const {
    const int teams = (rows + rows_per_team - 1) / rows_per_team;
    return policy_type(teams > 0 ? teams : 1, rows_per_team, lanes);
  }

  // The row of this team thread (may be >= the row count in the last team).
  KOKKOS_INLINE_FUNCTION static int row(const member& t) { return t.league_rank() * t.team_size() + t.team_rank(); }
};

}  // namespace cntdem
