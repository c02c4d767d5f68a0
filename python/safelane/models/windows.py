"""The window forecasts that ``safelane evaluate --forecasts FILE`` writes (docs/prediction.md,
"Window forecasts"): every trajectory window of the evaluated split with the network input
features of its history exactly as the C++ predictors compute them, its present state, the
true future and the evaluated predictor's forecast. Reading them gives Python the toolkit's own
windows (the data protocol is not reimplemented here)."""
import csv

import numpy as np

from .model_file import FEATURE_NAMES

STATE_COLUMNS = ("x_m", "y_m", "heading_rad", "speed_mps", "accel_mps2")


class WindowForecasts:
    """Arrays of one export, one row per window in the file's order.

    vehicle_id, frame: (n,) int64; split: (n,) str; present: (n, 5) float64 with columns
    STATE_COLUMNS; features: (n, history_steps, 9) float32 (oldest step first, FEATURE_NAMES);
    truth_m, forecast_m: (n, future_steps, 2) float64, positions relative to the present at
    t_k = k * 0.2 s, k = 1 .. future_steps."""

    def __init__(self, vehicle_id, frame, split, present, features, truth_m, forecast_m):
        self.vehicle_id, self.frame, self.split = vehicle_id, frame, split
        self.present, self.features, self.truth_m, self.forecast_m = present, features, truth_m, forecast_m

    def __len__(self):
        return len(self.vehicle_id)

    def subset(self, mask):
        """The windows where the boolean array ``mask`` is true."""
        return WindowForecasts(self.vehicle_id[mask], self.frame[mask], self.split[mask], self.present[mask],
                               self.features[mask], self.truth_m[mask], self.forecast_m[mask])


def read_window_forecasts(path):
    """Reads an ``evaluate --forecasts`` CSV; raises ValueError naming the column when the header
    is not the documented one."""
    with open(path, newline="") as f:
        header = next(csv.reader(f))
    if header[:3] != ["vehicle_id", "frame", "split"] or tuple(header[3:8]) != STATE_COLUMNS:
        raise ValueError(f"{path}: not an evaluate --forecasts file (header starts {header[:8]})")
    history = sum(1 for h in header if h.startswith("f") and h.endswith("_" + FEATURE_NAMES[0]))
    future = sum(1 for h in header if h.startswith("true_dx"))
    expected = (["vehicle_id", "frame", "split", *STATE_COLUMNS] +
                [f"f{k}_{n}" for k in range(history) for n in FEATURE_NAMES] +
                [f"{w}_d{a}{k}_m" for w in ("true", "pred") for k in range(1, future + 1) for a in "xy"])
    for i, (got, want) in enumerate(zip(header, expected)):
        if got != want:
            raise ValueError(f"{path}: column {i} is '{got}', expected '{want}'")
    if len(header) != len(expected):
        raise ValueError(f"{path}: {len(header)} columns, expected {len(expected)}")
    numeric = [i for i in range(len(header)) if i != 2]
    values = np.loadtxt(path, delimiter=",", skiprows=1, usecols=numeric, dtype=np.float64, ndmin=2)
    with open(path, newline="") as f:
        next(f)
        split = np.array([line.split(",", 3)[2] for line in f])
    n = values.shape[0]
    F = len(FEATURE_NAMES)
    c = 2 + len(STATE_COLUMNS)  # columns of `values`: vehicle_id, frame, state, features, truth, forecast
    features = values[:, c:c + history * F].astype(np.float32).reshape(n, history, F)
    c += history * F
    truth = values[:, c:c + 2 * future].reshape(n, future, 2)
    forecast = values[:, c + 2 * future:c + 4 * future].reshape(n, future, 2)
    return WindowForecasts(values[:, 0].astype(np.int64), values[:, 1].astype(np.int64), split,
                           values[:, 2:2 + len(STATE_COLUMNS)].copy(), features, truth, forecast)
