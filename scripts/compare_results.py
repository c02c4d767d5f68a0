#!/usr/bin/python3
"""Checks that two result sets of the toolkit agree, timing, provenance and execution aside.

    scripts/compare_results.py A B
    scripts/compare_results.py --episodes A.json B.json

A and B are both directories or both files:
  - a `safelane simulate --out DIR` folder (summary.json, and per scenario/variant
    timeseries.csv, agents.csv, summary.json), compared file by file;
  - a `safelane benchmark closed-loop --json F` file;
  - a `safelane benchmark nmpc --json F` file;
  - a `safelane analyze lane-changes --json F` or `safelane analyze gap-sweep --json F` file.
With --episodes, A and B are Monte-Carlo results (`benchmark closed-loop --json`) and only their
per-episode records are compared, those of the episodes both hold: a 20-episode rerun against a
committed 200-episode result of the same seed checks that the behaviour is unchanged on the
first 20 episodes (the aggregates of different episode counts differ by construction).
JSON is compared value by value, CSV cell by cell (columns matched by header name), any other
file byte by byte. Numbers must be equal exactly: the question asked is "is the behaviour
unchanged", and a refactoring that keeps it gives bit-identical results.

Exit status: 0 when equal, 1 with the list of differences on stdout, 2 on bad usage.
Standard library only (Debian's /usr/bin/python3).
"""

import csv
import fnmatch
import json
import math
import os
import sys

# ---- what is ignored, and why --------------------------------------------------------------
# JSON object keys, matched anywhere in a file (fnmatch patterns on the key alone). A key that
# matches is skipped with everything below it.
IGNORED_JSON_KEYS = [
    # Provenance: which build, machine and libraries made the file; changes with every commit.
    "provenance",      # closed-loop / nmpc / simulate: commit, compiler, versions, BLAS, kernel path
    "versions",        # nmpc: safelane, compiler, eigen, ipopt, build_type
    "commit",          # nmpc top level and the sweep identity (`sweep.commit`) of closed-loop
    "machine",         # nmpc, analyze: CPU description
    "blas",            # analyze: path of the BLAS under MUMPS (provenance of the machine's setup)
    "date", "*_date", "timestamp", "created*",  # wall-clock dates, wherever a writer adds them
    # Timing: wall / CPU clocks, different on every run and with the machine's load.
    "wall_s", "*_wall_s",          # run wall times; simulate's per-run "timing" block splits it into
                                   # traffic / plant / controller (its simulated_s is compared)
    "wall_time_s",                 # analyze lane-changes / gap-sweep: the run's wall time
    "real_time_factor", "realtime_factor",  # simulated time / wall time
    "*solve_ms*",                  # Ipopt solve times (simulate, sweep, nmpc; analyze: mean_solve_ms)
    "cpu_ms*", "eval_ms*",         # nmpc: CPU time per solve, evaluation time per solve
    "eval_fraction",               # nmpc: evaluation share of the wall time
    "steps_over_*period",          # simulate, sweep: steps whose solve took over half / all of the period
    "slowest_step_t_s",            # simulate, sweep: when the longest solve was
    "over_controller_limit", "over_period",  # nmpc: solves over the controller's limit / the period
    "peak_rss_kib*",               # closed-loop execution: memory high-water mark of the processes
    # How a Monte-Carlo sweep was executed: worker processes, MPI ranks, shard, episodes resumed
    # from a journal or run anew, the merged shards' records (NonDeterministicResultKeys in
    # src/experiment/sweep.cpp): a sharded, resumed or MPI run has the same results as one process.
    "execution",
]

# CSV columns that are timings (timeseries.csv: the wall time of each MPC solve).
IGNORED_CSV_COLUMNS = ["solve_ms", "*_wall_s", "wall_s", "cpu_ms*", "eval_ms*"]

# Files skipped in a directory comparison (none is written today; logs would belong here).
IGNORED_FILES = ["*.log"]

MAX_REPORTED = 200  # differences listed per comparison before "... and N more"


def ignored(name, patterns):
    return any(fnmatch.fnmatchcase(name, p) for p in patterns)


def same_value(a, b):
    """Exact equality of two JSON scalars; 24 and 24.0 differ (the writer changed type), NaN == NaN."""
    if type(a) is not type(b):
        return False
    if isinstance(a, float) and math.isnan(a) and math.isnan(b):
        return True
    return a == b


def compare_json(a, b, where, out):
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if ignored(k, IGNORED_JSON_KEYS):
                continue
            if k not in a:
                out.append(f"{where}.{k}: only in B")
            elif k not in b:
                out.append(f"{where}.{k}: only in A")
            else:
                compare_json(a[k], b[k], f"{where}.{k}", out)
    elif isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{where}: {len(a)} elements in A, {len(b)} in B")
        for i, (x, y) in enumerate(zip(a, b)):
            compare_json(x, y, f"{where}[{i}]", out)
    elif isinstance(a, (dict, list)) or isinstance(b, (dict, list)):
        out.append(f"{where}: {type(a).__name__} in A, {type(b).__name__} in B")
    elif not same_value(a, b):
        out.append(f"{where}: {json.dumps(a)} in A, {json.dumps(b)} in B")


