#include "studies/spread_checkpoint.hpp"

#include <filesystem>

#include "io/checkpoint_file.hpp"

namespace pb::studies {

void write_fill_checkpoint(const std::string& path, const Simulation& sim, const std::string& key,
                           const FillRecord& r, const io::SnapshotRecorder& snaps) {
  io::Checkpoint c;
  c.state = sim.save_state();
  c.scene = key;
  c.counters = {{"inserted", static_cast<double>(r.inserted)},
                {"spill", static_cast<double>(r.spill)},
                {"spill_mass_kg", r.spill_mass},
                {"fill_steps", static_cast<double>(r.steps)},
                {"fill_simulated_time_s", r.simulated_time},
                {"fill_wall_time_s", r.wall_time},
                {"fill_particle_steps", r.particle_steps},
                {"fill_settled", r.settled ? 1.0 : 0.0}};
  c.snapshot_next = snaps.next_time();
  c.snapshots = snaps.snapshots();
  io::write_checkpoint(path, c);
}

bool read_fill_checkpoint(const std::string& path, const std::string& key, Simulation& sim, FillRecord& r,
                          io::SnapshotRecorder& snaps) {
  if (!std::filesystem::exists(path)) return false;
  io::Checkpoint c;
  try {
    c = io::read_checkpoint(path);
  } catch (const std::exception&) {
    return false;  // a damaged checkpoint costs the fill, nothing else
  }
  if (c.scene != key) return false;
  try {
    sim.restore_state(c.state);
  } catch (const std::invalid_argument&) {
    return false;  // restore_state checks before it changes anything
  }
  // Counts below 2^53 are exact in a double.
  r.inserted = static_cast<std::size_t>(c.counter("inserted"));
  r.spill = static_cast<std::size_t>(c.counter("spill"));
  r.spill_mass = c.counter("spill_mass_kg");
  r.steps = static_cast<std::int64_t>(c.counter("fill_steps"));
  r.simulated_time = c.counter("fill_simulated_time_s");
  r.wall_time = c.counter("fill_wall_time_s");
  r.particle_steps = c.counter("fill_particle_steps");
  r.settled = c.counter("fill_settled") != 0.0;
  r.git_revision = c.written_by_git_revision;
  snaps.restore(c.snapshot_next, c.snapshots);
  return true;
}

}  // namespace pb::studies
