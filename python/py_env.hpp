// PyEnv: the env behind cavg._core.Env (python/cavg_module.cpp binds it). It owns the config,
// the compiled scenario, the SUMO env and, for rendering, a TraCI session driving sumo-gui.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/scenario/compiled.hpp"
#include "cavg/sim/traci_session.hpp"

namespace cavg::py_env {

namespace py = pybind11;

using FloatArray = py::array_t<float, py::array::c_style | py::array::forcecast>;

/// How the env shows itself: off (libsumo in-process), or sumo-gui over TraCI (render()).
struct GuiSettings {
  bool enabled = false;
  std::string binary = "sumo-gui";
  int width = 800, height = 600;
};

/// The per-feature bounds of the local observation (method.md section 1), derived from the
/// compiled network: positions and gaps relative to the network length L, speeds relative to
/// v_max up to the fastest vehicle type's maxSpeed.
struct ObsBounds {
  std::vector<float> low, high;
};
ObsBounds observation_bounds(const scenario::CompiledScenario& sc, int obs_dim);

/// "(a, b)" or "(a,)": an array's shape as Python prints it.
std::string shape_str(const py::array& a);

class PyEnv {
 public:
  PyEnv(const std::string& config, const std::vector<std::string>& sets, std::string work_dir,
        const GuiSettings& gui);

  const env::SumoMultiAgentEnv& env() const { return *env_; }
  env::SumoMultiAgentEnv& env() { return *env_; }
  const Config& config() const { return cfg_; }
  const scenario::CompiledScenario& scenario() const { return *scenario_; }
  const ObsBounds& obs_bounds() const { return bounds_; }
  bool gui() const { return traci_ != nullptr; }

  /// (obs, nbr_idx, nbr_w, alive, reward, done) of the latest output, as read-only views.
  py::tuple arrays(py::handle self) const;
  void reset(std::uint64_t seed);
  void step(const FloatArray& actions);
  /// sumo-gui: the next step() first asks sumo-gui for a screenshot into `file`, which SUMO
  /// writes while it simulates that step (TraciSession::screenshot).
  void request_screenshot(const std::string& file);
  bool busy() const { return busy_.load(); }

 private:
  Config cfg_;
  std::string work_dir_;
  std::unique_ptr<scenario::CompiledScenario> scenario_;
  std::unique_ptr<sim::TraciSession> traci_;  ///< declared before env_: it outlives the env
  std::unique_ptr<env::SumoMultiAgentEnv> env_;
  ObsBounds bounds_;
  std::string shot_file_;
  struct Busy {  // marks a reset/step in progress (visible to other Python threads)
    explicit Busy(std::atomic<bool>& f) : f_(f) { f_.store(true); }
    ~Busy() { f_.store(false); }
    std::atomic<bool>& f_;
  };
  std::mutex mu_;  ///< the GIL is released while the env runs: one reset/step at a time
  std::atomic<bool> busy_{false};
};

// --- read-only views of the env's buffers ---------------------------------------------------

template <typename Mat>
py::array view2d(const Mat& m, py::handle owner) {
  using T = typename Mat::Scalar;
  const auto r = static_cast<py::ssize_t>(m.rows()), c = static_cast<py::ssize_t>(m.cols());
  py::array a(py::dtype::of<T>(), {r, c},
              {static_cast<py::ssize_t>(c * sizeof(T)), static_cast<py::ssize_t>(sizeof(T))},
              m.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

template <typename Vec>
py::array view1d(const Vec& v, py::handle owner) {
  using T = typename Vec::Scalar;
  py::array a(py::dtype::of<T>(), {static_cast<py::ssize_t>(v.size())},
              {static_cast<py::ssize_t>(sizeof(T))}, v.data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// The slot fields of the env's output that issue 22's slot reuse adds (the slot's occupant id
// and its terminal flag): views when this build's EnvOutput has them, else None.
template <typename O>
py::object agent_uid_view(const O& o, py::handle owner) {
  if constexpr (requires { o.agent_uid.data(); })
    return view1d(o.agent_uid, owner);
  else
    return py::none();
}
template <typename O>
py::object terminated_view(const O& o, py::handle owner) {
  if constexpr (requires { o.terminated.data(); })
    return view1d(o.terminated, owner);
  else
    return py::none();
}

}  // namespace cavg::py_env
