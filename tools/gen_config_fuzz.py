#!/usr/bin/env python3
"""Generates the committed config fuzz corpus, tests/data/config_fuzz/ (tests/cli/config_fuzz_test.cpp).

  bad/        malformed or mutated configs: `cavg simulate --config F --out D` must exit 2 with one
              line on stderr naming F, and leave no D
  bad_train/  configs that are valid but have nothing to train: `cavg train` exits 2 the same way
  good/       valid configs: `cavg train --config F --out D --dry-run` exits 0 and writes no D

The mutations start from the committed experiments/*.yaml. Every bad file is invalid whatever
yaml-cpp makes of it: a construct that is not YAML is also placed under a key the schema does not
know, so a parser that accepted the syntax would still refuse the key. Deterministic (seeded);
rerun after a schema change:  python3 tools/gen_config_fuzz.py [--cavg build/cavg]
The methods come from the method registry (`cavg methods --json` of --cavg, default build/cavg).
"""
import argparse
import json
import os
import random
import shutil
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests", "data", "config_fuzz")
BASES = ["smoke", "ring-v0", "ring-v1", "ring-v2", "eight-v0", "eight-v1", "eight-v2",
         "merge-v0", "merge-v1", "merge-v2"]

INT_KEYS = [("traffic", "vehicles"), ("env", "horizon"), ("env", "warmup_steps"),
            ("graph", "max_neighbors"), ("model", "hidden"), ("model", "heads"),
            ("train", "episodes"), ("train", "epochs"), ("eval", "episodes")]
DOUBLE_KEYS = [("traffic", "penetration"), ("env", "sim_step_s"), ("env", "target_speed_mps"),
               ("graph", "scan_scale_m"), ("graph", "length_scale_m"), ("train", "lr"),
               ("train", "gamma"), ("human", "v0_mps"), ("env", "w_v"),
               ("sumo", "netconvert_timeout_s")]
BOOL_KEYS = [("train", "normalize_advantages"), ("env", "cav_relative_features")]
ENUM_KEYS = [("scenario", "name"), ("method", "name"), ("graph", "adjacency"),
             ("human", "noise_scaling")]