def load_json(path):
    # Python's json reads NaN and Infinity as the toolkit may write them.
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def compare_csv(pa, pb, where, out):
    with open(pa, newline="", encoding="utf-8") as f:
        ra = list(csv.reader(f))
    with open(pb, newline="", encoding="utf-8") as f:
        rb = list(csv.reader(f))
    if not ra or not rb:
        if ra != rb:
            out.append(f"{where}: empty in one of A, B")
        return
    ha, hb = ra[0], rb[0]
    if ha != hb:
        out.append(f"{where}: header differs: A {ha}, B {hb}")
    cols = [c for c in ha if c in hb and not ignored(c, IGNORED_CSV_COLUMNS)]
    ia = {c: ha.index(c) for c in cols}
    ib = {c: hb.index(c) for c in cols}
    if len(ra) != len(rb):
        out.append(f"{where}: {len(ra) - 1} rows in A, {len(rb) - 1} in B")
    for n, (x, y) in enumerate(zip(ra[1:], rb[1:]), start=2):
        for c in cols:
            va = x[ia[c]] if ia[c] < len(x) else None
            vb = y[ib[c]] if ib[c] < len(y) else None
            if va != vb:
                out.append(f"{where}:{n} column {c}: {va} in A, {vb} in B")


def compare_file(pa, pb, where, out):
    if pa.endswith(".json"):
        try:
            ja, jb = load_json(pa), load_json(pb)
        except ValueError as e:
            out.append(f"{where}: not readable as JSON ({e})")
            return
        compare_json(ja, jb, where, out)
    elif pa.endswith(".csv"):
        compare_csv(pa, pb, where, out)
    else:
        with open(pa, "rb") as f, open(pb, "rb") as g:
            if f.read() != g.read():
                out.append(f"{where}: files differ")


def relative_files(root):
    found = set()
    for d, _, files in os.walk(root):
        for name in files:
            if not ignored(name, IGNORED_FILES):
                found.add(os.path.relpath(os.path.join(d, name), root))
    return found


def compare(a, b):
    out = []
    if os.path.isdir(a) and os.path.isdir(b):
        fa, fb = relative_files(a), relative_files(b)
        for r in sorted(fa - fb):
            out.append(f"{r}: only in A")
        for r in sorted(fb - fa):
            out.append(f"{r}: only in B")
        for r in sorted(fa & fb):
            compare_file(os.path.join(a, r), os.path.join(b, r), r, out)
    elif os.path.isfile(a) and os.path.isfile(b):
        compare_file(a, b, os.path.basename(a), out)
    else:
        for name, p in (("A", a), ("B", b)):
            if not os.path.exists(p):
                out.append(f"{name} ({p}) does not exist")
        if not out:
            out.append(f"A ({a}) and B ({b}) must both be directories or both files")
    return out


def compare_episode_records(a, b):
    """The records of the episodes both Monte-Carlo results hold, matched by episode number."""
    out = []
    records = []
    for name, path in (("A", a), ("B", b)):
        try:
            j = load_json(path)
        except (OSError, ValueError) as e:
            return [f"{name} ({path}): not readable as JSON ({e})"]
        if not isinstance(j, dict) or not isinstance(j.get("episode_records"), list):
            return [f"{name} ({path}): no episode_records (not a Monte-Carlo result of this version)"]
        records.append({r.get("episode"): r for r in j["episode_records"]})
    common = sorted(set(records[0]) & set(records[1]), key=lambda e: (e is None, e))
    if not common:
        return ["A and B hold no episode in common"]
    for e in common:
        compare_json(records[0][e], records[1][e], f"episode {e}", out)
    return out


def main(argv):
    args = argv[1:]
    episodes = bool(args) and args[0] == "--episodes"
    if episodes:
        args = args[1:]
    if len(args) != 2 or args[0] in ("-h", "--help"):
        print(__doc__.strip().splitlines()[0])
        print(f"usage: {argv[0]} [--episodes] A B   (two result directories or two result files)")
        return 2
    argv = [argv[0]] + args
    diffs = compare_episode_records(argv[1], argv[2]) if episodes else compare(argv[1], argv[2])
    if not diffs:
        print(f"identical apart from timing, provenance and execution: {argv[1]} and {argv[2]}")
        return 0
    print(f"{len(diffs)} difference(s) between A = {argv[1]} and B = {argv[2]}:")
    for d in diffs[:MAX_REPORTED]:
        print("  " + d)
    if len(diffs) > MAX_REPORTED:
        print(f"  ... and {len(diffs) - MAX_REPORTED} more")
    return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
