// cavg replay: shows a trained policy (--run DIR) or the IDM baseline (--config F) in sumo-gui.
// The env is the one of train/eval, driven through the TraCI build of the session (TraciSession),
// so SUMO runs as a sumo-gui process; the episodes are run by run::run_episodes exactly as eval
// runs them (eval.automation_on_s switches the CAVs on part way). CAVs and humans get distinct
// colours; --screenshot-every N saves the view every N decision steps through TraCI's
// gui.screenshot. Headless: `xvfb-run -a cavg replay ...`.
#include <netdb.h>
#include <poll.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <functional>
#include <vector>

#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/run_layout.hpp"
#include "cavg/env/make_env.hpp"
#include "cavg/rl/methods.hpp"
#include "cavg/run/run_dir.hpp"
#include "cavg/sim/traci_session.hpp"
#include "cli/args.hpp"
#include "cli/common.hpp"

namespace cavg::cli {

namespace {

const char* kReplayUsage =
    "usage: cavg replay --run DIR [--config F] [--set key=value ...] [--episodes N] [options]\n"
    "       cavg replay --config F [--set key=value ...] [--episodes N] [options]\n"
    "Runs evaluation episodes in sumo-gui (over TraCI): the trained policy of run DIR (mean\n"
    "action, as cavg eval), or with --config alone the IDM baseline. CAVs are drawn red, humans\n"
    "blue. --set eval.automation_on_s=T switches the CAVs on T s after the warm-up, as in eval.\n"
    "Default episodes: 1. Headless: xvfb-run -a cavg replay ...\n"
    "options:\n"
    "  --screenshot-every N    save the view every N decision steps (step 0 = end of warm-up)\n"
    "  --screenshot-dir D      where the PNGs go (ep<E>_step<S>.png); required with the above\n"
    "  --window WxH            sumo-gui window size (default 1000x800)\n"
    "  --delay MS              sumo-gui delay per simulation step (default 0; 100 = real time)\n"
    "  --gui-binary B          the SUMO GUI executable (default sumo-gui)\n"
    "  --out DIR               where the generated network goes (default: a temporary directory)\n";

int to_count(const std::string& flag, const std::string& v) {
  int out = -1;
  auto res = std::from_chars(v.data(), v.data() + v.size(), out);
  if (res.ec != std::errc() || res.ptr != v.data() + v.size() || out < 0)
    throw UsageError("cavg replay: --" + flag + ": expected a non-negative integer, got '" + v +
                     "'");
  return out;
}

struct ReplayFlags {
  int screenshot_every = 0;
  std::string screenshot_dir;
  int width = 1000, height = 800;
  int delay_ms = 0;
  std::string gui_binary = "sumo-gui";
};

// Takes replay's own flags out of argv (the rest goes to parse_args).
ReplayFlags take_replay_flags(int argc, char** argv, std::vector<char*>& rest) {
  ReplayFlags f;
  rest.assign(argv, argv + std::min(argc, 2));
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    std::string name, value;
    bool mine = false;
    for (const char* n : {"screenshot-every", "screenshot-dir", "window", "delay", "gui-binary"}) {
      const std::string flag = std::string("--") + n;
      if (a == flag) {
        if (i + 1 >= argc) throw UsageError("cavg replay: " + flag + " needs a value");
        name = n;
        value = argv[++i];
        mine = true;
      } else if (a.rfind(flag + "=", 0) == 0) {
        name = n;
        value = a.substr(flag.size() + 1);
        mine = true;
      }
      if (mine) break;
    }
    if (!mine) {
      rest.push_back(argv[i]);
      continue;
    }
    if (name == "screenshot-every") f.screenshot_every = to_count(name, value);
    else if (name == "screenshot-dir") f.screenshot_dir = value;
    else if (name == "delay") f.delay_ms = to_count(name, value);
    else if (name == "gui-binary") f.gui_binary = value;
    else if (name == "window") {
      const auto x = value.find('x');
      if (x == std::string::npos)
        throw UsageError("cavg replay: --window: expected WIDTHxHEIGHT, got '" + value + "'");
      f.width = to_count(name, value.substr(0, x));
      f.height = to_count(name, value.substr(x + 1));
      if (f.width < 100 || f.height < 100)
        throw UsageError("cavg replay: --window: at least 100x100, got '" + value + "'");
    }
  }
  if (f.screenshot_every > 0 && f.screenshot_dir.empty())
    throw UsageError("cavg replay: --screenshot-every needs --screenshot-dir D");
  if (!f.screenshot_dir.empty() && f.screenshot_every == 0)
    throw UsageError("cavg replay: --screenshot-dir needs --screenshot-every N (N >= 1)");
  return f;
}

// Why the X server of `display` ("[host]:N[.S]") cannot be reached ("" when it can): its local
// socket /tmp/.X11-unix/XN, or TCP port 6000+N of host, within 2 s.
std::string x_display_unreachable(const std::string& display) {
  const auto colon = display.rfind(':');
  if (colon == std::string::npos) return "not of the form [host]:N";
  const std::string host = display.substr(0, colon);
  const int n = std::atoi(display.c_str() + colon + 1);
  if (host.empty() || host == "unix") {
    const std::string path = "/tmp/.X11-unix/X" + std::to_string(n);
    const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return std::string("socket: ") + std::strerror(errno);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::snprintf(addr.sun_path, sizeof addr.sun_path, "%s", path.c_str());
    const int rc = connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr);
    const int err = errno;
    close(fd);
    return rc == 0 ? "" : path + ": " + std::strerror(err);
  }
  addrinfo hints{}, *res = nullptr;
  hints.ai_socktype = SOCK_STREAM;
  const std::string port = std::to_string(6000 + n);
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &res) != 0 || !res)
    return "unknown host " + host;
  std::string why = "no X server at " + host + ":" + port;
  for (addrinfo* p = res; p; p = p->ai_next) {
    const int fd = socket(p->ai_family, p->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) continue;
    int rc = connect(fd, p->ai_addr, p->ai_addrlen);
    if (rc != 0 && errno == EINPROGRESS) {
      pollfd pfd{fd, POLLOUT, 0};
      int soerr = 0;
      socklen_t len = sizeof soerr;
      rc = poll(&pfd, 1, 2000) == 1 && getsockopt(fd, SOL_SOCKET, SO_ERROR, &soerr, &len) == 0 &&
                   soerr == 0
               ? 0
               : -1;
    }
    close(fd);
    if (rc == 0) {
      why.clear();
      break;
    }
  }
  freeaddrinfo(res);
  return why;
}

