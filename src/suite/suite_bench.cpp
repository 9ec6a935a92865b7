#include "cavg/suite/suite_bench.hpp"

#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <map>
#include <thread>

#include "cavg/common/config.hpp"
#include "cavg/common/csv.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/process.hpp"
#include "cavg/common/run_layout.hpp"

namespace cavg::suite {

namespace {

double now_s() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

// metrics.csv's (episodes, wall_s) per row.
std::vector<std::pair<double, double>> episodes_and_wall(const std::string& path) {
  const auto table = parse_csv(read_text_file(path), path);
  if (table.empty()) throw RuntimeError(path + ": empty");
  const auto& head = table.front();
  const auto col = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) throw RuntimeError(path + ": no column '" + name + "'");
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t ce = col("episodes"), cw = col("wall_s");
  std::vector<std::pair<double, double>> rows;
  for (std::size_t i = 1; i < table.size(); ++i) {
    const auto& f = table[i];
    if (f.size() <= std::max(ce, cw)) continue;
    rows.emplace_back(std::strtod(f[ce].c_str(), nullptr), std::strtod(f[cw].c_str(), nullptr));
  }
  return rows;
}

// One child process of a probe.
struct Step {
  std::vector<std::string> argv;
  double start_s = 0.0, wall_s = 0.0;
};

// The probe of one (scenario, method): its steps run one after the other.
struct Probe {
  ProbeResult result;
  std::string dir;
  std::vector<Step> steps;
  std::size_t next = 0;
  pid_t pid = -1;
};

std::vector<std::string> with_sets(std::vector<std::string> argv,
                                   const std::vector<std::string>& sets) {
  for (const auto& s : sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  return argv;
}

Probe make_probe(const RunSpec& r, const std::string& work, int probe_episodes) {
  Probe p;
  p.result.scenario = r.scenario;
  p.result.method = r.method;
  p.result.run = r.name;
  p.dir = path_join(work, r.name);
  std::vector<std::string> sets = r.sets;
  sets.push_back("eval.episodes=1");
  if (!method_trains(r.method)) {
    p.steps.push_back({with_sets({"simulate", "--config", r.config_path, "--out", p.dir},
                                 merge_overrides(sets))});
  } else {
    sets.push_back("train.episodes=" + std::to_string(probe_episodes));
    p.steps.push_back(
        {with_sets({"train", "--config", r.config_path, "--out", p.dir}, merge_overrides(sets))});
    p.steps.push_back({{"eval", "--run", p.dir, "--out", path_join(p.dir, "eval1"), "--set",
                        "eval.episodes=1"}});
  }
  return p;
}

void finish_probe(Probe& p, int probe_episodes) {
  ProbeResult& r = p.result;
  r.probe_total_s = p.steps[0].wall_s;
  if (!method_trains(r.method)) {
    r.eval_episode_s = p.steps[0].wall_s;
    return;
  }
  r.eval_episode_s = p.steps[1].wall_s;
  const auto rows = episodes_and_wall(RunLayout(p.dir).metrics());
  if (rows.size() < 2 || rows.back().first <= rows.front().first)
    throw RuntimeError("bench --suite: probe " + r.run + ": metrics.csv has fewer than 2 updates in " +
                       std::to_string(probe_episodes) +
                       " episodes (train.episodes_per_update too large for the probe)");
  r.train_first_s = rows.front().second;
  r.train_episode_s =
      (rows.back().second - rows.front().second) / (rows.back().first - rows.front().first);
}

}  // namespace

double project_wall(const std::vector<double>& durations, int jobs) {
  std::vector<double> free_at(static_cast<std::size_t>(std::max(1, jobs)), 0.0);
  for (double d : durations) {
    auto it = std::min_element(free_at.begin(), free_at.end());
    *it += d;
  }
  return *std::max_element(free_at.begin(), free_at.end());
}

double project_run(const ProbeResult& p, bool idm, int probe_episodes, int episodes,
                   int eval_episodes, int extra_eval_episodes) {
  if (idm) return (eval_episodes + extra_eval_episodes) * p.eval_episode_s;
  return p.probe_total_s + (episodes - probe_episodes) * p.train_episode_s +
         (eval_episodes - 1 + extra_eval_episodes) * p.eval_episode_s;
}

namespace {

using ProbeIndex = std::map<std::pair<std::string, std::string>, std::size_t>;

// One probe per (scenario, method), standing for the first of its runs; `probe_of` maps the pair
// to its probe.
std::vector<Probe> make_probes(const std::vector<RunSpec>& runs, const SuiteBenchOptions& opt,
                               ProbeIndex& probe_of) {
  std::vector<Probe> probes;
  for (const RunSpec& r : runs) {
    const auto key = std::make_pair(r.scenario, r.method);
    if (!probe_of.count(key)) {
      probe_of[key] = probes.size();
      probes.push_back(make_probe(r, opt.work_dir, opt.probe_episodes));
    }
    ++probes[probe_of[key]].result.runs;
  }
  return probes;
}

// Runs every probe's steps, `jobs` probes at a time, timing each step; throws on a failed step.
void run_probes(std::vector<Probe>& probes, const std::string& exe, int jobs,
                const SuiteBenchOptions& opt) {
  auto log = [&](const std::string& s) {
    if (opt.log) opt.log(s);
  };
  std::size_t next_probe = 0;
  std::vector<std::size_t> running;
  auto launch = [&](Probe& p) {
    Step& s = p.steps[p.next];
    make_dirs(p.dir);
    s.start_s = now_s();
    p.pid = spawn_logged(exe, s.argv, path_join(opt.work_dir, p.result.run + ".log"));
  };
  while (next_probe < probes.size() || !running.empty()) {
    while (next_probe < probes.size() && static_cast<int>(running.size()) < jobs) {
      log("probe  " + probes[next_probe].result.run);
      launch(probes[next_probe]);
      running.push_back(next_probe++);
    }
    int st = 0;
    const pid_t pid = waitpid(-1, &st, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw RuntimeError("bench --suite: waitpid failed");
    }
    const auto it = std::find_if(running.begin(), running.end(),
                                 [&](std::size_t i) { return probes[i].pid == pid; });
    if (it == running.end()) continue;
    Probe& p = probes[*it];
    Step& s = p.steps[p.next];
    s.wall_s = now_s() - s.start_s;
    const std::string why = describe_wait_status(st);
    if (!why.empty())
      throw RuntimeError("bench --suite: probe " + p.result.run + " failed (" + why + "); see " +
                         path_join(opt.work_dir, p.result.run + ".log"));
    if (++p.next < p.steps.size()) {
      launch(p);
    } else {
      finish_probe(p, opt.probe_episodes);
      running.erase(it);
    }
  }
}

// Every run's projection, from its own resolved config, into res.run_s and its probe's mean.
void project_runs(const Suite& suite, const std::vector<RunSpec>& runs, std::vector<Probe>& probes,
                  ProbeIndex& probe_of, const SuiteBenchOptions& opt, SuiteBenchResult& res) {
  for (const RunSpec& r : runs) {
    ProbeResult& p = probes[probe_of[{r.scenario, r.method}]].result;
    const Config cfg = load_config(r.config_path, r.sets);
    int extra = 0;
    for (const auto& v : r.eval_values) {
      std::vector<std::string> ev = r.sets;
      ev.insert(ev.end(), suite.eval_sets.begin(), suite.eval_sets.end());
      ev.push_back(suite.eval_key + "=" + v);
      extra += load_config(r.config_path, merge_overrides(ev)).eval.episodes;
    }
    const double s = project_run(p, !method_trains(r.method), opt.probe_episodes, cfg.train.episodes,
                                 cfg.eval.episodes, extra);
    res.run_s.push_back(s);
    p.projected_run_s += s / p.runs;
  }
}

}  // namespace

SuiteBenchResult bench_suite(const Suite& suite, const std::vector<RunSpec>& runs,
                             const SuiteBenchOptions& opt) {
  if (opt.probe_episodes < 2) throw ConfigError("bench", "probe_episodes", "must be >= 2");
  const std::string exe = opt.executable.empty() ? own_executable() : opt.executable;
  SuiteBenchResult res;
  res.jobs = std::max(1, opt.jobs);
  make_dirs(opt.work_dir);
  ProbeIndex probe_of;
  std::vector<Probe> probes = make_probes(runs, opt, probe_of);

  const double t0 = now_s();
  children_share_cores(res.jobs);
  run_probes(probes, exe, res.jobs, opt);
  res.probe_wall_s = now_s() - t0;

  project_runs(suite, runs, probes, probe_of, opt, res);
  for (double s : res.run_s) res.cpu_s += s;
  res.wall_s = project_wall(res.run_s, res.jobs);
  for (auto& p : probes) res.probes.push_back(p.result);
  return res;
}

}  // namespace cavg::suite
