"""The statistics of safelane.report against published worked examples and known distributions.

Run by ctest (tests/CMakeLists.txt) with /usr/bin/python3 -m pytest."""
import math

import numpy as np
import pytest

from safelane.report import stats as S


def test_wilcoxon_darwin_zea_mays():
    # Darwin's cross- minus self-fertilised Zea mays heights (eighths of an inch), Fisher (1935),
    # The Design of Experiments, section 17: 15 pairs, two negative differences with ranks 10 and
    # 14, so W- = 24; the exact two-sided p is 2 * 676 / 2^15 = 0.0413 (676 of the 32768 sign
    # assignments have a rank sum <= 24).
    d = [6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75]
    c = S.paired_comparison(d, [0] * len(d), lower_is_better=False, seed=1, key="darwin", resamples=2000)
    assert c.n == 15
    assert c.statistic == 24.0
    assert c.p == pytest.approx(2 * 676 / 2 ** 15, abs=1e-12)
    assert (c.better, c.worse, c.ties) == (13, 2, 0)  # higher is better here: 13 positive differences
    assert c.difference.estimate == pytest.approx(sum(d) / 15)


def test_wilcoxon_drops_pairs_without_both_values_and_zero_differences():
    a = [1.0, 2.0, None, 4.0, float("nan"), 6.0, 3.0]
    b = [0.5, 2.0, 1.0, 3.0, 1.0, 1.0, 3.5]
    c = S.paired_comparison(a, b, lower_is_better=True, key="x", resamples=500)
    assert c.n == 5  # the None and the NaN pairs are dropped
    assert (c.better, c.worse, c.ties) == (1, 3, 1)  # lower is better: only 3.0 < 3.5
    # Zero differences dropped (Wilcoxon's method): ranks of |0.5|, |1|, |5|, |-0.5| -> W- = 1.5
    assert c.statistic == 1.5
    same = S.paired_comparison([1.0, 2.0], [1.0, 2.0], key="y", resamples=500)
    assert same.p is None and same.statistic is None and same.ties == 2


def test_holm_worked_example():
    # Holm (1979) step-down, the four-hypothesis example of the method's common presentation:
    # p = 0.01, 0.04, 0.03, 0.005; sorted 0.005 * 4 = 0.02, 0.01 * 3 = 0.03, 0.03 * 2 = 0.06,
    # 0.04 * 1 -> max(0.06, 0.04) = 0.06. At 0.05 H1 and H4 are rejected, H2 and H3 not.
    assert S.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    # Undefined tests are not in the family: the same result with a None among them.
    out = S.holm([0.01, None, 0.04, 0.03, 0.005])
    assert out[1] is None
    assert [out[0], out[2], out[3], out[4]] == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert S.holm([0.2, 0.8]) == pytest.approx([0.4, 0.8])
    assert S.holm([0.6, 0.7]) == pytest.approx([1.0, 1.0])  # capped at 1
    assert S.holm([0.9, 0.8]) == pytest.approx([1.0, 1.0])  # monotone: 0.8 * 2 caps both


@pytest.mark.parametrize("statistic,true_value", [("mean", 1.0), ("median", math.log(2.0))])
def test_bootstrap_coverage_of_an_exponential(statistic, true_value):
    # 400 seeded samples of 80 draws from Exp(1) (skewed, like many of the metrics): the 95 %
    # interval must cover the true mean (median) in about 95 % of them (BCa's coverage approaches
    # the nominal rate from below on skewed data: 0.94 for the mean here). The binomial spread of
    # the rate over 400 samples is +-1.1 %; the window [0.925, 0.975] fails an interval at another
    # level (a 90 % one covers 0.88-0.90 of these samples).
    rng = np.random.default_rng(20261220)
    covered = 0
    trials = 400
    for i in range(trials):
        x = rng.exponential(1.0, 80)
        iv = S.bootstrap_interval(x, statistic, seed=i, key="coverage", resamples=999)
        assert iv.low <= iv.estimate <= iv.high
        covered += iv.low <= true_value <= iv.high
    rate = covered / trials
    assert 0.925 <= rate <= 0.975, rate


def test_bootstrap_is_seeded():
    x = np.random.default_rng(3).exponential(1.0, 50)
    a = S.bootstrap_interval(x, "mean", seed=7, key="k", resamples=999)
    b = S.bootstrap_interval(x, "mean", seed=7, key="k", resamples=999)
    c = S.bootstrap_interval(x, "mean", seed=8, key="k", resamples=999)
    assert (a.low, a.high) == (b.low, b.high)
    assert (a.low, a.high) != (c.low, c.high)


@pytest.mark.parametrize("statistic", ["mean", "median"])
def test_bootstrap_intervals_stay_in_the_observed_range(statistic):
    # Samples like the max RAI of a Monte-Carlo (mostly zeros, a few large values), or a count,
    # where a normal-theory interval goes below zero.
    samples = [[0.0] * 195 + [0.3, 0.5, 0.01, 0.2, 0.9], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.9],
               [3.0, 3.0, 3.0], [5.0], [1.0, 1.0, 1.0, 1.0, 2.0], list(range(10))]
    for x in samples:
        iv = S.bootstrap_interval(x, statistic, seed=1, key="range", resamples=2000)
        assert min(x) <= iv.low <= iv.estimate <= iv.high <= max(x), (x, iv)
    # The normal-theory interval that the C++ ci95 used to print leaves it for the first sample.
    x = np.array(samples[0])
    assert x.mean() - 1.96 * x.std(ddof=1) / math.sqrt(x.size) < 0.0
    assert S.bootstrap_interval([5.0], statistic).method == "degenerate"
    assert S.bootstrap_interval([], statistic) is None
    assert S.bootstrap_interval([None, float("nan")], statistic) is None


def test_binomial_interval_clopper_pearson():
    # 0 of 200: the exact upper bound is 1 - 0.025^(1/200) (the "rule of three" ~ 3/200 for 95 %
    # one-sided); k = n mirrors it.
    iv = S.binomial_interval(0, 200)
    assert iv.low == 0.0
    assert iv.high == pytest.approx(1.0 - 0.025 ** (1.0 / 200), rel=1e-9)
    iv = S.binomial_interval(200, 200)
    assert iv.high == 1.0 and iv.low == pytest.approx(0.025 ** (1.0 / 200), rel=1e-9)
    # 3 of 200, against a published table value of the Clopper-Pearson interval (0.31 %, 4.32 %).
    iv = S.binomial_interval(3, 200)
    assert (round(iv.low, 4), round(iv.high, 4)) == (0.0031, 0.0432)
    assert S.binomial_interval(0, 0) is None
