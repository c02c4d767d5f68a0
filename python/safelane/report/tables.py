"""Tables as Markdown and as LaTeX (booktabs): one Table, two renderings. Units are in the row
headings ("min gap [m]"), the statistical method in the caption."""
import math

from . import metrics as M
from . import stats as S

DAGGER = "\u2020"


def number(x, decimals):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if x != 0 and abs(x) < 0.5 * 10.0 ** -decimals:  # would print as zero: two significant digits
        return f"{x:.1e}"
    s = f"{x:.{decimals}f}"
    if s.lstrip("-").strip("0.") == "":  # no "-0.000"
        s = s.lstrip("-")
    return s


def interval(iv, decimals):
    """"est [lo, hi]" with a dagger where the interval is the percentile one."""
    if iv is None:
        return "n/a"
    mark = DAGGER if iv.method == "percentile" else ""
    values = (iv.estimate, iv.low, iv.high)
    if any(x != 0 and abs(x) < 0.5 * 10.0 ** -decimals for x in values):  # one of them too small: all alike
        return "{} [{}, {}]{}".format(*(f"{x:.1e}" for x in values), mark)
    return f"{number(iv.estimate, decimals)} [{number(iv.low, decimals)}, {number(iv.high, decimals)}]{mark}"


def p_value(p):
    if p is None:
        return "n/a"
    return "<0.001" if p < 0.001 else f"{p:.3f}"


class Table:
    def __init__(self, name, caption, header, rows, align=None, wide=False):
        self.name, self.caption, self.header, self.rows = name, caption, header, rows
        self.align = align or ("l" + "r" * (len(header) - 1))
        self.wide = wide

    def markdown(self):
        def esc(s):
            return str(s).replace("|", "\\|")
        lines = [f"**{self.caption}**", "", "| " + " | ".join(esc(h) for h in self.header) + " |",
                 "|" + "|".join("---" if a == "l" else "---:" for a in self.align) + "|"]
        for r in self.rows:
            lines.append("| " + " | ".join(esc(c) for c in r) + " |")
        return "\n".join(lines) + "\n"

    def latex(self):
        env = "table*" if self.wide else "table"
        out = [f"\\begin{{{env}}}[tbp]", "\\centering", "\\small",
               f"\\caption{{{tex(self.caption)}}}", f"\\label{{tab:{self.name}}}",
               f"\\begin{{tabular}}{{{self.align}}}", "\\toprule",
               " & ".join(tex(h) for h in self.header) + " \\\\", "\\midrule"]
        for r in self.rows:
            out.append(" & ".join(tex(c) for c in r) + " \\\\")
        out += ["\\bottomrule", "\\end{tabular}", f"\\end{{{env}}}"]
        return "\n".join(out) + "\n"


_TEX = [("\\", "\\textbackslash{}"), ("&", "\\&"), ("%", "\\%"), ("$", "\\$"), ("#", "\\#"), ("_", "\\_"),
        ("{", "\\{"), ("}", "\\}"), ("~", "\\textasciitilde{}")]


def tex(s):
    s = str(s)
    for a, b in _TEX:
        s = s.replace(a, b)
    s = s.replace("^2", "$^2$").replace("^3", "$^3$").replace("^", "\\textasciicircum{}")
    s = s.replace(DAGGER, "$^\\dagger$").replace("\u2212", "$-$").replace("<0.001", "$<$0.001")
    s = s.replace("\u0394", "$\\Delta$")
    return s


def _describe(st, mixed):
    mc = st.mc
    files = ", ".join(sorted({f.path.rsplit("/", 1)[-1] for f in mc.files}))
    commit = (mc.commit or "unknown")[:10]
    text = (f"{mc.scenario} family, {len(mc.episodes)} episodes ({mc.seeds_text()}, models {mc.models}), "
            f"commit {commit}; from {files}")
    if mixed:
        text += "; combines runs that differ (--allow-mixed): see the report's warnings"
    return text


def _method(st):
    return S.METHOD_NOTE.format(resamples=st.resamples, seed=st.seed)


def summary_table(st, statistic, mixed=False):
    header = ["metric [unit]"] + [M.label(v) for v in st.variants]
    rows = []
    for m in st.metrics:
        row = [m.heading() + (" (timing)" if m.timing else "")]
        for v in st.variants:
            row.append(interval(st.summary[(v, m.name)][statistic], m.decimals))
        rows.append(row)
    ns = sorted({st.summary[(v, m.name)][statistic].n for v in st.variants for m in st.metrics
                 if st.summary[(v, m.name)][statistic] is not None})
    caption = (f"{statistic.capitalize()} per episode and variant with {_method(st)}; each over the episodes where "
               f"the metric is defined (n from {ns[0]} to {ns[-1]}); timing rows depend on the machine. "
               f"{_describe(st, mixed)}.")
    return Table(f"{st.mc.scenario}-{statistic}s", caption, header, rows, wide=True)


