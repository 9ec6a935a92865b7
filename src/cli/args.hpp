// Command-line parsing shared by the subcommands.
#pragma once

#include <string>
#include <vector>

namespace cavg::cli {

/// Flags of every subcommand; each subcommand declares which it accepts.
struct Args {
  std::string command;
  std::string config, out, run, resume, sweep;
  std::vector<std::string> sets;  ///< --set key=value, in order
  bool help = false;
  bool json = false;
  bool dry_run = false;        ///< --dry-run: check the config and the run directory, write nothing
  int jobs = 0;                ///< --jobs N (0 = default)
  int spacetime_every = -1;    ///< --spacetime-every N (-1 = from the config)
  int episodes = -1;           ///< --episodes N (-1 = from the config)
  std::string only;            ///< bench --only <part>
  std::string variant;         ///< netgen --variant NAME
  bool slurm = false;          ///< sweep --slurm: submit as a SLURM job array
  bool wait = false;           ///< sweep --slurm --wait: return when the array has ended
  std::string slurm_args;      ///< sweep --slurm-args "ARGS": extra sbatch arguments
  std::string suite;           ///< bench --suite FILE
  std::string scenario;        ///< bench --scenario CONFIG
  int reps = -1;               ///< bench --reps N (-1 = default)
  std::string osm, net;        ///< import --osm FILE.osm | --net FILE.net.xml
  std::string routes, period, end, seed, penetration;  ///< import's demand (parsed by import)
  std::string backend;         ///< bench --backend eigen|xsmm ("" = eigen)
};

/// Parses argv[2..] for `command`; `allowed` lists the long flags it takes (without "--").
/// UsageError on an unknown flag or a missing value.
Args parse_args(int argc, char** argv, const std::string& command,
                const std::vector<std::string>& allowed);

/// Prints `usage` (and returns 0) when --help was given.
bool print_help_if_asked(const Args& a, const char* usage);

/// The cavg binary: dispatches argv[1] to its subcommand, prints any error as one line on stderr
/// and returns the exit code (0, 2 bad usage/config/input, 1 failure while running, 128 + signal
/// when stopped).
int run_main(int argc, char** argv);

int cmd_netgen(int argc, char** argv);
int cmd_simulate(int argc, char** argv);
int cmd_train(int argc, char** argv);
int cmd_eval(int argc, char** argv);
int cmd_sweep(int argc, char** argv);
int cmd_report(int argc, char** argv);
int cmd_bench(int argc, char** argv);
int cmd_replay(int argc, char** argv);
int cmd_import(int argc, char** argv);
int cmd_methods(int argc, char** argv);

}  // namespace cavg::cli
