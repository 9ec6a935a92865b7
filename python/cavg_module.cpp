// The compiled part of the Python package `cavg` (cavg._core): the multi-agent SUMO env and the
// trained policies, in array form. The PettingZoo-style per-agent dict API is written in Python
// on top of it (python/cavg/__init__.py).
//
// - Env.reset(seed) / Env.step(actions) run with the GIL released and return read-only numpy
//   views of the env's own buffers (zero-copy; the env writes every buffer in place and never
//   reallocates it, and each view keeps the Env alive). A view shows the latest step: copy it to
//   keep a frame.
// - Threads: reset/step of one Env are serialised by a mutex (another Python thread runs
//   meanwhile, but a second step on the same Env waits for the first).
// - C++ errors become Python exceptions carrying the C++ message: cavg.ConfigError,
//   cavg.InputError, cavg.UsageError, cavg.SumoError, all subclasses of cavg.Error
//   (a RuntimeError).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/env/sumo_env.hpp"
#include "cavg/nn/backend.hpp"
#include "cavg/rl/methods.hpp"
#include "cavg/run/episodes.hpp"
#include "cavg/run/run_dir.hpp"
#include "py_env.hpp"
#include "py_agents.hpp"
#include "py_vector.hpp"

namespace py = pybind11;
using cavg::py_env::PyEnv;
using cavg::py_env::view1d;
using cavg::py_env::view2d;

namespace {

py::dict info_dict(const cavg::env::EnvOutput& o) {
  py::dict d;
  d["mean_speed_mps"] = o.info.mean_speed_mps;
  d["speed_with_waiting_mps"] = cavg::env::speed_with_waiting_mps(o.info);
  d["cav_accel_abs_mps2"] = o.info.cav_accel_abs_mps2;
  d["collisions"] = o.info.collisions;
  d["arrived"] = o.info.arrived;
  d["arrived_travel_s"] = o.info.arrived_travel_s;
  d["teleports"] = o.info.teleports;
  d["waiting"] = o.info.waiting;
  d["mean_time_headway_s"] = o.info.mean_time_headway_s;
  d["min_time_headway_s"] = o.info.min_time_headway_s;
  d["vehicles"] = o.info.vehicles;
  d["cavs"] = o.info.cavs;
  d["time_s"] = o.info.time_s;
  d["step"] = o.step;
  d["collided"] = o.collided;
  return d;
}

// A trained policy of a run directory, deterministic (mean action clipped to the bounds).
class PyPolicy {
 public:
  PyPolicy(const std::string& run_dir, const PyEnv& env) : dims_(env.env().dims()) {
    const cavg::Config cfg = cavg::run::policy_config(run_dir, env.config());
    if (!cavg::method_config(cfg).trains)
      throw cavg::InputError(run_dir + ": method " + cfg.method.name + " has no policy");
    method_ = cfg.method.name;
    // The run's own GEMM backend (process-wide, as in the CLI): the actions `cavg eval` takes.
    const cavg::Config run_cfg = cavg::run::eval_config(run_dir, "", {});
    cavg::nn::set_gemm_backend(*cavg::nn::parse_backend(cavg::to_string(run_cfg.nn.backend)));
    fn_ = cavg::rl::training_method(cfg).load(run_dir, cfg, dims_);
    scratch_.obs = cavg::env::RowMatXf::Zero(dims_.max_agents, dims_.obs_dim);
    scratch_.central_obs = cavg::env::RowMatXf::Zero(1, dims_.central_obs_dim());
    scratch_.alive = Eigen::VectorXf::Zero(dims_.max_agents);
    scratch_.nbr_idx = cavg::env::RowMatXi::Constant(dims_.max_agents, dims_.neighbor_slots(), -1);
    scratch_.nbr_w = cavg::env::RowMatXf::Zero(dims_.max_agents, dims_.neighbor_slots());
    actions_ = Eigen::VectorXf::Zero(dims_.max_agents);
  }

