#pragma once
// powderbed bench --per-cpu: the machine's own cores as the yardstick of thread scaling. The vCPUs
// of a shared VM need not be equal (a busy hyperthread sibling on the host takes part of a core's
// issue width), so "N threads over 1 thread" can be capped below N by the hardware. Timing one
// thread pinned to each CPU gives each core's own rate; N threads cannot beat the sum of the N
// fastest.
#include <vector>

#include <sched.h>

namespace pb::app {

// The CPUs this process may run on (its affinity mask), in increasing order.
std::vector<int> allowed_cpus();

// Pins the calling thread to one CPU while alive; restores the thread's previous mask after.
// Throws std::runtime_error if the CPU cannot be used.
class PinnedToCpu {
 public:
  explicit PinnedToCpu(int cpu);
  ~PinnedToCpu();
  PinnedToCpu(const PinnedToCpu&) = delete;
  PinnedToCpu& operator=(const PinnedToCpu&) = delete;

 private:
  cpu_set_t previous_;
};

// The round trip of a cache line between two CPUs, ns: two threads pinned to `cpu_a` and `cpu_b`
// hand a flag back and forth (median of 5 blocks of 20000). On a VM it shows how far apart the
// host placed the two vCPUs (tens of ns on one core complex, hundreds across), which is what
// threads sharing neighbouring data pay.
double round_trip_ns(int cpu_a, int cpu_b);

// A rate of `threads` threads measured against single-thread rates pinned to each CPU.
struct CoreScaling {
  double over_fastest_cpu = 0.0;  // rate / the fastest single CPU's rate
  double bound = 0.0;             // the sum of the `threads` fastest CPUs' rates / the fastest
  double efficiency = 0.0;        // rate / that sum: 1 is all the cores can give
};
// Zeros if there are no single-CPU rates or `threads` < 1.
CoreScaling core_scaling(double rate, int threads, std::vector<double> single_cpu_rates);

}  // namespace pb::app
