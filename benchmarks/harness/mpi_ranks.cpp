#include "benchmarks/harness/mpi_ranks.h"

#include <mpi.h>

#include <cstdlib>

#include "core/error.h"

namespace mcv::bench {
namespace {

bool launched_by_mpi() {
  return std::getenv("OMPI_COMM_WORLD_SIZE") || std::getenv("PMIX_RANK") || std::getenv("PMI_RANK");
}

}  // namespace

Ranks::Ranks() {
  if (!launched_by_mpi()) return;
  int provided = 0;
  // Trials run on several threads of a rank, but only the main thread calls MPI.
  if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
    throw ServiceError("MPI_Init_thread failed (started by mpirun, but MPI could not be initialised)");
  mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Ranks::~Ranks() {
  if (mpi_) MPI_Finalize();
}

int Ranks::all_max(int value) const {
  if (!mpi_) return value;
  int result = value;
  MPI_Allreduce(&value, &result, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return result;
}

}  // namespace mcv::bench
