// GradientReducer over an MPI communicator (only with CAVG_HAVE_MPI). Sums are deterministic by
// construction: every rank's vector is gathered on rank 0, added there in rank order in double,
// and the result broadcast, so all ranks receive the same bits whatever reduction algorithm the
// MPI library would have picked for MPI_Allreduce.
#pragma once

#ifdef CAVG_HAVE_MPI

// The C API only (no deprecated C++ bindings, which would need their own library).
#ifndef OMPI_SKIP_MPICXX
#define OMPI_SKIP_MPICXX 1
#endif
#ifndef MPICH_SKIP_MPICXX
#define MPICH_SKIP_MPICXX 1
#endif
#include <mpi.h>

#include "cavg/rl/parallel/grad_reducer.hpp"

namespace cavg::rl {

class MpiReducer : public GradientReducer {
 public:
  /// Uses `comm` (not owned, must outlive the reducer; MPI must be initialised).
  explicit MpiReducer(MPI_Comm comm);

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void sum(std::vector<double>& values) override;
  void broadcast(std::string& bytes) override;
  std::vector<std::string> all_gather(const std::string& bytes) override;
  std::vector<std::string> gather(const std::string& bytes) override;
  std::string scatter(const std::vector<std::string>& parts) override;

 private:
  MPI_Comm comm_;
  int rank_ = 0, size_ = 1;
  std::vector<double> gathered_;
};

}  // namespace cavg::rl

#endif  // CAVG_HAVE_MPI
