#!/usr/bin/python3
"""Figures of `safelane analyze` (docs/lane-change-analysis.md).

  plot_analysis.py lane-changes RESULT.json --out DIR
      lane-change-distributions.png  human / planned / tracked distributions, tracking error,
                                     human vs planned peak lateral acceleration
      lane-change-examples.png       a few changes overlaid: human, planned path, simulated vehicle
  plot_analysis.py gap-sweep RESULT.json --out DIR
      gap-sweep-<sweep>.png          heat maps over gap x relative speed: accepted, time to
                                     complete, peak lateral acceleration, max RAI_field

Needs Debian's python3-matplotlib (/usr/bin/python3); no numpy needed beyond matplotlib's own.
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DPI = 80  # small PNGs: the docs commit them


def _values(records, side, field):
    out = []
    for r in records:
        s = r.get(side)
        if isinstance(s, dict) and s.get(field) is not None and r.get("planned") is not None:
            out.append(s[field])
    return out


def lane_changes(data, out):
    recs = data["records"]
    fields = [("duration_s", "duration [s]"), ("peak_lat_acc_mps2", "peak lateral acc. [m/s$^2$]"),
              ("rms_lat_acc_mps2", "RMS lateral acc. [m/s$^2$]"), ("peak_lat_jerk_mps3", "peak lateral jerk [m/s$^3$]")]
    fig, axes = plt.subplots(2, 3, figsize=(12, 6.5))
    for ax, (f, label) in zip(axes.flat, fields):
        series = [(side, _values(recs, side, f)) for side in ("human", "planned", "tracked")]
        allv = [v for _, s in series for v in s if v is not None and math.isfinite(v)]
        if not allv:
            continue
        hi = sorted(allv)[int(0.99 * (len(allv) - 1))] * 1.05
        bins = [hi * i / 30 for i in range(31)]
        for side, s in series:
            if s:
                ax.hist([min(v, hi) for v in s], bins=bins, histtype="step", linewidth=1.5,
                        label=f"{side} (median {sorted(s)[len(s) // 2]:.2f})")
        ax.set_xlabel(label)
        ax.set_ylabel("lane changes")
        ax.legend(fontsize=7)
    ax = axes.flat[4]
    rms = [r["tracking"]["lateral_rms_m"] for r in recs if r.get("tracking")]
    if rms:
        ax.hist(rms, bins=30, color="tab:green")
        ax.axvline(0.2, color="k", linestyle="--", linewidth=1)
        ax.set_xlabel("tracking error, lateral RMS [m] (dashed: 0.2 m target)")
        ax.set_ylabel("lane changes")
        ax.set_yscale("log")
    ax = axes.flat[5]
    h = _values(recs, "human", "peak_lat_acc_mps2")
    p = _values(recs, "planned", "peak_lat_acc_mps2")
    ax.scatter(h, p, s=8, alpha=0.6)
    m = max(h + p) if h else 1.0
    ax.plot([0, m], [0, m], "k--", linewidth=1)
    ax.set_xlabel("human peak lateral acc. [m/s$^2$]")
    ax.set_ylabel("planned peak lateral acc. [m/s$^2$]")
    sm = data.get("settings", {}).get("smoothing", {})
    fig.suptitle(f"{data['lane_changes']} NGSIM lane changes; human figures from Savitzky-Golay "
                 f"(window {sm.get('window_s', '?')} s, order {sm.get('order', '?')})", fontsize=10)
    fig.tight_layout()
    path = os.path.join(out, "lane-change-distributions.png")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print("wrote", path)

    ex = [r for r in recs if "paths" in r][:6]
    if not ex:
        return
    cols = 3
    rows = (len(ex) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(12, 3.2 * rows), squeeze=False)
    for ax, r in zip(axes.flat, ex):
        for key, style in (("human", "k."), ("planned", "b-"), ("simulated", "r--")):
            pth = r["paths"][key]
            if pth["x_m"]:
                ax.plot(pth["x_m"], pth["y_m"], style, markersize=2, linewidth=1.2, label=key)
        hm = r["human"]
        pl = r["planned"] or {}
        ax.set_title(f"vehicle {r['vehicle_id']}, lane {hm['from_lane']}->{hm['to_lane']}: "
                     f"human {hm['duration_s']:.1f} s / {hm['peak_lat_acc_mps2']:.2f} m/s$^2$, "
                     f"plan {pl.get('duration_s', float('nan')):.1f} s / {pl.get('peak_lat_acc_mps2', float('nan')):.2f}",
                     fontsize=8)
        ax.set_xlabel("x from the human's start [m]")
        ax.set_ylabel("y [m]")
        ax.legend(fontsize=7)
    for ax in list(axes.flat)[len(ex):]:
        ax.axis("off")
    fig.tight_layout()
    path = os.path.join(out, "lane-change-examples.png")
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    print("wrote", path)


def gap_sweep(data, out):
    cells = data["cells"]
    for sweep in data["settings"]["sweeps"]:
        cs = [c for c in cells if c["sweep"] == sweep]
        gaps = sorted({c["gap_m"] for c in cs})
        dvs = sorted({c["relative_speed_mps"] for c in cs})
        panels = [("accepted", "accepted by the planner", "RdYlGn"), ("time_to_complete_s", "delay + duration [s]", "viridis"),
                  ("peak_lat_acc_mps2", "peak lateral acc. [m/s$^2$]", "viridis"), ("max_rai_field", "max RAI$_{field}$ (RAI$_{gap}$ is 0 on every accepted plan)", "magma_r")]
        fig, axes = plt.subplots(1, 4, figsize=(15, 3.6))
        for ax, (key, title, cmap) in zip(axes, panels):
            grid = [[float("nan")] * len(gaps) for _ in dvs]
            for c in cs:
                v = c[key]
                if isinstance(v, bool):
                    v = 1.0 if v else 0.0
                grid[dvs.index(c["relative_speed_mps"])][gaps.index(c["gap_m"])] = float("nan") if v is None else v
            im = ax.imshow(grid, origin="lower", aspect="auto", cmap=cmap,
                           vmin=0 if key in ("accepted", "max_rai_field") else None,
                           vmax=1 if key == "accepted" else None)
            ax.set_xticks(range(len(gaps)))
            ax.set_xticklabels([f"{g:g}" for g in gaps], fontsize=7)
            ax.set_yticks(range(len(dvs)))
            ax.set_yticklabels([f"{v:g}" for v in dvs], fontsize=7)
            ax.set_xlabel(f"{sweep} gap, bumper to bumper [m]")
            ax.set_ylabel(f"{sweep} speed - ego speed [m/s]")
            ax.set_title(title, fontsize=9)
            fig.colorbar(im, ax=ax, fraction=0.046)
        fig.suptitle(f"gap sweep '{sweep}', ego at {data['settings']['ego_speed_mps']:g} m/s (blank: rejected)", fontsize=10)
        fig.tight_layout()
        path = os.path.join(out, f"gap-sweep-{sweep}.png")
        fig.savefig(path, dpi=DPI)
        plt.close(fig)
        print("wrote", path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("kind", choices=["lane-changes", "gap-sweep"])
    ap.add_argument("json")
    ap.add_argument("--out", default=None, help="folder for the PNGs (default: beside the JSON)")
    a = ap.parse_args()
    try:
        with open(a.json) as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        print(f"plot_analysis.py: {a.json}: {e}", file=sys.stderr)
        return 3
    out = a.out or os.path.dirname(os.path.abspath(a.json))
    os.makedirs(out, exist_ok=True)
    (lane_changes if a.kind == "lane-changes" else gap_sweep)(data, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
