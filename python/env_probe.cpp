// cavg_env_probe: the C++ side of the Python module's tests and bench. Runs the same env the
// module wraps (SumoMultiAgentEnv on libsumo), without Python.
//
//   cavg_env_probe trajectory --config F [--set k=v ...] --seed S --actions A.f32 --out T.bin
//     reset(S), then one step per row of A.f32 (raw float32, rows of max_agents) until the file
//     or the episode ends. T.bin gets one record per output (the reset's first): obs, alive,
//     nbr_idx (int32), nbr_w, reward, done (float32 0/1), raw little-endian, row-major.
//   cavg_env_probe bench --config F [--set k=v ...] --seed S --steps N
//     reset(S), then N steps with zero actions (a new episode, untimed, when one ends); prints
//     "env_step_us <mean> env_steps_per_s <rate>".
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "cavg/common/config.hpp"
#include "cavg/common/error.hpp"
#include "cavg/common/files.hpp"
#include "cavg/env/sumo_env.hpp"

namespace {

template <typename Mat>
void put(std::ofstream& os, const Mat& m) {
  os.write(reinterpret_cast<const char*>(m.data()),
           static_cast<std::streamsize>(m.size() * sizeof(typename Mat::Scalar)));
}

void put_record(std::ofstream& os, const cavg::env::EnvOutput& o) {
  put(os, o.obs);
  put(os, o.alive);
  put(os, o.nbr_idx);
  put(os, o.nbr_w);
  const float tail[2] = {o.reward, o.done ? 1.0f : 0.0f};
  os.write(reinterpret_cast<const char*>(tail), sizeof(tail));
}

int run(int argc, char** argv) {
  if (argc < 2) throw cavg::UsageError("usage: cavg_env_probe trajectory|bench --config F ...");
  const std::string mode = argv[1];
  std::string config, actions_path, out_path, work;
  std::vector<std::string> sets;
  std::uint64_t seed = 1;
  long steps = 1000;
  for (int i = 2; i < argc; ++i) {
    const std::string f = argv[i];
    if (i + 1 >= argc) throw cavg::UsageError(f + " needs a value");
    const std::string v = argv[++i];
    if (f == "--config") config = v;
    else if (f == "--set") sets.push_back(v);
    else if (f == "--seed") seed = std::stoull(v);
    else if (f == "--steps") steps = std::stol(v);
    else if (f == "--actions") actions_path = v;
    else if (f == "--out") out_path = v;
    else if (f == "--work") work = v;
    else throw cavg::UsageError("unknown option " + f);
  }
  if (config.empty()) throw cavg::UsageError("--config F is required");
  if (work.empty()) throw cavg::UsageError("--work DIR is required");
  const cavg::Config cfg = cavg::load_config(config, sets);
  cavg::make_dirs(work);
  cavg::env::SumoMultiAgentEnv env(cfg, work);
  const int n = env.dims().max_agents;
  Eigen::VectorXf a = Eigen::VectorXf::Zero(n);

  if (mode == "trajectory") {
    std::ifstream in(actions_path, std::ios::binary);
    if (!in) throw cavg::InputError(actions_path + ": cannot read");
    std::ofstream os(out_path, std::ios::binary);
    if (!os) throw cavg::InputError(out_path + ": cannot write");
    const cavg::env::EnvOutput* o = &env.reset(seed);
    put_record(os, *o);
    while (!o->done && in.read(reinterpret_cast<char*>(a.data()), n * sizeof(float))) {
      o = &env.step(a);
      put_record(os, *o);
    }
    return 0;
  }
  if (mode == "bench") {
    env.reset(seed);
    double busy = 0.0;
    for (long t = 0; t < steps; ++t) {
      const auto t0 = std::chrono::steady_clock::now();
      const bool done = env.step(a).done;
      busy += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (done) env.reset(seed + static_cast<std::uint64_t>(t));
    }
    std::printf("env_step_us %.3f env_steps_per_s %.1f\n", busy / steps * 1e6, steps / busy);
    return 0;
  }
  throw cavg::UsageError("unknown mode '" + mode + "' (trajectory or bench)");
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const cavg::Error& e) {
    std::fprintf(stderr, "cavg_env_probe: error: %s\n", e.what());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cavg_env_probe: error: %s\n", e.what());
    return 1;
  }
}
