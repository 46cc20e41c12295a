#include "apps/machine_load.hpp"

#include <omp.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "apps/bench_cpus.hpp"

namespace pb::app {
namespace {

struct CpuTimes {
  unsigned long long busy = 0, total = 0;
};

// The per-CPU lines of /proc/stat: cpuN user nice system idle iowait irq softirq steal ...
std::map<int, CpuTimes> read_cpu_times() {
  std::map<int, CpuTimes> out;
  std::ifstream in("/proc/stat");
  std::string line;
  while (std::getline(in, line)) {
    if (line.compare(0, 3, "cpu") != 0 || line.size() < 4 || line[3] < '0' || line[3] > '9') continue;
    std::istringstream fields(line.substr(3));
    int cpu = -1;
    unsigned long long v[8] = {};
    fields >> cpu;
    for (auto& x : v) fields >> x;
    if (!fields && !fields.eof()) continue;
    const unsigned long long idle = v[3] + v[4];
    const unsigned long long busy = v[0] + v[1] + v[2] + v[5] + v[6] + v[7];
    out[cpu] = {busy, busy + idle};
  }
  return out;
}

}  // namespace

std::vector<double> cpu_busy_fractions(double seconds) {
  const auto before = read_cpu_times();
  if (before.empty()) return {};
  std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  const auto after = read_cpu_times();
  std::vector<double> out;
  for (int cpu : allowed_cpus()) {
    const auto a = before.find(cpu), b = after.find(cpu);
    if (a == before.end() || b == after.end() || b->second.total <= a->second.total) continue;
    out.push_back(static_cast<double>(b->second.busy - a->second.busy) /
                  static_cast<double>(b->second.total - a->second.total));
  }
  return out;
}

int free_thread_count(int requested, int cpus, const std::vector<double>& busy) {
  int free = cpus;
  if (!busy.empty()) {
    free = 0;
    for (double f : busy) free += f <= busy_cpu_share ? 1 : 0;
  }
  const int want = requested > 0 ? requested : cpus;
  return std::max(1, std::min(want, free));
}

int threads_to_use(int requested) {
  const int cpus = std::max<int>(1, static_cast<int>(allowed_cpus().size()));
  const int asked = requested > 0 ? requested : omp_get_max_threads();  // OMP_NUM_THREADS, or every CPU
  const char* ignore = std::getenv("POWDERBED_IGNORE_LOAD");
  if (ignore && std::string(ignore) == "1") return asked;
  static std::once_flag sampled;
  static std::vector<double> busy;
  std::call_once(sampled, [] { busy = cpu_busy_fractions(0.25); });
  const int threads = free_thread_count(asked, cpus, busy);
  if (threads < asked) {
    int busy_cpus = 0;
    for (double f : busy) busy_cpus += f > busy_cpu_share ? 1 : 0;
    static std::once_flag told;
    std::call_once(told, [&] {
      std::fprintf(stderr,
                   "powderbed: %d of this process's %d CPU(s) are busy with other work: running on %d thread(s) "
                   "instead of %d (threads waiting for a shared core would slow every step; "
                   "POWDERBED_IGNORE_LOAD=1 takes the count as given)\n",
                   busy_cpus, cpus, threads, asked);
    });
  }
  return threads;
}

BusyCores::BusyCores(int count) {
  for (int k = 0; k < count; ++k) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("bench --busy-cores: cannot start a busy process");
    if (pid == 0) {
      volatile unsigned long long spin = 0;
      for (;;) spin = spin + 1;  // until SIGKILL
    }
    children_.push_back(pid);
  }
  if (count > 0) std::this_thread::sleep_for(std::chrono::milliseconds(300));  // let them take their cores
}

BusyCores::~BusyCores() {
  for (int pid : children_) kill(pid, SIGKILL);
  for (int pid : children_) waitpid(pid, nullptr, 0);
}

}  // namespace pb::app
