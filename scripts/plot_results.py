#!/usr/bin/python3
"""Figures of a safelane closed-loop comparison (as the paper's figures 4 and 5, and more).

Usage: scripts/plot_results.py RESULTS_DIR [--allow-mixed]

RESULTS_DIR holds one folder per scenario, each with one folder per variant containing
timeseries.csv (ego and metrics, one row per control step) and agents.csv (every surrounding
vehicle). Writes RESULTS_DIR/<scenario>/figures/*.png:
  rai.png        RAI_gap and RAI_field over time, actual (solid) and predicted (dashed)
  lateral.png    the ego's lateral position
  speed.png      the ego's speed and longitudinal acceleration
  gap.png        gap to the relevant vehicle and TTC
  topdown.png    top-down view of the trajectories (ego of each variant, agents of the first)
  forecasts.png  the relevant vehicle's forecasts by LSTM-MPC and NIO-MPC (as the paper's figure
                 5) against its true path, at chosen times (forecasts.csv, agents.csv)
  plan.png       the MPC's planned lateral position and speed at the same times against the
                 driven ones (plan.csv)
Variants whose summary.json records another commit or configuration than the others (a folder
copied in from another run) are refused (exit 3, naming the files and fields) unless
--allow-mixed. For paper figures and tables see `safelane report` (docs/closed-loop.md).
Needs Debian's python3-matplotlib (/usr/bin/python3).
"""
import csv
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

VARIANT_ORDER = ["lstm", "nio", "cv", "oracle"]
COLOURS = {"lstm": "tab:blue", "nio": "tab:orange", "cv": "tab:green", "oracle": "tab:gray"}
LABELS = {"lstm": "LSTM-MPC", "nio": "NIO-MPC", "cv": "CV-MPC", "oracle": "oracle-MPC"}


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    cols = {}
    for row in rows:
        for k, v in row.items():
            try:
                cols.setdefault(k, []).append(float(v))
            except (TypeError, ValueError):
                cols.setdefault(k, []).append(v)
    return cols


def finite(values):
    return [v if isinstance(v, float) and math.isfinite(v) else float("nan") for v in values]


