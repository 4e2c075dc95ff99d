// MPI distribution of the ensemble runner (Debian's OpenMPI, when the build found it).
// `mpirun -np K vibrobed experiment ...`: rank r runs the trials whose global index g has
// g % K == r (combined with --shard i/n: g % (n K) == i + n r), each rank on its own TBB
// threads, every rank writing its own trial files into the shared --out folder; rank 0 locks
// the folder and writes manifest.yaml and failures.txt. Seeds depend on the trial only, so the
// files are those of a one-process run.
#pragma once

#include <string>

#include "vibrobed/experiment/ensemble.hpp"

namespace vibrobed::experiment {

/// MPI for the life of the object, when the process was started by mpirun (OpenMPI's or a PMI
/// launcher's environment); otherwise (or in a build without MPI) a world of one process.
class MpiSession {
 public:
  MpiSession();
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  bool active() const { return active_; }
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// The runner's team hooks over MPI_COMM_WORLD (rank 0 the coordinator).
  RunnerOptions::Team team() const;
  /// This rank's part of `shard` (the job array's part of the plan).
  Shard split(const Shard& shard) const;
  /// Ends every rank at once after an error on this one (a lone rank would leave the others
  /// waiting in a collective); prints `what` with the rank first. Returns only without MPI.
  void abort(const std::string& what) const;

 private:
  bool active_ = false;
  int rank_ = 0, size_ = 1;
};

/// Whether this build has MPI.
bool built_with_mpi();

}  // namespace vibrobed::experiment
