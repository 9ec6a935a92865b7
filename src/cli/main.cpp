// cavg: one binary, one subcommand per job (interface.md); everything happens in run_main().
#include "cli/args.hpp"

int main(int argc, char** argv) { return cavg::cli::run_main(argc, argv); }
