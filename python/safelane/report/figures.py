"""Figures as PDF, SVG and PNG, each at one-column (3.5 in) and two-column (7.16 in) width (IEEE
and most two-column journals), with one colour per variant in every figure (metrics.colour)."""
import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from . import metrics as M  # noqa: E402

WIDTHS_IN = {"1col": 3.5, "2col": 7.16}
FORMATS = ("pdf", "svg", "png")
PNG_DPI = 300

plt.rcParams.update({
    "font.size": 7, "axes.labelsize": 7, "axes.titlesize": 7, "legend.fontsize": 6.5, "xtick.labelsize": 6.5,
    "ytick.labelsize": 6.5, "lines.linewidth": 1.0, "axes.grid": True, "grid.linewidth": 0.3, "grid.alpha": 0.5,
    "pdf.fonttype": 42, "svg.fonttype": "none", "svg.hashsalt": "safelane", "savefig.bbox": "tight", "savefig.pad_inches": 0.02,
})
SHORT = {"lstm": "LSTM", "nio": "NIO", "cv": "CV", "oracle": "oracle"}


def short(v):
    return SHORT.get(v, v)


def save(fig, folder, name, written):
    os.makedirs(folder, exist_ok=True)
    for fmt in FORMATS:
        path = os.path.join(folder, f"{name}.{fmt}")
        meta = {"Date": None} if fmt in ("pdf", "svg") else {}
        fig.savefig(path, dpi=PNG_DPI, metadata=meta)
        written.append(path)
    plt.close(fig)


def _finite(vals):
    return np.asarray([v for v in vals if v is not None and math.isfinite(v)], dtype=float)


def metric_panels(ms, row_height_in, draw, folder, name, written):
    """One panel per metric, drawn by draw(ax, metric), two per row at one-column and four at
    two-column width; saved as NAME-1col and NAME-2col."""
    for width, cols in (("1col", 2), ("2col", 4)):
        rows = math.ceil(len(ms) / cols)
        fig, axes = plt.subplots(rows, cols, figsize=(WIDTHS_IN[width], row_height_in * rows + 0.1), squeeze=False)
        for ax, m in zip(axes.flat, ms):
            draw(ax, m)
        for ax in list(axes.flat)[len(ms):]:
            ax.axis("off")
        fig.tight_layout(pad=0.3, h_pad=0.6, w_pad=0.5)
        save(fig, folder, f"{name}-{width}", written)


def distributions(st, folder, written):
    """Per metric group: one panel per metric, the episodes' values of each variant (box: quartiles,
    whiskers: 5th-95th percentile, dots: every episode), the mean as a white diamond."""
    mc = st.mc
    for group in M.GROUPS:
        ms = [m for m in st.metrics if m.group == group]
        if not ms:
            continue
        def draw(ax, m):
            data = [_finite(mc.values(v, m.name)) for v in st.variants]
            pos = range(len(st.variants))
            for i, (v, d) in enumerate(zip(st.variants, data)):
                if d.size == 0:
                    continue
                bp = ax.boxplot([d], positions=[i], widths=0.55, whis=(5, 95), showfliers=False,
                                patch_artist=True, medianprops={"color": "black", "linewidth": 0.8})
                bp["boxes"][0].set_facecolor(M.colour(v))
                bp["boxes"][0].set_alpha(0.35)
                jitter = np.random.default_rng(i).uniform(-0.18, 0.18, d.size)
                # Every episode a dot, rasterised inside the vector formats (thousands of dots
                # would make each SVG and PDF a megabyte); boxes, axes and text stay vector.
                ax.scatter(i + jitter, d, s=1.5, color=M.colour(v), alpha=0.5, linewidths=0, zorder=3,
                           rasterized=True)
                ax.scatter([i], [d.mean()], marker="D", s=9, facecolor="white", edgecolor="black",
                           linewidths=0.5, zorder=4)
            ax.set_xticks(list(pos))
            ax.set_xticklabels([short(v) for v in st.variants])
            ax.set_title(m.heading(), pad=2)
        metric_panels(ms, 1.45, draw, folder, f"distributions-{group}", written)


def paired(st, folder, written):
    """Per metric group: one panel per metric, the mean paired difference of each comparison with
    its bootstrap interval (0: no difference), in the colour of the compared variant."""
    for group in M.GROUPS:
        ms = [m for m in st.metrics if m.group == group and any(p[0] is m for p in st.paired)]
        if not ms:
            continue
        def draw(ax, m):
            items = [(v, ref, c) for mm, v, ref, c in st.paired if mm is m and c.difference is not None]
            for i, (v, ref, c) in enumerate(items):
                d = c.difference
                ax.errorbar([d.estimate], [i], xerr=[[d.estimate - d.low], [d.high - d.estimate]], fmt="o",
                            ms=3, color=M.colour(v), elinewidth=1.0, capsize=2)
            ax.axvline(0.0, color="black", linewidth=0.6)
            ax.set_yticks(range(len(items)))
            ax.set_yticklabels([f"{short(v)}\u2212{short(ref)}" for v, ref, _ in items])
            ax.set_ylim(-0.6, len(items) - 0.4)
            ax.invert_yaxis()
            ax.set_title(f"\u0394 {m.heading()}", pad=2)
        metric_panels(ms, 1.3, draw, folder, f"paired-{group}", written)


