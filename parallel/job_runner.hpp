#pragma once
// Independent jobs on threads of one process: the calibration's evaluations, a study's cases.
#include <cstddef>
#include <functional>

namespace pb::parallel {

// Runs job(0) ... job(count - 1) on `workers` threads of their own (at most `count`), each handing
// out the next job as it comes free. Each worker runs its jobs' OpenMP regions on
// `threads_per_job` threads: that is the worker's own OpenMP setting, so the caller's is never
// changed. A job that throws stops the handing out; the first exception is rethrown once every
// worker has finished the job it held.
void run_jobs(std::size_t count, int workers, int threads_per_job, const std::function<void(std::size_t)>& job);

}  // namespace pb::parallel
