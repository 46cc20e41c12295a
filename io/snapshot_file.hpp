#pragma once
// A result file with a final particle state and snapshots (HDF5), as the spreading study writes:
//   the particle-state layout of hdf5_writer.hpp (the final state; read_particle_state reads it),
//   root attributes: the given strings and numbers (e.g. the case's name, speed and gap),
//   /snapshots (attribute interval_s) / NNNNNN:
//     position, velocity N x 3 float64, diameter N float64, id N int64 (sorted by id);
//     attributes time_s, step, stage and the snapshot's own numbers (e.g. blade_front_x_m).
//   /xdmf_connectivity  0, 1, ..., M - 1 int64, M the largest particle count of the final state
//     and the snapshots: the particles' Polyvertex connectivity that the .xmf refers to
//     (io/xdmf.hpp).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/simulation.hpp"
#include "io/hdf5_writer.hpp"

namespace pb::io {

struct StateSnapshot {
  double time = 0.0;  // s
  std::int64_t step = 0;
  std::string stage;
  std::vector<std::pair<std::string, double>> numbers;  // extra attributes, SI
  std::vector<Vec3> wall_offsets;  // each wall's motion so far (for the XDMF wall surfaces)
  ParticleState state;             // config and seeds are not written per snapshot
};

// Takes a snapshot whenever the simulated time has reached the next multiple of `interval`
// (interval <= 0: never). Call offer() between chunks of steps.
class SnapshotRecorder {
 public:
  explicit SnapshotRecorder(double interval) : interval_(interval) {}
  void offer(const Simulation& sim, const std::string& stage,
             std::vector<std::pair<std::string, double>> numbers = {});
  double interval() const { return interval_; }
  const std::vector<StateSnapshot>& snapshots() const { return snapshots_; }
  // The time of the next snapshot; with restore(), what a checkpoint needs to carry on.
  double next_time() const { return next_; }
  void restore(double next_time, std::vector<StateSnapshot> snapshots) {
    next_ = next_time;
    snapshots_ = std::move(snapshots);
  }

 private:
  double interval_;
  double next_ = 0.0;
  std::vector<StateSnapshot> snapshots_;
};

struct ResultAttributes {
  std::vector<std::pair<std::string, std::string>> strings;
  std::vector<std::pair<std::string, double>> numbers;
};

// Writes PATH.partial and renames it to PATH, so PATH is either absent or complete.
// Throws std::runtime_error on failure (nothing is left behind).
void write_state_with_snapshots(const std::string& path, const ParticleState& final_state,
                                const std::vector<StateSnapshot>& snapshots, double interval_s,
                                const ResultAttributes& attributes);

// The above, then PATH with .xmf for .h5 beside it (io/xdmf.hpp): every snapshot and the final
// state of `sim` as one time series, with the walls where they were.
void write_result_files(const std::string& path, const Simulation& sim, const ParticleState& final_state,
                        const SnapshotRecorder& recorder, const ResultAttributes& attributes);

}  // namespace pb::io
