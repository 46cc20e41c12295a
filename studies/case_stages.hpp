#pragma once
// The stages of a spreading case as the engine runs them (studies/spread_study.cpp puts them
// together): the particle arrays, the fill, a settle with its progress lines, a run that removes
// crushed particles, the result files.
#include <chrono>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/simulation.hpp"
#include "io/progress.hpp"
#include "io/snapshot_file.hpp"
#include "studies/spread_checkpoint.hpp"
#include "studies/spread_config.hpp"
#include "studies/spread_study.hpp"

namespace pb::studies::detail {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

double seconds_since(Clock::time_point t);

struct Arrays {
  std::vector<Vec3> position;
  std::vector<double> radius, mass;
  std::vector<std::int64_t> id;
};

Arrays arrays_of(const Simulation& sim);

// The final state, the snapshots and the case's parameters (io/snapshot_file.hpp), and the XDMF
// description beside them.
void write_case_h5(const std::string& path, const Simulation& sim, const io::ParticleState& final_state,
                   const io::SnapshotRecorder& snaps, const SpreadCase& c);

struct StageStats {
  std::int64_t steps = 0;
  double simulated_time = 0.0;
  double wall_time = 0.0;
  double particle_steps = 0.0;
  bool settled = false;
  json to_json() const {
    return {{"steps", steps},
            {"simulated_time_s", simulated_time},
            {"wall_time_s", wall_time},
            {"particle_steps_per_s", wall_time > 0.0 ? particle_steps / wall_time : 0.0}};
  }
};

// Progress reporting of one stage.
class StageClock {
 public:
  StageClock(const Simulation& sim, const CaseRunOptions& o)
      : o_(o), start_(Clock::now()), t0_(sim.time()), s0_(sim.step_count()) {
    next_report_ = o.progress_interval_s;
  }
  void advanced(std::int64_t steps, std::size_t particles) {
    particle_steps_ += static_cast<double>(steps) * static_cast<double>(particles);
  }
  bool report_due() {
    const double wall = seconds_since(start_);
    if (o_.quiet || wall < next_report_) return false;
    next_report_ = wall + o_.progress_interval_s;
    return true;
  }
  double rate() const {
    const double wall = seconds_since(start_);
    return wall > 0.0 ? particle_steps_ / wall : 0.0;
  }
  // Wall time left at this pace when `fraction` of the stage is done, as text.
  std::string eta(double fraction) const {
    return fraction > 0.0 ? io::format_duration(seconds_since(start_) * (1.0 - fraction) / fraction) : "--";
  }
  StageStats finish(const Simulation& sim, bool settled) const {
    StageStats s;
    s.steps = sim.step_count() - s0_;
    s.simulated_time = sim.time() - t0_;
    s.wall_time = seconds_since(start_);
    s.particle_steps = particle_steps_;
    s.settled = settled;
    return s;
  }

 private:
  const CaseRunOptions& o_;
  Clock::time_point start_;
  double t0_;
  std::int64_t s0_;
  double particle_steps_ = 0.0;
  double next_report_;
};

// Settles until at rest (rest), with a progress line every progress interval and the snapshots.
StageStats settle_stage(Simulation& sim, const RestCriterion& rest, const char* stage, const SpreadCase& c,
                        const CaseRunOptions& o, io::SnapshotRecorder& snaps, double blade_front);

struct Crushed {
  std::int64_t id = 0;
  double diameter = 0.0, mass = 0.0, time = 0.0, blade_front = 0.0;
  Vec3 position = Vec3::Zero();
  std::string wall;              // the wall it overlaps most ("" if none)
  std::int64_t partner_id = -1;  // the particle it was crushed against (-1: a wall)
};

// The wall a particle overlaps most (empty if none).
std::string deepest_wall(const Simulation& sim, const Vec3& x, double radius);

// Runs `steps` steps; a particle whose overlap with a wall reaches the limit is removed (moved
// out of the domain, dropped at the next list rebuild) and logged, if the settings allow.
void run_with_crush(Simulation& sim, std::int64_t steps, const CrushSettings& crush, double blade_front,
                    std::vector<Crushed>& crushed);

// The fill: the seeded cloud above the reservoir, settled until at rest, then the spill removed.
FillRecord fill_stage(Simulation& sim, const SpreadConfig& cfg, const SpreadingLayout& layout, const SpreadCase& c,
                      const CaseRunOptions& o, io::SnapshotRecorder& snaps, double blade_front);

// Copies a case's fill checkpoint to the shared fill folder (a failure is logged, not thrown).
void publish_shared_fill(const std::string& checkpoint, const std::string& shared, const SpreadCase& c,
                         const CaseRunOptions& o);

}  // namespace pb::studies::detail