std::string temp_dir() {
  const char* base = std::getenv("TMPDIR");
  std::string tmpl = std::string(base && *base ? base : "/tmp") + "/cavg-replay-XXXXXX";
  std::vector<char> buf(tmpl.begin(), tmpl.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) throw RuntimeError("cavg replay: cannot create a temporary directory");
  return buf.data();
}

// The config: as cavg eval for a run, else the file itself (IDM baseline); one episode unless
// --episodes. `policy_run`: a trained policy drives the CAVs.
Config replay_config(const Args& a, bool& policy_run) {
  Config cfg;
  if (!a.run.empty()) {
    cfg = run::eval_config(a.run, a.config, a.sets);
    policy_run = method_config(cfg).trains;
    if (policy_run && !path_exists(rl::checkpoint_path(a.run)))
      throw InputError(rl::checkpoint_path(a.run) + ": missing; is " + a.run + " a trained run?");
  } else {
    cfg = load_config(a.config, a.sets);
  }
  cfg.eval.episodes = a.episodes > 0 ? a.episodes : 1;
  use_nn_backend(cfg);
  return cfg;
}

// What sumo-gui needs before the first episode: the executables, a display, the screenshot folder.
void check_replay_inputs(const ReplayFlags& f, const Config& cfg) {
  if (find_executable(f.gui_binary).empty())
    throw InputError("cavg replay: '" + f.gui_binary +
                     "' not found (--gui-binary; install Debian's 'sumo' package)");
  if (find_executable(cfg.sumo.netconvert).empty())
    throw InputError("netconvert executable '" + cfg.sumo.netconvert +
                     "' not found (key sumo.netconvert; install Debian's 'sumo' package)");
  const char* display = std::getenv("DISPLAY");
  if (f.gui_binary.find("gui") != std::string::npos && (!display || !*display))
    throw InputError("cavg replay: no X display (DISPLAY is unset); run it under xvfb-run -a, or "
                     "from a desktop session");
  if (f.gui_binary.find("gui") != std::string::npos) {
    const std::string why = x_display_unreachable(display);
    if (!why.empty())
      throw RuntimeError("cannot open the X display DISPLAY=" + std::string(display) + " (" + why +
                         "); run it under xvfb-run -a, or from a desktop session");
  }
  if (!f.screenshot_dir.empty()) make_dirs(f.screenshot_dir);
}

// sumo-gui started, playing at once and quitting at the end, CAVs red and humans blue.
sim::GuiOptions gui_options(const ReplayFlags& f) {
  sim::GuiOptions gui;
  gui.binary = f.gui_binary;
  gui.extra_args = {"--start", "true", "--quit-on-end", "true", "--window-size",
                    std::to_string(f.width) + "," + std::to_string(f.height), "--delay",
                    std::to_string(f.delay_ms)};
  gui.type_colors = {{"cav", 230, 25, 25, 255}, {"human", 40, 110, 255, 255}};
  return gui;
}

