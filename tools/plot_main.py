#!/usr/bin/python3
"""Pictures of one trained run (the main job, tools/run_main.sh), PNG with matplotlib (Agg).

Usage:
  plot_main.py --run DIR [--idm DIR2] [--out DIR3]   # default out: DIR/plots
  plot_main.py --selftest

Reads DIR/metrics.csv, DIR/eval/spacetime.csv and, for the baseline, DIR2/spacetime.csv (`cavg
simulate` of the same config: the IDM on the same evaluation seeds). Writes, and prints one line
per file ("<path>: <what it shows>"):
  spacetime.png       the first evaluation episode: position along the ring vs time, every vehicle
                      a dot coloured by its speed (stop-and-go waves are the dark stripes)
  velocity_vs_idm.png mean speed of all vehicles vs time, the trained policy beside the IDM
                      baseline on the same seed
  learning_curve.png  return (and mean velocity) per update vs training episodes, metrics.csv
Each file is checked after saving (written, plausible size, not a single colour); a missing input
or an empty plot exits 1 with one line naming it.
"""
import argparse
import csv
import json
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import run_layout  # noqa: E402  (the names of a run directory's files)
import plot_report  # noqa: E402  (check_png, save, PlotError, the matplotlib Agg set-up)
from plot_report import PlotError, plt  # noqa: E402


def read_csv(path, what):
    if not os.path.exists(path):
        raise PlotError(f"{path}: missing ({what})")
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise PlotError(f"{path}: no rows ({what})")
    return rows


def f(s):
    return plot_report.fnum(s)


def episode_rows(rows, episode="0"):
    return [r for r in rows if r["episode"] == episode]


def mean_speed_by_time(rows):
    acc = {}
    for r in rows:
        t, v = f(r["time_s"]), f(r["speed_mps"])
        if math.isfinite(t) and math.isfinite(v):
            s = acc.setdefault(t, [0.0, 0])
            s[0] += v
            s[1] += 1
    ts = sorted(acc)
    return ts, [acc[t][0] / acc[t][1] for t in ts]


def plot_spacetime(rows, out, made, title):
    ep = episode_rows(rows)
    pts = [(f(r["time_s"]), f(r["position_m"]), f(r["speed_mps"]), r["kind"]) for r in ep]
    pts = [p for p in pts if all(math.isfinite(v) for v in p[:3])]
    if not pts:
        raise PlotError("space-time: no rows of episode 0")
    fig, ax = plt.subplots(figsize=(9, 5))
    vmax = max(max(p[2] for p in pts), 1e-6)
    sc = ax.scatter([p[0] for p in pts], [p[1] for p in pts], c=[p[2] for p in pts], s=1.5,
                    cmap="viridis", vmin=0, vmax=vmax, linewidths=0)
    fig.colorbar(sc, ax=ax, label="speed (m/s)")
    ax.set_xlabel("time since warm-up (s)")
    ax.set_ylabel("position along the ring (m)")
    ax.set_title(title)
    fig.tight_layout()
    path = os.path.join(out, "spacetime.png")
    plot_report.save(fig, path, made)
    return path


def plot_velocity(rows, idm_rows, out, made, label):
    t1, v1 = mean_speed_by_time(episode_rows(rows))
    if not t1:
        raise PlotError("velocity: no rows of evaluation episode 0")
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(t1, v1, label=f"{label} (mean {sum(v1) / len(v1):.2f} m/s)")
    if idm_rows:
        t2, v2 = mean_speed_by_time(episode_rows(idm_rows))
        if not t2:
            raise PlotError("velocity: no rows of IDM episode 0")
        ax.plot(t2, v2, label=f"IDM baseline (mean {sum(v2) / len(v2):.2f} m/s)", alpha=0.85)
    ax.set_xlabel("time since warm-up (s)")
    ax.set_ylabel("mean speed of all vehicles (m/s)")
    ax.set_title("velocity over time, same evaluation seed")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = os.path.join(out, "velocity_vs_idm.png")
    plot_report.save(fig, path, made)
    return path


