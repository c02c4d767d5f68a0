#!/usr/bin/python3
"""A predictor written in Python in the closed loop (docs/python.md): a lane-keeping
constant-velocity predictor (every vehicle keeps its speed and stays on its present lane's centre
line, unlike the built-in "cv", which extrapolates the heading and so any lateral drift),
subclassing safelane.Predictor with NumPy, registered as the variant "cv-lane" and run beside the
built-in cv in the paper's lane change and in a short Monte-Carlo sweep (forked worker processes
inherit the variant).

Usage: custom_predictor.py [--duration S] [--episodes N] [--jobs J]
Prints the new predictor's forecast for the first vehicle of a scene, then per variant the
closed loop's collision, smallest gap, lane-change outcome, and the sweep's mean prediction error
(ADE) per variant. Writes nothing.
"""
import argparse
import json

import numpy as np

import safelane


class LaneKeepingConstantVelocity(safelane.Predictor):
    def __init__(self):
        super().__init__()  # required: the C++ side of the object

    def name(self):
        return "cv-lane"

    def predict(self, scene, times):
        """(agents, times, 4): x_m, y_m, heading_rad, speed_mps at the absolute `times`."""
        p = scene.present  # (agents, 6): t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2
        width, first = scene.lane_width_m, scene.lane_center_y(1)
        lane = np.clip(np.rint((p[:, 2] - first) / width), 0, scene.lane_count - 1)
        centre = first + lane * width
        speed = p[:, 4] * np.cos(p[:, 3])  # the speed along the road
        out = np.zeros((len(p), len(times), 4))
        out[:, :, 0] = p[:, 1:2] + speed[:, None] * (times[None, :] - p[:, 0:1])
        out[:, :, 1] = centre[:, None]
        out[:, :, 3] = speed[:, None]
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=0.0, help="episode duration [s] (0: the scenario's 20 s)")
    ap.add_argument("--episodes", type=int, default=4, help="episodes of the Monte-Carlo sweep")
    ap.add_argument("--jobs", type=int, default=2, help="its worker processes")
    args = ap.parse_args()

    predictor = LaneKeepingConstantVelocity()
    # A vehicle drifting left at 0.3 m/s in lane 2: cv follows the drift, cv-lane keeps the lane.
    t = np.arange(-3.0, 0.01, 0.2)
    history = np.column_stack([t, 25 * t, 0.3 * t, np.full_like(t, 0.012), np.full_like(t, 25.0), 0 * t])
    scene = safelane.Scene(0.0, [history])
    times = np.array([1.0, 2.0, 3.0])
    for p in [predictor, safelane.load_predictor("cv")]:
        f = p.predict(scene, times)[0]
        print(f"{p.name():>8}: y at 1, 2, 3 s = " + ", ".join(f"{y:+.3f}" for y in f[:, 1]) + " m")

    safelane.register_variant("cv-lane", predictor)
    scenario = safelane.Scenario("lane-change")
    if args.duration:
        d = json.loads(scenario.to_json())
        d["duration_s"] = args.duration
        d["events"] = [e for e in d["events"] if e["time_s"] < args.duration]
        scenario = safelane.Scenario.from_json(json.dumps(d), f"lane-change ({args.duration:g} s)")
    result = safelane.simulate(scenario, variants=["cv", "cv-lane"])
    for variant in result.variants:
        m = result.metrics[result.scenarios[0]][variant]
        gap = m["min_gap_m"] if m["min_gap_m"] is not None else float("inf")  # null: no leader
        print(f"{variant:>8}-mpc: collision {'YES' if m['collision'] else 'no'}, min gap {gap:.2f} m, "
              f"lane change {m['lane_change_outcome']}, {result.run(variant=variant).steps} steps")

    sweep = safelane.benchmark_closed_loop("lane-change", episodes=args.episodes, jobs=args.jobs,
                                           duration_s=args.duration, variants=["cv", "cv-lane"])
    for variant, agg in sweep.result["variants"].items():
        print(f"sweep of {args.episodes}: {variant:>8}-mpc mean ADE {agg['metrics']['prediction_ade_m']['mean']:.3f} m, "
              f"collisions {agg['collisions']}")
    if sweep.errors:
        raise SystemExit("\n".join(sweep.errors))


if __name__ == "__main__":
    main()