// Every --screenshot-every steps, a screenshot requested into `shots` (its path).
std::function<void(int, int, const env::EnvOutput&)> screenshot_taker(
    const ReplayFlags& f, sim::TraciSession& session, std::vector<std::string>& shots) {
  return [&f, &session, &shots](int ep, int step, const env::EnvOutput& out) {
    const bool take = step % f.screenshot_every == 0;
    if (take) {
      char name[64];
      std::snprintf(name, sizeof(name), "ep%d_step%05d.png", ep, step);
      shots.push_back(path_join(f.screenshot_dir, name));
      session.screenshot(shots.back());
    }
    // sumo-gui writes a requested screenshot during the next simulation step; after the
    // episode's last step give it that step (the next reset reloads SUMO anyway).
    if (out.done && take) session.step();
  };
}

// How many of the requested screenshots sumo-gui wrote; RuntimeError when some are missing.
void check_screenshots(const std::vector<std::string>& shots, const ReplayFlags& f) {
  if (shots.empty()) return;
  int written = 0;
  for (const std::string& p : shots) written += path_exists(p) ? 1 : 0;
  std::printf("screenshots: %d of %zu written to %s\n", written, shots.size(),
              f.screenshot_dir.c_str());
  if (written < static_cast<int>(shots.size()))
    throw RuntimeError("cavg replay: sumo-gui wrote " + std::to_string(written) + " of " +
                       std::to_string(shots.size()) + " screenshots");
}

}  // namespace

int cmd_replay(int argc, char** argv) {
  std::vector<char*> rest;
  const ReplayFlags f = take_replay_flags(argc, argv, rest);
  const Args a = parse_args(static_cast<int>(rest.size()), rest.data(), "replay",
                            {"run", "config", "set", "episodes", "out"});
  if (print_help_if_asked(a, kReplayUsage)) return 0;
  if (a.run.empty() && a.config.empty())
    throw UsageError("cavg replay: --run DIR (a trained run) or --config F (IDM baseline) is required");

  if (a.episodes == 0) throw UsageError("--episodes: must be at least 1 (got 0)");
  // A GUI that dies leaves a closed socket: writing to it is an error, not a SIGPIPE.
  signal(SIGPIPE, SIG_IGN);
  bool policy_run = false;
  const Config cfg = replay_config(a, policy_run);
  check_replay_inputs(f, cfg);

  sim::TraciSession session(gui_options(f));
  const std::string work = a.out.empty() ? temp_dir() : a.out;
  make_dirs(work);
  const std::string net_dir =
      cfg.sumo.network_dir.empty() ? RunLayout(work).network() : cfg.sumo.network_dir;
  const std::unique_ptr<env::MultiAgentEnv> env_ptr = env::make_sumo_env(cfg, net_dir, session);
  env::MultiAgentEnv& env = *env_ptr;

  run::EpisodePlan plan;
  plan.episodes = cfg.eval.episodes;
  plan.seeds = run::eval_seeds(cfg.seed, plan.episodes);
  plan.automation_on_s = cfg.eval.automation_on_s;
  plan.cav_control = policy_run;
  plan.step_s = cfg.env.sim_step_s * cfg.env.sims_per_step;
  run::PolicyFn policy;
  if (policy_run) policy = rl::training_method(cfg).load(a.run, cfg, env.dims());
  std::vector<std::string> shots;
  if (f.screenshot_every > 0) plan.on_step = screenshot_taker(f, session, shots);
  char switch_note[64] = "";
  if (plan.automation_on_s > 0 && policy_run)
    std::snprintf(switch_note, sizeof(switch_note), ", automation on at %g s", plan.automation_on_s);
  spdlog::info("replay: {} on {} in {}, {} episode(s){}",
               policy_run ? cfg.method.name : std::string("idm"), cfg.scenario.name,
               f.gui_binary, plan.episodes, switch_note);
  const auto eps = run::run_episodes(env, plan, policy, nullptr);
  session.close();
  const run::Summary s = run::summarize(eps);
  std::printf(
      "replay (%s): %d episode(s), velocity %.3f m/s, |accel| %.3f m/s^2, return %.2f, "
      "collisions %d\n",
      policy_run ? cfg.method.name.c_str() : "idm", s.episodes, s.velocity_mean_mps,
      s.accel_abs_mean_mps2, s.return_mean, s.collisions);
  check_screenshots(shots, f);
  return 0;
}

}  // namespace cavg::cli