def risk_efficiency(st, folder, written):
    """Risk (max RAI_gap) against efficiency (time lost), every episode faint, the variant's mean
    with its bootstrap intervals in both directions."""
    mc = st.mc
    if not any(m.name == "max_rai_gap" for m in st.metrics) or not any(m.name == "time_lost_s" for m in st.metrics):
        return
    for width, height in (("1col", 2.4), ("2col", 3.2)):
        fig, ax = plt.subplots(figsize=(WIDTHS_IN[width], height))
        for v in st.variants:
            x, y = mc.values(v, "time_lost_s"), mc.values(v, "max_rai_gap")
            pts = [(a, b) for a, b in zip(x, y) if a is not None and b is not None]
            if pts:
                ax.scatter(*zip(*pts), s=2, color=M.colour(v), alpha=0.25, linewidths=0, rasterized=True)
            sx, sy = st.summary[(v, "time_lost_s")]["mean"], st.summary[(v, "max_rai_gap")]["mean"]
            if sx is None or sy is None:
                continue
            ax.errorbar([sx.estimate], [sy.estimate], xerr=[[sx.estimate - sx.low], [sx.high - sx.estimate]],
                        yerr=[[sy.estimate - sy.low], [sy.high - sy.estimate]], fmt="o", ms=4, color=M.colour(v),
                        capsize=2, label=M.label(v), zorder=5)
        ax.set_xlabel(M.BY_NAME["time_lost_s"].heading())
        ax.set_ylabel(M.BY_NAME["max_rai_gap"].heading())
        ax.legend(loc="best", frameon=False)
        fig.tight_layout(pad=0.3)
        save(fig, folder, f"risk-efficiency-{width}", written)


def simulate(sim, scenario, variants, folder, written):
    """RAI_gap over time (actual solid, predicted dashed), lateral position and speed, per variant."""
    data = {v: sim.timeseries(scenario, v) for v in variants}
    panels = [("rai", [("rai_gap_actual", "-"), ("rai_gap_predicted", "--")], "RAI_gap [-]"),
              ("lateral", [("y_m", "-")], "lateral position y [m]"),
              ("speed", [("vx_mps", "-")], "speed [m/s]")]
    for name, cols, ylabel in panels:
        for width, height in (("1col", 2.0), ("2col", 2.6)):
            fig, ax = plt.subplots(figsize=(WIDTHS_IN[width], height))
            for v in variants:
                d = data[v]
                for col, ls in cols:
                    if col in d:
                        ax.plot(d["t_s"], d[col], color=M.colour(v), ls=ls, lw=1.0 if ls == "-" else 0.7,
                                label=M.label(v) if ls == "-" else None)
            ax.set_xlabel("t [s]")
            ax.set_ylabel(ylabel)
            ax.legend(loc="best", frameon=False)
            fig.tight_layout(pad=0.3)
            save(fig, folder, f"{name}-{width}", written)


def planned_monte_carlo(st):
    """The base names (without width and format) of the figures the functions above draw for `st`."""
    names = [f"distributions-{g}" for g in M.GROUPS if any(m.group == g for m in st.metrics)]
    names += [f"paired-{g}" for g in M.GROUPS if any(m.group == g for m, _, _, _ in st.paired)]
    if any(m.name == "max_rai_gap" for m in st.metrics) and any(m.name == "time_lost_s" for m in st.metrics):
        names.append("risk-efficiency")
    return names


PLANNED_SIMULATE = ["rai", "lateral", "speed"]


_MODEL_COLOURS = {"cv": M.VARIANT_COLOURS["cv"], "ca": "#E69F00"}
_MODEL_SPARE = ["#0072B2", "#CC79A7", "#009E73", "#56B4E9", "#000000", "#F0E442"]


def prediction_rmse(files, folder, written):
    """RMSE per horizon of every evaluate result (one line per model; files as given, cv and ca first)."""
    from .solver_prediction import ordered_evaluations
    spare = iter(_MODEL_SPARE * 4)
    colours = {f.model: _MODEL_COLOURS.get(f.model) or next(spare) for f in ordered_evaluations(files)}
    for width, height in (("1col", 2.2), ("2col", 2.6)):
        fig, ax = plt.subplots(figsize=(WIDTHS_IN[width], height))
        for f in ordered_evaluations(files):
            ls = "--" if f.model in _MODEL_COLOURS else "-"
            ax.plot(f.horizons_s, f.rmse_m, color=colours[f.model], ls=ls, marker="o", ms=2.5, label=f.model)
        ax.set_xlabel("prediction horizon [s]")
        ax.set_ylabel("RMSE [m]")
        ax.legend(loc="upper left", frameon=False)
        fig.tight_layout(pad=0.3)
        save(fig, folder, f"rmse-{width}", written)


PLANNED_PREDICTION = ["rmse"]