def counts_table(st, mixed=False):
    from .analysis import COUNTS
    header = ["count"] + [M.label(v) for v in st.variants]
    rows = []
    for what, name, of in COUNTS:
        row = [f"{name} ({of})"]
        any_n = False
        for v in st.variants:
            k, iv = st.counts[(v, what)]
            if iv is None:
                row.append("n/a")
                continue
            any_n = True
            row.append(f"{k} / {iv.n} [{100 * iv.low:.1f}, {100 * iv.high:.1f}] %")
        if any_n:
            rows.append(row)
    caption = ("Counts per variant, k / n with the 95 % Clopper-Pearson interval of the proportion in percent "
               f"(scipy.stats.binomtest). {_describe(st, mixed)}.")
    return Table(f"{st.mc.scenario}-counts", caption, header, rows, wide=True)


def paired_table(st, mixed=False):
    header = ["metric [unit]", "comparison", "n", "mean difference [95 % CI]", "W", "p", "p (Holm)",
              "better / worse / tie"]
    rows = []
    for m, v, ref, c in st.paired:
        rows.append([m.heading() + (" (lower)" if m.lower_is_better is None else ""),
                     f"{M.label(v)} \u2212 {M.label(ref)}", str(c.n), interval(c.difference, m.decimals),
                     "n/a" if c.statistic is None else f"{c.statistic:.1f}", p_value(c.p), p_value(c.p_holm),
                     f"{c.better} / {c.worse} / {c.ties}"])
    caption = (f"Paired comparisons on the same episodes: the difference variant \u2212 reference per episode, its "
               f"mean with {_method(st)}; two-sided Wilcoxon signed-rank test (scipy.stats.wilcoxon, zero "
               f"differences dropped, exact up to 50 pairs without zeros, else the normal approximation; W the "
               f"smaller rank sum), p-values Holm-corrected over the {st.family_size} "
               f"tests of this table (statsmodels; n/a: every difference zero, not a test); better / worse / tie: "
               f"episodes where the variant was better than, worse than or equal to the reference "
               f"(\"(lower)\": no better direction, lower / higher / tie). Units of the differences as the metric's. "
               f"{_describe(st, mixed)}.")
    return Table(f"{st.mc.scenario}-paired", caption, header, rows, align="llrrrrrr", wide=True)


SIMULATE_METRICS = ["max_rai_gap", "mean_rai_gap", "max_rai_field", "min_gap_m", "min_ttc_s", "min_thw_s",
                    "max_drac_mps2", "max_decel_mps2", "rms_jerk_mps3", "jerk_sign_changes_per_s",
                    "lane_change_completion_s", "time_lost_s", "mean_speed_mps", "braking_onset_delay_s",
                    "prediction_ade_m", "fallbacks"]


def simulate_table(sim, scenario, variants, mixed=False):
    res = sim.scenarios[scenario]
    header = ["metric [unit]"] + [M.label(v) for v in variants]
    rows = [["collision"] + [("yes" if res[v].get("collision") else "no") for v in variants]]
    if any(res[v].get("lane_change_needed") for v in variants):
        rows.append(["lane change outcome"] + [str(res[v].get("lane_change_outcome", "n/a")) for v in variants])
    for name in SIMULATE_METRICS:
        m = M.BY_NAME[name]
        vals = [res[v].get(name) for v in variants]
        if all(x is None for x in vals):
            continue
        rows.append([m.heading()] + [str(x) if isinstance(x, int) and not isinstance(x, bool) else
                                     number(x if isinstance(x, float) else None, m.decimals) for x in vals])
    commit = (sim.commit or "unknown")[:10]
    caption = (f"One episode of {scenario} per variant (safelane simulate, models {sim.settings.get('models')}), "
               f"commit {commit}; from {sim.path.rsplit('/', 2)[-2] if '/' in sim.path else sim.path}"
               f"{'; combines runs that differ (--allow-mixed)' if mixed else ''}.")
    return Table(f"simulate-{scenario}".replace("#", "-"), caption, header, rows, wide=len(variants) > 3)


def variants_table(name, variants, specs, source, note=""):
    """What each variant ran: its kind, predictor, model file and the file's SHA-256 (from the
    result files' variant_specs), or None when the files do not record it (older versions)."""
    if not any(v in specs for v in variants):
        return None
    rows = []
    for v in variants:
        s = specs.get(v, {})
        rows.append([M.label(v), str(s.get("kind") or "n/a"), str(s.get("predictor") or "n/a"),
                     str(s.get("model_file") or "-"), str(s.get("model_sha256") or "-")])
    caption = (f"The variants of {source}: kind (network, constant-velocity, oracle, model-file, registered), "
               f"predictor, model file and the SHA-256 of its bytes{note}.")
    return Table(name, caption, ["variant", "kind", "predictor", "model file", "SHA-256"], rows,
                 align="lllll", wide=True)
