// Two lanes of work for the update: the actor's and the critic's passes of a minibatch are
// independent (separate parameters, separate buffers), so with nn threads = 2 the critic's run
// on a helper thread while the caller runs the actor's. Each lane's arithmetic is exactly the
// single-threaded one, so results do not depend on the thread count (tested).
//
// Process-wide like the GEMM backend: set_threads() once at start-up (cavg train, bench; the
// sweep's children through CAVG_THREADS, see default_threads()).
#pragma once

#include <functional>

namespace cavg::nn {

/// 1 (everything on the calling thread, the default) or 2 (a persistent helper thread runs the
/// second lane). std::invalid_argument for any other value.
void set_threads(int n);
int threads();
/// The thread count a command uses: CAVG_THREADS when set (1 or 2, else std::invalid_argument
/// naming it); otherwise 1 in an MPI rank of a world larger than 1 (OMPI_COMM_WORLD_SIZE,
/// PMI_SIZE or PMIX_SIZE), else 2 when this process may run on at least 2 CPUs, else 1.
int default_threads();

/// Runs a() on the calling thread and b() on the helper thread (threads() == 2), or a() then b()
/// (threads() == 1), and returns when both are done. An exception of either is rethrown here
/// (a's first) after both have finished. Not re-entrant: lanes() may not be called from a lane.
void lanes(const std::function<void()>& a, const std::function<void()>& b);

/// Starts `job` on the helper thread (threads() == 2) and returns at once, or runs it right
/// here (threads() == 1). wait_background() returns when it is done and rethrows its
/// exception, in both cases. One job at a time: lanes(), set_threads() and another
/// run_in_background() before wait_background() are std::logic_error. The rollout runs the
/// critic's passes this way, beside the actor and SUMO.
void run_in_background(std::function<void()> job);
void wait_background();

}  // namespace cavg::nn
