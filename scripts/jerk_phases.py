#!/usr/bin/python3
"""Where the jerk of the applied longitudinal command arises in emergency-braking episodes.

Reads `safelane simulate --scenario emergency-braking --seed N --out ROOT/sN` outputs (any
number of members under ROOT) and splits each episode's sum of squared jerk (differences of
the command between control periods, as the rms_jerk_mps3 metric) into phases around the
leader's scripted braking (summary.json's "brake start" and "brake end" events):
before the onset, onset to +1 s, the rest of the braking, the release (brake end to +3 s),
and after. Prints per variant the mean over the members of each phase's share of the squared
RMS jerk (sum of j^2 in the phase / steps of the episode; the phases add up to the mean squared
RMS jerk), the mean RMS jerk and its ratio to the oracle's (docs/closed-loop.md, "Jerk").

    /usr/bin/python3 scripts/jerk_phases.py ROOT
"""
import csv
import glob
import json
import math
import os
import sys
from collections import defaultdict

PHASES = ["before", "onset+1s", "braking", "release+3s", "after"]
ORDER = ["lstm", "nio", "cv", "oracle"]
EPS_S = 1e-9  # event times are multiples of the 0.1 s step up to rounding


def phase(t, onset, end):
    if t < onset - EPS_S:
        return "before"
    if t < onset + 1.0 - EPS_S:
        return "onset+1s"
    if t < end - EPS_S:
        return "braking"
    if t < end + 3.0 - EPS_S:
        return "release+3s"
    return "after"


def episode(folder):
    summary = json.load(open(os.path.join(folder, "summary.json")))
    events = {e["what"]: e["time_s"] for e in summary["events"]}
    if "brake start" not in events:
        return None
    onset, end = events["brake start"], events.get("brake end", math.inf)
    rows = list(csv.DictReader(open(os.path.join(folder, "timeseries.csv"))))
    t = [float(r["t_s"]) for r in rows]
    a = [float(r["accel_mps2"]) for r in rows]
    squares = defaultdict(float)
    for k in range(1, len(a)):
        squares[phase(t[k], onset, end)] += ((a[k] - a[k - 1]) / (t[k] - t[k - 1])) ** 2
    n = len(a) - 1
    return {"share": {p: squares[p] / n for p in PHASES}, "rms": math.sqrt(sum(squares.values()) / n),
            "metric": summary["metrics"]["rms_jerk_mps3"]}


def main(root):
    runs = defaultdict(dict)
    for folder in sorted(glob.glob(os.path.join(root, "*", "emergency-braking*", "*"))):
        if os.path.isfile(os.path.join(folder, "summary.json")):
            e = episode(folder)
            if e:
                runs[os.path.basename(folder)][os.path.dirname(folder)] = e
    if not runs:
        sys.exit("no emergency-braking simulate outputs under " + root)
    variants = [v for v in ORDER if v in runs] + sorted(set(runs) - set(ORDER))
    print("variant " + "".join("%12s" % p for p in PHASES) + "%10s%8s%10s" % ("rms", "ratio", "members"))
    oracle = sum(e["rms"] for e in runs["oracle"].values()) / len(runs["oracle"]) if "oracle" in runs else math.nan
    for v in variants:
        eps = list(runs[v].values())
        share = {p: sum(e["share"][p] for e in eps) / len(eps) for p in PHASES}
        rms = sum(e["rms"] for e in eps) / len(eps)
        print("%-8s" % v + "".join("%12.3f" % share[p] for p in PHASES) + "%10.3f%8.2f%10d" % (rms, rms / oracle, len(eps)))
        off = [e for e in eps if abs(e["rms"] - e["metric"]) > 1e-6 * max(1.0, e["metric"])]
        if off:
            print("   %d episodes differ from their rms_jerk_mps3 metric" % len(off))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
