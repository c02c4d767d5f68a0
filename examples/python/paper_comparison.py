#!/usr/bin/python3
"""The paper's comparison from Python (docs/python.md): both scenarios, lane-change and
emergency-braking, with the same MPC and the four predictors (LSTM-MPC, NIO-MPC, CV-MPC,
oracle-MPC), run by safelane.simulate: the code of `safelane simulate`, the same files with --out.

Usage: paper_comparison.py [--duration S] [--out DIR]
Prints per scenario and variant: collision, maximum and mean risk index (RAI), smallest gap to
the leader, largest deceleration and the lane change's outcome; with --duration the scenarios
are cut to S seconds (their events after S left out). Writes files only with --out.
"""
import argparse
import json

import safelane


def scenarios(duration_s):
    out = []
    for name in safelane.Scenario.builtin_names():
        s = safelane.Scenario(name)
        if duration_s:
            d = json.loads(s.to_json())  # the events are read and changed through the file's JSON
            d["duration_s"] = duration_s
            d["events"] = [e for e in d["events"] if e["time_s"] < duration_s]
            s = safelane.Scenario.from_json(json.dumps(d), f"{name} ({duration_s:g} s)")
        out.append(s)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.0, help="cut the scenarios to this many seconds")
    ap.add_argument("--out", help="write simulate's files here")
    args = ap.parse_args()
    result = safelane.simulate(scenarios(args.duration), variants="all", out=args.out)
    print(f"{'scenario':<18} {'variant':<7} {'collision':<9} {'max RAI':>8} {'mean RAI':>8} {'min gap':>8} "
          f"{'max dec':>8}  lane change")
    print(f"{'':<18} {'':<7} {'':<9} {'[-]':>8} {'[-]':>8} {'[m]':>8} {'[m/s2]':>8}")
    for scenario in result.scenarios:
        for variant in result.variants:
            m = result.metrics[scenario][variant]
            gap = m["min_gap_m"] if m["min_gap_m"] is not None else float("inf")
            print(f"{scenario:<18} {variant:<7} {'YES' if m['collision'] else 'no':<9} {m['max_rai_gap']:8.3f} "
                  f"{m['mean_rai_gap']:8.4f} {gap:8.2f} {m['max_decel_mps2']:8.2f}  {m['lane_change_outcome']}")
    # The time series of one run, as a pandas DataFrame (a dict of NumPy arrays without pandas).
    series = result.timeseries(result.scenarios[0], "lstm")
    print(f"\n{result.scenarios[0]} / lstm-mpc: {len(series['t_s'])} control steps, final speed "
          f"{list(series['vx_mps'])[-1]:.2f} m/s, lane {list(series['lane'])[-1]}")


if __name__ == "__main__":
    main()
