#include "vibrobed/experiment/mpi_team.hpp"

#include <fmt/core.h>

#include <cstdlib>
#include <stdexcept>
#include <vector>

#ifdef VIBROBED_WITH_MPI
// The C API only: OpenMPI's deprecated C++ bindings would need libmpi_cxx.
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace vibrobed::experiment {

bool built_with_mpi() {
#ifdef VIBROBED_WITH_MPI
  return true;
#else
  return false;
#endif
}

namespace {
// Started by a launcher: OpenMPI's mpirun, PMIx or PMI (Slurm's srun --mpi=...).
bool launched_by_mpirun() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}
}  // namespace

MpiSession::MpiSession() {
#ifdef VIBROBED_WITH_MPI
  if (!launched_by_mpirun()) return;
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized == 0) {
    int provided = 0;
    // Only the main thread calls MPI; the trials run on TBB's threads.
    if (MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided) != MPI_SUCCESS)
      throw std::runtime_error("MPI_Init_thread failed");
  }
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  active_ = true;
#endif
}

MpiSession::~MpiSession() {
#ifdef VIBROBED_WITH_MPI
  if (active_) MPI_Finalize();
#endif
}

Shard MpiSession::split(const Shard& shard) const {
  Shard s;
  s.count = shard.count * size_;
  s.index = shard.index + shard.count * rank_;
  return s;
}

void MpiSession::abort(const std::string& what) const {
  fmt::print(stderr, "vibrobed: error (rank {} of {}): {}\n", rank_, size_, what);
#ifdef VIBROBED_WITH_MPI
  if (active_ && size_ > 1) MPI_Abort(MPI_COMM_WORLD, 1);
#endif
}

RunnerOptions::Team MpiSession::team() const {
  RunnerOptions::Team t;
  t.coordinator = rank_ == 0;
#ifdef VIBROBED_WITH_MPI
  if (!active_ || size_ == 1) return t;
  t.all_ok = [](bool ok) {
    int mine = ok ? 1 : 0, all = 0;
    MPI_Allreduce(&mine, &all, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD);
    return all == 1;
  };
  const int rank = rank_, size = size_;
  t.gather = [rank, size](const std::string& text) {
    int length = static_cast<int>(text.size());
    std::vector<int> lengths(static_cast<std::size_t>(size)), offsets(lengths.size());
    MPI_Gather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
    std::vector<char> all;
    if (rank == 0) {
      int total = 0;
      for (std::size_t r = 0; r < lengths.size(); ++r) {
        offsets[r] = total;
        total += lengths[r];
      }
      all.resize(static_cast<std::size_t>(total));
    }
    MPI_Gatherv(text.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR,
                0, MPI_COMM_WORLD);
    std::vector<std::string> parts;
    if (rank == 0)
      for (std::size_t r = 0; r < lengths.size(); ++r)
        parts.emplace_back(all.data() + offsets[r], static_cast<std::size_t>(lengths[r]));
    return parts;
  };
#endif
  return t;
}

}  // namespace vibrobed::experiment
