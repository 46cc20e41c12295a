#pragma once
// A spreading case's checkpoint: after its fill a case writes CASE/checkpoint.h5 (the settled,
// trimmed bed as the engine's complete state, io/checkpoint_file.hpp, with what the fill
// reported and the snapshots so far). A case started again while that file is there (the
// process was killed during the spread or the relax) skips the fill and gives the result it
// would have given uninterrupted, bit for bit. The spread and relax stages are not checkpointed
// inside: their running analysis (heap samples, crushed particles, rest timers) lives in the case
// function, so a case killed there loses those stages but never the fill.
#include <cstdint>
#include <string>

#include "core/simulation.hpp"
#include "io/snapshot_file.hpp"

namespace pb::studies {

struct FillRecord {
  std::size_t inserted = 0;    // particles placed in the cloud
  std::size_t spill = 0;       // removed after the fill (outside the reservoir)
  double spill_mass = 0.0;     // kg
  std::int64_t steps = 0;      // of the fill stage
  double simulated_time = 0.0; // s
  double wall_time = 0.0;      // s
  double particle_steps = 0.0;
  bool settled = false;
  std::string git_revision;    // of the build that ran the fill
};

// `key` identifies the fill and its config (fill_key(...).dump()): the cases that differ only in
// blade speed have the same fill.
void write_fill_checkpoint(const std::string& path, const Simulation& sim, const std::string& key,
                           const FillRecord& record, const io::SnapshotRecorder& snaps);
// Restores the filled bed into `sim` (built like the case's) and `snaps`; false, touching nothing,
// if there is no checkpoint, it is unreadable, or it was written for another key.
bool read_fill_checkpoint(const std::string& path, const std::string& key, Simulation& sim,
                          FillRecord& record, io::SnapshotRecorder& snaps);

}  // namespace pb::studies
