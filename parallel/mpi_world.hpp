#pragma once
// The one place that talks to MPI (used by the spreading study and the calibration). Outside
// core/ on purpose: the engine stays Eigen + OpenMP only. Every function works in a build without
// MPI and in a plain start without mpirun: there the process is rank 0 of 1 and the collectives
// are no-ops. Collectives must be called by every rank in the same order, from the main thread
// (MPI is initialised with MPI_THREAD_FUNNELED).
#include <cstdint>
#include <vector>

namespace pb::parallel {

// True when this build can distribute work over MPI ranks (POWDERBED_WITH_MPI).
bool mpi_built();

struct World {
  int rank = 0, size = 1;
};

// Under a launcher (mpirun of Open MPI, or a PMI/PMIx one) initialises MPI once (finalised at
// exit) and returns this rank; otherwise {0, 1}. Detection by the launcher's environment keeps a
// plain start from initialising MPI at all.
World world();

// Waits for every rank.
void barrier();

// Element-wise sums over the ranks, in place; every rank gets the result.
void sum(std::vector<double>& values);
void sum(std::vector<long>& values);

// True when `value` is the same on every rank (to catch ranks whose searches diverged).
bool same_on_all_ranks(std::uint64_t value);

}  // namespace pb::parallel
