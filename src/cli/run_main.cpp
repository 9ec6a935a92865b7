// cavg's command line (interface.md), one subcommand per job: cavg::cli::run_main() is the whole
// binary (src/cli/main.cpp only calls it; the tests call it in forked children too). Errors are one
// line on stderr; the exit code is 2 for bad usage, config or input, 1 for failures while running.
#include <spdlog/spdlog.h>

#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "cavg/common/error.hpp"
#include "cli/args.hpp"
#include "cli/error_line.hpp"

namespace {

const char* kUsage =
    "usage: cavg <command> [options]\n"
    "\n"
    "commands:\n"
    "  netgen    --config F --out DIR     generate the SUMO network and config files\n"
    "  simulate  --config F --out DIR     run episodes with the IDM controller (no learning)\n"
    "  train     --config F --out DIR     train a method (--resume DIR continues a run)\n"
    "  eval      --run DIR --out DIR2     evaluate a trained run (--config F: another scenario)\n"
    "  sweep     --config SUITE --out DIR run a suite of methods x scenarios x seeds\n"
    "  report    --sweep DIR --out DIR2   tables and plots of a sweep\n"
    "  bench                              print the performance figures (--json)\n"
    "  replay    --run DIR | --config F   show a trained policy or the IDM baseline in sumo-gui\n"
    "  import    --osm F | --net F --out DIR  a user scenario with random demand, ready to train\n"
    "  methods   [--json]                 list the registered methods\n"
    "\n"
    "Every command takes --help; commands with --config also take --set key=value.\n";

}  // namespace

namespace cavg::cli {

int run_main(int argc, char** argv) {
  spdlog::set_pattern("[%H:%M:%S] %v");
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::fputs(kUsage, argc < 2 ? stderr : stdout);
    return argc < 2 ? 2 : 0;
  }
  const std::string cmd = argv[1];
  try {
    if (cmd == "netgen") return cavg::cli::cmd_netgen(argc, argv);
    if (cmd == "simulate") return cavg::cli::cmd_simulate(argc, argv);
    if (cmd == "train") return cavg::cli::cmd_train(argc, argv);
    if (cmd == "eval") return cavg::cli::cmd_eval(argc, argv);
    if (cmd == "sweep") return cavg::cli::cmd_sweep(argc, argv);
    if (cmd == "report") return cavg::cli::cmd_report(argc, argv);
    if (cmd == "bench") return cavg::cli::cmd_bench(argc, argv);
    if (cmd == "replay") return cavg::cli::cmd_replay(argc, argv);
    if (cmd == "import") return cavg::cli::cmd_import(argc, argv);
    if (cmd == "methods") return cavg::cli::cmd_methods(argc, argv);
    std::fprintf(stderr, "cavg: unknown command '%s' (see cavg --help)\n", cmd.c_str());
    return 2;
  } catch (const cavg::Stopped& e) {
    std::fprintf(stderr, "cavg %s: %s\n", one_line(cmd.c_str()).c_str(), one_line(e.what()).c_str());
    return e.exit_code();
  } catch (const cavg::Error& e) {
    std::fprintf(stderr, "cavg %s: error: %s\n", one_line(cmd.c_str()).c_str(),
                 error_text(e.what(), cmd).c_str());
    return e.exit_code();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cavg %s: error: %s\n", one_line(cmd.c_str()).c_str(),
                 error_text(e.what(), cmd).c_str());
    return 1;
  }
}

}  // namespace cavg::cli
