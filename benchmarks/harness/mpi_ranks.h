#pragma once
// The benchmark's processes: one, or the ranks of an MPI job when mcverify runs under `mpirun` (Open MPI). MPI is
// initialised only when the process was started by an MPI launcher (its environment says so), so a plain run
// never touches MPI. The ranks agree on outcomes by reductions only (no rank waits at a barrier that a failed
// rank would never reach): every phase ends with all_max(status), which every rank calls exactly once.

namespace mcv::bench {

class Ranks {
 public:
  // Initialises MPI when launched by mpirun (OMPI_COMM_WORLD_SIZE, PMIX_RANK or PMI_RANK set); else one rank.
  Ranks();
  ~Ranks();  // MPI_Finalize when initialised
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool mpi() const { return mpi_; }
  // The maximum of `value` over all ranks (the value itself for one rank). Collective: every rank must call it.
  int all_max(int value) const;

 private:
  int rank_ = 0, size_ = 1;
  bool mpi_ = false;
};

}  // namespace mcv::bench
