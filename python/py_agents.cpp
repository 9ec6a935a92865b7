// cavg._core._agent_entries: the per-agent entries of one ParallelEnv step (python/cavg/
// parallel.py, ParallelEnv._present), built with the C API: the dict form's per-step cost is
// these 17-odd entries of five dicts, and a loop in Python spends most of it in the
// interpreter.
#include "py_agents.hpp"

#include <pybind11/numpy.h>

#include <algorithm>
#include <cmath>
#include <string>

namespace cavg::py_agents {

namespace py = pybind11;

namespace {

// A read-only-safe view of row `s`'s first `c` weights of the (max_agents, K) float32 array `w`
// (a C-contiguous copy owned by the caller), keeping `w` alive.
py::object weights_view(const py::array& w, py::ssize_t s, py::ssize_t c) {
  const auto* base = static_cast<const float*>(w.data()) + s * w.shape(1);
  return py::array(py::dtype::of<float>(), {c}, {static_cast<py::ssize_t>(sizeof(float))}, base, w);
}

}  // namespace

// For every (name, slot) of `live`, in its order: obs_d[name] = obs[slot] (a view of the
// caller's copy), info_d[name] = {"slot", "neighbors" (the names of the row's first valid
// neighbour slots of nbr_idx, -1 ends a row), "weights" (their weights, a view of w), "env"
// (a copy of `info` per agent), "action_clipped"}; rew_d, term_d, trunc_d get reward, term and
// trunc for each, and 0.0 for the slots in `new` (a new agent's first reward).
void agent_entries(const py::dict& live, const py::array& obs, const py::array& w,
                   const py::array_t<int, py::array::c_style>& nbr_idx, const py::list& names,
                   const py::dict& info, const py::object& clipped, float reward, bool term,
                   bool trunc, const py::object& new_slots, const py::tuple& dicts) {
  if (dicts.size() != 5) throw py::value_error("_agent_entries: dicts must be 5 dicts");
  if (w.dtype().kind() != 'f' || w.itemsize() != 4 || w.ndim() != 2 ||
      !(w.flags() & py::array::c_style) || nbr_idx.ndim() != 2 || nbr_idx.shape(1) != w.shape(1) ||
      nbr_idx.shape(0) != w.shape(0))
    throw py::value_error("_agent_entries: w must be a C-contiguous (max_agents, K) float32 array "
                          "shaped like nbr_idx");
  py::dict obs_d = dicts[0], rew_d = dicts[1], term_d = dicts[2], trunc_d = dicts[3],
           info_d = dicts[4];
  const py::ssize_t kk = nbr_idx.shape(1), rows = nbr_idx.shape(0);
  const int* idx = nbr_idx.data();
  const bool have_clipped = !clipped.is_none();
  const py::set clipped_set = have_clipped ? py::set(clipped) : py::set();
  const py::float_ rew(reward);
  const py::bool_ t(term), tr(trunc);
  const py::str k_slot("slot"), k_nb("neighbors"), k_w("weights"), k_env("env"),
      k_clip("action_clipped");
  for (auto item : live) {
    const py::handle name = item.first;
    const py::ssize_t s = item.second.cast<py::ssize_t>();
    if (s < 0 || s >= rows) throw py::value_error("_agent_entries: slot out of range");
    const int* row = idx + s * kk;
    py::ssize_t c = 0;
    while (c < kk && row[c] != -1) ++c;
    py::tuple nb(c);
    for (py::ssize_t k = 0; k < c; ++k) nb[k] = names[static_cast<std::size_t>(row[k])];
    py::dict d;
    d[k_slot] = py::int_(s);
    d[k_nb] = nb;
    d[k_w] = weights_view(w, s, c);
    PyObject* env_copy = PyDict_Copy(info.ptr());  // py::dict(info) would share `info` itself
    if (!env_copy) throw py::error_already_set();
    d[k_env] = py::reinterpret_steal<py::dict>(env_copy);
    const py::int_ slot(s);
    d[k_clip] = py::bool_(have_clipped && clipped_set.contains(slot));
    obs_d[name] = obs[slot];
    info_d[name] = d;
    rew_d[name] = rew;
    term_d[name] = t;
    trunc_d[name] = tr;
  }
  for (auto s : new_slots) rew_d[names[s.cast<std::size_t>()]] = py::float_(0.0);
}

// The dict form's actions in the common case (python/cavg/actions.py, ActionEncoder.encode):
// every action a float ndarray of shape (1,) (float32 or float64) or a Python float, for an agent
// of `live` ({name: slot}), finite, one for every agent of `live`. Writes them into `acts`
// (float32, zeros elsewhere), clipped to [low, high] as ActionEncoder does (the comparison in
// double, the store rounded to float32), and returns the set of clipped slots; None for anything
// else, which the caller's checked loop then handles (and names).
py::object encode_fast(const py::handle& actions, const py::dict& live,
                       py::array_t<float, py::array::c_style>& acts, double low, double high) {
  if (!PyDict_CheckExact(actions.ptr())) return py::none();
  const py::dict acts_d = py::reinterpret_borrow<py::dict>(actions);
  if (acts_d.size() != live.size()) return py::none();
  float* out = acts.mutable_data();
  const py::ssize_t n = acts.shape(0);
  std::fill(out, out + n, 0.0f);
  py::set clipped;
  PyObject* ndarray_type = reinterpret_cast<PyObject*>(py::detail::npy_api::get().PyArray_Type_);
  for (auto item : acts_d) {
    PyObject* slot = PyDict_GetItemWithError(live.ptr(), item.first.ptr());
    if (!slot) {
      if (PyErr_Occurred()) throw py::error_already_set();
      return py::none();
    }
    const py::ssize_t s = PyLong_AsSsize_t(slot);
    if (s < 0 || s >= n) return py::none();
    PyObject* a = item.second.ptr();
    double v = 0.0;
    if (PyFloat_CheckExact(a)) {
      v = PyFloat_AS_DOUBLE(a);
    } else if (reinterpret_cast<PyObject*>(Py_TYPE(a)) == ndarray_type) {
      const py::array arr = py::reinterpret_borrow<py::array>(item.second);
      if (arr.ndim() != 1 || arr.shape(0) != 1 || arr.dtype().kind() != 'f') return py::none();
      if (arr.itemsize() == 4) {
        v = *static_cast<const float*>(arr.data());
      } else if (arr.itemsize() == 8) {
        v = *static_cast<const double*>(arr.data());
      } else {
        return py::none();
      }
    } else {
      return py::none();
    }
    if (!(low <= v && v <= high)) {
      if (!std::isfinite(v)) return py::none();
      v = v < low ? low : high;
      clipped.add(py::int_(s));
    }
    out[s] = static_cast<float>(v);
  }
  return std::move(clipped);
}

void bind(py::module_& m) {
  m.def("_encode_fast", &encode_fast, py::arg("actions"), py::arg("live"), py::arg("acts"),
        py::arg("low"), py::arg("high"),
        "The dict form's actions in the common case, or None (internal; see cavg/actions.py).");
  m.def("_agent_entries", &agent_entries, py::arg("live"), py::arg("obs"), py::arg("w"),
        py::arg("nbr_idx"), py::arg("names"), py::arg("info"), py::arg("clipped"),
        py::arg("reward"), py::arg("term"), py::arg("trunc"), py::arg("new"), py::arg("dicts"),
        "The per-agent entries of one ParallelEnv step (internal; see cavg/parallel.py).");
}

}  // namespace cavg::py_agents