def trained_methods():
    """The registered methods that train, in registration order (`cavg methods --json`)."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cavg", default=os.path.join(ROOT, "build", "cavg"),
                    help="the cavg executable whose method registry is used")
    args = ap.parse_args()
    try:
        out = subprocess.run([args.cavg, "methods", "--json"], capture_output=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError) as e:
        sys.exit("gen_config_fuzz.py: --cavg %s: cannot list the methods (%s)" % (args.cavg, e))
    return [m["name"] for m in json.loads(out)["methods"] if m["trains"]]


TRAINED_METHODS = trained_methods()
rng = random.Random(12)
files = {"bad": [], "bad_train": [], "good": []}


def add(kind, name, data):
    if isinstance(data, str):
        data = data.encode("utf-8")
    files[kind].append((name, data))


def base(name):
    with open(os.path.join(ROOT, "experiments", name + ".yaml"), encoding="utf-8") as f:
        return f.read()


def lines_of(text):
    return text.splitlines(keepends=True)


def insert_at_top_level(text, snippet):
    """Puts `snippet` (top-level lines) before a random top-level key of `text`."""
    ls = lines_of(text)
    tops = [i for i, l in enumerate(ls) if l[:1].isalpha()]
    i = rng.choice(tops)
    return "".join(ls[:i]) + snippet + "".join(ls[i:])


def with_section(section, key, value):
    return "%s:\n  %s: %s\n" % (section, key, value)


# ---------------------------------------------------------------------------------------- good
for b in BASES:
    add("good", "base_%s.yaml" % b, base(b))
    add("good", "docmarks_%s.yaml" % b, "---\n" + base(b) + "...\n")
for b in ["smoke", "ring-v2", "eight-v0", "merge-v1"]:
    # the same config without its comments, top-level sections in reverse order
    t = "".join(l for l in lines_of(base(b)) if not l.startswith("#"))
    sections, cur = [], ""
    for l in lines_of(t):
        if l[:1].isalpha() and cur:
            sections.append(cur)
            cur = ""
        cur += l
    sections.append(cur)
    add("good", "reordered_%s.yaml" % b, "".join(reversed(sections)))
add("good", "empty.yaml", "")
add("good", "comments_only.yaml", "# nothing but a comment\n\n# and another\n")
add("good", "flow_map.yaml", "{seed: 3, scenario: {name: ring, ring: {length_m: [220, 270]}}}\n")
add("good", "anchors.yaml",
    "seed: 2\nenv: {horizon: &h 100, warmup_steps: *h}\ntraffic: {vehicles: 20, penetration: 0.5}\n")
add("good", "quoted_keys.yaml", '"seed": 4\n\'env\': {"horizon": 50}\n')
add("good", "null_sections.yaml", "seed: 5\nenv:\ngraph: ~\n")
add("good", "crlf.yaml", "seed: 6\r\nenv:\r\n  horizon: 80\r\n")
add("good", "merge_small.yaml",
    "scenario: {name: merge, merge: {inflow_vph: 500}}\ntraffic: {penetration: 0.1}\n")
add("good", "eight_lanes.yaml", "scenario: {name: figure_eight, figure_eight: {lanes: 2}}\n")
add("good", "extra_section.yaml", base("smoke") + "human: {noise_std: 0.1}\n")
for m in [m for m in TRAINED_METHODS if m != "marl_cavg"]:  # marl_cavg: the smoke base itself
    add("good", "method_%s.yaml" % m, base("smoke").replace("name: marl_cavg", "name: " + m))
add("good", "target_speed_small.yaml", "env: {target_speed_mps: 0.001}\n")
add("good", "one_cav.yaml", "traffic: {vehicles: 22, penetration: 0.05}\n")
add("good", "utf8_comment.yaml", "# Fahrzeug \u00fcber 30 km/h \u2014 \u00e9t\u00e9\nseed: 7\n")
add("good", "bom.yaml", "\ufeffseed: 8\n")

# ----------------------------------------------------------------------------------- bad_train
for b in ["smoke", "ring-v0", "ring-v1", "ring-v2", "eight-v0", "eight-v1", "eight-v2"]:
    add("bad_train", "no_cav_%s.yaml" % b, base(b).replace("penetration:", "penetration: 0 #"))
for b in ["merge-v0", "merge-v1", "merge-v2"]:
    add("bad_train", "no_cav_%s.yaml" % b, base(b).replace("penetration:", "penetration: 0 #"))
    add("bad_train", "no_inflow_%s.yaml" % b, base(b).replace("inflow_vph:", "inflow_vph: 0 #", 1))
add("bad_train", "rounds_to_zero.yaml", "traffic: {vehicles: 22, penetration: 0.02}\n")
add("bad_train", "few_vehicles.yaml", "traffic: {vehicles: 1, penetration: 0.4}\n")

# ----------------------------------------------------------------------------------------- bad
n = 0


def bad(name, data):
    global n
    n += 1
    add("bad", "%03d_%s.yaml" % (n, name), data)


# D1: duplicate keys, top level, nested, repeated maps, flow maps
for b in BASES:
    t = base(b)
    bad("dup_top_seed_" + b, t + "seed: 99\n")
    bad("dup_section_" + b, t + "env:\n  horizon: 10\n")
    ls = lines_of(t)
    nested = [l for l in ls if l.startswith("  ") and not l.startswith("   ") and ":" in l]
    if nested:
        line = rng.choice(nested)
        i = ls.index(line)
        bad("dup_nested_" + b, "".join(ls[:i + 1]) + line + "".join(ls[i + 1:]))
bad("dup_flow", "env: {horizon: 10, warmup_steps: 2, horizon: 20}\n")
bad("dup_flow_nested", "scenario: {ring: {lanes: 1, lanes: 2}}\n")
bad("dup_flow_top", "{seed: 1, seed: 2}\n")
bad("dup_quoted", 'seed: 1\n"seed": 2\n')
bad("dup_number_key", "scenario:\n  ring:\n    lanes: 1\n    'lanes': 1\n")

# D3: complex and null keys
for b in ["smoke", "ring-v0", "merge-v0", "eight-v0"]:
    bad("complex_seq_key_" + b, insert_at_top_level(base(b), "? [a, b]\n: 1\n"))
    bad("complex_map_key_" + b, insert_at_top_level(base(b), "? {a: 1}\n: 2\n"))
bad("complex_flow_key", "{[a, b]: 1}\n")
bad("complex_nested_key", "env:\n  ? [horizon]\n  : 5\n")
bad("null_key", "~: 1\n")
bad("empty_key", ": 1\n")
bad("alias_key", "zz: &k seed\n*k : 3\n")

# D4: several documents
for b in BASES:
    bad("two_docs_" + b, base(b) + "---\nseed: 2\nbogus: 1\n")
bad("two_docs_empty_second", "seed: 1\n---\n")
bad("three_docs", "---\nseed: 1\n---\nseed: 2\n---\nseed: 3\n")
bad("doc_end_then_doc", "seed: 1\n...\n---\nenv: {horizon: 3}\n")

# syntax errors (each also under an unknown key)
SYNTAX = [
    "zz_fuzz: [1, 2\n", "zz_fuzz: {a: 1\n", "zz_fuzz: 'unterminated\n", 'zz_fuzz: "unterminated\n',
    "zz_fuzz: a: b: c\n", "zz_fuzz: ]\n", "zz_fuzz: }\n", "zz_fuzz:\n  - a\n  b: c\n",
    "zz_fuzz:\n\t- tab\n", "zz_fuzz: *undefined_alias\n", "zz_fuzz: &a [*a]\n",
    "zz_fuzz: !<!bad tag> 1\n", "zz_fuzz: %\n", "zz_fuzz: @reserved\n", "zz_fuzz: `reserved\n",
    "zz_fuzz:\n  a: 1\n   b: 2\n", "- a\nzz_fuzz: 1\n", "zz_fuzz: |\n bad\nindent\n  x: 1\n",
]
for i, s in enumerate(SYNTAX):
    bad("syntax_%02d" % i, insert_at_top_level(base(BASES[i % len(BASES)]), s))
    bad("syntax_%02d_alone" % i, s)
bad("syntax_top_list", "- seed\n- 1\n")
bad("syntax_top_scalar", "just a string\n")
bad("syntax_top_number", "42\n")
for b in BASES:  # a random structural character deleted or doubled in each base
    t = base(b)
    pos = [i for i, c in enumerate(t) if c in ":{}[]"]
    i = rng.choice(pos)
    mutated = t[:i] + t[i + 1:] + "zz_fuzz: 1\n"  # the unknown key makes any outcome a refusal
    bad("deleted_char_" + b, mutated)
    i = rng.choice(pos)
    bad("doubled_char_" + b, t[:i] + t[i] + t[i:] + "zz_fuzz: 1\n")
    ls = lines_of(t)
    keyed = [j for j, l in enumerate(ls) if ":" in l and not l.lstrip().startswith("#")]
    j = rng.choice(keyed)
    l = ls[j]
    ls[j] = "   " + l  # re-indented: a key moves into another mapping, or the YAML breaks
    bad("reindented_" + b, "".join(ls) + "zz_fuzz: 1\n")

# unknown and misspelled keys
for b in BASES:
    t = base(b)
    ls = lines_of(t)
    keyed = [j for j, l in enumerate(ls) if ":" in l and l.strip()[:1].isalpha()]
    j = rng.choice(keyed)
    l = ls[j]
    k = l.index(l.strip()[0])
    name = l[k:l.index(":")]
    ls[j] = l[:k] + name[:-1] + ("y" if name.endswith("x") else "x") + l[l.index(":"):]
    bad("misspelled_" + b, "".join(ls))
bad("unknown_top", "seeds: 1\n")
bad("unknown_section", "enviroment:\n  horizon: 3\n")
bad("unknown_nested", "scenario:\n  ring:\n    radius_m: 3\n")
bad("unknown_deep_under_leaf", "env:\n  horizon:\n    value: 3\n")
bad("section_not_a_map", "env: 3\n")
bad("section_is_list", "env: [horizon, 3]\n")

# wrong types
WRONG = ["[1, 2]", "{a: 1}", "'text'", "true", "1.5.3", "0x", "''", "[]", "{}", "- 1"]
for sec, key in INT_KEYS:
    for v in rng.sample(WRONG, 3) + ["2.5", "1e3", "12abc"]:
        if v == "- 1":
            bad("type_int_%s_%s_blockseq" % (sec, key), "%s:\n  %s:\n    - 1\n" % (sec, key))
        else:
            bad("type_int_%s_%s" % (sec, key), with_section(sec, key, v))
for sec, key in DOUBLE_KEYS:
    for v in rng.sample(WRONG[:4] + ["abc", "1,5", "[0.1]"], 3):
        bad("type_double_%s_%s" % (sec, key), with_section(sec, key, v))
for sec, key in BOOL_KEYS:
    for v in ["2", "maybe", "[true]", "'yes please'"]:
        bad("type_bool_%s_%s" % (sec, key), with_section(sec, key, v))
for sec, key in ENUM_KEYS:
    for v in ["bogus", "[ring]", "{x: 1}", "3", "RING"]:
        bad("type_enum_%s_%s" % (sec, key), with_section(sec, key, v))
bad("type_seed_negative", "seed: -1\n")
bad("type_seed_float", "seed: 1.0\n")
bad("type_seed_list", "seed: [1]\n")
bad("type_seed_binary_tag", "seed: !!binary AAAA\n")
bad("type_string_list", "sumo: {netconvert: [a, b]}\n")
bad("type_string_map", "sumo: {network_dir: {a: b}}\n")
bad("type_length_triple", "scenario: {ring: {length_m: [220, 230, 240]}}\n")
bad("type_length_reversed", "scenario: {ring: {length_m: [270, 220]}}\n")
bad("type_length_nested", "scenario: {ring: {length_m: [[220], 230]}}\n")

# huge and non-finite numbers, out of range
for sec, key in DOUBLE_KEYS:
    for v in [".inf", "-.inf", ".nan", "1e400", "-1e400", "1e308", "-1e308"]:
        bad("num_%s_%s_%s" % (sec, key, v.replace(".", "p").replace("-", "m")),
            with_section(sec, key, v))
for sec, key in INT_KEYS:
    for v in ["99999999999999999999999", "-99999999999999999999", "2147483648", "-1", ".inf"]:
        bad("num_int_%s_%s_%s" % (sec, key, v.replace("-", "m").replace(".", "p")[:12]),
            with_section(sec, key, v))
bad("num_seed_huge", "seed: 99999999999999999999999\n")
bad("num_target_speed_zero", "env: {target_speed_mps: 0}\n")  # D5
bad("num_target_speed_zero_float", "env: {target_speed_mps: 0.0}\n")
bad("num_target_speed_negative_zero", "env: {target_speed_mps: -0.0}\n")
bad("num_timeout_zero", "sumo: {netconvert_timeout_s: 0}\n")
bad("num_actions_crossed", "env: {action_min_mps2: -0.0, action_max_mps2: 0.0}\n")
bad("num_max_agents_small", "traffic: {vehicles: 22, penetration: 1.0, max_agents: 3}\n")
bad("num_automation_after_end", "env: {horizon: 10}\neval: {automation_on_s: 100}\n")

# binary data
for i in range(12):
    data = bytes(rng.randrange(256) for _ in range(rng.randrange(16, 600)))
    bad("binary_random_%02d" % i, data)
for b in ["smoke", "ring-v0", "merge-v2"]:
    t = base(b).encode()
    i = rng.randrange(len(t))
    bad("binary_nul_in_" + b, t[:i] + b"\x00" + t[i:])
    bad("binary_invalid_utf8_key_" + b, t + b"z\xff\xfe\x80: 1\n")
bad("binary_control_chars", "seed: 1\n\x01\x02\x03: 4\n")
bad("binary_utf16", "seed: 1\n".encode("utf-16"))
bad("binary_gzip_magic", b"\x1f\x8b\x08\x00" + bytes(range(64)))
bad("binary_elf_magic", b"\x7fELF\x02\x01\x01" + bytes(100))

# deep nesting
for depth in [100, 1000, 5000, 20000]:
    bad("deep_flow_seq_%d" % depth, "zz_fuzz: " + "[" * depth + "]" * depth + "\n")
    bad("deep_flow_map_%d" % depth, "zz_fuzz: " + "{a: " * depth + "1" + "}" * depth + "\n")
    bad("deep_unclosed_%d" % depth, "zz_fuzz: " + "[" * depth + "\n")
for depth in [50, 300]:
    bad("deep_block_map_%d" % depth,
        "".join("  " * i + "k%d:\n" % i for i in range(depth)) + "  " * depth + "v: 1\n")
    bad("deep_block_seq_%d" % depth, "zz_fuzz:\n" + "".join("  " * (i + 1) + "-\n"
                                                              for i in range(depth)))
bad("deep_under_known_key", "env: " + "{horizon: " * 200 + "1" + "}" * 200 + "\n")
bad("long_line", "zz_fuzz: " + "x" * 100000 + "\n")
bad("many_keys", "".join("zz_k%d: %d\n" % (i, i) for i in range(3000)))


def main():
    if os.path.isdir(OUT):
        shutil.rmtree(OUT)
    for kind, entries in files.items():
        d = os.path.join(OUT, kind)
        os.makedirs(d)
        names = set()
        for name, data in entries:
            assert name not in names, name
            names.add(name)
            with open(os.path.join(d, name), "wb") as f:
                f.write(data)
    # A directory given as --config (D2); git keeps it through the file inside.
    d = os.path.join(OUT, "bad", "999_is_a_directory.yaml")
    os.makedirs(d)
    with open(os.path.join(d, "README"), "w") as f:
        f.write("A directory named like a config: cavg must refuse it as --config.\n")
    for kind, entries in files.items():
        print("%s: %d" % (kind, len(entries) + (kind == "bad")))


if __name__ == "__main__":
    sys.exit(main())
