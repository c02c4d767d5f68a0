"""The NGSIM protocol's windows from Python are the C++ training's: the tensors of a window are
its track's samples relative to the present (history features) and the future less the
constant-velocity extrapolation (residuals), recomputed here from the track; evaluate gives
`safelane evaluate --json`'s figures, for the library's cv and for a NumPy one. Needs the shared
NGSIM subset ($SAFELANE_SHARED_DATA/ngsim-us101-subset)."""
import json
import os

import numpy as np
import pytest

import safelane
from test_predictor import FORECAST_ATOL_M, FORECAST_RTOL, ConstantVelocity

SUBSET = os.path.join(os.environ.get("SAFELANE_SHARED_DATA", ""), "ngsim-us101-subset", "tracks")
# As the C++ tests (tests/support/shared_data.hpp): skipped when the variable is unset (a user's
# clone), failed when it is set and the data are missing.
pytestmark = pytest.mark.skipif(not os.environ.get("SAFELANE_SHARED_DATA"),
                                reason="SAFELANE_SHARED_DATA is not set (set it to ../shared/data)")
# The tensors are float32: ~1e-7 relative of values up to ~50 m (history offsets, residuals).
FLOAT32_ATOL_M = 2e-5


@pytest.fixture(scope="module")
def data():
    assert os.path.isdir(SUBSET), f"SAFELANE_SHARED_DATA is set but {SUBSET} does not exist"
    return safelane.load_dataset(SUBSET)


def test_tensors_are_the_windows_of_the_tracks(data):
    train = data.select("train", need_future=True)
    t = data.tensors(split="train")
    assert list(t["windows"]) == list(train)
    n, steps, future = len(train), data.history_steps, data.future_steps
    assert t["history"].shape == (n, steps, 9) and t["residual"].shape == (n, future, 2)
    assert t["feature_names"][:4] == ["dx_m", "dy_m", "speed_mps", "accel_mps2"]
    windows = data.windows()
    rng = np.random.default_rng(7)
    for j in rng.choice(n, size=25, replace=False):
        w = train[j]
        track, present = windows["track"][w], windows["present"][w]
        s = data.track(int(track))["samples"]  # t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2, ...
        assert data.track(int(track))["split"] == "train"
        past, p0 = s[present + 1 - steps:present + 1], s[present]
        np.testing.assert_allclose(t["history"][j, :, 0], past[:, 1] - p0[1], atol=FLOAT32_ATOL_M)
        np.testing.assert_allclose(t["history"][j, :, 1], past[:, 2] - p0[2], atol=FLOAT32_ATOL_M)
        np.testing.assert_allclose(t["history"][j, :, 2], past[:, 4], rtol=1e-6)
        np.testing.assert_allclose(t["history"][j, :, 3], past[:, 5], rtol=1e-6, atol=1e-6)
        fut = s[present + 1:present + 1 + future]
        tau = fut[:, 0] - p0[0]
        cv_x = p0[1] + p0[4] * np.cos(p0[3]) * tau
        cv_y = p0[2] + p0[4] * np.sin(p0[3]) * tau
        np.testing.assert_allclose(t["residual"][j, :, 0], fut[:, 1] - cv_x, atol=FLOAT32_ATOL_M)
        np.testing.assert_allclose(t["residual"][j, :, 1], fut[:, 2] - cv_y, atol=FLOAT32_ATOL_M)
    with pytest.raises(safelane.InvalidParameter) as e:
        data.tensors(split="holdout")
    assert e.value.field == "split"


def test_evaluate_gives_the_commands_figures(data, cli, tmp):
    ours = safelane.evaluate("cv", data, split="test")
    code, _, err = cli("evaluate", "--quiet", "--data", SUBSET, "--model", "cv", "--split", "test", "--json",
                       tmp / "cv.json")
    assert code == 0, err
    theirs = json.loads((tmp / "cv.json").read_text())
    for key in ["samples", "rmse_m", "ade_m", "fde_m", "horizons_s"]:
        assert ours[key] == theirs[key], key
    # The NumPy constant-velocity predictor through the trampoline, scenes of up to 512 vehicles.
    python_cv = safelane.evaluate(ConstantVelocity(), data, split="test")
    assert python_cv["samples"] == ours["samples"]
    np.testing.assert_allclose(python_cv["rmse_m"], ours["rmse_m"], rtol=FORECAST_RTOL, atol=FORECAST_ATOL_M)
    assert python_cv["model"] == "py-cv"
