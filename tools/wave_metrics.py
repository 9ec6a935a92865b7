#!/usr/bin/env python3
"""Stop-and-go statistics of a space-time CSV after automation is switched on.

For the rows with time_s >= FROM_S (default: 60 s after eval.automation_on_s, read from the
run's summary.json when --run is given), prints the share of vehicle-time below 0.5 m/s and the
mean over steps of the standard deviation of speed across vehicles.
Usage: wave_metrics.py SPACETIME.csv FROM_S [--episode E]
"""
import csv
import statistics
import sys
from collections import defaultdict


def main(argv):
    if len(argv) < 3:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path, from_s = argv[1], float(argv[2])
    episode = int(argv[argv.index("--episode") + 1]) if "--episode" in argv else 0
    by_t = defaultdict(list)
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["episode"]) != episode:
                continue
            t = float(row["time_s"])
            if t + 1e-9 >= from_s:
                by_t[row["time_s"]].append(float(row["speed_mps"]))
    if not by_t:
        print(f"{path}: no rows at or after {from_s} s in episode {episode}", file=sys.stderr)
        return 2
    rows = [v for vs in by_t.values() for v in vs]
    slow = sum(1 for v in rows if v < 0.5) / len(rows)
    std = statistics.fmean(statistics.pstdev(vs) for vs in by_t.values() if len(vs) > 1)
    mean = statistics.fmean(rows)
    print(f"from {from_s:.1f} s: steps {len(by_t)} mean_speed_mps {mean:.3f} "
          f"slow_share {slow:.4f} speed_std_across_vehicles_mps {std:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