  // Actions for the env's latest output.
  py::array act_env(const PyEnv& env) {
    {
      py::gil_scoped_release nogil;
      fn_(env.env().output(), actions_);
    }
    return copy_actions();
  }

  // Actions for arrays of the env's shapes (e.g. a stored frame).
  py::array act_arrays(py::array_t<float, py::array::c_style | py::array::forcecast> obs,
                       py::array_t<float, py::array::c_style | py::array::forcecast> alive,
                       py::array_t<int, py::array::c_style | py::array::forcecast> nbr_idx,
                       py::array_t<float, py::array::c_style | py::array::forcecast> nbr_w) {
    const int n = dims_.max_agents, d = dims_.obs_dim, k = dims_.neighbor_slots();
    check_shape("obs", obs, n, d);
    check_shape("alive", alive, n, -1);
    check_shape("nbr_idx", nbr_idx, n, k);
    check_shape("nbr_w", nbr_w, n, k);
    std::copy_n(obs.data(), n * d, scratch_.obs.data());
    std::copy_n(alive.data(), n, scratch_.alive.data());
    std::copy_n(nbr_idx.data(), n * k, scratch_.nbr_idx.data());
    std::copy_n(nbr_w.data(), n * k, scratch_.nbr_w.data());
    // The centralised observation: every slot's observation flattened, then the alive mask.
    std::copy_n(obs.data(), n * d, scratch_.central_obs.data());
    std::copy_n(alive.data(), n, scratch_.central_obs.data() + n * d);
    {
      py::gil_scoped_release nogil;
      fn_(scratch_, actions_);
    }
    return copy_actions();
  }

  const std::string& method() const { return method_; }

 private:
  template <typename T>
  static void check_shape(const char* name, const py::array_t<T, py::array::c_style | py::array::forcecast>& a,
                          int rows, int cols) {
    const bool ok = cols < 0 ? (a.ndim() == 1 && a.shape(0) == rows)
                             : (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols);
    if (!ok)
      throw py::value_error(std::string(name) + ": expected shape (" + std::to_string(rows) +
                            (cols < 0 ? "," : ", " + std::to_string(cols)) + "), got " +
                            cavg::py_env::shape_str(a));
  }
  py::array copy_actions() const {
    py::array_t<float> out(actions_.size());
    std::copy_n(actions_.data(), actions_.size(), out.mutable_data());
    return out;
  }

  cavg::env::EnvDims dims_;
  std::string method_;
  cavg::run::PolicyFn fn_;
  cavg::env::EnvOutput scratch_;
  Eigen::VectorXf actions_;
};

// cavg.Error and its subclasses, and the translation of the C++ errors into them.
void register_errors(py::module_& m) {
  static py::exception<cavg::Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<cavg::ConfigError> config_error(m, "ConfigError", error.ptr());
  static py::exception<cavg::InputError> input_error(m, "InputError", error.ptr());
  static py::exception<cavg::UsageError> usage_error(m, "UsageError", error.ptr());
  static py::exception<cavg::SumoError> sumo_error(m, "SumoError", error.ptr());
  for (py::handle e : std::initializer_list<py::handle>{error, config_error, input_error,
                                                        usage_error, sumo_error})
    e.attr("__module__") = "cavg";
  // Most derived first: the first matching catch wins.
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const cavg::ConfigError& e) {
      config_error(e.what());
    } catch (const cavg::InputError& e) {
      input_error(e.what());
    } catch (const cavg::UsageError& e) {
      usage_error(e.what());
    } catch (const cavg::SumoError& e) {
      sumo_error(e.what());
    } catch (const cavg::Error& e) {
      error(e.what());
    }
  });
}

void bind_env_views(py::class_<PyEnv>& cls);

