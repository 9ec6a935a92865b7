// The subcommands' flags, parsed with CLI11. Each flag is declared once, in kFlags (its name, its
// kind and the Args member it fills); a subcommand lists the names it accepts. The errors keep
// the CLI's one-line form: "cavg <command>: ..." (a UsageError, exit code 2).
#include "cli/args.hpp"

#include <CLI/CLI.hpp>

#include <algorithm>
#include <charconv>
#include <cstdio>

#include "cavg/common/error.hpp"

namespace cavg::cli {

namespace {

enum class Kind { kText, kCount, kSwitch, kList };

struct FlagSpec {
  const char* name;
  Kind kind;
  std::string Args::*text = nullptr;
  int Args::*count = nullptr;
  bool Args::*on = nullptr;
  std::vector<std::string> Args::*list = nullptr;
};

FlagSpec text(const char* n, std::string Args::*m) { return {n, Kind::kText, m}; }
FlagSpec count(const char* n, int Args::*m) { return {n, Kind::kCount, nullptr, m}; }
FlagSpec on(const char* n, bool Args::*m) { return {n, Kind::kSwitch, nullptr, nullptr, m}; }

const std::vector<FlagSpec>& flags() {
  static const std::vector<FlagSpec> kFlags = {
      text("config", &Args::config),
      text("out", &Args::out),
      text("run", &Args::run),
      text("resume", &Args::resume),
      text("sweep", &Args::sweep),
      {"set", Kind::kList, nullptr, nullptr, nullptr, &Args::sets},
      on("json", &Args::json),
      on("dry-run", &Args::dry_run),
      count("jobs", &Args::jobs),
      count("spacetime-every", &Args::spacetime_every),
      count("episodes", &Args::episodes),
      text("only", &Args::only),
      text("variant", &Args::variant),
      on("slurm", &Args::slurm),
      on("wait", &Args::wait),
      text("slurm-args", &Args::slurm_args),
      text("suite", &Args::suite),
      text("scenario", &Args::scenario),
      count("reps", &Args::reps),
      text("osm", &Args::osm),
      text("net", &Args::net),
      text("routes", &Args::routes),
      text("period", &Args::period),
      text("end", &Args::end),
      text("seed", &Args::seed),
      text("penetration", &Args::penetration),
      text("backend", &Args::backend),
  };
  return kFlags;
}

int to_int(const std::string& flag, const std::string& v) {
  int out = 0;
  auto res = std::from_chars(v.data(), v.data() + v.size(), out);
  if (res.ec != std::errc() || res.ptr != v.data() + v.size() || out < 0)
    throw UsageError("--" + flag + ": expected a non-negative integer, got '" + v + "'");
  return out;
}

// The flag name of a command-line word: "--out=x" -> "out", "-h" -> "h".
std::string flag_name(const std::string& word) {
  std::string f = word.substr(word.find_first_not_of('-'));
  return f.substr(0, f.find('='));
}

}  // namespace

namespace {

// After CLI11 refused the command line: UsageError for the word it stopped at, a flag missing
// its value or a switch given one (returns when there is none).
void throw_misused_flag(int argc, char** argv, const std::string& who) {
  for (int i = 2; i < argc; ++i) {
    const std::string w = argv[i];
    if (w.rfind("--", 0) != 0) continue;
    const std::string name = flag_name(w);
    const auto it = std::find_if(flags().begin(), flags().end(),
                                 [&](const FlagSpec& f) { return name == f.name; });
    if (it == flags().end()) continue;
    if (it->kind == Kind::kSwitch && w.find('=') != std::string::npos)
      throw UsageError(who + "--" + name + " takes no value");
    if (it->kind != Kind::kSwitch && w.find('=') == std::string::npos &&
        (i + 1 >= argc || std::string(argv[i + 1]).rfind("--", 0) == 0))
      throw UsageError(who + "--" + name + " needs a value");
  }
}

}  // namespace

Args parse_args(int argc, char** argv, const std::string& command,
                const std::vector<std::string>& allowed) {
  Args a;
  a.command = command;
  const std::string who = "cavg " + command + ": ";
  for (const auto& name : allowed)
    if (std::none_of(flags().begin(), flags().end(),
                     [&](const FlagSpec& f) { return name == f.name; }))
      throw RuntimeError(who + "internal: undeclared flag '--" + name + "'");

  CLI::App app("cavg " + command);
  app.set_help_flag();  // --help is an ordinary switch: each subcommand prints its own usage
  app.add_flag("-h,--help", a.help);
  app.allow_extras();   // unknown words are reported below, in the CLI's own words
  std::vector<std::string> count_text(flags().size());  // checked after parsing
  for (std::size_t i = 0; i < flags().size(); ++i) {
    const FlagSpec& f = flags()[i];
    if (std::find(allowed.begin(), allowed.end(), f.name) == allowed.end()) continue;
    const std::string opt = std::string("--") + f.name;
    switch (f.kind) {
      case Kind::kText:  // given twice: the last one counts
        app.add_option(opt, a.*(f.text))->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        break;
      case Kind::kCount:
        app.add_option(opt, count_text[i])->multi_option_policy(CLI::MultiOptionPolicy::TakeLast);
        break;
      case Kind::kSwitch: app.add_flag(opt, a.*(f.on))->disable_flag_override(); break;
      case Kind::kList:
        app.add_option(opt, a.*(f.list))  // one value per --set
            ->allow_extra_args(false)
            ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
        break;
    }
  }
  try {
    app.parse(argc - 1, argv + 1);
  } catch (const CLI::ParseError& e) {
    throw_misused_flag(argc, argv, who);
    throw UsageError(who + e.what());
  }
  const std::vector<std::string> extras = app.remaining();
  if (!extras.empty()) {
    const std::string& w = extras.front();
    if (w.rfind("-", 0) == 0)
      throw UsageError(who + "unknown option '--" + flag_name(w) + "' (see --help)");
    throw UsageError(who + "unexpected argument '" + w + "' (see --help)");
  }
  for (std::size_t i = 0; i < flags().size(); ++i)
    if (flags()[i].kind == Kind::kCount && !count_text[i].empty())
      a.*(flags()[i].count) = to_int(flags()[i].name, count_text[i]);
  return a;
}

bool print_help_if_asked(const Args& a, const char* usage) {
  if (!a.help) return false;
  std::fputs(usage, stdout);
  return true;
}

}  // namespace cavg::cli
