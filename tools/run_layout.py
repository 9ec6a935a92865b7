"""The names of a run directory's files, for the Python tools: read from the one place that names
them, include/cavg/common/run_layout.hpp (the lines `inline constexpr RunFile kName{"key",
"name"};`), so that the tools and the C++ side cannot disagree.

    import run_layout
    run_layout.path(run_dir, "metrics")          # <run_dir>/metrics.csv
    run_layout.path(run_dir, "eval", "summary")  # <run_dir>/eval/summary.json
"""

import os
import re

HEADER = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "include",
                      "cavg", "common", "run_layout.hpp")
ENTRY = re.compile(r'^inline constexpr RunFile k\w+\{"(\w+)", "([^"]+)"\};$', re.M)


def _read_names():
    with open(HEADER) as f:
        names = dict(ENTRY.findall(f.read()))
    if not names:
        raise RuntimeError(HEADER + ": no RunFile entry found")
    return names


NAMES = _read_names()


def name(key):
    """The name of file `key` inside a run directory (KeyError for an unknown key)."""
    return NAMES[key]


def path(run_dir, *keys):
    """run_dir joined with the names of `keys` in turn (e.g. "eval", "summary")."""
    return os.path.join(run_dir, *(NAMES[k] for k in keys))


if __name__ == "__main__":
    for k, v in NAMES.items():
        print(k, v)