// cavg.Env: PyEnv's constructor, reset/step, info and the IDM switch (bind_env_views: the rest).
void bind_env(py::class_<PyEnv>& cls) {
  cls.def(py::init([](const std::string& config, const std::vector<std::string>& sets,
                      std::string work_dir, bool gui, const std::string& gui_binary,
                      int width, int height) {
                     return std::make_unique<PyEnv>(config, sets, std::move(work_dir),
                                                    cavg::py_env::GuiSettings{gui, gui_binary,
                                                                              width, height});
                   }),
          py::arg("config"), py::arg("sets") = std::vector<std::string>{},
          py::arg("work_dir") = std::string(), py::arg("gui") = false,
          py::arg("gui_binary") = std::string("sumo-gui"), py::arg("width") = 800,
          py::arg("height") = 600)
      .def(
          "reset",
          [](py::object self, std::uint64_t seed) {
            PyEnv& e = self.cast<PyEnv&>();
            e.reset(seed);
            return e.arrays(self);
          },
          py::arg("seed"),
          "Starts an episode (warm-up included); returns (obs, nbr_idx, nbr_w, alive, reward, "
          "done) as read-only views.")
      .def(
          "step",
          [](py::object self, const cavg::py_env::FloatArray& a) {
            PyEnv& e = self.cast<PyEnv&>();
            e.step(a);
            return e.arrays(self);
          },
          py::arg("actions"),
          "Applies actions (max_agents,) in m/s^2 and advances one decision step; returns "
          "(obs, nbr_idx, nbr_w, alive, reward, done).")
      .def_property_readonly("busy", &PyEnv::busy,
                             "True while reset()/step() runs (seen from another Python thread: "
                             "the GIL is released meanwhile).")
      .def("info", [](const PyEnv& e) { return info_dict(e.env().output()); },
           "Per-step information of the latest output (dict).")
      .def("set_cav_control", [](PyEnv& e, bool on) { e.env().set_cav_control(on); }, py::arg("enabled"),
           "False: CAVs drive with the human IDM and the actions are ignored (the IDM baseline).");
  bind_env_views(cls);
}

// cavg.Env's read-only views of its latest output, its dims and its network's facts.
void bind_env_views(py::class_<PyEnv>& cls) {
  cls.def_property_readonly("obs", [](py::object self) { return view2d(self.cast<PyEnv&>().env().output().obs, self); })
      .def_property_readonly("central_obs", [](py::object self) { return view2d(self.cast<PyEnv&>().env().output().central_obs, self); })
      .def_property_readonly("alive", [](py::object self) { return view1d(self.cast<PyEnv&>().env().output().alive, self); })
      .def_property_readonly("nbr_idx", [](py::object self) { return view2d(self.cast<PyEnv&>().env().output().nbr_idx, self); })
      .def_property_readonly("nbr_w", [](py::object self) { return view2d(self.cast<PyEnv&>().env().output().nbr_w, self); })
      .def_property_readonly("reward", [](const PyEnv& e) { return e.env().output().reward; })
      .def_property_readonly("done", [](const PyEnv& e) { return e.env().output().done; })
      .def_property_readonly("collided", [](const PyEnv& e) { return e.env().output().collided; })
      .def_property_readonly("step_count", [](const PyEnv& e) { return e.env().output().step; })
      .def_property_readonly("max_agents", [](const PyEnv& e) { return e.env().dims().max_agents; })
      .def_property_readonly("obs_dim", [](const PyEnv& e) { return e.env().dims().obs_dim; })
      .def_property_readonly("neighbor_slots", [](const PyEnv& e) { return e.env().dims().neighbor_slots(); })
      .def_property_readonly("action_bounds", [](const PyEnv& e) {
        return py::make_tuple(e.env().dims().action_min, e.env().dims().action_max);
      })
      .def_property_readonly("horizon", [](const PyEnv& e) { return e.env().dims().horizon; })
      .def_property_readonly("scenario", [](const PyEnv& e) { return e.config().scenario.name; },
                             "scenario.name of the config: ring, figure_eight or merge.")
      .def_property_readonly("network_length_m", [](const PyEnv& e) { return e.env().network_length_m(); },
                             "L of the observations: the current episode's network length (m).")
      .def_property_readonly("speed_limit_mps", [](const PyEnv& e) { return e.env().speed_limit_mps(); },
                             "v_max of the observations (m/s).")
      .def_property_readonly("arrived_total", [](const PyEnv& e) { return e.env().arrived_total(); },
                             "Vehicles that left the network since reset (the merge's outflow).")
      .def_property_readonly("sumo_version", [](const PyEnv& e) { return e.env().sumo_version(); })
      .def_property_readonly("sumo_args", [](const PyEnv& e) { return e.env().sumo_args(); });
}

