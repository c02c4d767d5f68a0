"""The closed-loop metrics of an episode (docs/closed-loop.md, "Metrics"): label, unit, which
direction is better, number of decimals in tables, group in figures. The names are those of
the result files (SweepAggregatedMetrics in src/experiment/sweep.cpp)."""

VARIANT_ORDER = ["lstm", "nio", "cv", "oracle"]
VARIANT_LABELS = {"lstm": "LSTM-MPC", "nio": "NIO-MPC", "cv": "CV-MPC", "oracle": "oracle-MPC"}
# One colour per variant in every figure (Okabe & Ito's colour-blind-safe palette).
VARIANT_COLOURS = {"lstm": "#0072B2", "nio": "#CC79A7", "cv": "#D55E00", "oracle": "#009E73"}
_SPARE_COLOURS = ["#E69F00", "#56B4E9", "#F0E442", "#000000"]


def colour(variant):
    if variant in VARIANT_COLOURS:
        return VARIANT_COLOURS[variant]
    return _SPARE_COLOURS[sum(map(ord, variant)) % len(_SPARE_COLOURS)]


def label(variant):
    return VARIANT_LABELS.get(variant, variant)


def ordered_variants(names):
    names = list(names)
    return [v for v in VARIANT_ORDER if v in names] + sorted(v for v in names if v not in VARIANT_ORDER)


class Metric:
    __slots__ = ("name", "label", "unit", "lower_is_better", "decimals", "group", "timing")

    def __init__(self, name, label, unit, lower_is_better, decimals, group, timing=False):
        self.name, self.label, self.unit = name, label, unit
        self.lower_is_better = lower_is_better  # True, False, or None: no better direction
        self.decimals, self.group, self.timing = decimals, group, timing

    def heading(self):
        return f"{self.label} [{self.unit}]" if self.unit else self.label


# lower_is_better None: the direction depends on what one wants (an earlier braking onset is
# safer but may be unnecessary); the paired tables then count "lower" and "higher".
METRICS = [
    Metric("max_rai_gap", "max RAI_gap", "-", True, 3, "risk"),
    Metric("mean_rai_gap", "mean RAI_gap", "-", True, 4, "risk"),
    Metric("max_rai_field", "max RAI_field", "-", True, 3, "risk"),
    Metric("mean_rai_field", "mean RAI_field", "-", True, 4, "risk"),
    Metric("max_rai_gap_predicted", "max RAI_gap predicted", "-", True, 3, "risk"),
    Metric("min_gap_m", "min gap", "m", False, 1, "risk"),
    Metric("min_ttc_s", "min TTC", "s", False, 2, "risk"),
    Metric("min_thw_s", "min THW", "s", False, 2, "risk"),
    Metric("max_drac_mps2", "max DRAC", "m/s^2", True, 2, "risk"),
    Metric("max_decel_mps2", "max deceleration", "m/s^2", True, 2, "comfort"),
    Metric("rms_jerk_mps3", "RMS jerk", "m/s^3", True, 2, "comfort"),
    Metric("jerk_sign_changes_per_s", "jerk sign changes", "1/s", True, 2, "comfort"),
    Metric("accel_second_difference_rms_mps2", "accel. 2nd difference RMS", "m/s^2", True, 3, "comfort"),
    Metric("lane_change_completion_s", "lane change completed after", "s", True, 1, "efficiency"),
    Metric("lane_change_reversals", "lane change reversals", "-", True, 2, "efficiency"),
    Metric("lane_change_tracking_rms_m", "lane change tracking error, RMS", "m", True, 3, "efficiency"),
    Metric("lane_change_tracking_max_m", "lane change tracking error, max", "m", True, 3, "efficiency"),
    Metric("time_lost_s", "time lost", "s", True, 2, "efficiency"),
    Metric("mean_speed_mps", "mean speed", "m/s", False, 2, "efficiency"),
    Metric("distance_m", "distance", "m", False, 1, "efficiency"),
    Metric("braking_onset_delay_s", "braking onset after leader's", "s", None, 2, "efficiency"),
    Metric("prediction_ade_m", "prediction ADE", "m", True, 3, "prediction"),
    Metric("prediction_fde_m", "prediction FDE", "m", True, 3, "prediction"),
    Metric("iterations_median", "Ipopt iterations, median", "-", True, 1, "prediction"),
    Metric("fallbacks", "fallback steps", "-", True, 2, "prediction"),
    # Timing: machine- and load-dependent; in the per-variant tables, not in the paired tests.
    Metric("solve_ms_median", "solve time, median", "ms", True, 1, "timing", True),
    Metric("solve_ms_p99", "solve time, p99", "ms", True, 1, "timing", True),
    Metric("solve_ms_p999", "solve time, p99.9", "ms", True, 1, "timing", True),
    Metric("solve_ms_max", "solve time, max", "ms", True, 1, "timing", True),
    Metric("steps_over_half_period", "steps over 50 % of the period", "-", True, 2, "timing", True),
    Metric("steps_over_period", "steps over the period", "-", True, 2, "timing", True),
    Metric("realtime_factor", "real-time factor", "-", False, 1, "timing", True),
]
BY_NAME = {m.name: m for m in METRICS}
GROUPS = ["risk", "comfort", "efficiency", "prediction"]
