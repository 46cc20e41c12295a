#pragma once
// Splitting a force pass among threads by measured time. Each thread takes a contiguous range of
// particles; the ranges' bounds are fractions of an estimated work (particles plus list entries,
// see work_split in contact_forces.cpp). The estimate misses what it cannot count (how many
// candidates touch, cache misses, walls that need the slow rounded-edge path), so one thread
// would wait for the other at every step. The bounds therefore move towards equal measured busy
// time. Results do not depend on the bounds: every particle's sums run in a fixed order.
#include <algorithm>
#include <cstddef>
#include <vector>

namespace pb {

class AdaptiveSplit {
 public:
  // Steps whose busy times are summed before the bounds move, and how far they move towards
  // the bounds that would have balanced that window (1: all the way; less damps the noise).
  static constexpr int window = 16;
  static constexpr double step_fraction = 0.5;

  // Bound t of `threads` as a fraction of the estimated work (0 for t = 0, 1 for t = threads).
  double bound(int t, int threads) {
    ensure(threads);
    return bounds_[t];
  }

  // Adds one step's busy time of thread t; after `window` steps of all threads, moves the bounds.
  // Called by one thread at a time (after the pass).
  void record(const std::vector<double>& busy) {
    if (static_cast<int>(busy.size()) + 1 != static_cast<int>(bounds_.size())) return;
    for (std::size_t t = 0; t < busy.size(); ++t) busy_[t] += busy[t];
    if (++steps_ < window) return;
    bounds_ = rebalanced(bounds_, busy_, step_fraction);
    std::fill(busy_.begin(), busy_.end(), 0.0);
    steps_ = 0;
  }

  // New bounds: the cost of a thread's range is taken as spread evenly over its estimated work,
  // and the bounds are placed where the cumulative cost reaches t / threads of the total, then
  // moved `fraction` of the way there from `bounds`.
  static std::vector<double> rebalanced(const std::vector<double>& bounds,
                                        const std::vector<double>& busy, double fraction) {
    const int threads = static_cast<int>(busy.size());
    double total = 0.0;
    for (double b : busy) total += b;
    if (!(total > 0.0)) return bounds;
    std::vector<double> out = bounds;
    int range = 0;
    double cost_before = 0.0;  // of the ranges before `range`
    for (int t = 1; t < threads; ++t) {
      const double target = total * t / threads;
      while (range < threads - 1 && cost_before + busy[range] < target) cost_before += busy[range++];
      const double width = bounds[range + 1] - bounds[range];
      const double share = busy[range] > 0.0 ? (target - cost_before) / busy[range] : 0.5;
      const double ideal = bounds[range] + std::clamp(share, 0.0, 1.0) * width;
      out[t] = bounds[t] + fraction * (ideal - bounds[t]);
    }
    return out;
  }

 private:
  void ensure(int threads) {
    if (static_cast<int>(bounds_.size()) == threads + 1) return;
    bounds_.resize(threads + 1);
    for (int t = 0; t <= threads; ++t) bounds_[t] = static_cast<double>(t) / threads;
    busy_.assign(threads, 0.0);
    steps_ = 0;
  }

  std::vector<double> bounds_, busy_;
  int steps_ = 0;
};

}  // namespace pb