// cavg.Policy: PyPolicy, a run directory's trained policy.
void bind_policy(py::module_& m) {
  py::class_<PyPolicy>(m, "Policy",
                       "Policy(run_dir, env): the trained policy of a run directory for env's "
                       "dims, deterministic (mean action clipped to the bounds).")
      .def(py::init<const std::string&, const PyEnv&>(), py::arg("run_dir"), py::arg("env"))
      .def("act", &PyPolicy::act_env, py::arg("env"), "Actions (max_agents,) for env's latest output.")
      .def("act_arrays", &PyPolicy::act_arrays, py::arg("obs"), py::arg("alive"),
           py::arg("nbr_idx"), py::arg("nbr_w"), "Actions (max_agents,) for one frame's arrays.")
      .def_property_readonly("method", &PyPolicy::method);
}

}  // namespace

// cavg.Env: the observation bounds, the slot fields of slot reuse, sumo-gui.
void bind_env_extra(py::class_<PyEnv>& cls) {
  cls.def_property_readonly(
         "obs_bounds",
         [](const PyEnv& e) {
           const auto& b = e.obs_bounds();
           py::array_t<float> lo(static_cast<py::ssize_t>(b.low.size()));
           py::array_t<float> hi(static_cast<py::ssize_t>(b.high.size()));
           std::copy(b.low.begin(), b.low.end(), lo.mutable_data());
           std::copy(b.high.begin(), b.high.end(), hi.mutable_data());
           return py::make_tuple(lo, hi);
         },
         "(low, high) of each observation feature (obs_dim,), from the compiled network.")
      .def_property_readonly("closed", [](const PyEnv& e) { return e.scenario().facts().closed; },
                             "True on closed networks (ring, figure eight): no CAV leaves.")
      .def_property_readonly(
          "agent_uid",
          [](py::object self) {
            return cavg::py_env::agent_uid_view(self.cast<PyEnv&>().env().output(), self);
          },
          "Per-episode id of each slot's occupant (-1 = free), or None when the env has none.")
      .def_property_readonly(
          "terminated",
          [](py::object self) {
            return cavg::py_env::terminated_view(self.cast<PyEnv&>().env().output(), self);
          },
          "1 for a slot whose CAV left in the latest step, or None when the env has no such field.")
      .def_property_readonly(
          "step_s",
          [](const PyEnv& e) { return e.config().env.sim_step_s * e.config().env.sims_per_step; },
          "Length of one decision step (s): env.sim_step_s * env.sims_per_step.")
      .def_property_readonly("gui", &PyEnv::gui, "True when SUMO runs in sumo-gui (over TraCI).")
      .def("request_screenshot", &PyEnv::request_screenshot, py::arg("file"),
           "sumo-gui: the next step() asks for a screenshot of the view into `file` (PNG), "
           "written while SUMO simulates that step.");
}

PYBIND11_MODULE(_core, m) {
  m.doc() = "cavg: multi-agent SUMO env (libsumo) and trained policies, array form";
  register_errors(m);
  m.def("eval_seeds", &cavg::run::eval_seeds, py::arg("run_seed"), py::arg("episodes"),
        "The episode seeds cavg eval uses for a run with config seed `run_seed`.");
  py::class_<PyEnv> env(m, "Env",
                        "Env(config, sets=[], work_dir='', gui=False): the multi-agent SUMO env of "
                        "a cavg YAML config (`sets`: 'dotted.key=value' overrides as --set). One "
                        "per process (libsumo; gui=True: sumo-gui over TraCI, for render()).");
  bind_env(env);
  bind_env_extra(env);
  bind_policy(m);
  cavg::py_vector::bind(m);
  cavg::py_agents::bind(m);
}
