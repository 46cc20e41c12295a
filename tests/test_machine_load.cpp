// The thread count a command takes on a loaded machine (apps/machine_load.hpp): the CPUs busy with
// other work are left to it, and /proc/stat's sample sees a process that spins.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "apps/bench_cpus.hpp"
#include "apps/machine_load.hpp"

namespace {

using pb::app::free_thread_count;

TEST(MachineLoad, BusyCpusAreLeftToTheirWork) {
  EXPECT_EQ(free_thread_count(0, 2, {0.02, 0.03}), 2) << "an idle machine: every CPU";
  EXPECT_EQ(free_thread_count(0, 2, {0.99, 0.01}), 1) << "one core spinning elsewhere";
  EXPECT_EQ(free_thread_count(2, 2, {0.01, 0.97}), 1) << "an explicit count is capped too";
  EXPECT_EQ(free_thread_count(1, 4, {0.0, 0.0, 0.0, 0.0}), 1) << "never more than asked";
  EXPECT_EQ(free_thread_count(0, 2, {1.0, 1.0}), 1) << "all busy: one thread still runs";
  EXPECT_EQ(free_thread_count(3, 4, {0.5, 0.51, 0.2, 0.9}), 2) << "busy means over half the sample";
  EXPECT_EQ(free_thread_count(0, 2, {}), 2) << "no sample (no /proc/stat): the count as asked";
}

TEST(MachineLoad, TheSampleSeesASpinningProcess) {
  const std::size_t cpus = pb::app::allowed_cpus().size();
  const std::vector<double> idle = pb::app::cpu_busy_fractions(0.2);
  ASSERT_EQ(idle.size(), cpus) << "one fraction per CPU of the process's mask";
  for (double f : idle) {
    EXPECT_GE(f, 0.0);
    EXPECT_LE(f, 1.0);
  }
  // One spinning child takes a whole CPU over the sample: some CPU reads busy, whatever else runs.
  const pb::app::BusyCores busy(1);
  const std::vector<double> loaded = pb::app::cpu_busy_fractions(0.3);
  ASSERT_EQ(loaded.size(), cpus);
  double total = 0.0;
  for (double f : loaded) total += f;
  EXPECT_GT(total, 0.8) << "the spinning process's CPU time is in the sample";
}

}  // namespace
