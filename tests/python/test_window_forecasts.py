"""safelane.models.windows reads the `safelane evaluate --forecasts` CSV (docs/prediction.md,
"Window forecasts") into arrays of the documented shapes, and refuses a file whose header is not
the documented one, naming the column."""
import json
import os
import subprocess

import numpy as np
import pytest

from safelane.models.windows import STATE_COLUMNS, read_window_forecasts

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
# The CSV's offsets have 9 significant digits (below 100 m: 5e-7 m).
CSV_OFFSET_TOL_M = 1e-6


def cli():
    path = os.environ.get("SAFELANE_CLI") or os.path.join(ROOT, "build", "bin", "safelane")
    if not os.path.exists(path):
        pytest.skip("no safelane program (ctest sets SAFELANE_CLI)")
    return path


@pytest.fixture(scope="module")
def export(tmp_path_factory):
    d = tmp_path_factory.mktemp(f"windows-{os.getpid()}")
    run = subprocess.run([cli(), "generate-dataset", "--out", str(d / "data"), "--episodes", "1", "--duration", "20",
                          "--seed", "5", "--quiet"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    run = subprocess.run([cli(), "evaluate", "--quiet", "--data", str(d / "data" / "tracks"), "--model", "cv", "--split", "all",
                          "--forecasts", str(d / "w.csv"), "--json", str(d / "e.json")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return d / "w.csv", json.load(open(d / "e.json"))


def test_the_arrays_have_the_documented_shapes_and_values(export):
    path, evaluation = export
    w = read_window_forecasts(path)
    n = evaluation["samples"]
    assert len(w) == n > 100
    assert w.features.shape == (n, 16, 9) and w.features.dtype == np.float32
    assert w.present.shape == (n, len(STATE_COLUMNS))
    assert w.truth_m.shape == w.forecast_m.shape == (n, 25, 2)
    assert set(w.split) <= {"train", "validation", "test"} and len(set(w.split)) == 3
    assert np.all(w.features[:, -1, 0] == 0.0)  # the present's dx
    t = 0.2 * np.arange(1, 26)
    v, psi = w.present[:, 3:4], w.present[:, 2:3]
    np.testing.assert_allclose(w.forecast_m[:, :, 0], v * np.cos(psi) * t, atol=CSV_OFFSET_TOL_M, rtol=0)
    np.testing.assert_allclose(w.forecast_m[:, :, 1], v * np.sin(psi) * t, atol=CSV_OFFSET_TOL_M, rtol=0)
    e2 = ((w.forecast_m - w.truth_m) ** 2).sum(axis=-1)
    np.testing.assert_allclose(np.sqrt(e2[:, [4, 9, 14, 19, 24]].mean(axis=0)), evaluation["rmse_m"], rtol=1e-5)
    mask = w.split == "test"
    assert len(w.subset(mask)) == mask.sum()


def test_a_wrong_header_is_refused_naming_the_column(export, tmp_path):
    path, _ = export
    text = open(path).read()
    bad = tmp_path / "bad.csv"
    bad.write_text(text.replace("f3_leader_gap_m", "f3_gap_m", 1))
    with pytest.raises(ValueError, match="f3_gap_m"):
        read_window_forecasts(bad)
    bad.write_text(text.replace("vehicle_id,frame,split", "vehicle,frame,split", 1))
    with pytest.raises(ValueError, match="not an evaluate --forecasts file"):
        read_window_forecasts(bad)
