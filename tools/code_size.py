#!/usr/bin/python3
"""Checks the size limits of the sources: no file over 400 lines, no function over 60 lines.

usage: tools/code_size.py [--root DIR] [--max-file-lines N] [--max-function-lines N]

Files: every .cpp, .hpp and .py under src, include, python and tests of the repository (--root,
by default the directory above this script). Functions: the C++ functions and the Python functions
and methods that universal-ctags finds there, from their first line to their last (ctags' `end`
field); classes are not functions and are not measured. Prints every file and function over its
limit and exits 1 when there is one, 0 otherwise (2 when ctags cannot be run). Registered as the
ctest `code.size`.
"""

import argparse
import json
import os
import subprocess
import sys

DIRS = ["src", "include", "python", "tests"]
EXTENSIONS = (".cpp", ".hpp", ".py")
# ctags kinds measured: C++ functions; Python functions and methods (class members).
KINDS = {"C++": {"function"}, "Python": {"function", "member"}}


def source_files(root):
    """Every source file under DIRS, as a path relative to root, sorted."""
    out = []
    for d in DIRS:
        for base, dirs, files in os.walk(os.path.join(root, d)):
            dirs[:] = sorted(x for x in dirs if x != "__pycache__")
            for f in files:
                if f.endswith(EXTENSIONS):
                    out.append(os.path.relpath(os.path.join(base, f), root))
    return sorted(out)


def line_count(path):
    with open(path, "rb") as f:
        return len(f.read().splitlines())


def display_name(tag):
    """The tag's qualified name without ctags' names of anonymous namespaces and lambdas."""
    sep = "." if tag.get("language") == "Python" else "::"
    parts = [p for p in tag.get("scope", "").split(sep) if p and not p.startswith("__anon")]
    name = tag["name"]
    if name.startswith("__anon"):
        name = "(lambda)"
    return sep.join(parts + [name])


def functions(root, files):
    """(path, line, name, lines) of every C++ and Python function of `files` (ctags' json)."""
    cmd = ["ctags", "-x", "--kinds-c++=f", "--kinds-python=cfm", "--fields=+neKl",
           "--output-format=json", "-f", "-"] + files
    try:
        p = subprocess.run(cmd, cwd=root, capture_output=True, text=True, check=True)
    except (OSError, subprocess.CalledProcessError) as e:
        sys.exit(f"code_size: cannot run universal-ctags ({e}); Debian: universal-ctags")
    out = []
    for line in p.stdout.splitlines():
        if not line.startswith("{"):
            continue
        tag = json.loads(line)
        if tag.get("_type") != "tag" or "end" not in tag:
            continue
        if tag.get("kind") not in KINDS.get(tag.get("language"), ()):
            continue
        out.append((tag["path"], tag["line"], display_name(tag), tag["end"] - tag["line"] + 1))
    return sorted(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    ap.add_argument("--max-file-lines", type=int, default=400)
    ap.add_argument("--max-function-lines", type=int, default=60)
    args = ap.parse_args()
    files = source_files(args.root)
    over = 0
    for f in files:
        n = line_count(os.path.join(args.root, f))
        if n > args.max_file_lines:
            print(f"{f}: {n} lines (limit {args.max_file_lines})")
            over += 1
    fns = functions(args.root, files)
    for path, line, name, n in fns:
        if n > args.max_function_lines:
            print(f"{path}:{line}: {name}: {n} lines (limit {args.max_function_lines})")
            over += 1
    print(f"code_size: {len(files)} files, {len(fns)} functions; {over} over the limits "
          f"({args.max_file_lines} lines a file, {args.max_function_lines} a function)")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
