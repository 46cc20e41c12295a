#include "apps/bench_cpus.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <functional>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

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

double round_trip_ns(int cpu_a, int cpu_b) {
  const std::vector<int> cpus = allowed_cpus();
  for (int cpu : {cpu_a, cpu_b})
    if (std::find(cpus.begin(), cpus.end(), cpu) == cpus.end())
      throw std::invalid_argument("CPU " + std::to_string(cpu) + " is not in this process's mask");
  if (cpu_a == cpu_b) throw std::invalid_argument("a round trip needs two different CPUs");
  constexpr long trips = 20000;
  constexpr int blocks = 5;
  alignas(64) std::atomic<long> flag{0};
  std::vector<double> ns;
  // The partner answers each odd value with the next even one.
  std::thread partner([&] {
    // Both CPUs are in the mask, so pinning fails only if the mask changed meanwhile; the partner
    // then answers from wherever it runs rather than leave the caller spinning.
    std::optional<PinnedToCpu> pin;
    try {
      pin.emplace(cpu_b);
    } catch (const std::runtime_error&) {
    }
    for (long k = 0; k < trips * blocks; ++k) {
      while (flag.load(std::memory_order_acquire) != 2 * k + 1) {
      }
      flag.store(2 * k + 2, std::memory_order_release);
    }
  });
  {
    const PinnedToCpu pin(cpu_a);
    for (int block = 0; block < blocks; ++block) {
      const auto start = std::chrono::steady_clock::now();
      for (long k = block * trips; k < (block + 1) * trips; ++k) {
        flag.store(2 * k + 1, std::memory_order_release);
        while (flag.load(std::memory_order_acquire) != 2 * k + 2) {
        }
      }
      ns.push_back(std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count() / trips);
    }
  }
  partner.join();
  std::sort(ns.begin(), ns.end());
  return ns[blocks / 2];
}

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
