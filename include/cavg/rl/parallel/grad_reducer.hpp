// The hook of data-parallel training: the collective operations the learners and trainers use to
// keep K worker processes (MPI ranks) in lockstep. The base class is the single-process group
// (one worker, every operation the identity), so code written against it runs unchanged without
// MPI; MpiReducer (mpi_reducer.hpp, built when MPI is found) is the K-process implementation.
//
// Contract of every collective: all workers of the group call it in the same order with
// same-sized arguments; the result is bit-identical on every worker and, for a fixed worker count,
// reproducible (sums are added in rank order in double, independent of the MPI library's
// reduction algorithm).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "cavg/nn/adam.hpp"
#include "cavg/nn/param_store.hpp"

namespace cavg::rl {

class GradientReducer {
 public:
  virtual ~GradientReducer() = default;

  /// This worker's index in [0, size()) and the worker count.
  virtual int rank() const { return 0; }
  virtual int size() const { return 1; }

  /// values <- element-wise sum of every worker's `values`, added in rank order (worker 0 first)
  /// in double. Sizes must agree across workers.
  virtual void sum(std::vector<double>& values) { (void)values; }
  /// bytes <- worker 0's bytes (any size on the other workers).
  virtual void broadcast(std::string& bytes) { (void)bytes; }
  /// Every worker's `bytes`, in rank order, on every worker.
  virtual std::vector<std::string> all_gather(const std::string& bytes) { return {bytes}; }
  /// Every worker's `bytes`, in rank order, on worker 0 only (an empty vector elsewhere). Any
  /// sizes, also beyond 2 GiB in total (for the replay buffers of an off-policy checkpoint).
  virtual std::vector<std::string> gather(const std::string& bytes) { return {bytes}; }
  /// Worker r receives parts[r] of worker 0's `parts` (size() entries there; ignored elsewhere).
  virtual std::string scatter(const std::vector<std::string>& parts) {
    return parts.empty() ? std::string() : parts[0];
  }
};

/// Averages the gradients of `params` over the workers that `participate` (a worker with no
/// samples in its minibatch passes false and contributes nothing; its own gradient is ignored).
/// `stats` (same length on every worker) is averaged the same way and comes back as that mean.
/// Returns the number of participating workers; 0 means nobody had data (gradients and stats are
/// then left zero and the caller must skip its optimiser step). With one worker that participates
/// the gradients and stats are returned unchanged, bit for bit.
int average_gradients(GradientReducer& reducer, nn::ParamStore& params, std::vector<double>& stats,
                      bool participate);

/// Copies worker 0's parameter values (and, when `adam` is non-null, its Adam state) to every
/// worker. Layouts must agree. Used after a resume, where only worker 0 reads the checkpoint.
void broadcast_parameters(GradientReducer& reducer, nn::ParamStore& params, nn::Adam* adam);

/// 64-bit hash of every parameter value's bits, in store order (equal parameters <=> equal hash
/// up to collisions); for checking that the workers hold identical parameters.
std::uint64_t parameter_hash(const nn::ParamStore& params);

/// Collective: true on every worker when `flag` is true on any of them (no collective for one).
bool any_worker(GradientReducer& reducer, bool flag);

/// Collective check of the data-parallel invariant: throws RuntimeError("<where>: the workers'
/// parameters differ ...") on every worker unless all workers hold bit-identical `stores`.
void require_identical_parameters(GradientReducer& reducer,
                                  const std::vector<const nn::ParamStore*>& stores,
                                  const std::string& where);

}  // namespace cavg::rl