def plot_scenario(folder):
    name = os.path.basename(folder.rstrip("/"))
    variants = [v for v in VARIANT_ORDER if os.path.isfile(os.path.join(folder, v, "timeseries.csv"))]
    variants += sorted(v for v in os.listdir(folder)
                       if v not in variants and os.path.isfile(os.path.join(folder, v, "timeseries.csv")))
    if not variants:
        return []
    data = {v: read_csv(os.path.join(folder, v, "timeseries.csv")) for v in variants}
    out = os.path.join(folder, "figures")
    os.makedirs(out, exist_ok=True)
    written = []

    def save(fig, fname):
        path = os.path.join(out, fname)
        fig.tight_layout()
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    for v in variants:
        d, c = data[v], COLOURS.get(v)
        axes[0].plot(d["t_s"], finite(d["rai_gap_actual"]), color=c, label=LABELS.get(v, v))
        axes[0].plot(d["t_s"], finite(d["rai_gap_predicted"]), color=c, ls="--", lw=0.8)
        axes[1].plot(d["t_s"], finite(d["rai_field_actual"]), color=c, label=LABELS.get(v, v))
        axes[1].plot(d["t_s"], finite(d["rai_field_predicted"]), color=c, ls="--", lw=0.8)
    axes[0].set_ylabel("RAI_gap [-]")
    axes[1].set_ylabel("RAI_field [-]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(loc="upper right", fontsize=8)
    axes[0].set_title(f"{name}: risk index, actual (solid) and predicted over the horizon (dashed)")
    save(fig, "rai.png")

    fig, ax = plt.subplots(figsize=(8, 3.5))
    for v in variants:
        ax.plot(data[v]["t_s"], data[v]["y_m"], color=COLOURS.get(v), label=LABELS.get(v, v))
    # At least 2 m of y: an ego that keeps its lane would otherwise fill the plot with drift of
    # micrometres on an axis scaled by 1e-5.
    ys = [y for v in variants for y in finite(data[v]["y_m"]) if math.isfinite(y)]
    if ys and max(ys) - min(ys) < 2.0:
        mid = 0.5 * (max(ys) + min(ys))
        ax.set_ylim(mid - 1.0, mid + 1.0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("lateral position y [m]")
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: lateral position of the ego")
    save(fig, "lateral.png")

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for v in variants:
        d, c = data[v], COLOURS.get(v)
        axes[0].plot(d["t_s"], [math.hypot(a, b) for a, b in zip(d["vx_mps"], d["vy_mps"])], color=c, label=LABELS.get(v, v))
        axes[1].plot(d["t_s"], d["accel_mps2"], color=c)
    axes[0].set_ylabel("speed [m/s]")
    axes[1].set_ylabel("accel. command [m/s^2]")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    axes[0].set_title(f"{name}: ego speed and acceleration")
    save(fig, "speed.png")

    fig, axes = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for v in variants:
        d, c = data[v], COLOURS.get(v)
        axes[0].plot(d["t_s"], finite(d["gap_m"]), color=c, label=LABELS.get(v, v))
        axes[1].plot(d["t_s"], [t if t < 30 else float("nan") for t in finite(d["ttc_s"])], color=c)
    axes[0].set_ylabel("gap to relevant vehicle [m]")
    axes[1].set_ylabel("TTC [s] (< 30 s shown)")
    axes[1].set_xlabel("t [s]")
    axes[0].legend(fontsize=8)
    save(fig, "gap.png")

    fig, ax = plt.subplots(figsize=(11, 3.5))
    agents_path = os.path.join(folder, variants[0], "agents.csv")
    if os.path.isfile(agents_path):
        a = read_csv(agents_path)
        ids = sorted(set(int(i) for i in a["id"]))
        for i in [i for i in ids if i != 0]:  # 0 is the ego, drawn per variant below
            xs = [x for x, j in zip(a["x_m"], a["id"]) if int(j) == i]
            ys = [y for y, j in zip(a["y_m"], a["id"]) if int(j) == i]
            ax.plot(xs, ys, color="0.6", lw=0.8)
            ax.annotate(str(i), (xs[0], ys[0]), fontsize=7, color="0.4")
    for v in variants:
        ax.plot(data[v]["x_m"], data[v]["y_m"], color=COLOURS.get(v), lw=1.6, label=LABELS.get(v, v))
    ax.set_xlabel("x along the road [m]")
    ax.set_ylabel("y [m]")
    ax.legend(fontsize=8)
    ax.set_title(f"{name}: top-down view (grey: surrounding vehicles of {LABELS.get(variants[0], variants[0])})")
    save(fig, "topdown.png")

    forecast_times = chosen_forecast_times(folder, variants, data)
    if forecast_times:
        plot_forecasts(folder, variants, data, forecast_times, save)
        plot_plans(folder, variants, data, forecast_times, save)
    return written


def relevant_vehicle(data, variants):
    """The vehicle most often the ego's relevant one (its leader) over the variants' runs."""
    counts = {}
    for v in variants:
        for i in data[v].get("relevant_id", []):
            if isinstance(i, float) and i >= 0:
                counts[int(i)] = counts.get(int(i), 0) + 1
    return max(counts, key=counts.get) if counts else None


def chosen_forecast_times(folder, variants, data):
    """Forecast times for figures 5: around the first scripted event (1 s before, at it, 1 and
    2 s after), or spread over the episode when there is none."""
    import json
    t = data[variants[0]]["t_s"]
    if len(t) < 2:
        return []
    event_time = None
    summary = os.path.join(folder, variants[0], "summary.json")
    if os.path.isfile(summary):
        with open(summary) as f:
            events = json.load(f).get("scenario", {}).get("events", [])
        times = [e.get("time_s") for e in events if isinstance(e.get("time_s"), (int, float))]
        event_time = min(times) if times else None
    if event_time is None or not (t[0] <= event_time <= t[-1]):
        span = t[-1] - t[0]
        return [round(t[0] + f * span, 1) for f in (0.2, 0.4, 0.6, 0.8)]
    return [round(x, 1) for x in (event_time - 1.0, event_time, event_time + 1.0, event_time + 2.0) if t[0] <= x <= t[-1]]


def rows_at(cols, key, value, tol=1e-6):
    idx = [i for i, x in enumerate(cols[key]) if abs(x - value) < tol]
    return {k: [cols[k][i] for i in idx] for k in cols}


def plot_forecasts(folder, variants, data, forecast_times, save):
    name = os.path.basename(folder.rstrip("/"))
    shown = [v for v in ("lstm", "nio") if v in variants and os.path.isfile(os.path.join(folder, v, "forecasts.csv"))]
    vehicle = relevant_vehicle(data, variants)
    if not shown or vehicle is None:
        return
    fig, axes = plt.subplots(2, len(shown), figsize=(5.5 * len(shown), 6), squeeze=False)
    for col, v in enumerate(shown):
        truth = rows_at(read_csv(os.path.join(folder, v, "agents.csv")), "id", vehicle)
        fc = rows_at(read_csv(os.path.join(folder, v, "forecasts.csv")), "id", vehicle)
        axes[0][col].plot(truth["t_s"], truth["speed_mps"], color="k", lw=1.6, label="true")
        axes[1][col].plot(truth["x_m"], truth["y_m"], color="k", lw=1.6, label="true")
        shades = plt.cm.viridis([i / max(1, len(forecast_times) - 1) for i in range(len(forecast_times))])
        xs = []
        for tf, shade in zip(forecast_times, shades):
            f = rows_at(fc, "t_s", tf, tol=1e-3)
            if not f["t_forecast_s"]:
                continue
            axes[0][col].plot(f["t_forecast_s"], f["speed_mps"], color=shade, ls="--", label=f"forecast at {tf:g} s")
            axes[1][col].plot(f["x_m"], f["y_m"], color=shade, ls="--")
            xs += f["x_m"]
        if xs:  # the road around the forecasts, not the whole episode
            pad = 0.1 * (max(xs) - min(xs)) + 5.0
            axes[1][col].set_xlim(min(xs) - pad, max(xs) + pad)
        axes[0][col].set_title(f"{name}: {LABELS.get(v, v)}'s forecasts of vehicle {vehicle}")
        axes[0][col].set_xlabel("t [s]")
        axes[0][col].set_ylabel("speed [m/s]")
        axes[1][col].set_xlabel("x along the road [m]")
        axes[1][col].set_ylabel("y [m]")
        axes[0][col].legend(fontsize=7)
    save(fig, "forecasts.png")


def plot_plans(folder, variants, data, forecast_times, save):
    name = os.path.basename(folder.rstrip("/"))
    shown = [v for v in variants if os.path.isfile(os.path.join(folder, v, "plan.csv"))]
    if not shown:
        return
    fig, axes = plt.subplots(len(shown), 2, figsize=(11, 2.2 * len(shown)), sharex=True, squeeze=False)
    for row, v in enumerate(shown):
        d, c = data[v], COLOURS.get(v)
        plan = read_csv(os.path.join(folder, v, "plan.csv"))
        axes[row][0].plot(d["t_s"], d["y_m"], color=c, lw=1.6)
        axes[row][1].plot(d["t_s"], [math.hypot(a, b) for a, b in zip(d["vx_mps"], d["vy_mps"])], color=c, lw=1.6)
        for tf in forecast_times:
            p = rows_at(plan, "t_s", tf, tol=1e-3)
            axes[row][0].plot(p["t_plan_s"], p["y_m"], color="0.3", ls="--", lw=0.9)
            axes[row][1].plot(p["t_plan_s"], [math.hypot(a, b) for a, b in zip(p["vx_mps"], p["vy_mps"])],
                              color="0.3", ls="--", lw=0.9)
        ys = [y for y in finite(d["y_m"]) if math.isfinite(y)]
        if ys and max(ys) - min(ys) < 2.0:  # as in lateral.png: no micrometre drift blown up
            mid = 0.5 * (max(ys) + min(ys))
            axes[row][0].set_ylim(mid - 1.0, mid + 1.0)
        axes[row][0].set_ylabel(f"{LABELS.get(v, v)}\ny [m]", fontsize=8)
        axes[row][1].set_ylabel("speed [m/s]", fontsize=8)
    axes[-1][0].set_xlabel("t [s]")
    axes[-1][1].set_xlabel("t [s]")
    fig.suptitle(f"{name}: driven (solid) and planned at {', '.join(f'{t:g}' for t in forecast_times)} s (dashed)",
                 fontsize=10)
    save(fig, "plan.png")


def check_same_run(root, allow_mixed):
    """The variants drawn together must come from one commit and configuration (their
    summary.json files): else exit 3 naming the folders and fields, or a warning with --allow-mixed."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
    from safelane.report.results import json_differences  # noqa: E402
    first, problems = None, []
    for scenario in sorted(os.listdir(root)):
        for variant in sorted(os.listdir(os.path.join(root, scenario))) if os.path.isdir(os.path.join(root, scenario)) else []:
            path = os.path.join(root, scenario, variant, "summary.json")
            if not os.path.isfile(path):
                continue
            with open(path) as f:
                j = json.load(f)
            mine = {"provenance": {"commit": j.get("provenance", {}).get("commit")}, "config": j.get("config")}
            if first is None:
                first = (path, mine)
                continue
            d = json_differences(first[1], mine)
            if d:
                problems.append(f"{first[0]} and {path} differ: " + "; ".join(d))
    for p in problems:
        print(("warning: drawing together anyway (--allow-mixed): " if allow_mixed else "") + p, file=sys.stderr)
    if problems and not allow_mixed:
        print("refusing to draw runs of different commits or configurations together (--allow-mixed to draw them anyway)",
              file=sys.stderr)
        sys.exit(3)


def main(argv):
    allow_mixed = "--allow-mixed" in argv
    argv = [a for a in argv if a != "--allow-mixed"]
    if len(argv) != 2 or not os.path.isdir(argv[1]):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root = argv[1]
    check_same_run(root, allow_mixed)
    written = []
    for entry in sorted(os.listdir(root)):
        path = os.path.join(root, entry)
        if os.path.isdir(path):
            written += plot_scenario(path)
    for w in written:
        print("wrote", w)
    return 0 if written else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
