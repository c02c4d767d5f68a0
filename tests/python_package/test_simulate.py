"""safelane.simulate runs what `safelane simulate` runs: for the same scenario file, seed and
configuration the files it writes are the command's, byte for byte but for the timing column
(solve_ms) and the timing fields of the summaries; the arrays it returns are those files'
columns at full precision."""
import csv
import json
import math

import numpy as np
import pytest

import safelane
from conftest import short_scenario, without_timing

CONFIG = {"closed_loop": {"lane_centre_tolerance_m": 0.25, "controller": {"obstacle_range_m": 120.0}}}


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.reader(f))


def without_column(rows, name):
    i = rows[0].index(name)
    return [r[:i] + r[i + 1:] for r in rows]


@pytest.mark.parametrize("seed", [None, 5])
def test_simulate_writes_the_commands_files(tmp, cli, seed):
    scenario = short_scenario()
    scenario_file = tmp / "short.json"
    scenario_file.write_text(scenario.to_json())
    config_file = tmp / "config.json"
    config_file.write_text(json.dumps(CONFIG))
    py_out, cli_out = tmp / "py", tmp / "cli"
    result = safelane.simulate(scenario, variants=["cv", "nio"], config=CONFIG, out=py_out, seed=seed)
    args = ["simulate", "--quiet", "--scenario", scenario_file, "--variant", "cv,nio", "--config", config_file,
            "--out", cli_out]
    if seed is not None:
        args += ["--seed", seed]
    code, _, err = cli(*args)
    assert code == 0, err
    name = result.scenarios[0]
    for variant in ["cv", "nio"]:
        py_dir, cli_dir = py_out / name / variant, cli_out / name / variant
        py_ts, cli_ts = read_csv(py_dir / "timeseries.csv"), read_csv(cli_dir / "timeseries.csv")
        assert len(py_ts) == 31  # header and 30 control steps
        assert without_column(py_ts, "solve_ms") == without_column(cli_ts, "solve_ms")
        for f in ["agents.csv", "forecasts.csv", "plan.csv"]:
            assert (py_dir / f).read_bytes() == (cli_dir / f).read_bytes(), f
        py_sum = json.loads((py_dir / "summary.json").read_text())
        cli_sum = json.loads((cli_dir / "summary.json").read_text())
        assert without_timing(py_sum["metrics"]) == without_timing(cli_sum["metrics"])
        assert py_sum["config"] == cli_sum["config"]
    py_all = json.loads((py_out / "summary.json").read_text())
    cli_all = json.loads((cli_out / "summary.json").read_text())
    assert py_all == result.summary
    assert without_timing(py_all["scenarios"]) == without_timing(cli_all["scenarios"])
    assert py_all["settings"] == cli_all["settings"]
    assert py_all["config"]["closed_loop"]["lane_centre_tolerance_m"] == 0.25
    assert py_all["config"] == cli_all["config"]


def test_returned_arrays_are_the_files_columns(tmp):
    result = safelane.simulate(short_scenario(), variants="cv", out=tmp / "out")
    assert result.metrics[result.scenarios[0]]["cv"]["collision"] is False
    series = result.timeseries(variant="cv")
    rows = read_csv(tmp / "out" / result.scenarios[0] / "cv" / "timeseries.csv")
    header, rows = rows[0], rows[1:]
    assert list(series.keys()) == header
    assert len(series["t_s"]) == len(rows) == result.run(variant="cv").steps
    for j, name in enumerate(header):
        column = list(series[name])
        for k, text in enumerate(r[j] for r in rows):
            if name in ("mpc_status", "fallback", "decision", "last_start", "decision_rule"):
                assert column[k] == text
            elif text in ("inf", "-inf", "nan", "-nan"):
                assert math.isinf(column[k]) or math.isnan(column[k])
            else:
                # The file has 10 (positions, inputs), 6 (risk, gaps) or 4 (solve_ms) digits.
                assert float(column[k]) == pytest.approx(float(text), rel=1e-5, abs=1e-4), (name, k)
    forecasts = result.forecasts(variant="cv")
    frows = read_csv(tmp / "out" / result.scenarios[0] / "cv" / "forecasts.csv")[1:]
    assert len(forecasts["x_m"]) == len(frows)
    np.testing.assert_allclose(np.asarray(forecasts["x_m"]), [float(r[3]) for r in frows], rtol=1e-9)


def test_changed_fields_reach_the_closed_loop():
    base = short_scenario()
    slower = short_scenario()
    slower.ego.speed_mps = 20.0
    slower.ego.desired_speed_mps = 20.0
    assert slower.ego.speed_mps == 20.0 and base.ego.speed_mps == 25.0
    slower.agents[0].speed_mps = 21.0  # a reference into the scenario
    assert slower.agents[0].speed_mps == 21.0
    a = safelane.simulate(base, variants=["cv"]).timeseries(variant="cv")
    b = safelane.simulate(slower, variants=["cv"]).timeseries(variant="cv")
    assert list(b["vx_mps"])[0] == pytest.approx(20.0)
    assert list(a["vx_mps"])[0] == pytest.approx(25.0)
