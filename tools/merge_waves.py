#!/usr/bin/env python3
"""Measures the waves on the merge's highway from a space-time CSV (cavg simulate/eval output).

Method: the highway rows (edges inflow_highway and left, before the merge) are averaged into a
speed field of 10 m x 1 s cells. For detector pairs 100 m apart, the speed series at the
downstream detector is cross-correlated with the upstream one over lags of -60..60 s; the lag of
the peak correlation is the time a speed disturbance needs from one detector to the other. A
positive lag (downstream first) means the wave travels upstream, at speed -100 m / lag.

Prints one line per pair and a summary line
  waves: pairs N upstream U median_speed_mps V median_corr C
and, with --check, exits 1 unless most pairs see upstream travel at -1..-15 m/s with a peak
correlation of at least 0.3.
Usage: merge_waves.py SPACETIME.csv [--episode E] [--check]
"""
import csv
import math
import statistics
import sys

HIGHWAY = ("inflow_highway", "left")
CELL_M, CELL_S, MAX_LAG_S, PAIR_M = 10.0, 1.0, 60, 100.0


def speed_field(path, episode):
    sums, counts = {}, {}
    t_max = 0
    x_max = 0
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["episode"]) != episode or row["edge"] not in HIGHWAY:
                continue
            i = int(float(row["position_m"]) // CELL_M)
            k = int(float(row["time_s"]) // CELL_S)
            sums[(i, k)] = sums.get((i, k), 0.0) + float(row["speed_mps"])
            counts[(i, k)] = counts.get((i, k), 0) + 1
            t_max, x_max = max(t_max, k), max(x_max, i)
    return {key: sums[key] / counts[key] for key in sums}, x_max, t_max


def series(field, i, t_max):
    """Speed at cell i per second; gaps filled with the last value seen (a detector's reading)."""
    out, last = [], None
    for k in range(t_max + 1):
        v = field.get((i, k))
        if v is None:
            v = last
        out.append(v)
        last = v
    first = next((v for v in out if v is not None), None)
    return [first if v is None else v for v in out] if first is not None else None


def corr_at(a, b, lag):
    """Pearson correlation of a[t] with b[t + lag]."""
    pairs = [(a[t], b[t + lag]) for t in range(len(a)) if 0 <= t + lag < len(b)]
    if len(pairs) < 30:
        return float("nan")
    xs, ys = zip(*pairs)
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sx = math.sqrt(sum((x - mx) ** 2 for x in xs))
    sy = math.sqrt(sum((y - my) ** 2 for y in ys))
    if sx == 0 or sy == 0:
        return float("nan")
    return sum((x - mx) * (y - my) for x, y in pairs) / (sx * sy)


def main(argv):
    if len(argv) < 2:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    path, episode, check = argv[1], 0, "--check" in argv
    if "--episode" in argv:
        episode = int(argv[argv.index("--episode") + 1])
    field, x_max, t_max = speed_field(path, episode)
    if not field:
        print(f"{path}: no highway rows in episode {episode}", file=sys.stderr)
        return 2
    step = int(PAIR_M / CELL_M)
    speeds, corrs, n = [], [], 0
    for down in range(x_max - 2, step - 1, -step // 2):
        up = down - step
        a, b = series(field, down, t_max), series(field, up, t_max)
        if a is None or b is None:
            continue
        n += 1
        best_lag, best = 0, -2.0
        for lag in range(-MAX_LAG_S, MAX_LAG_S + 1):
            c = corr_at(a, b, lag)
            if not math.isnan(c) and c > best:
                best_lag, best = lag, c
        v = -PAIR_M / (best_lag * CELL_S) if best_lag != 0 else float("inf")
        print(f"pair {up * CELL_M:.0f}->{down * CELL_M:.0f} m: lag {best_lag:+d} s, "
              f"corr {best:.2f}, wave speed {v:+.2f} m/s")
        if best_lag > 0:
            speeds.append(v)
        corrs.append(best)
    med_v = statistics.median(speeds) if speeds else float("nan")
    med_c = statistics.median(corrs) if corrs else float("nan")
    print(f"waves: pairs {n} upstream {len(speeds)} median_speed_mps {med_v:.2f} "
          f"median_corr {med_c:.2f}")
    if check:
        ok = n > 0 and len(speeds) * 2 > n and -15.0 <= med_v <= -1.0 and med_c >= 0.3
        return 0 if ok else 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
