"""Statistics of Monte-Carlo results: seeded bootstrap intervals that cannot leave the observed
range, exact binomial intervals for counts, paired comparisons on the same episodes and the
Holm correction over a family of tests. All from scipy.stats and statsmodels.

Methods (stated in every table's caption, see ``METHOD_NOTE``):
- mean and median: BCa bootstrap (Efron 1987; scipy.stats.bootstrap, method "BCa"). A BCa
  interval's ends are quantiles of the bootstrap replicates, and every replicate of a mean or a
  median lies within the sample's [min, max], so the interval never leaves the observed range
  (hence never the metric's physical range). Where BCa is undefined (its bias correction or
  acceleration is infinite or NaN, e.g. a median that no replicate falls below) the percentile
  interval of the same replicates is given and marked; a sample of identical values gives the
  degenerate interval [x, x].
- counts (collisions, lane changes not completed): Clopper-Pearson interval,
  scipy.stats.binomtest(k, n).proportion_ci(method="exact").
- paired comparisons: the differences variant - baseline over the episodes where both are
  defined; mean difference with the bootstrap interval above; Wilcoxon signed-rank test
  (scipy.stats.wilcoxon, two-sided, zero differences dropped, Wilcoxon 1945); Holm's step-down
  correction (Holm 1979; statsmodels.stats.multitest.multipletests(method="holm")) over every
  test of one table.
"""
import math
import zlib

import numpy as np
from scipy import stats
from statsmodels.stats.multitest import multipletests

CONFIDENCE = 0.95
DEFAULT_RESAMPLES = 10000

METHOD_NOTE = ("95 % BCa bootstrap intervals ({resamples} resamples, seed {seed}; "
               "\u2020 percentile bootstrap where BCa is undefined)")


class Interval:
    """A point estimate and its interval; ``method`` is "bca", "percentile" or "degenerate"."""

    __slots__ = ("estimate", "low", "high", "method", "n")

    def __init__(self, estimate, low, high, method, n):
        self.estimate, self.low, self.high, self.method, self.n = estimate, low, high, method, n

    def __repr__(self):
        return f"Interval({self.estimate!r}, [{self.low!r}, {self.high!r}], {self.method}, n={self.n})"


def derived_rng(seed, key):
    """A generator for one cell of a table: seeded by the report's seed and the cell's name, so a
    cell's interval does not depend on which other cells are computed or in which order."""
    return np.random.default_rng(np.random.SeedSequence([int(seed), zlib.crc32(key.encode())]))


def bootstrap_interval(values, statistic="mean", seed=1, key="", resamples=DEFAULT_RESAMPLES,
                       confidence=CONFIDENCE):
    """The mean or median of ``values`` (finite values only) with its BCa bootstrap interval.
    Returns None for an empty sample."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if x.size == 0:
        return None
    fn = {"mean": np.mean, "median": np.median}[statistic]
    est = float(fn(x))
    if x.size == 1 or np.ptp(x) == 0.0:
        return Interval(est, est, est, "degenerate", int(x.size))
    with np.errstate(divide="ignore", invalid="ignore"):
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # scipy warns where BCa is undefined: handled below
            res = stats.bootstrap((x,), fn, n_resamples=int(resamples), confidence_level=confidence,
                                  method="BCa", vectorized=True, axis=-1,
                                  random_state=derived_rng(seed, key + "/" + statistic))
    lo, hi = float(res.confidence_interval.low), float(res.confidence_interval.high)
    method = "bca"
    if not (math.isfinite(lo) and math.isfinite(hi)):
        alpha = (1.0 - confidence) / 2.0
        lo, hi = (float(q) for q in np.quantile(res.bootstrap_distribution, [alpha, 1.0 - alpha]))
        method = "percentile"
    # Quantiles of replicates that lie in [min, max]; the clip removes interpolation rounding only.
    lo, hi = max(lo, float(x.min())), min(hi, float(x.max()))
    return Interval(est, lo, hi, method, int(x.size))


def binomial_interval(k, n, confidence=CONFIDENCE):
    """k of n with the Clopper-Pearson interval of the proportion; None for n == 0."""
    if n == 0:
        return None
    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return Interval(k / n, float(ci.low), float(ci.high), "clopper-pearson", int(n))


class PairedComparison:
    """variant - baseline over paired episodes."""

    __slots__ = ("n", "difference", "statistic", "p", "p_holm", "better", "worse", "ties")

    def __init__(self):
        self.n = 0
        self.difference = None
        self.statistic = self.p = self.p_holm = None
        self.better = self.worse = self.ties = 0


def paired_comparison(variant, baseline, lower_is_better=True, seed=1, key="",
                      resamples=DEFAULT_RESAMPLES):
    """``variant`` and ``baseline`` are equally long sequences, element i from the same episode
    (None or non-finite where the metric is undefined; such pairs are dropped). ``better``
    counts the episodes where the variant was better (lower when ``lower_is_better``, higher
    when False; with None: lower), ``worse`` those where the baseline was, ``ties`` equal ones.
    The Wilcoxon test is left undefined (None) when every difference is zero."""
    if len(variant) != len(baseline):
        raise ValueError("paired samples of different lengths")
    d = []
    for a, b in zip(variant, baseline):
        if a is None or b is None or not (math.isfinite(a) and math.isfinite(b)):
            continue
        d.append(a - b)
    out = PairedComparison()
    out.n = len(d)
    if not d:
        return out
    sign = -1.0 if lower_is_better in (True, None) else 1.0
    out.better = sum(1 for x in d if sign * x > 0)
    out.worse = sum(1 for x in d if sign * x < 0)
    out.ties = sum(1 for x in d if x == 0)
    out.difference = bootstrap_interval(d, "mean", seed=seed, key=key, resamples=resamples)
    if any(x != 0 for x in d):
        import warnings
        with warnings.catch_warnings():
            # scipy says when it uses the normal approximation (zero differences, or more than 50
            # pairs): the documented method, stated in the tables' captions.
            warnings.simplefilter("ignore", UserWarning)
            res = stats.wilcoxon(d, zero_method="wilcox", alternative="two-sided")
        out.statistic, out.p = float(res.statistic), float(res.pvalue)
    return out


def holm(p_values):
    """Holm-adjusted p-values (same order); None entries stay None and are not in the family."""
    idx = [i for i, p in enumerate(p_values) if p is not None]
    out = [None] * len(p_values)
    if idx:
        _, adjusted, _, _ = multipletests([p_values[i] for i in idx], method="holm")
        for i, p in zip(idx, adjusted):
            out[i] = float(p)
    return out
