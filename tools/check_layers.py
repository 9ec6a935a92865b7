#!/usr/bin/python3
"""Checks that no include goes up the layers: a layer includes only its own headers and those of
the layers it is built on.

usage: tools/check_layers.py [--root DIR]

The layer graph is read from the `cavg_layer(<name> cavg_<dep> ...)` lines of the root's
CMakeLists.txt (the same lines that make the libraries and their links); a layer sees itself and
every layer below it, transitively. Checked: every `#include "..."` and `#include <...>` of the
.cpp and .hpp files under
  - src/<layer>/ and include/cavg/<layer>/: the layer's own files;
  - tests/<layer>/ and tests/<layer>_<part>/ (e.g. rl_offpolicy): a layer's tests, which see
    what the layer sees and its private headers;
  - python/ and every other folder of tests/: above every layer (they see every public header,
    but no layer's private ones).
An include names a layer's public header as "cavg/<layer>/...", a private one (src/<layer>/) as
"<layer>/...", or a file by a path relative to the including file (resolved, then classified by
where it lies). Anything else (the standard library, Eigen, SUMO, ...) is not a layer's and is
not checked. Errors: an include of a layer not below; a private header of another layer; a public
header including a private one; a folder of src/ or include/cavg/ that is not a declared layer; a
cavg_layer() that names a dependency not declared above it. Prints one line per error and exits
1 when there is one, 0 otherwise (2 when CMakeLists.txt cannot be read). Registered as the ctest
`code.layers`.
"""

import argparse
import os
import re
import sys

LAYER_LINE = re.compile(r"^\s*cavg_layer\(\s*(\w+)([^)]*)\)", re.M)
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]', re.M)
EXTENSIONS = (".cpp", ".hpp")
TOP = None  # the pseudo-layer of python/ and the tests that are not a layer's


def read_layers(root):
    """{layer: set of layers it sees (itself included)} from the cavg_layer() lines."""
    path = os.path.join(root, "CMakeLists.txt")
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        sys.exit(f"check_layers: cannot read {path}: {e.strerror}")
    sees, errors = {}, []
    for m in LAYER_LINE.finditer(text):
        name, deps = m.group(1), re.findall(r"\bcavg_(\w+)", m.group(2))
        seen = {name}
        for d in deps:
            if d not in sees:
                errors.append(f"CMakeLists.txt: cavg_layer({name}): cavg_{d} is not a layer "
                              "declared above it")
            else:
                seen |= sees[d]
        sees[name] = seen
    if not sees:
        errors.append("CMakeLists.txt: no cavg_layer() line")
    return sees, errors


def walk(top):
    """Every .cpp/.hpp file under top (sorted)."""
    out = []
    for base, dirs, files in os.walk(top):
        dirs.sort()
        out += [os.path.join(base, f) for f in sorted(files) if f.endswith(EXTENSIONS)]
    return out


def owner(rel, layers):
    """(layer or TOP, 'public'|'private'|'test'|'top') of a file given relative to the root."""
    parts = rel.split(os.sep)
    if parts[0] == "src" and len(parts) > 2:
        return parts[1], "private"
    if parts[:2] == ["include", "cavg"] and len(parts) > 3:
        return parts[2], "public"
    if parts[0] == "tests" and len(parts) > 2 and parts[1].split("_")[0] in layers:
        return parts[1].split("_")[0], "test"
    return TOP, "top"


def target(root, includer, name, layers):
    """(layer, 'public'|'private') that an include names, or None when no layer's."""
    rel = os.path.normpath(os.path.join(os.path.dirname(includer), name))
    if os.path.isfile(os.path.join(root, rel)):
        layer, kind = owner(rel, layers)
        return (layer, kind) if kind in ("public", "private") else None
    parts = name.split("/")
    if parts[0] == "cavg" and len(parts) > 2:
        return parts[1], "public"
    if len(parts) > 1 and parts[0] in layers:
        return parts[0], "private"
    return None


def check_include(layers, src_layer, src_kind, tgt):
    """The error of one include (src_layer/src_kind including tgt), or None."""
    layer, kind = tgt
    if layer not in layers:
        return f"{layer} is not a layer (no cavg_layer({layer}) in CMakeLists.txt)"
    if src_layer is TOP:
        return f"the private header of {layer}" if kind == "private" else None
    if kind == "private":
        if layer != src_layer:
            return f"a private header of {layer} (only {layer} and its tests see it)"
        return "a public header includes a private one" if src_kind == "public" else None
    if layer not in layers[src_layer]:
        below = ", ".join(sorted(layers[src_layer] - {src_layer})) or "none"
        return f"{src_layer} includes {layer}, which is not below it (below: {below})"
    return None


def check_tree(root):
    """Every error of the tree at root, as printable lines."""
    layers, errors = read_layers(root)
    for top in ("src", os.path.join("include", "cavg")):
        if os.path.isdir(os.path.join(root, top)):
            for d in sorted(os.listdir(os.path.join(root, top))):
                if os.path.isdir(os.path.join(root, top, d)) and d not in layers:
                    errors.append(f"{os.path.join(top, d)}: not a layer (declare it with "
                                  "cavg_layer() in CMakeLists.txt)")
    for top in ("src", "include", "python", "tests"):
        for path in walk(os.path.join(root, top)):
            rel = os.path.relpath(path, root)
            src_layer, src_kind = owner(rel, layers)
            with open(path, errors="replace") as f:
                text = f.read()
            for m in INCLUDE.finditer(text):
                tgt = target(root, rel, m.group(1), layers)
                err = check_include(layers, src_layer, src_kind, tgt) if tgt else None
                if err:
                    line = text.count("\n", 0, m.start()) + 1
                    errors.append(f"{rel}:{line}: #include \"{m.group(1)}\": {err}")
    return errors


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    args = ap.parse_args()
    errors = check_tree(args.root)
    for e in errors:
        print(e)
    if errors:
        print(f"check_layers: {len(errors)} include(s) against the layers")
        return 1
    print("check_layers: every include keeps to the layers")
    return 0


if __name__ == "__main__":
    sys.exit(main())
