// The dict form's per-step C++ helpers (python/py_agents.cpp): cavg._core._agent_entries and
// cavg._core._encode_fast, used by python/cavg/parallel.py and python/cavg/actions.py.
#pragma once

#include <pybind11/pybind11.h>

namespace cavg::py_agents {

/// Binds _agent_entries and _encode_fast into the module.
void bind(pybind11::module_& m);

}  // namespace cavg::py_agents
