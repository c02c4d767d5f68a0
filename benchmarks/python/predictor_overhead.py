#!/usr/bin/python3
"""What a predictor written in Python costs in the closed loop (docs/python.md, "Overhead"): the
same episode with the built-in constant-velocity predictor ("cv") and with a NumPy
constant-velocity predictor registered from Python ("py-cv"), whose forecasts are the same to
float rounding, so that both episodes solve the same problems. Per control step it reports the
controller's wall time (EpisodeResult::controller_wall_s / steps: prediction, decision layer and
MPC solve) of each, their difference (what the Python predictor adds: the GIL, the scene's copy
and its arrays, the NumPy work, the conversion of the forecast), and the time inside the
Python predict method itself. Printed figures only; runs alternate so that machine load falls on
both alike.

Usage: PYTHONPATH=python:build/python benchmarks/python/predictor_overhead.py [--repeats N] [--scenario NAME]
"""
import argparse
import statistics
import time

import numpy as np

import safelane


class ConstantVelocity(safelane.Predictor):
    def __init__(self):
        super().__init__()
        self.seconds = 0.0
        self.calls = 0

    def name(self):
        return "py-cv"

    def predict(self, scene, times):
        start = time.perf_counter()
        p = scene.present
        tau = times[None, :] - p[:, 0:1]
        v, h = p[:, 4:5], p[:, 3:4]
        out = np.zeros((len(p), len(times), 5))
        out[:, :, 0] = p[:, 1:2] + v * np.cos(h) * tau
        out[:, :, 1] = p[:, 2:3] + v * np.sin(h) * tau
        out[:, :, 2] = h
        out[:, :, 3] = v
        self.seconds += time.perf_counter() - start
        self.calls += 1
        return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scenario", default="lane-change")
    args = ap.parse_args()
    predictor = ConstantVelocity()
    safelane.register_variant("py-cv", predictor)
    scenario = safelane.Scenario(args.scenario)
    per_step = {"cv": [], "py-cv": []}
    inside_ms = []
    steps = calls_per_step = 0
    for _ in range(args.repeats):
        for variant in ["cv", "py-cv"]:  # alternating
            seconds, calls = predictor.seconds, predictor.calls
            run = safelane.simulate(scenario, variants=[variant]).run()
            steps = run.steps
            per_step[variant].append(1e3 * run.controller_wall_s / run.steps)
            if variant == "py-cv":
                inside_ms.append(1e3 * (predictor.seconds - seconds) / run.steps)
                calls_per_step = (predictor.calls - calls) / run.steps
    cv, py = statistics.median(per_step["cv"]), statistics.median(per_step["py-cv"])
    added = [b - a for a, b in zip(per_step["cv"], per_step["py-cv"])]
    print(f"{args.scenario}: {steps} control steps, {args.repeats} runs of each variant (medians)")
    print(f"  cv     controller wall time per step   {cv:7.3f} ms")
    print(f"  py-cv  controller wall time per step   {py:7.3f} ms")
    print(f"  added by the Python predictor          {statistics.median(added):7.3f} ms per step "
          f"(paired runs: min {min(added):.3f}, max {max(added):.3f})")
    print(f"  inside py-cv's predict (NumPy)         {statistics.median(inside_ms):7.3f} ms per step "
          f"({calls_per_step:g} calls per step)")

    # The predictor alone, called through the C++ interface (Predictor::PredictAll, as the
    # controller calls it; for py-cv through the trampoline) on a scene of the episode's size:
    # 3 vehicles with 3 s of history at 10 Hz, the MPC's 31 grid times.
    t = np.arange(-3.0, 0.001, 0.1)
    histories = [np.column_stack([t, x0 + 25 * t, np.full_like(t, y), 0 * t, np.full_like(t, 25.0), 0 * t])
                 for x0, y in [(30.0, 0.0), (-20.0, 3.75), (60.0, 3.75)]]
    scene = safelane.Scene(0.0, histories)
    times = np.arange(31) * 0.1 + 0.1
    calls = 2000
    for name, p in [("cv", safelane.load_predictor("cv")), ("py-cv", predictor)]:
        best = float("inf")
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(calls):
                safelane.Predictor.predict(p, scene, times)
            best = min(best, (time.perf_counter() - start) / calls)
        print(f"  {name:<6} one call through the C++ interface {1e3 * best:7.3f} ms (best of 5 x {calls})")


if __name__ == "__main__":
    main()