def plot_learning(metrics, out, made):
    pts = [(f(r["episodes"]), f(r["return_mean"]), f(r.get("velocity_mean_mps"))) for r in metrics]
    pts = [p for p in pts if math.isfinite(p[0]) and math.isfinite(p[1])]
    if not pts:
        raise PlotError("learning curve: metrics.csv has no finite return_mean")
    fig, ax = plt.subplots(figsize=(8, 4.5))
    ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="." if len(pts) < 40 else None,
            color="tab:blue", label="return")
    ax.set_xlabel("training episodes")
    ax.set_ylabel("return (mean over the update's episodes)", color="tab:blue")
    vel = [p for p in pts if math.isfinite(p[2])]
    if vel:
        ax2 = ax.twinx()
        ax2.plot([p[0] for p in vel], [p[2] for p in vel], color="tab:orange", alpha=0.8,
                 label="velocity")
        ax2.set_ylabel("mean velocity (m/s)", color="tab:orange")
    ax.set_title("learning curve (metrics.csv, one point per update)")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path = os.path.join(out, "learning_curve.png")
    plot_report.save(fig, path, made)
    return path


def run(run_dir, idm_dir, out):
    os.makedirs(out, exist_ok=True)
    made = []
    metrics = read_csv(run_layout.path(run_dir, "metrics"), "training metrics")
    st = read_csv(run_layout.path(run_dir, "eval", "spacetime"), "evaluation space-time")
    idm = read_csv(run_layout.path(idm_dir, "spacetime"), "IDM space-time") if idm_dir else []
    method = "policy"
    summary = run_layout.path(run_dir, "eval", "summary")
    if os.path.exists(summary):
        with open(summary) as fh:
            method = json.load(fh).get("method", method)
    lines = [
        (plot_spacetime(st, out, made, f"{method}, evaluation episode 0: space-time, coloured by speed"),
         "space-time diagram of evaluation episode 0 (position along the ring vs time, "
         "coloured by speed)"),
        (plot_velocity(st, idm, out, made, method),
         f"mean speed vs time of evaluation episode 0, {method} beside the IDM baseline on the "
         "same seed" if idm else f"mean speed vs time of evaluation episode 0 ({method})"),
        (plot_learning(metrics, out, made), "learning curve: return and velocity per update vs "
         "training episodes"),
    ]
    return lines


def selftest():
    d = tempfile.mkdtemp(prefix="plot-main-")
    run_dir, idm_dir = os.path.join(d, "run"), os.path.join(d, "idm")
    os.makedirs(run_layout.path(run_dir, "eval"))
    os.makedirs(idm_dir)
    with open(run_layout.path(run_dir, "metrics"), "w") as fh:
        fh.write("update,episodes,return_mean,velocity_mean_mps\n")
        for k in range(1, 11):
            fh.write(f"{k},{k},{-100 + 5 * k},{3 + 0.1 * k}\n")
    for path, wave in ((run_layout.path(run_dir, "eval", "spacetime"), 0.2),
                       (run_layout.path(idm_dir, "spacetime"), 2.0)):
        with open(path, "w") as fh:
            fh.write("episode,time_s,vehicle_id,kind,edge,lane,position_m,x_m,y_m,speed_mps,"
                     "accel_mps2\n")
            for step in range(100):
                t = step * 0.5
                for i in range(22):
                    x = (i * 230 / 22 + 4 * t) % 230
                    v = 4 + wave * math.sin(x / 20 + t / 5)
                    fh.write(f"0,{t},v{i},human,e,0,{x},0,0,{v},0\n")
    lines = run(run_dir, idm_dir, os.path.join(d, "plots"))
    assert len(lines) == 3 and all(os.path.exists(p) for p, _ in lines)
    os.remove(run_layout.path(run_dir, "metrics"))
    try:
        run(run_dir, idm_dir, os.path.join(d, "plots2"))
        raise AssertionError("missing metrics.csv accepted")
    except PlotError as e:
        assert "metrics.csv: missing" in str(e)
    print("selftest ok")


def main():
    ap = argparse.ArgumentParser(description="pictures of one trained run")
    ap.add_argument("--run")
    ap.add_argument("--idm", default="")
    ap.add_argument("--out", default="")
    ap.add_argument("--selftest", action="store_true")
    a = ap.parse_args()
    if a.selftest:
        selftest()
        return 0
    if not a.run:
        print("plot_main.py: --run DIR is required", file=sys.stderr)
        return 2
    try:
        lines = run(a.run, a.idm, a.out or os.path.join(a.run, "plots"))
    except PlotError as e:
        print(f"plot_main.py: error: {e}", file=sys.stderr)
        return 1
    for path, what in lines:
        print(f"{path}: {what}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
