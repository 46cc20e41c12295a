#pragma once
// The cores other work keeps busy. The threads of one OpenMP team meet at barriers several times a
// step (a step of the bench bed takes 100-150 µs on 2 threads), so a thread that shares its core
// with another process stalls the whole team for the scheduler's time slices (milliseconds): on a
// 2-core machine with one core busy, 2 threads run at about half the speed of 1. A command
// therefore runs on the cores that are free.
#include <string>
#include <vector>

namespace pb::app {

// The busy fraction of each CPU of this process's mask over `seconds`, from /proc/stat (user,
// nice, system, irq, softirq and steal over all), while this process sleeps; empty when
// /proc/stat cannot be read.
std::vector<double> cpu_busy_fractions(double seconds);

// A CPU busy for more than this share of the sample is taken by other work.
inline constexpr double busy_cpu_share = 0.5;

// Threads for `requested` (0: one per CPU) on `cpus` CPUs whose busy fractions are `busy` (empty:
// not known): at most the CPUs below busy_cpu_share, and at least 1.
int free_thread_count(int requested, int cpus, const std::vector<double>& busy);

// The threads a command runs with: free_thread_count of the CPUs of this process's mask, sampled
// once per process over 0.25 s. POWDERBED_IGNORE_LOAD=1 skips the sample (then `requested`, or all
// CPUs). Prints one line on stderr when it takes fewer threads than asked for.
int threads_to_use(int requested);

// N child processes that each spin on a core until this object is destroyed (bench --busy-cores):
// the load of another user's job.
class BusyCores {
 public:
  explicit BusyCores(int count);
  ~BusyCores();
  BusyCores(const BusyCores&) = delete;
  BusyCores& operator=(const BusyCores&) = delete;

 private:
  std::vector<int> children_;
};

}  // namespace pb::app
