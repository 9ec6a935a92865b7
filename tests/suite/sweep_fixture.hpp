// The sweep tests' fixture: a fake worker script standing in for the cavg binary (it mimics the
// CLI: `train|simulate|eval ... --out DIR`), a suite on one ring config, and readers of the
// sweep directory.
#pragma once

#include <gtest/gtest.h>
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cavg/common/csv.hpp"
#include "cavg/common/files.hpp"
#include "cavg/common/json.hpp"
#include "cavg/suite/sweep.hpp"
#include "test_files.hpp"

namespace sweep_test {

namespace fs = std::filesystem;
using namespace cavg;

inline std::string tmpdir(const std::string& name) {
  return suite_test_files::fresh_tmpdir("cavg_test_sweep_", name);
}
using suite_test_files::write;

inline std::vector<std::string> read_lines(const std::string& path) {
  std::vector<std::string> out;
  std::ifstream in(path);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

// A fake `cavg`: records its argv, optionally fails once for a run, sleeps, writes the expected
// summary.json (the run's method and seed) atomically (temp + rename), then appends its pid to a
// per-run counter file kept outside the sweep directory. Environment: FAKE_COUNTERS (dir),
// FAKE_SLEEP (s), FAKE_FAIL (a substring of --out that fails once: writes junk, then kills itself
// with SIGKILL).
inline const char* const kFakeWorker = R"SH(#!/bin/bash
cmd=$1
all="$*"
out=""
prev=""
for a in "$@"; do
  if [ "$prev" = "--out" ]; then out=$a; fi
  prev=$a
done
[ -n "$out" ] || { echo "fake: no --out" >&2; exit 2; }
case $cmd in
  train) key=$(basename "$out"); f=$out/eval/summary.json ;;
  simulate|eval)
    if [[ $(basename "$out") == eval_* ]]; then key=$(basename "$(dirname "$out")")+$(basename "$out")
    else key=$(basename "$out"); fi
    f=$out/summary.json ;;
  *) echo "fake: bad command $cmd" >&2; exit 2 ;;
esac
mkdir -p "$(dirname "$f")"
echo "$all" > "$out/argv.txt"
if [ -n "$FAKE_FAIL" ] && [[ "$out" == *"$FAKE_FAIL"* ]] && [ ! -e "$FAKE_COUNTERS/failed_once" ]; then
  touch "$FAKE_COUNTERS/failed_once"
  echo junk > "$out/junk.txt"
  echo '{"partial": ' > "$f.partial"
  kill -9 $$
fi
sleep "${FAKE_SLEEP:-0.05}"
# The run's method and seed, from its directory name scenario__method[__key-value]__s<seed>.
run=$(basename "$out"); [[ $run == eval_* ]] && run=$(basename "$(dirname "$out")")
method=$(echo "$run" | awk -F'__' '{print $2}'); seed=${run##*__s}
echo "{\"scenario\": \"ring\", \"method\": \"$method\", \"seed\": $seed, \"return_mean\": 1.5}" > "$f.partial"
mv "$f.partial" "$f"
echo $$ >> "$FAKE_COUNTERS/$key"
echo "fake $cmd done: $out"
)SH";

struct Fixture {
  std::string root, out, counters, script, suite_path;
};

// A suite of `n_seeds` seeds x 2 methods (idm, marl_cavg) on one ring config, with the fake worker.
inline Fixture make_fixture(const std::string& name, int n_seeds, const std::string& extra = "") {
  Fixture f;
  f.root = tmpdir(name);
  f.out = f.root + "/sweep";
  f.counters = f.root + "/counters";
  fs::create_directories(f.counters);
  f.script = f.root + "/fake_cavg.sh";
  write(f.script, kFakeWorker);
  fs::permissions(f.script, fs::perms::owner_all);
  write(f.root + "/configs/ring.yaml", "seed: 1\nscenario:\n  name: ring\n");
  f.suite_path = f.root + "/suites/s.yaml";
  write(f.suite_path, "name: t\nscenarios:\n  ring: ../configs/ring.yaml\n"
                      "methods: [idm, marl_cavg]\nseeds: " +
                          std::to_string(n_seeds) + "\nset:\n  train.episodes: 2\n" + extra);
  setenv("FAKE_COUNTERS", f.counters.c_str(), 1);
  unsetenv("FAKE_FAIL");
  return f;
}

inline suite::SweepOptions options(const Fixture& f, int jobs) {
  suite::SweepOptions o;
  o.executable = f.script;
  o.jobs = jobs;
  o.poll_s = 0.005;
  o.log = [](const std::string&) {};
  return o;
}

// Counter lines per key.
inline std::map<std::string, int> counts(const Fixture& f) {
  std::map<std::string, int> c;
  for (const auto& e : fs::directory_iterator(f.counters)) {
    const std::string k = e.path().filename().string();
    if (k == "failed_once") continue;
    c[k] = static_cast<int>(read_lines(e.path().string()).size());
  }
  return c;
}

// Waits until no process holds any run lock (orphans of a killed sweep have finished).
inline void wait_for_locks(const std::string& out) {
  const std::string dir = out + "/.locks";
  if (!fs::exists(dir)) return;
  for (const auto& e : fs::directory_iterator(dir)) {
    const int fd = open(e.path().c_str(), O_RDWR);
    ASSERT_GE(fd, 0);
    flock(fd, LOCK_EX);
    close(fd);
  }
}

// index.csv rows as maps column -> value.
inline std::vector<std::map<std::string, std::string>> read_index(const std::string& out) {
  const auto lines = read_lines(out + "/index.csv");
  EXPECT_FALSE(lines.empty());
  std::vector<std::map<std::string, std::string>> rows;
  if (lines.empty()) return rows;
  EXPECT_EQ(lines[0], suite::kIndexHeader);
  const auto table = parse_csv(read_text_file(out + "/index.csv"), out + "/index.csv");
  const auto& head = table.at(0);
  for (std::size_t i = 1; i < table.size(); ++i) {
    const auto& f = table[i];
    EXPECT_EQ(f.size(), head.size()) << lines.at(i);
    std::map<std::string, std::string> row;
    for (std::size_t c = 0; c < head.size() && c < f.size(); ++c) row[head[c]] = f[c];
    rows.push_back(row);
  }
  return rows;
}

// Every run of `runs` is complete: summary parses, no partial files anywhere.
inline void expect_all_complete(const Fixture& f, const std::vector<suite::RunSpec>& runs) {
  for (const auto& r : runs) {
    const std::string p = f.out + "/" + r.name + "/" + suite::summary_relpath(r);
    ASSERT_TRUE(fs::exists(p)) << p;
    std::map<std::string, double> nums;
    std::map<std::string, std::string> strs;
    EXPECT_NO_THROW(read_json_scalars(read_text_file(p), p, nums, strs)) << p;
    EXPECT_DOUBLE_EQ(nums["return_mean"], 1.5);
  }
  for (const auto& e : fs::recursive_directory_iterator(f.out))
    EXPECT_EQ(e.path().string().find(".partial"), std::string::npos) << e.path();
  const auto rows = read_index(f.out);
  ASSERT_EQ(rows.size(), runs.size());
  std::set<std::string> names;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(rows[i].at("run"), runs[i].name);
    EXPECT_EQ(rows[i].at("status"), "complete") << runs[i].name;
    names.insert(rows[i].at("run"));
  }
  EXPECT_EQ(names.size(), runs.size());
}

}  // namespace sweep_test
