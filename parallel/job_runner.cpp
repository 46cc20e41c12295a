#include "parallel/job_runner.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace pb::parallel {

void run_jobs(std::size_t count, int workers, int threads_per_job, const std::function<void(std::size_t)>& job) {
  if (count == 0) return;
  const std::size_t team = std::clamp<std::size_t>(static_cast<std::size_t>(std::max(workers, 1)), 1, count);
  std::atomic<std::size_t> next{0};
  std::mutex failure_mutex;
  std::exception_ptr failure;
  auto worker = [&] {
    omp_set_num_threads(std::max(threads_per_job, 1));  // this worker thread's own setting
    for (std::size_t k; (k = next++) < count;) {
      try {
        job(k);
      } catch (...) {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure) failure = std::current_exception();
        next = count;  // hand out no more
      }
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(team);
  for (std::size_t w = 0; w < team; ++w) pool.emplace_back(worker);
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace pb::parallel
