#!/usr/bin/python3
"""Paired comparison of two Monte-Carlo runs of one scenario family that differ in their
configuration (for example the lane-change planner: cubic against lstm), episode by episode:

    /usr/bin/python3 scripts/paired_runs.py BASELINE.json OTHER.json [--variant lstm ...]

For each variant run in both, and each metric of the report (safelane.report.metrics, timing
excluded), the mean of OTHER - BASELINE over the episodes of the same seed where both are
defined, with its BCa bootstrap interval and the Wilcoxon signed-rank p-value, as `safelane
report`'s paired tables compute them against a baseline variant (safelane.report.stats). Prints
Markdown. Both files must be runs of the same family (scenario definition, seeds); their
configurations may differ, and the differences are printed."""
import argparse
import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
from safelane.report import metrics as M  # noqa: E402
from safelane.report import results as R  # noqa: E402
from safelane.report import stats as S  # noqa: E402


def values_by_seed(run, variant, metric):
    """{seed: value} of the metric (MonteCarloSet.values: None where undefined or failed)."""
    return dict(zip((e.seed for e in run.episodes), run.values(variant, metric)))


def flags_by_seed(run, variant, key):
    """{seed: the record's value of `key`} (MonteCarloSet.flags)."""
    return dict(zip((e.seed for e in run.episodes), run.flags(variant, key)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("baseline")
    ap.add_argument("other")
    ap.add_argument("--variant", action="append", help="variants to compare (default: every variant in both)")
    ap.add_argument("--seed", type=int, default=1, help="bootstrap seed")
    args = ap.parse_args()
    try:
        a, b = R.load(args.baseline), R.load(args.other)
    except R.InputError as e:
        print(f"paired_runs: {e}", file=sys.stderr)
        return 3
    if a.kind != "monte-carlo" or b.kind != "monte-carlo":
        print("paired_runs: both files must be Monte-Carlo results", file=sys.stderr)
        return 3
    if a.scenario_definition != b.scenario_definition:
        print("paired_runs: the runs are of different scenario families", file=sys.stderr)
        return 3
    sa, sb = R.MonteCarloSet([a]), R.MonteCarloSet([b])
    seeds = sorted({e.seed for e in a.episodes} & {e.seed for e in b.episodes})
    if not seeds:
        print("paired_runs: no episode seed in both runs", file=sys.stderr)
        return 3
    variants = args.variant or [v for v in a.variants if v in b.variants]
    print(f"{a.scenario}: {len(seeds)} paired episodes; baseline {os.path.basename(args.baseline)} "
          f"(commit {a.commit[:7]}), other {os.path.basename(args.other)} (commit {b.commit[:7]})")
    for d in R.json_differences(a.config, b.config, "config"):
        print(f"  differs: {d}")
    print()
    for v in variants:
        print(f"### {M.label(v)}: other - baseline")
        print()
        print("| metric | baseline mean | other mean | difference [95 % CI] | p (Wilcoxon) | other better / worse / ties |")
        print("|---|---|---|---|---|---|")
        done_a = flags_by_seed(sa, v, "lane_change_completed")
        done_b = flags_by_seed(sb, v, "lane_change_completed")
        need = flags_by_seed(sa, v, "lane_change_needed")
        n_need = sum(1 for s in seeds if need.get(s))
        print(f"| lane change not completed (of needed) | {sum(1 for s in seeds if need.get(s) and not done_a.get(s))} / {n_need} "
              f"| {sum(1 for s in seeds if need.get(s) and not done_b.get(s))} / {n_need} | | | |")
        for m in M.METRICS:
            if m.timing:
                continue
            xa, xb = values_by_seed(sa, v, m.name), values_by_seed(sb, v, m.name)
            pa, pb = [xa.get(s) for s in seeds], [xb.get(s) for s in seeds]
            c = S.paired_comparison(pb, pa, m.lower_is_better, args.seed, key=f"{v}/{m.name}")
            if c.n == 0 or c.difference is None:
                continue
            # The means over the same pairs as the difference (pairs where both are defined).
            both = [(x, y) for x, y in zip(pa, pb) if x is not None and y is not None and math.isfinite(x) and math.isfinite(y)]
            mean_a = sum(x for x, _ in both) / len(both)
            mean_b = sum(y for _, y in both) / len(both)
            f = f"{{:.{m.decimals}f}}"
            d = c.difference
            p = "-" if c.p is None else f"{c.p:.3g}"
            print(f"| {m.heading()} (n = {c.n}) | {f.format(mean_a)} | {f.format(mean_b)} | "
                  f"{f.format(d.estimate)} [{f.format(d.low)}, {f.format(d.high)}] | {p} | "
                  f"{c.better} / {c.worse} / {c.ties} |")
        print()
    return 0


if __name__ == "__main__":
    sys.exit(main())
