// powderbed bench --per-cpu: pinning one thread to a CPU, and the scaling against the cores'
// own rates (apps/bench_cpus.hpp).
#include <gtest/gtest.h>
#include <sched.h>

#include "apps/bench_cpus.hpp"

namespace {

using pb::app::allowed_cpus;
using pb::app::core_scaling;
using pb::app::PinnedToCpu;

TEST(BenchCpus, PinnedThreadRunsOnItsCpuAndGetsItsMaskBack) {
  const std::vector<int> before = allowed_cpus();
  ASSERT_FALSE(before.empty());
  for (int cpu : before) {
    {
      const PinnedToCpu pin(cpu);
      EXPECT_EQ(allowed_cpus(), std::vector<int>{cpu});
      EXPECT_EQ(sched_getcpu(), cpu);  // the kernel moves the thread at once
    }
    EXPECT_EQ(allowed_cpus(), before);
  }
}

TEST(BenchCpus, ACpuOutsideTheMaskIsRefused) {
  EXPECT_THROW(PinnedToCpu(CPU_SETSIZE - 1), std::runtime_error);
}

// A round trip is two transfers of one cache line: more than a nanosecond and far below a
// millisecond (a time slice, which is what two threads sharing one CPU would measure).
TEST(BenchCpus, RoundTripBetweenTwoCpusIsACacheLineTransfer) {
  const std::vector<int> cpus = allowed_cpus();
  if (cpus.size() < 2) GTEST_SKIP() << "one CPU";
  const double ns = pb::app::round_trip_ns(cpus[0], cpus[1]);
  EXPECT_GT(ns, 1.0);
  EXPECT_LT(ns, 1e5);
  EXPECT_THROW(pb::app::round_trip_ns(cpus[0], cpus[0]), std::invalid_argument);
  EXPECT_THROW(pb::app::round_trip_ns(cpus[0], CPU_SETSIZE - 1), std::invalid_argument);
}

// Two cores of 2e7 and 1.5e7 particle-steps/s: two threads cannot beat 3.5e7, which is 1.75x the
// faster core; 3e7 is 1.5x that core and 6/7 of what the two give.
TEST(BenchCpus, ScalingIsAgainstTheSumOfTheFastestCores) {
  const auto s = core_scaling(3.0e7, 2, {1.5e7, 2.0e7});
  EXPECT_DOUBLE_EQ(s.over_fastest_cpu, 1.5);
  EXPECT_DOUBLE_EQ(s.bound, 1.75);
  EXPECT_DOUBLE_EQ(s.efficiency, 3.0 / 3.5);
  // More threads than CPUs: the bound stays that of all the CPUs.
  EXPECT_DOUBLE_EQ(core_scaling(3.0e7, 4, {1.5e7, 2.0e7}).bound, 1.75);
  // One thread on three cores: the fastest alone.
  EXPECT_DOUBLE_EQ(core_scaling(2.0e7, 1, {1.0e7, 2.0e7, 1.5e7}).efficiency, 1.0);
  EXPECT_EQ(core_scaling(3.0e7, 2, {}).bound, 0.0);
}

}  // namespace
