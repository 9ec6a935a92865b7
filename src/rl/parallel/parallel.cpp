#include "cavg/rl/parallel/parallel.hpp"

#include <cstdlib>
#include <stdexcept>

#ifdef CAVG_HAVE_MPI
#include "cavg/rl/parallel/mpi_reducer.hpp"
#endif

namespace cavg::rl {

namespace {
bool g_session_live = false;  // MPI allows one initialisation per process
}  // namespace

bool mpi_built() {
#ifdef CAVG_HAVE_MPI
  return true;
#else
  return false;
#endif
}

bool launched_by_mpi() {
  for (const char* var : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK", "MPI_LOCALNRANKS"}) {
    if (std::getenv(var) != nullptr) return true;
  }
  return false;
}

std::vector<std::string> mpi_oversubscribe_flags() {
#if defined(CAVG_HAVE_MPI) && defined(OMPI_MAJOR_VERSION)
  return {"--oversubscribe"};
#else
  return {};
#endif
}

ParallelSession::ParallelSession() {
  if (g_session_live) throw std::logic_error("ParallelSession: a session is already live");
#ifdef CAVG_HAVE_MPI
  if (launched_by_mpi()) {
    int already = 0;
    MPI_Initialized(&already);
    if (!already) {
      if (MPI_Init(nullptr, nullptr) != MPI_SUCCESS) throw std::runtime_error("MPI_Init failed");
      initialised_mpi_ = true;
    }
    reducer_ = std::make_unique<MpiReducer>(MPI_COMM_WORLD);
  }
#endif
  if (!reducer_) reducer_ = std::make_unique<GradientReducer>();
  g_session_live = true;
}

ParallelSession::~ParallelSession() {
  reducer_.reset();
#ifdef CAVG_HAVE_MPI
  if (initialised_mpi_) MPI_Finalize();
#endif
  g_session_live = false;
}

void ParallelSession::abort_group(int exit_code) {
#ifdef CAVG_HAVE_MPI
  if (size() > 1) MPI_Abort(MPI_COMM_WORLD, exit_code);
#else
  (void)exit_code;
#endif
}

}  // namespace cavg::rl
