#include "apps/bench_cpus.hpp"

#include <algorithm>
#include <cstring>
#include <functional>
#include <numeric>
#include <stdexcept>
#include <string>

namespace pb::app {

std::vector<int> allowed_cpus() {
  cpu_set_t set;
  CPU_ZERO(&set);
  std::vector<int> cpus;
  if (sched_getaffinity(0, sizeof set, &set) != 0) return cpus;
  for (int cpu = 0; cpu < CPU_SETSIZE; ++cpu)
    if (CPU_ISSET(cpu, &set)) cpus.push_back(cpu);
  return cpus;
}

PinnedToCpu::PinnedToCpu(int cpu) {
  CPU_ZERO(&previous_);
  if (sched_getaffinity(0, sizeof previous_, &previous_) != 0)
    throw std::runtime_error(std::string("cannot read the CPU affinity: ") + std::strerror(errno));
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(cpu, &one);
  if (sched_setaffinity(0, sizeof one, &one) != 0)
    throw std::runtime_error("cannot pin to CPU " + std::to_string(cpu) + ": " + std::strerror(errno));
}

PinnedToCpu::~PinnedToCpu() { sched_setaffinity(0, sizeof previous_, &previous_); }

CoreScaling core_scaling(double rate, int threads, std::vector<double> single_cpu_rates) {
  if (single_cpu_rates.empty() || threads < 1) return {};
  std::sort(single_cpu_rates.begin(), single_cpu_rates.end(), std::greater<>());
  const std::size_t used = std::min<std::size_t>(threads, single_cpu_rates.size());
  const double fastest = single_cpu_rates.front();
  const double capacity = std::accumulate(single_cpu_rates.begin(), single_cpu_rates.begin() + used, 0.0);
  if (!(fastest > 0.0)) return {};
  return {rate / fastest, capacity / fastest, rate / capacity};
}

}  // namespace pb::app
