// The sweep of a spreading study: the pending cases in a fixed order, shared among MPI ranks
// (no communication but a barrier and two sums) and run on a pool of threads within each rank.
#include <omp.h>

#include <atomic>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "parallel/job_runner.hpp"
#include "parallel/mpi_world.hpp"
#include "studies/spread_log.hpp"
#include "studies/spread_study.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace pb::studies {

using detail::log_line;

namespace {

// "41.2 deg (chord 36.0 deg)", or the reason there is no steady angle.
std::string steady_angle_text(const json& heap) {
  const json& fit = heap["steady_angle_deg"];
  if (!fit.is_number()) return "none (" + heap.value("plateau_reason", std::string("no plateau")) + ")";
  const json& chord = heap["steady_chord_angle_deg"];
  return format_text("%.1f deg (chord %s)", fit.get<double>(),
                chord.is_number() ? format_text("%.1f deg", chord.get<double>()).c_str() : "n/a");
}

}  // namespace

// ---------------------------------------------------------------- the sweep

std::vector<SpreadCase> schedule_order(const SpreadConfig& cfg) {
  std::vector<SpreadCase> cases = cfg.cases();
  std::stable_sort(cases.begin(), cases.end(), [](const SpreadCase& a, const SpreadCase& b) {
    if (a.blade_speed != b.blade_speed) return a.blade_speed < b.blade_speed;  // slow = long first
    return false;
  });
  return cases;
}

std::vector<int> assign_ranks(const SpreadConfig& cfg, const std::vector<SpreadCase>& ordered, int ranks) {
  // Cost ~ fill + travel time of the blade; the fill is taken as a fixed 0.02 s.
  std::vector<double> load(std::max(1, ranks), 0.0);
  std::vector<int> out;
  for (const SpreadCase& c : ordered) {
    const SpreadingGeometry g = cfg.geometry_for(c);
    const double travel = g.deposition_length + g.zone_gap + g.accumulation_length + g.blade_start_clearance +
                          g.blade_overrun;
    const int r = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
    load[r] += 0.02 + travel / c.blade_speed;
    out.push_back(r);
  }
  return out;
}

SweepOutcome run_spread_sweep(const SpreadConfig& cfg, const SweepOptions& so) {
  SweepOutcome out;
  // Under mpirun (or another launcher) the ranks share the cases; a plain start runs alone.
  const parallel::World world = parallel::world();
  out.rank = world.rank;
  out.ranks = world.size;
  CaseRunOptions base;
  base.quiet = so.quiet;
  base.progress_interval_s = so.progress_interval_s;
  base.fill_dir = (fs::path(so.out_dir) / "fills").string();  // one fill per (gap, seed)
  if (out.ranks > 1) base.log_prefix = "[rank " + std::to_string(out.rank) + "] ";

  const std::vector<SpreadCase> ordered = schedule_order(cfg);
  const std::vector<int> rank_of = assign_ranks(cfg, ordered, out.ranks);
  out.cases = ordered.size();
  std::vector<SpreadCase> pending;
  for (std::size_t k = 0; k < ordered.size(); ++k) {
    if (rank_of[k] != out.rank) continue;
    const SpreadCase& c = ordered[k];
    std::string why;
    if (case_finished(cfg, c, case_directory(so.out_dir, c), &why)) {
      ++out.skipped;
      log_line(base, format_text("skip %s (finished)", c.name.c_str()));
      continue;
    }
    if (why.find("different config") != std::string::npos)
      log_line(base, format_text("rerun %s: %s", c.name.c_str(), why.c_str()));
    pending.push_back(c);
  }

  const int threads = so.threads > 0 ? so.threads : omp_get_max_threads();
  const int jobs =
      std::max(1, std::min<int>(so.jobs > 0 ? so.jobs : threads, static_cast<int>(pending.size())));
  const int per_case = std::max(1, threads / jobs);
  std::mutex failures_mutex;
  std::atomic<std::size_t> started{0};
  CaseRunOptions o = base;
  o.threads = per_case;
  // A failed case is logged and counted; the others still run.
  auto run_case = [&](std::size_t k) {
    const SpreadCase& c = pending[k];
    const std::size_t index = ++started;
    log_line(o, format_text("start %s (%zu of %zu here) on %d thread(s)", c.name.c_str(), index, pending.size(),
                            per_case));
    try {
      const json r = run_spread_case(cfg, c, case_directory(so.out_dir, c), o);
      log_line(o, format_text("done %s in %.1f s wall: steady angle %s, reservoir mass fraction %.3f, "
                              "%zu particles in the bed, %zu crushed",
                              c.name.c_str(), r["wall_time_s"].get<double>(), steady_angle_text(r["heap"]).c_str(),
                              r["reservoir"]["mass_fraction"].get<double>(),
                              r["bed"]["total_particles"].get<std::size_t>(),
                              r["crushed"]["count"].get<std::size_t>()));
    } catch (const std::exception& e) {
      log_line(o, format_text("FAILED %s: %s", c.name.c_str(), e.what()));
      std::lock_guard<std::mutex> lock(failures_mutex);
      out.failures.push_back(c.name + ": " + e.what());
    }
  };
  if (!pending.empty()) {
    log_line(base, format_text("%zu case(s) to run, %d at a time with %d thread(s) each", pending.size(), jobs,
                               per_case));
    parallel::run_jobs(pending.size(), jobs, per_case, run_case);
  }
  out.ran = pending.size() - out.failures.size();
  std::sort(out.failures.begin(), out.failures.end());
  out.failed = out.failures.size();

  parallel::barrier();
  if (out.rank == 0) {
    fs::create_directories(so.out_dir);
    out.summary = write_spread_summary(cfg, so.out_dir);
  }
  // Every rank learns how many cases failed, ran and were skipped anywhere, so all exit alike.
  if (out.ranks > 1) {
    std::vector<long> counts{static_cast<long>(out.failures.size()), static_cast<long>(out.ran),
                             static_cast<long>(out.skipped)};
    parallel::sum(counts);
    out.failed = static_cast<std::size_t>(counts[0]);
    out.ran = static_cast<std::size_t>(counts[1]);
    out.skipped = static_cast<std::size_t>(counts[2]);
  }
  return out;
}

}  // namespace pb::studies
