// PyEnv (python/py_env.hpp): construction, reset/step with the GIL released, the observation
// bounds of the compiled network.
#include "py_env.hpp"

#include <stdlib.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"

namespace cavg::py_env {

namespace {

std::string make_temp_dir() {
  const char* base = std::getenv("TMPDIR");
  std::string tmpl = std::string(base && *base ? base : "/tmp") + "/cavg-py-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw RuntimeError("cannot create a temporary directory");
  return buf.data();
}

std::unique_ptr<sim::TraciSession> make_gui_session(const GuiSettings& g) {
  if (!g.enabled) return nullptr;
  if (find_executable(g.binary).empty())
    throw InputError("render: '" + g.binary + "' not found (install Debian's 'sumo' package)");
  const char* display = std::getenv("DISPLAY");
  if (!display || !*display)
    throw InputError("render: no X display (DISPLAY is unset); run under xvfb-run -a");
  sim::GuiOptions o;
  o.binary = g.binary;
  o.extra_args = {"--start",       "true",
                  "--quit-on-end", "true",
                  "--window-size", std::to_string(g.width) + "," + std::to_string(g.height)};
  o.type_colors = {{"cav", 230, 25, 25, 255}, {"human", 40, 110, 255, 255}};
  return std::make_unique<sim::TraciSession>(o);
}

}  // namespace

std::string shape_str(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i)
    s += std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : i + 1 < a.ndim() ? ", " : "");
  return s + ")";
}

// Features (method.md section 1): 0 x/L; 1 v/v_max; 2, 4 (and 6, 8) speed differences / v_max;
// 3, 5 (and 7, 9) gaps / L. Speeds lie in [0, max_speed] (no vehicle is faster than its vType's
// maxSpeed, and v_max itself stands in for a missing leader). A gap is at most L on a closed
// network (the leader is within one lap; none: L) and at most the longest route on an open one;
// it is never below minus the longest vehicle (overlapping vehicles in a collision). Positions
// run over the routes' edges (the merge's ramp starts before 0); an open network without listed
// routes leaves positions and gaps unbounded. Every finite bound is widened by 0.1% so that float
// rounding at an edge's end stays inside.
ObsBounds observation_bounds(const scenario::CompiledScenario& sc, int obs_dim) {
  const scenario::CompiledNetwork& net = sc.network();
  const scenario::ScenarioFacts& f = sc.facts();
  const double L = net.layout.total_length_m > 0.0 ? net.layout.total_length_m : 1.0;
  // A ring of drawn length: the shortest ring has the largest relative lengths.
  const double L_min = f.ring_length_range ? static_cast<double>(f.ring_length_min_m) : L;
  double x_lo = 0.0, x_hi = 1.0, gap_hi = 1.0;
  if (!net.spec.closed) {
    const auto& off = net.layout.edge_offset_m;
    const auto& len = net.layout.edge_length_m;
    for (const scenario::RouteSpec& r : net.spec.routes) {
      if (r.edges.empty() || !off.count(r.edges.front()) || !off.count(r.edges.back())) continue;
      const double start = off.at(r.edges.front());
      const auto l = len.find(r.edges.back());
      const double end = off.at(r.edges.back()) + (l != len.end() ? l->second : 0.0);
      x_lo = std::min(x_lo, start / L);
      x_hi = std::max(x_hi, end / L);
      gap_hi = std::max(gap_hi, (end - start) / L);
    }
  }
  double longest = 0.0;
  for (const auto& [type, length] : net.type_length_m) longest = std::max(longest, length);
  double gap_lo = -longest / L_min;
  if (!net.spec.closed && net.spec.routes.empty()) {
    // An open network whose routes the scenario does not list (e.g. a user's own .rou.xml): the
    // positions and gaps have no bound known here.
    const double inf = std::numeric_limits<double>::infinity();
    x_lo = gap_lo = -inf;
    x_hi = gap_hi = inf;
  }
  const double V = std::max(f.max_speed_mps, f.speed_limit_mps) / f.speed_limit_mps;
  ObsBounds b;
  b.low.resize(obs_dim);
  b.high.resize(obs_dim);
  for (int k = 0; k < obs_dim; ++k) {
    double lo = gap_lo, hi = gap_hi;  // odd features from 3 on: gaps
    if (k == 0) {
      lo = x_lo;
      hi = x_hi;
    } else if (k == 1) {
      lo = 0.0;
      hi = V;
    } else if (k % 2 == 0) {  // 2, 4, 6, 8: speed differences
      lo = -V;
      hi = V;
    }
    const double pad = std::isfinite(hi - lo) ? 1e-3 * std::max(hi - lo, 1.0) : 0.0;
    b.low[k] = static_cast<float>(lo - pad);
    b.high[k] = static_cast<float>(hi + pad);
  }
  return b;
}

PyEnv::PyEnv(const std::string& config, const std::vector<std::string>& sets, std::string work_dir,
             const GuiSettings& gui)
    : cfg_(load_config(config, sets)) {
  if (find_executable(cfg_.sumo.netconvert).empty())
    throw InputError("netconvert executable '" + cfg_.sumo.netconvert +
                     "' not found (key sumo.netconvert; install Debian's 'sumo' package)");
  if (work_dir.empty())
    work_dir = cfg_.sumo.network_dir.empty() ? make_temp_dir() : cfg_.sumo.network_dir;
  make_dirs(work_dir);
  work_dir_ = work_dir;
  scenario_ = std::make_unique<scenario::CompiledScenario>(cfg_, work_dir_);
  traci_ = make_gui_session(gui);
  env_ = traci_ ? std::make_unique<env::SumoMultiAgentEnv>(cfg_, *scenario_, *traci_)
                : std::make_unique<env::SumoMultiAgentEnv>(cfg_, *scenario_);
  bounds_ = observation_bounds(*scenario_, env_->dims().obs_dim);
}

py::tuple PyEnv::arrays(py::handle self) const {
  const env::EnvOutput& o = env_->output();
  return py::make_tuple(view2d(o.obs, self), view2d(o.nbr_idx, self), view2d(o.nbr_w, self),
                        view1d(o.alive, self), o.reward, o.done);
}

void PyEnv::reset(std::uint64_t seed) {
  py::gil_scoped_release nogil;
  const std::lock_guard<std::mutex> lock(mu_);
  const Busy busy(busy_);
  env_->reset(seed);
}

void PyEnv::step(const FloatArray& actions) {
  const int n = env_->dims().max_agents;
  if (actions.ndim() != 1 || actions.shape(0) != n)
    throw py::value_error("actions: expected shape (" + std::to_string(n) + ",), got " +
                          shape_str(actions));
  const Eigen::Map<const Eigen::VectorXf> a(actions.data(), n);
  py::gil_scoped_release nogil;
  const std::lock_guard<std::mutex> lock(mu_);
  const Busy busy(busy_);
  if (traci_ && !shot_file_.empty()) {
    traci_->screenshot(shot_file_);
    shot_file_.clear();
  }
  env_->step(a);
}

void PyEnv::request_screenshot(const std::string& file) {
  if (!traci_) throw UsageError("screenshot: this env has no sumo-gui (render_mode None)");
  shot_file_ = file;
}

}  // namespace cavg::py_env
