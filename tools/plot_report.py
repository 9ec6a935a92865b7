#!/usr/bin/python3
"""Plots of `cavg report` (PNG, matplotlib with the Agg backend).

Usage:
  plot_report.py --data DIR --out DIR2   # reads DIR/curves.csv, velocity.csv, spacetime.csv
  plot_report.py --selftest              # draws fabricated data, checks the checker too

Plots (one file per group):
  curve_<scenario>[_<sweep value>].png   return vs episode per method: mean line and a band of
                                         +- one standard deviation across seeds
  velocity_<label>.png                   mean vehicle speed vs time, automation switch marked
  spacetime_<label>_<method>.png         position vs time coloured by speed, before | after the
                                         automation switch
Every plot is checked after saving: data present, file non-trivial, and the image read back is not
a single colour. Any failure exits 1 (an empty or blank plot is a failure).
"""
import argparse
import csv
import math
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


class PlotError(Exception):
    pass


def read_rows(path):
    if not os.path.exists(path):
        return []
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def fnum(s):
    try:
        v = float(s)
    except (TypeError, ValueError):
        return math.nan
    return v


def safe(s):
    return "".join(c if c.isalnum() or c in "._+-" else "_" for c in s)


def check_png(path, min_bytes=2000):
    """Raises PlotError unless `path` is a PNG of more than one colour and of a plausible size."""
    if not os.path.exists(path):
        raise PlotError(f"{path}: not written")
    size = os.path.getsize(path)
    if size < min_bytes:
        raise PlotError(f"{path}: only {size} bytes")
    img = mpimg.imread(path)
    h, w = img.shape[0], img.shape[1]
    flat = img.reshape(h * w, -1)
    first = flat[0]
    if (abs(flat - first).max(axis=1) < 1e-6).all():
        raise PlotError(f"{path}: blank (a single colour)")


def save(fig, path, made):
    fig.savefig(path, dpi=100)
    plt.close(fig)
    check_png(path)
    made.append(path)


def plot_curves(rows, out, made):
    groups = {}
    for r in rows:
        groups.setdefault((r["scenario"], r["sweep_value"]), {}).setdefault(r["method"], []).append(
            (fnum(r["episodes"]), fnum(r["return_mean"]), fnum(r["return_std"])))
    for (scen, sval), methods in groups.items():
        fig, ax = plt.subplots(figsize=(7, 4.5))
        points = 0
        for method, pts in methods.items():
            pts = sorted(p for p in pts if math.isfinite(p[0]) and math.isfinite(p[1]))
            if not pts:
                continue
            x = [p[0] for p in pts]
            m = [p[1] for p in pts]
            s = [p[2] if math.isfinite(p[2]) else 0.0 for p in pts]
            line, = ax.plot(x, m, label=method, marker="." if len(x) < 30 else None)
            ax.fill_between(x, [a - b for a, b in zip(m, s)], [a + b for a, b in zip(m, s)],
                            color=line.get_color(), alpha=0.25, linewidth=0)
            points += len(x)
        if points == 0:
            plt.close(fig)
            raise PlotError(f"learning curve {scen} {sval}: no data")
        ax.set_xlabel("training episode")
        ax.set_ylabel("return (mean over the update's episodes)")
        ax.set_title(f"{scen}{' ' + sval if sval else ''}: return vs episode "
                     "(mean, band = ± std across seeds)")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        save(fig, os.path.join(out, f"curve_{safe(scen)}{'_' + safe(sval) if sval else ''}.png"),
             made)


def plot_velocity(rows, out, made):
    groups = {}
    for r in rows:
        groups.setdefault(r["label"], {}).setdefault(r["method"], []).append(
            (fnum(r["time_s"]), fnum(r["velocity_mps"]), fnum(r["automation_on_s"])))
    for label, methods in groups.items():
        fig, ax = plt.subplots(figsize=(7, 4.5))
        points = 0
        on = math.nan
        for method, pts in methods.items():
            pts = sorted(p for p in pts if math.isfinite(p[0]) and math.isfinite(p[1]))
            if not pts:
                continue
            ax.plot([p[0] for p in pts], [p[1] for p in pts], label=method)
            points += len(pts)
            on = pts[0][2]
        if points == 0:
            plt.close(fig)
            raise PlotError(f"velocity {label}: no data")
        if math.isfinite(on):
            ax.axvline(on, color="k", linestyle="--", label=f"automation on ({on:g} s)")
        ax.set_xlabel("time since warm-up (s)")
        ax.set_ylabel("mean speed of all vehicles (m/s)")
        ax.set_title(f"{label}: velocity, automation switched on part way")
        ax.grid(alpha=0.3)
        ax.legend()
        fig.tight_layout()
        save(fig, os.path.join(out, f"velocity_{safe(label)}.png"), made)


