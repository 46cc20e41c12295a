// The threads' shares of a force pass (core/load_balance.hpp): bounds placed by measured time.
#include <gtest/gtest.h>

#include <cmath>

#include "core/load_balance.hpp"

namespace {

// Cost of the work fractions [a, b) for a cost density 1 + slope f: the dense end of a bed.
double cost(double a, double b, double slope) { return (b - a) + 0.5 * slope * (b * b - a * a); }

// The bound that splits [0, 1) into `threads` ranges of equal cost: solves
// f + slope f^2 / 2 = t / threads * (1 + slope / 2) for f.
double balanced_bound(int t, int threads, double slope) {
  const double target = (1.0 + 0.5 * slope) * t / threads;
  return (-1.0 + std::sqrt(1.0 + 2.0 * slope * target)) / slope;
}

TEST(AdaptiveSplit, RebalancedPlacesTheBoundWhereTheMeasuredCostsMeet) {
  // Thread 0 took 3 s on [0, 0.5), thread 1 took 1 s on [0.5, 1): cost densities 6 and 2 per unit
  // of work. Equal halves of the 4 s need the bound at 2 / 6 = 1/3.
  const auto full = pb::AdaptiveSplit::rebalanced({0.0, 0.5, 1.0}, {3.0, 1.0}, 1.0);
  EXPECT_NEAR(full[1], 1.0 / 3.0, 1e-12);
  EXPECT_EQ(full[0], 0.0);
  EXPECT_EQ(full[2], 1.0);
  // Half of the way there.
  const auto half = pb::AdaptiveSplit::rebalanced({0.0, 0.5, 1.0}, {3.0, 1.0}, 0.5);
  EXPECT_NEAR(half[1], 0.5 + 0.5 * (1.0 / 3.0 - 0.5), 1e-12);
  // Balanced already, or nothing measured: unchanged.
  EXPECT_EQ(pb::AdaptiveSplit::rebalanced({0.0, 0.5, 1.0}, {2.0, 2.0}, 1.0)[1], 0.5);
  EXPECT_EQ(pb::AdaptiveSplit::rebalanced({0.0, 0.5, 1.0}, {0.0, 0.0}, 1.0)[1], 0.5);
}

TEST(AdaptiveSplit, BoundCrossesARangeWhenOneThreadDidAlmostEverything) {
  // Three threads; the last range holds nearly all the cost, so both bounds move into it.
  const auto b = pb::AdaptiveSplit::rebalanced({0.0, 0.2, 0.4, 1.0}, {0.1, 0.1, 5.8}, 1.0);
  const double density = 5.8 / 0.6;
  EXPECT_NEAR(b[1], 0.4 + (2.0 - 0.2) / density, 1e-12);
  EXPECT_NEAR(b[2], 0.4 + (4.0 - 0.2) / density, 1e-12);
  EXPECT_LT(b[1], b[2]);
}

TEST(AdaptiveSplit, ConvergesToEqualCostUnderALinearCostDensity) {
  for (int threads : {2, 3, 4}) {
    const double slope = 3.0;  // the last particle costs 4 times the first
    pb::AdaptiveSplit split;
    for (int step = 0; step < 40 * pb::AdaptiveSplit::window; ++step) {
      std::vector<double> busy(threads);
      for (int t = 0; t < threads; ++t)
        busy[t] = cost(split.bound(t, threads), split.bound(t + 1, threads), slope);
      split.record(busy);
    }
    for (int t = 1; t < threads; ++t)
      EXPECT_NEAR(split.bound(t, threads), balanced_bound(t, threads, slope), 1e-4)
          << threads << " threads, bound " << t;
    // The static split (equal work) would be far off: the first bound of 2 threads at 0.5
    // against the balanced 0.64.
    if (threads == 2) {
      EXPECT_GT(split.bound(1, 2) - 0.5, 0.1);
    }
  }
}

TEST(AdaptiveSplit, NewThreadCountStartsFromEqualWork) {
  pb::AdaptiveSplit split;
  for (int step = 0; step < pb::AdaptiveSplit::window; ++step) split.record({0.0, 0.0});
  EXPECT_EQ(split.bound(1, 2), 0.5);
  for (int step = 0; step < pb::AdaptiveSplit::window; ++step) split.record({3.0, 1.0});
  EXPECT_LT(split.bound(1, 2), 0.5);
  EXPECT_NEAR(split.bound(1, 3), 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(split.bound(2, 3), 2.0 / 3.0, 1e-15);
}

}  // namespace
