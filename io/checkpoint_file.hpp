#pragma once
// Checkpoint files: a Simulation's complete state (core/simulation_state.hpp) plus what the
// command that runs it needs to carry on (its snapshots so far, its counters, the scene it ran).
//
// Format: HDF5, like every other result, so a checkpoint can be inspected with h5dump/h5py and
// doubles are stored as IEEE binary64 exactly (no text round trip). Root attributes
// `format` = "powderbed-checkpoint" and `format_version` (checkpoint_format_version) guard
// against reading anything else or an older layout; the root attribute `scene` holds the
// resolved scene/config the run was started from (compared on resume). Layout:
//   /state                 one dataset per array of SimulationState (N x 3 float64 for vectors,
//                          N for scalars, in the engine's slot order), attributes for scalars
//   /counters/values       the command's own numbers (e.g. particle_steps), names in the
//                          attribute values_names (one per line)
//   /snapshots             attribute next_s; NNNNNN groups with the snapshot arrays
// Written to PATH.tmp and renamed (io/atomic_file.hpp), so PATH is always a complete checkpoint.
#include <string>
#include <utility>
#include <vector>

#include "core/simulation_state.hpp"
#include "io/snapshot_file.hpp"

namespace pb::io {

inline constexpr int checkpoint_format_version = 1;

struct Checkpoint {
  SimulationState state;
  std::string scene;                                     // resolved YAML, compared on resume
  std::vector<std::pair<std::string, double>> counters;  // the command's bookkeeping
  double snapshot_next = 0.0;                            // SnapshotRecorder::next_time()
  std::vector<StateSnapshot> snapshots;
  // Set by read_checkpoint: the revision of the build that wrote the file (write_checkpoint
  // always records this build's).
  std::string written_by_git_revision;

  // The counter's value, or `fallback` if absent.
  double counter(const std::string& name, double fallback = 0.0) const;
};

// Throws std::runtime_error on failure (any previous PATH is left as it was).
void write_checkpoint(const std::string& path, const Checkpoint& checkpoint);
// Throws std::runtime_error if PATH is missing, not a checkpoint, or of another format version.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace pb::io
