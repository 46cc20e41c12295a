#pragma once
// The spreading study as data: a list of cases (blade speed x layer gap x seed), each its own
// simulation writing its own result (DIR/cases/<name>/result.h5 and result.json, atomically);
// the summary (DIR/summary.json) is aggregated from those files alone.
//
// A case: fill (the seeded cloud above the reservoir, settled until at rest), spread (the blade
// from its parking place behind the reservoir across the deposition pocket at the set speed,
// sampling the heap in front of it), relax (until at rest), then the analysis of bed_analysis.hpp.
//
// Cases run concurrently on one machine, each with its own share of the threads, and across
// machines as MPI ranks when built with POWDERBED_WITH_MPI (each rank takes a fixed share of the
// case list; DIR must be on a file system all ranks see). A case's result does not depend on
// where or next to what it runs: the engine's sums are ordered per particle, so its result is
// the same for any thread count (tests/test_spread_study.cpp checks 1 against 2 threads).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "studies/spread_config.hpp"

namespace pb::studies {

struct CaseRunOptions {
  int threads = 1;  // OpenMP threads of this case; <= 0: leave the current setting
  bool quiet = false;
  double progress_interval_s = 10.0;  // wall seconds between progress lines on stderr
  std::string log_prefix;             // put before every line (e.g. the MPI rank)
  bool keep_checkpoint = false;       // keep CASE/checkpoint.h5 (the filled bed) after the case
  // Where filled beds are shared between cases that differ only in blade speed (the fill does not
  // depend on it: the blade is parked until the spread). Empty: every case fills its own bed.
  std::string fill_dir;
};

// What a case's result depends on: its point's config without the sweep, and (speed, gap, seed).
nlohmann::json case_key(const SpreadConfig& study, const SpreadCase& c);
// What a case's fill depends on: its point's config without the sweep and the keys only the
// spread reads (analysis, relax, crush), the layer gap and the seed.
nlohmann::json fill_key(const SpreadConfig& study, const SpreadCase& c);
// A point's swept settings as {key: value} (numbers as numbers, ~ as null).
nlohmann::json swept_json(const SpreadPoint& p);
// FILL_DIR/gap<gap>-seed<seed>-<hash of fill_key>.h5: the filled bed shared by the cases with
// this fill key, a checkpoint like CASE/checkpoint.h5 (studies/spread_checkpoint.hpp).
std::string shared_fill_path(const std::string& fill_dir, const SpreadConfig& config, const SpreadCase& c);
// DIR/cases/<name>
std::string case_directory(const std::string& out_dir, const SpreadCase& c);
// True when case_dir holds result.json and result.h5 of this case made with this config.
bool case_finished(const SpreadConfig& config, const SpreadCase& c, const std::string& case_dir,
                   std::string* reason = nullptr);

// Runs one case and writes case_dir/result.h5 (the final state, /snapshots/NNNNNN at the set
// cadence) and then case_dir/result.json; returns the JSON. Throws BlowUpError on a blow-up.
// After the fill it writes case_dir/checkpoint.h5 and resumes from it when started again
// (studies/spread_checkpoint.hpp); the file is removed once result.json is written. With
// options.fill_dir set, a case whose filled bed is already there (made by a case at another
// blade speed) starts from it, and a case that fills publishes its bed there; result.json's
// fill_reused_from names the file a reused bed came from (null when the fill ran in the case).
nlohmann::json run_spread_case(const SpreadConfig& config, const SpreadCase& c, const std::string& case_dir,
                               const CaseRunOptions& options = {});

// The summary's `cases` from per-case results (result.json contents): one entry per
// (speed, gap) in the config's order with the mean and sample standard deviation over the
// seeds found. Pure: the tests feed it synthetic results.
nlohmann::json aggregate_spread(const SpreadConfig& config, const std::vector<nlohmann::json>& results);
// Reads the results of the config's finished cases under out_dir, writes out_dir/summary.json.
nlohmann::json write_spread_summary(const SpreadConfig& config, const std::string& out_dir);

struct SweepOptions {
  std::string out_dir;
  int threads = 0;  // threads of this process (rank); <= 0: OpenMP's default
  int jobs = 0;     // cases at once; <= 0: as many as threads allow (one thread each at least)
  bool quiet = false;
  double progress_interval_s = 10.0;
};

struct SweepOutcome {
  std::size_t cases = 0, ran = 0, skipped = 0;  // over all ranks
  std::vector<std::string> failures;            // "CASE: message" of this rank's cases
  std::size_t failed = 0;                       // cases failed on any rank
  int rank = 0, ranks = 1;
  nlohmann::json summary;  // on rank 0
};

// Runs the unfinished cases of this rank's share, then (rank 0) writes the summary.
SweepOutcome run_spread_sweep(const SpreadConfig& config, const SweepOptions& options);

// Case order for scheduling: the most expensive first (blade travel time), ties by name.
std::vector<SpreadCase> schedule_order(const SpreadConfig& config);
// The rank that runs each case of schedule_order (greedy: the least loaded rank takes the next).
std::vector<int> assign_ranks(const SpreadConfig& config, const std::vector<SpreadCase>& ordered, int ranks);

}  // namespace pb::studies
