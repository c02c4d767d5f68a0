"""The statistics of one scenario's pooled Monte-Carlo episodes: per variant and metric the mean
and median with bootstrap intervals, per variant the counts with binomial intervals, and the
paired comparisons of each variant with the baseline and of LSTM-MPC with NIO-MPC, Holm-corrected
over the whole family of paired tests."""
from . import metrics as M
from . import stats as S

COUNTS = [
    ("collisions", "collisions", "episodes"),
    ("lane_change_not_completed", "lane change not completed", "of the episodes that needed one"),
    ("lane_change_reversed", "lane change reversed", "of the episodes that needed one"),
    ("fallback_episodes", "episodes with a fallback step", "episodes"),
    ("left_road", "left the road", "episodes"),
]


def comparisons(variants, baseline):
    """(variant, reference) pairs: every variant against the baseline, then LSTM against NIO."""
    out = [(v, baseline) for v in variants if v != baseline] if baseline in variants else []
    if "lstm" in variants and "nio" in variants and ("lstm", "nio") not in out and ("nio", "lstm") not in out:
        out.append(("lstm", "nio"))
    return out


def _count(mc, variant, what):
    k = n = 0
    for e in mc.episodes:
        m = e.variants.get(variant)
        if m is None or e.error:
            continue
        if what in ("lane_change_not_completed", "lane_change_reversed"):
            if not m.get("lane_change_needed", False):
                continue
            n += 1
            if what == "lane_change_not_completed":
                k += 0 if m.get("lane_change_completed", False) else 1
            else:
                k += 1 if (m.get("lane_change_reversals") or 0) > 0 else 0
        else:
            n += 1
            if what == "collisions":
                k += 1 if m.get("collision", False) else 0
            elif what == "fallback_episodes":
                k += 1 if (m.get("fallbacks") or 0) > 0 else 0
            elif what == "left_road":
                k += 1 if m.get("left_road", False) else 0
    return k, n


class MonteCarloStatistics:
    def __init__(self, mc, seed=1, resamples=S.DEFAULT_RESAMPLES, baseline="cv"):
        self.mc, self.seed, self.resamples, self.baseline = mc, seed, resamples, baseline
        self.variants = mc.variants
        self.metrics = [m for m in M.METRICS if any(v is not None for var in mc.variants for v in mc.values(var, m.name))]
        self.summary = {}
        for v in self.variants:
            for m in self.metrics:
                vals = mc.values(v, m.name)
                key = f"{mc.scenario}/{v}/{m.name}"
                self.summary[(v, m.name)] = {
                    "mean": S.bootstrap_interval(vals, "mean", seed, key, resamples),
                    "median": S.bootstrap_interval(vals, "median", seed, key, resamples),
                }
        self.counts = {}
        for v in self.variants:
            for what, _, _ in COUNTS:
                k, n = _count(mc, v, what)
                self.counts[(v, what)] = (k, S.binomial_interval(k, n))
        self.comparisons = comparisons(self.variants, baseline)
        self.paired = []  # (metric, variant, reference, PairedComparison)
        for m in self.metrics:
            if m.timing:
                continue
            for v, ref in self.comparisons:
                c = S.paired_comparison(mc.values(v, m.name), mc.values(ref, m.name), m.lower_is_better, seed,
                                        f"{mc.scenario}/{v}-{ref}/{m.name}", resamples)
                if c.n > 0:
                    self.paired.append((m, v, ref, c))
        adjusted = S.holm([c.p for _, _, _, c in self.paired])
        for (_, _, _, c), p in zip(self.paired, adjusted):
            c.p_holm = p
        self.family_size = sum(1 for p in adjusted if p is not None)
