#!/usr/bin/python3
"""Markdown table of a `safelane benchmark closed-loop --json` result: one row per metric, one
column per variant, so that docs show figures made from a committed result file instead of
hand-copied ones.

Usage: scripts/monte_carlo_table.py RESULT.json [--before OTHER.json]

With --before, each cell reads "before -> after" (OTHER.json first). The statistics are the
file's own (mean with its 95 % interval of the mean, normal approximation; medians; counts).
Standard library only.
"""
import json
import math
import sys

LABELS = {"lstm": "LSTM-MPC", "nio": "NIO-MPC", "cv": "CV-MPC", "oracle": "oracle-MPC"}

# (label, kind, metric, statistic, format); kind "count" reads a per-variant count.
ROWS = [
    ("collisions", "count", "collisions", None, "{:d}"),
    ("lane change needed, not completed", "ratio", "lane_change_not_completed", "lane_change_needed", None),
    ("lane change reversed (episodes)", "count", "lane_change_reversed", None, "{:d}"),
    ("max RAI_gap, mean [CI95]", "ci", "max_rai_gap", None, "{:.3f}"),
    ("min gap [m], median", "stat", "min_gap_m", "median", "{:.1f}"),
    ("min THW [s], median", "stat", "min_thw_s", "median", "{:.2f}"),
    ("max DRAC [m/s^2], mean", "stat", "max_drac_mps2", "mean", "{:.2f}"),
    ("min TTC [s], median", "stat", "min_ttc_s", "median", "{:.2f}"),
    ("max deceleration [m/s^2], mean", "stat", "max_decel_mps2", "mean", "{:.2f}"),
    ("lane change completed [s], median", "stat", "lane_change_completion_s", "median", "{:.1f}"),
    ("time lost [s], mean", "stat", "time_lost_s", "mean", "{:.2f}"),
    ("braking onset after the leader's [s], median", "stat", "braking_onset_delay_s", "median", "{:+.1f}"),
    ("RMS jerk [m/s^3], mean", "stat", "rms_jerk_mps3", "mean", "{:.2f}"),
    ("jerk sign changes [1/s], mean", "stat", "jerk_sign_changes_per_s", "mean", "{:.2f}"),
    ("prediction ADE [m], mean", "stat", "prediction_ade_m", "mean", "{:.3f}"),
    ("fallback steps per episode, mean", "stat", "fallbacks", "mean", "{:.2f}"),
    ("MPC solve p99 [ms], median", "stat", "solve_ms_p99", "median", "{:.1f}"),
    ("MPC solve max [ms], max", "stat", "solve_ms_max", "max", "{:.1f}"),
    ("real-time factor, median", "stat", "realtime_factor", "median", "{:.1f}"),
]


def cell(variant, row):
    label, kind, key, stat, fmt = row
    if key.startswith("lane_change") and not variant.get("lane_change_needed"):
        return "-"  # a family without lane changes
    if kind == "count":
        return fmt.format(variant[key]) if key in variant else "-"
    if kind == "ratio":
        return f"{variant[key]} / {variant[stat]}" if key in variant and variant.get(stat) else "-"
    m = variant["metrics"].get(key)
    if not m or m.get("mean") is None:
        return "-"
    if kind == "ci":
        lo, hi = m["ci95"]
        return f"{fmt.format(m['mean'])} [{fmt.format(lo)}, {fmt.format(hi)}]"
    value = m.get(stat)
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return fmt.format(value)


def main(argv):
    args = argv[1:]
    before = None
    if "--before" in args:
        i = args.index("--before")
        before = json.load(open(args[i + 1]))
        del args[i:i + 2]
    if len(args) != 1:
        print(__doc__.strip(), file=sys.stderr)
        return 2
    result = json.load(open(args[0]))
    variants = [v for v in ("lstm", "nio", "cv", "oracle") if v in result["variants"]]
    commit = result.get("provenance", {}).get("commit", "?")[:7]
    print(f"`{result['scenario']}` family: {result['episodes']} episodes (seed {result['seed']}), commit {commit}"
          + (f"; before -> after, before at {before.get('provenance', {}).get('commit', '?')[:7]}" if before else ""))
    print()
    print("| metric | " + " | ".join(LABELS.get(v, v) for v in variants) + " |")
    print("|---|" + "---|" * len(variants))
    for row in ROWS:
        cells = []
        for v in variants:
            after = cell(result["variants"][v], row)
            if before and v in before["variants"]:
                cells.append(f"{cell(before['variants'][v], row)} -> {after}")
            else:
                cells.append(after)
        if all(c in ("-", "- -> -") for c in cells):
            continue
        print(f"| {row[0]} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
