// The shared-memory protocol of cavg.VectorEnv (python/cavg/vector.py) in C++: the command and
// done words of the block, their waits (polling, then a futex on the word itself) and the
// worker's serve loop, which steps and resets its env straight into the block with the GIL
// released. Python keeps the rest: starting the workers, the handshake, infos, errors, deaths.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstdint>

#include "py_env.hpp"

namespace cavg::py_vector {

namespace py = pybind11;

// The control words: one 64-byte row of 16 int32 per env, then the parent's row.
// Env row: the parent's command number and the worker's number of the last command it finished,
// the command (an Op), its status (0 done, 1 failed: the worker's message is on its pipe) and
// whether the worker sleeps on its command word.
enum EnvWord { kCmd = 0, kDone = 1, kOp = 2, kStatus = 3, kAsleep = 4 };
// Parent row: whether the parent sleeps on kFinished, whether polling pays (the parent's
// verdict, shared with the workers), and the count of finished commands (the parent's futex).
enum ParentWord { kParentAsleep = 0, kMaySpin = 1, kFinished = 2 };
enum Op { kOpStep = 1, kOpReset = 2, kOpInfo = 3, kOpClose = 4 };
constexpr int kRowWords = 16;

/// A view of the shared block (kept exported while it lives) with the offsets of its buffers,
/// from the layout dict of cavg._vector_worker._layout: name -> (dtype str, shape, offset).
class Block {
 public:
  Block(py::buffer buf, const py::dict& layout, int num_envs);

  /// Parent: posts command `op` numbered `seq` to every env, waking the ones asleep.
  void post(int op, std::int32_t seq);
  /// Parent: validates `actions` (num_envs, max_agents), writes them into the block and posts
  /// a step numbered `seq`. ValueError names the problem (shape, dtype, the first non-finite
  /// entry).
  void post_step(const py::array& actions, std::int32_t seq);
  /// Parent: waits (GIL released) until every env has finished command `seq`: polls for
  /// `spin_s` where the verdict allows, then sleeps on the finished count; returns false after
  /// `slice_s` without them all (the caller checks its workers and calls again).
  bool wait(std::int32_t seq, double spin_s, double slice_s);
  /// Parent, after a post: in host mode (`host_env` not None) runs env 0's command here first,
  /// as run_here() and finishing an info or close at once (an error of env 0 propagates), then
  /// waits as wait() does. Returns -1 when not every env finished within `slice_s`, else
  /// first_failed(). One call per step: the parent's Python between posting and the outputs is
  /// the step's only serial part beside the envs' own.
  int run_and_wait(const py::object& host_env, std::int32_t seq, double spin_s, double slice_s);
  /// The first env whose last finished command failed, or num_envs when none did.
  int first_failed() const;

  /// Worker `index`: serves steps and resets of `env` until a command of another kind (info,
  /// close) comes, which it returns, leaving it unfinished; returns kOpClose when the process
  /// `parent_pid` is no longer its parent. An error propagates with the command unfinished.
  int serve(py_env::PyEnv& env, int index, double spin_s, long parent_pid);
  /// Host mode (env `index` stepped by the parent itself): runs the posted command of row
  /// `index` on `env` (GIL released) and marks it finished if it is a step or a reset; returns
  /// the command, unfinished if of another kind. An error propagates with it unfinished.
  int run_here(py_env::PyEnv& env, int index);
  /// Worker `index`: marks the current command finished with `status`, waking the parent.
  void finish(int index, int status);

 private:
  std::int32_t* row(int i) const { return ctrl_ + static_cast<std::ptrdiff_t>(i) * kRowWords; }
  bool all_done(std::int32_t seq) const;
  void check_env(const py_env::PyEnv& env, int index) const;
  bool next_command(int index, double spin_s, long parent_pid);
  void run_step(py_env::PyEnv& env, int index);
  void run_reset(py_env::PyEnv& env, int index);
  void write_output(const env::EnvOutput& o, int index);

  py::buffer_info info_;
  char* base_ = nullptr;
  std::int32_t* ctrl_ = nullptr;
  int n_ = 0, agents_ = 0, obs_dim_ = 0, slots_ = 0;
  struct Offsets {
    std::ptrdiff_t seed, obs, nbr_idx, nbr_w, alive, reward, done, collided, final_obs,
        final_alive, actions;
  } off_{};
};

/// Binds Block as cavg._core._VectorBlock.
void bind(py::module_& m);

}  // namespace cavg::py_vector
