// One batch of evaluations (the grid design, or the points a strategy proposes at once): the
// (point, seed) tasks of the points not stored yet are split among the MPI ranks in contiguous
// blocks and run on a small pool of threads within each rank; the angles are then summed over the
// ranks (a task's slots are zero on the ranks that did not run it, and x + 0 is exact), so every
// rank holds the whole batch and continues the search with identical data.
//
// Results do not depend on the number of ranks or threads: every task is deterministic per seed,
// file indices are given in point order before anything runs, and the batch is assembled in order.
// An evaluation whose seeds all ran on one rank is stored by that rank as soon as it completes (a
// killed run loses only the evaluations in flight); one split over ranks is stored after the sum
// by the rank that ran its first seed.
#include <omp.h>

#include <atomic>
#include <chrono>
#include <exception>
#include <stdexcept>
#include <thread>

#include "calibration/search.hpp"
#include "parallel/job_runner.hpp"

namespace pb::calibration::detail {

namespace {

// Rank r runs tasks [n r / ranks, n (r + 1) / ranks).
std::size_t block_begin(std::size_t n, int rank, int ranks) { return n * rank / ranks; }

int block_owner(std::size_t task, std::size_t n, int ranks) {
  int r = 0;
  while (r + 1 < ranks && block_begin(n, r + 1, ranks) <= task) ++r;
  return r;
}

}  // namespace

struct EvaluationStore::Batch {
  std::vector<Evaluation> out;     // one per point, in order
  std::vector<Task> tasks;         // of all ranks, point-major
  std::size_t first = 0, last = 0;  // this rank's tasks
  std::vector<int> remaining;      // this rank's unfinished tasks per point
  std::vector<char> whole;         // every seed of the point runs on this rank
  std::exception_ptr failure;
};

EvaluationStore::Batch EvaluationStore::prepare(const std::vector<std::vector<double>>& points,
                                                const std::string& phase) {
  Batch b;
  b.out.resize(points.size());
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < points.size(); ++i) {
    Evaluation& e = b.out[i];
    e.x = to_x(points[i]);
    e.seeds = s_.seeds;
    e.phase = phase;
    keys.push_back(phase + key(e.x));
    const auto hit = stored_.find(key(e.x));
    if (hit != stored_.end()) {
      e = hit->second;
      e.reused = true;
      e.phase = phase;
      notify(e);
      continue;
    }
    e.index = next_index_++;
    e.per_seed.assign(s_.seeds.size(), {0.0, 0.0});
    for (std::size_t k = 0; k < s_.seeds.size(); ++k) b.tasks.push_back({i, k});
  }
  // The searches are deterministic, so the ranks ask for the same batch; if they did not (e.g.
  // different floating point on unlike machines), the sums below would mix unrelated points.
  check_ranks_agree("the points of a " + phase + " batch (their searches diverged)", keys);
  const std::size_t n = b.tasks.size();
  b.first = block_begin(n, world_.rank, world_.size);
  b.last = block_begin(n, world_.rank + 1, world_.size);
  b.remaining.assign(points.size(), 0);
  for (std::size_t t = b.first; t < b.last; ++t) ++b.remaining[b.tasks[t].point];
  b.whole.assign(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i)
    b.whole[i] = !b.out[i].reused && b.remaining[i] == static_cast<int>(s_.seeds.size());
  return b;
}

void EvaluationStore::run_local(Batch& b) {
  const std::size_t count = b.last - b.first;
  const int workers = std::max(1, std::min<int>(s_.parallel_evaluations, static_cast<int>(count)));
  const int total = s_.threads > 0 ? s_.threads : omp_get_max_threads();
  const int per_task = std::max(1, total / std::max(1, s_.parallel_evaluations));
  auto run_task = [&](std::size_t k) {
    const Task task = b.tasks[b.first + k];
    const auto start = std::chrono::steady_clock::now();
    const auto angles = fn_(b.out[task.point].x, s_.seeds[task.seed]);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::lock_guard<std::mutex> lock(mutex_);
    Evaluation& e = b.out[task.point];
    e.per_seed[task.seed] = angles;
    e.wall_time += wall;
    if (--b.remaining[task.point] == 0 && b.whole[task.point]) {
      finish(e);
      store(e);
      notify(e);
    }
  };
  try {
    parallel::run_jobs(count, workers, per_task, run_task);
  } catch (...) {
    b.failure = std::current_exception();  // shared with the other ranks before it is rethrown
  }
}

void EvaluationStore::gather(Batch& b) {
  const std::size_t n = b.tasks.size();
  // Per task: the two angles and the wall time; last: the number of ranks that failed.
  std::vector<double> sums(3 * n + 1, 0.0);
  for (std::size_t t = b.first; t < b.last; ++t) {
    const Evaluation& e = b.out[b.tasks[t].point];
    sums[3 * t] = e.per_seed[b.tasks[t].seed][0];
    sums[3 * t + 1] = e.per_seed[b.tasks[t].seed][1];
    // A rank knows its seeds' share of a point's wall time: it goes with its first seed there.
    const bool first_here = t == b.first || b.tasks[t - 1].point != b.tasks[t].point;
    sums[3 * t + 2] = first_here ? e.wall_time : 0.0;
  }
  sums[3 * n] = b.failure ? 1.0 : 0.0;
  parallel::sum(sums);  // every rank gets here, failed or not, so none waits forever
  if (b.failure) std::rethrow_exception(b.failure);
  if (sums[3 * n] > 0) throw std::runtime_error("calibration: an evaluation failed on another MPI rank");
  for (auto& e : b.out)
    if (!e.reused) e.wall_time = 0.0;
  for (std::size_t t = 0; t < n; ++t) {
    Evaluation& e = b.out[b.tasks[t].point];
    e.per_seed[b.tasks[t].seed] = {sums[3 * t], sums[3 * t + 1]};
    e.wall_time += sums[3 * t + 2];
  }
  for (std::size_t t = 0; t < n; ++t) {
    const std::size_t i = b.tasks[t].point;
    if (t > 0 && b.tasks[t - 1].point == i) continue;  // once per point, at its first seed
    Evaluation& e = b.out[i];
    finish(e);
    if (!b.whole[i] && block_owner(t, n, world_.size) == world_.rank) store(e);
    if (!b.whole[i]) notify(e);
    stored_[key(e.x)] = e;
  }
}

std::vector<Evaluation> EvaluationStore::evaluate(const std::vector<std::vector<double>>& points,
                                                  const std::string& phase) {
  Batch b = prepare(points, phase);
  run_local(b);
  gather(b);
  for (auto& e : b.out) {
    (e.reused ? reused_ : computed_)++;
    history_.push_back(e);
  }
  return b.out;
}

}  // namespace pb::calibration::detail
