// The process group of a data-parallel run, usable whether or not the build has MPI.
//
// A ParallelSession initialises MPI only when the build has it (CAVG_HAVE_MPI) AND the process was
// started by an MPI launcher (mpirun/mpiexec/srun set OMPI_COMM_WORLD_SIZE, PMI_SIZE or
// PMIX_RANK); otherwise it is the single-process group and no MPI call is made, so a plain
// `cavg train` never needs an MPI runtime.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "cavg/rl/parallel/grad_reducer.hpp"

namespace cavg::rl {

/// True when the binary was built with MPI support.
bool mpi_built();
/// True when the environment shows an MPI launcher started this process.
bool launched_by_mpi();
/// Extra launcher flags for running more ranks than cores on one machine (Open MPI:
/// --oversubscribe; empty for other MPI libraries and for builds without MPI).
std::vector<std::string> mpi_oversubscribe_flags();

class ParallelSession {
 public:
  /// Initialises MPI (MPI_COMM_WORLD) when mpi_built() && launched_by_mpi(). At most one live
  /// session per process (std::logic_error otherwise; MPI cannot be re-initialised).
  ParallelSession();
  /// Finalises MPI when this session initialised it.
  ~ParallelSession();
  ParallelSession(const ParallelSession&) = delete;
  ParallelSession& operator=(const ParallelSession&) = delete;

  int rank() const { return reducer_->rank(); }
  int size() const { return reducer_->size(); }
  /// The group's collectives (the single-process no-op reducer without MPI).
  GradientReducer& reducer() { return *reducer_; }
  /// Terminates every process of the group with `exit_code` (MPI_Abort) when size() > 1; a
  /// no-op for a single process. For an error on one rank, which would leave the others blocked
  /// in a collective.
  void abort_group(int exit_code);

 private:
  bool initialised_mpi_ = false;
  std::unique_ptr<GradientReducer> reducer_;
};

}  // namespace cavg::rl
