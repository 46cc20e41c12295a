// MPI helpers. Open MPI's blocking collectives spin on the CPU while they wait; a rank that has
// finished its share would then take a core from the ranks still computing (this project runs
// several ranks on one small machine). So every collective is started non-blocking and polled
// with short sleeps: a few milliseconds of latency per call, no core burnt.
#include "parallel/mpi_world.hpp"

#include <chrono>
#include <cstdlib>
#include <thread>

#ifdef POWDERBED_WITH_MPI
#include <mpi.h>
#endif

namespace pb::parallel {

bool mpi_built() {
#ifdef POWDERBED_WITH_MPI
  return true;
#else
  return false;
#endif
}

#ifdef POWDERBED_WITH_MPI
namespace {

bool launched() {
  static const bool yes = std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMI_SIZE") || std::getenv("PMIX_RANK");
  return yes;
}

void wait(MPI_Request& request) {
  for (int done = 0;;) {
    MPI_Test(&request, &done, MPI_STATUS_IGNORE);
    if (done) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
}

}  // namespace

World world() {
  static const World w = [] {
    World out;
    if (!launched()) return out;
    int ready = 0;
    MPI_Initialized(&ready);
    if (!ready) {
      int provided = 0;
      MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
      std::atexit([] {
        int finalized = 0;
        MPI_Finalized(&finalized);
        if (!finalized) MPI_Finalize();
      });
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &out.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &out.size);
    return out;
  }();
  return w;
}

void barrier() {
  if (world().size < 2) return;
  MPI_Request request;
  MPI_Ibarrier(MPI_COMM_WORLD, &request);
  wait(request);
}

void sum(std::vector<double>& values) {
  if (world().size < 2 || values.empty()) return;
  MPI_Request request;
  MPI_Iallreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD,
                 &request);
  wait(request);
}

void sum(std::vector<long>& values) {
  if (world().size < 2 || values.empty()) return;
  MPI_Request request;
  MPI_Iallreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_LONG, MPI_SUM, MPI_COMM_WORLD,
                 &request);
  wait(request);
}

bool same_on_all_ranks(std::uint64_t value) {
  if (world().size < 2) return true;
  std::uint64_t low = value, high = value;
  MPI_Request requests[2];
  MPI_Iallreduce(MPI_IN_PLACE, &low, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD, &requests[0]);
  MPI_Iallreduce(MPI_IN_PLACE, &high, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD, &requests[1]);
  wait(requests[0]);
  wait(requests[1]);
  return low == high;
}

#else  // a build without MPI: one process

World world() { return {}; }
void barrier() {}
void sum(std::vector<double>&) {}
void sum(std::vector<long>&) {}
bool same_on_all_ranks(std::uint64_t) { return true; }

#endif

}  // namespace pb::parallel
