// cavg.VectorEnv's shared-memory protocol (python/py_vector.hpp).
//
// Ordering: every word is accessed through a sequentially consistent atomic_ref, so a sleeper's
// "I sleep" store and its futex's re-check of the word cannot both be missed by the poster's
// "new value" store and its "is anyone asleep" load: no wake-up is lost, and no sleeper needs to
// nap and re-check.
#include "py_vector.hpp"

#include <pybind11/stl.h>

#include <linux/futex.h>
#include <sched.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstring>
#include <string>

namespace cavg::py_vector {

namespace {

using Clock = std::chrono::steady_clock;

std::int32_t load(std::int32_t* w) { return std::atomic_ref<std::int32_t>(*w).load(); }
void store(std::int32_t* w, std::int32_t v) { std::atomic_ref<std::int32_t>(*w).store(v); }

// Sleeps while *w == expected, for at most timeout_s (a shared, not process-private, futex).
void futex_wait(std::int32_t* w, std::int32_t expected, double timeout_s) {
  const double t = timeout_s > 0.0 ? timeout_s : 0.0;
  timespec ts{static_cast<time_t>(t), static_cast<long>((t - std::floor(t)) * 1e9)};
  syscall(SYS_futex, w, FUTEX_WAIT, expected, &ts, nullptr, 0);
}
void futex_wake_all(std::int32_t* w) { syscall(SYS_futex, w, FUTEX_WAKE, INT_MAX, nullptr, nullptr, 0); }

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#endif
}

// Polls ready() for up to spin_s seconds, yielding the CPU after every poll: a process that
// shares its core (the parent with one worker when the workers fill the cores) gets it back at
// once, where yielding every 64 polls kept it waiting (docs/python.md); returns ready()'s last
// value.
template <typename F>
bool spin(F&& ready, double spin_s) {
  if (ready()) return true;
  if (spin_s <= 0.0) return false;
  const auto end = Clock::now() + std::chrono::duration<double>(spin_s);
  while (true) {
    cpu_relax();
    if (ready()) return true;
    if (Clock::now() >= end) return false;
    sched_yield();
  }
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The offset of buffer `name` in the layout, checked against the dtype and shape it must have.
std::ptrdiff_t offset_of(const py::dict& layout, const char* name, const char* dtype,
                         std::initializer_list<py::ssize_t> shape) {
  if (!layout.contains(name)) throw py::value_error(std::string("VectorEnv block: no buffer ") + name);
  const py::tuple spec = layout[name].cast<py::tuple>();
  const std::string dt = spec[0].cast<std::string>();
  const std::vector<py::ssize_t> got = spec[1].cast<std::vector<py::ssize_t>>();
  if (dt != dtype || got != std::vector<py::ssize_t>(shape))
    throw py::value_error(std::string("VectorEnv block: buffer ") + name + " has dtype " + dt +
                          ", expected " + dtype + " of another shape");
  return spec[2].cast<std::ptrdiff_t>();
}

}  // namespace

Block::Block(py::buffer buf, const py::dict& layout, int num_envs) : info_(buf.request(true)), n_(num_envs) {
  base_ = static_cast<char*>(info_.ptr);
  const py::tuple obs = layout["obs"].cast<py::tuple>();
  const auto obs_shape = obs[1].cast<std::vector<py::ssize_t>>();
  const auto idx_shape = layout["nbr_idx"].cast<py::tuple>()[1].cast<std::vector<py::ssize_t>>();
  if (obs_shape.size() != 3 || idx_shape.size() != 3)
    throw py::value_error("VectorEnv block: obs and nbr_idx must be 3-d");
  agents_ = static_cast<int>(obs_shape[1]);
  obs_dim_ = static_cast<int>(obs_shape[2]);
  slots_ = static_cast<int>(idx_shape[2]);
  const py::ssize_t n = n_, a = agents_, d = obs_dim_, k = slots_;
  ctrl_ = reinterpret_cast<std::int32_t*>(base_ + offset_of(layout, "ctrl", "<i4", {n + 1, kRowWords}));
  off_.seed = offset_of(layout, "seed", "<u8", {n});
  off_.obs = offset_of(layout, "obs", "<f4", {n, a, d});
  off_.nbr_idx = offset_of(layout, "nbr_idx", "<i4", {n, a, k});
  off_.nbr_w = offset_of(layout, "nbr_w", "<f4", {n, a, k});
  off_.alive = offset_of(layout, "alive", "<f4", {n, a});
  off_.reward = offset_of(layout, "reward", "<f4", {n});
  off_.done = offset_of(layout, "done", "|b1", {n});
  off_.collided = offset_of(layout, "collided", "|b1", {n});
  off_.final_obs = offset_of(layout, "final_obs", "<f4", {n, a, d});
  off_.final_alive = offset_of(layout, "final_alive", "<f4", {n, a});
  off_.actions = offset_of(layout, "actions", "<f4", {n, a});
}

void Block::post(int op, std::int32_t seq) {
  for (int i = 0; i < n_; ++i) {
    store(row(i) + kOp, op);  // before the number: a worker reads them in that order
    store(row(i) + kCmd, seq);
  }
  for (int i = 0; i < n_; ++i) {
    if (load(row(i) + kAsleep)) futex_wake_all(row(i) + kCmd);
  }
}

void Block::post_step(const py::array& actions, std::int32_t seq) {
  const char kind = actions.dtype().kind();
  if (actions.ndim() != 2 || actions.shape(0) != n_ || actions.shape(1) != agents_)
    throw py::value_error("VectorEnv.step: actions: expected shape (" + std::to_string(n_) + ", " +
                          std::to_string(agents_) + "), got " + py_env::shape_str(actions));
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error("VectorEnv.step: actions: expected a float array, got " +
                          py::str(actions.dtype()).cast<std::string>());
  const auto a = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(actions);
  if (!a) throw py::error_already_set();
  const float* src = a.data();
  for (int i = 0; i < n_; ++i) {
    for (int s = 0; s < agents_; ++s) {
      if (!std::isfinite(src[i * agents_ + s]))
        throw py::value_error("VectorEnv.step: actions[" + std::to_string(i) + ", " +
                              std::to_string(s) + "] (env " + std::to_string(i) + ", slot " +
                              std::to_string(s) + ") is not finite");
    }
  }
  std::memcpy(base_ + off_.actions, src, sizeof(float) * n_ * agents_);
  post(kOpStep, seq);
}

bool Block::all_done(std::int32_t seq) const {
  for (int i = 0; i < n_; ++i) {
    if (load(row(i) + kDone) != seq) return false;
  }
  return true;
}

bool Block::wait(std::int32_t seq, double spin_s, double slice_s) {
  py::gil_scoped_release nogil;
  std::int32_t* parent = row(n_);
  if (spin([&] { return all_done(seq); }, load(parent + kMaySpin) ? spin_s : 0.0)) return true;
  const auto t0 = Clock::now();
  store(parent + kParentAsleep, 1);
  bool done = false;
  while (!(done = all_done(seq))) {
    const std::int32_t finished = load(parent + kFinished);
    if ((done = all_done(seq))) break;
    const double left = slice_s - seconds_since(t0);
    if (left <= 0.0) break;
    futex_wait(parent + kFinished, finished, left);
  }
  store(parent + kParentAsleep, 0);
  return done;
}

int Block::run_and_wait(const py::object& host_env, std::int32_t seq, double spin_s,
                        double slice_s) {
  if (!host_env.is_none()) {
    const int op = run_here(host_env.cast<py_env::PyEnv&>(), 0);
    if (op != kOpStep && op != kOpReset) finish(0, 0);  // info: answered in Python; close
  }
  return wait(seq, spin_s, slice_s) ? first_failed() : -1;
}

int Block::first_failed() const {
  for (int i = 0; i < n_; ++i) {
    if (load(row(i) + kStatus) != 0) return i;
  }
  return n_;
}

void Block::finish(int index, int status) {
  std::int32_t* r = row(index);
  std::int32_t* parent = row(n_);
  store(r + kStatus, status);
  store(r + kDone, load(r + kCmd));
  std::atomic_ref<std::int32_t>(parent[kFinished]).fetch_add(1);
  if (load(parent + kParentAsleep)) futex_wake_all(parent + kFinished);
}

bool Block::next_command(int index, double spin_s, long parent_pid) {
  std::int32_t* r = row(index);
  const std::int32_t seen = load(r + kDone);
  const auto fresh = [&] { return load(r + kCmd) != seen; };
  if (spin(fresh, load(row(n_) + kMaySpin) ? spin_s : 0.0)) return true;
  store(r + kAsleep, 1);
  while (!fresh()) {
    futex_wait(r + kCmd, seen, 0.1);
    if (!fresh() && getppid() != parent_pid) break;  // the parent is gone
  }
  store(r + kAsleep, 0);
  return fresh();
}

void Block::check_env(const py_env::PyEnv& env, int index) const {
  if (index < 0 || index >= n_) throw py::value_error("VectorEnv block: env index out of range");
  if (env.env().dims().max_agents != agents_ || env.env().dims().obs_dim != obs_dim_ ||
      env.env().dims().neighbor_slots() != slots_)
    throw py::value_error("VectorEnv block: the env's dims differ from the block's");
}

int Block::run_here(py_env::PyEnv& env, int index) {
  check_env(env, index);
  const int op = load(row(index) + kOp);
  if (op != kOpStep && op != kOpReset) return op;
  {
    py::gil_scoped_release nogil;
    if (op == kOpStep) {
      run_step(env, index);
    } else {
      run_reset(env, index);
    }
  }
  finish(index, 0);
  return op;
}

int Block::serve(py_env::PyEnv& env, int index, double spin_s, long parent_pid) {
  check_env(env, index);
  py::gil_scoped_release nogil;
  while (true) {
    if (!next_command(index, spin_s, parent_pid)) return kOpClose;
    const int op = load(row(index) + kOp);
    if (op == kOpStep) {
      run_step(env, index);
    } else if (op == kOpReset) {
      run_reset(env, index);
    } else {
      return op;
    }
    finish(index, 0);
  }
}

void Block::write_output(const env::EnvOutput& o, int index) {
  const std::size_t a = agents_, d = obs_dim_, k = slots_;
  std::memcpy(base_ + off_.obs + index * a * d * sizeof(float), o.obs.data(), a * d * sizeof(float));
  std::memcpy(base_ + off_.nbr_idx + index * a * k * sizeof(std::int32_t), o.nbr_idx.data(),
              a * k * sizeof(std::int32_t));
  std::memcpy(base_ + off_.nbr_w + index * a * k * sizeof(float), o.nbr_w.data(), a * k * sizeof(float));
  std::memcpy(base_ + off_.alive + index * a * sizeof(float), o.alive.data(), a * sizeof(float));
  reinterpret_cast<float*>(base_ + off_.reward)[index] = o.reward;
  reinterpret_cast<bool*>(base_ + off_.done)[index] = o.done;
}

// A step; an episode that ends in it is reset within it (auto-reset, cavg/vector.py's docstring):
// the block then holds the new episode's first output, with the step's reward and done = true.
void Block::run_step(py_env::PyEnv& env, int index) {
  const std::size_t a = agents_, d = obs_dim_;
  const Eigen::Map<const Eigen::VectorXf> act(
      reinterpret_cast<const float*>(base_ + off_.actions) + index * a, agents_);
  const env::EnvOutput& o = env.env().step(act);
  bool* collided = reinterpret_cast<bool*>(base_ + off_.collided);
  if (!o.done) {
    write_output(o, index);
    collided[index] = false;
    return;
  }
  std::memcpy(base_ + off_.final_obs + index * a * d * sizeof(float), o.obs.data(), a * d * sizeof(float));
  std::memcpy(base_ + off_.final_alive + index * a * sizeof(float), o.alive.data(), a * sizeof(float));
  collided[index] = o.collided;
  const float reward = o.reward;
  std::uint64_t& seed = reinterpret_cast<std::uint64_t*>(base_ + off_.seed)[index];
  seed += static_cast<std::uint64_t>(n_);
  write_output(env.env().reset(seed), index);
  reinterpret_cast<float*>(base_ + off_.reward)[index] = reward;
  reinterpret_cast<bool*>(base_ + off_.done)[index] = true;
}

void Block::run_reset(py_env::PyEnv& env, int index) {
  const std::uint64_t seed = reinterpret_cast<const std::uint64_t*>(base_ + off_.seed)[index];
  write_output(env.env().reset(seed), index);
  reinterpret_cast<bool*>(base_ + off_.collided)[index] = false;
}

void bind(py::module_& m) {
  py::class_<Block>(m, "_VectorBlock",
                    "cavg.VectorEnv's shared block: its command words and the workers' serve loop "
                    "(internal; see cavg/vector.py).")
      .def(py::init<py::buffer, const py::dict&, int>(), py::arg("buf"), py::arg("layout"),
           py::arg("num_envs"))
      .def("post", &Block::post, py::arg("op"), py::arg("seq"))
      .def("post_step", &Block::post_step, py::arg("actions"), py::arg("seq"))
      .def("wait", &Block::wait, py::arg("seq"), py::arg("spin_s"), py::arg("slice_s"))
      .def("serve", &Block::serve, py::arg("env"), py::arg("index"), py::arg("spin_s"),
           py::arg("parent_pid"))
      .def("run_and_wait", &Block::run_and_wait, py::arg("host_env"), py::arg("seq"),
           py::arg("spin_s"), py::arg("slice_s"))
      .def("first_failed", &Block::first_failed)
      .def("finish", &Block::finish, py::arg("index"), py::arg("status"));
}

}  // namespace cavg::py_vector