def plot_spacetime(rows, out, made):
    groups = {}
    for r in rows:
        groups.setdefault((r["label"], r["method"]), []).append(
            (fnum(r["time_s"]), fnum(r["position_m"]), fnum(r["speed_mps"]),
             fnum(r["automation_on_s"])))
    for (label, method), pts in groups.items():
        pts = [p for p in pts if all(math.isfinite(v) for v in p[:3])]
        if not pts:
            raise PlotError(f"space-time {label} {method}: no data")
        on = pts[0][3]
        vmax = max(p[2] for p in pts)
        parts = [("before automation", [p for p in pts if p[0] < on]),
                 ("after automation", [p for p in pts if p[0] >= on])]
        parts = [(t, ps) for t, ps in parts if ps]
        fig, axes = plt.subplots(1, len(parts), figsize=(6 * len(parts), 4.5), squeeze=False)
        sc = None
        for ax, (title, ps) in zip(axes[0], parts):
            sc = ax.scatter([p[0] for p in ps], [p[1] for p in ps], c=[p[2] for p in ps],
                            s=2, cmap="viridis", vmin=0, vmax=max(vmax, 1e-6), linewidths=0)
            ax.set_xlabel("time since warm-up (s)")
            ax.set_ylabel("position along the network (m)")
            ax.set_title(f"{label} {method}: {title}")
        fig.colorbar(sc, ax=list(axes[0]), label="speed (m/s)")
        save(fig, os.path.join(out, f"spacetime_{safe(label)}_{safe(method)}.png"), made)


def run(data, out):
    os.makedirs(out, exist_ok=True)
    made = []
    plot_curves(read_rows(os.path.join(data, "curves.csv")), out, made)
    plot_velocity(read_rows(os.path.join(data, "velocity.csv")), out, made)
    plot_spacetime(read_rows(os.path.join(data, "spacetime.csv")), out, made)
    return made


def selftest():
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "data")
        os.makedirs(data)
        with open(os.path.join(data, "curves.csv"), "w") as f:
            f.write("scenario,sweep_value,method,episodes,return_mean,return_std,n\n")
            for m, k in (("marl_cavg", 2.0), ("mappo", 1.0)):
                for e in range(1, 21):
                    f.write(f"ring,,{m},{e},{k * e},{0.5 * e},3\n")
        with open(os.path.join(data, "velocity.csv"), "w") as f:
            f.write("label,method,time_s,velocity_mps,automation_on_s\n")
            for i in range(200):
                t = 0.1 * i
                v = 3 + (math.sin(t) if t < 10 else 0.1 * math.sin(t))
                f.write(f"ring,marl_cavg,{t},{v},10\n")
        with open(os.path.join(data, "spacetime.csv"), "w") as f:
            f.write("label,method,time_s,position_m,speed_mps,automation_on_s\n")
            for i in range(200):
                for veh in range(22):
                    t = 0.1 * i
                    f.write(f"ring,marl_cavg,{t},{(veh * 10.5 + 3 * t) % 230},"
                            f"{3 + math.sin(t + veh)},10\n")
        made = run(data, os.path.join(tmp, "out"))
        names = sorted(os.path.basename(p) for p in made)
        expected = ["curve_ring.png", "spacetime_ring_marl_cavg.png", "velocity_ring.png"]
        if names != expected:
            raise PlotError(f"selftest: made {names}, expected {expected}")
        # The checker must reject a blank image and an empty data set.
        fig = plt.figure(figsize=(4, 3))
        blank = os.path.join(tmp, "blank.png")
        fig.savefig(blank)
        plt.close(fig)
        try:
            check_png(blank, min_bytes=0)
        except PlotError:
            pass
        else:
            raise PlotError("selftest: a blank PNG passed the check")
        try:
            plot_curves([{"scenario": "ring", "sweep_value": "", "method": "x", "episodes": "",
                          "return_mean": "", "return_std": ""}], tmp, [])
        except PlotError:
            pass
        else:
            raise PlotError("selftest: an empty learning curve passed")
    print("plot_report selftest: ok (" + ", ".join(names) + ")")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--data")
    ap.add_argument("--out")
    ap.add_argument("--selftest", action="store_true")
    a = ap.parse_args()
    try:
        if a.selftest:
            selftest()
            return 0
        if not a.data or not a.out:
            ap.error("--data and --out are required")
        made = run(a.data, a.out)
        for p in made:
            print("plot:", p)
        if not made:
            print("plot_report: no plot data (no metrics.csv and no automation-switch run)")
    except PlotError as e:
        print(f"plot_report: error: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
