#pragma once
// Where a run's wall time goes: the phases of a step, and each thread's busy time in the two
// force passes (the rest of a pass's wall time is that thread waiting for the others).
// Kept by every Simulation; reading omp_get_wtime() a few times per step costs well under 1 %.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace pb {

struct StepProfile {
  std::int64_t steps = 0;
  double integrate_s = 0.0;  // kick, drift and the rebuild test
  double rebuild_s = 0.0;    // neighbour and wall lists, sorting
  double force_s = 0.0;      // both force passes, wall time
  // Busy time of each thread (index = thread number) in pass 1 (pairs) and pass 2 (gather,
  // walls, final kick), summed over steps.
  std::vector<double> pair_pass_s, gather_pass_s;

  double total_s() const { return integrate_s + rebuild_s + force_s; }
  // A phase's seconds as a fraction of the total (0 before any step).
  double share(double seconds) const { return total_s() > 0.0 ? seconds / total_s() : 0.0; }
  // Slowest thread's busy time over the mean: 1 is a perfect split.
  static double imbalance(const std::vector<double>& busy) {
    if (busy.size() < 2) return 1.0;
    const double mean = std::accumulate(busy.begin(), busy.end(), 0.0) / busy.size();
    return mean > 0.0 ? *std::max_element(busy.begin(), busy.end()) / mean : 1.0;
  }
};

}  // namespace pb
