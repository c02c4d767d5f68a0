"""safelane.Predictor subclassed in Python: a constant-velocity predictor written with NumPy gives
the built-in cv's forecasts to float rounding, alone and as a variant of the closed loop, and runs
in a Monte-Carlo sweep of two episodes in two forked worker processes; a predictor that fails
is handled as the closed loop handles a failing C++ predictor."""
import json
import os

import numpy as np
import pytest

import safelane
from conftest import short_scenario, without_timing

# Float rounding of the same formula evaluated by NumPy instead of C++ (cos, sin and the products
# in another order): a few ulp of positions up to ~1 km.
FORECAST_RTOL = 1e-12
FORECAST_ATOL_M = 1e-9


class ConstantVelocity(safelane.Predictor):
    def __init__(self):
        super().__init__()
        self.calls = 0

    def name(self):
        return "py-cv"

    def predict(self, scene, times):
        self.calls += 1
        p = scene.present  # t_s, x_m, y_m, heading_rad, speed_mps, accel_mps2
        tau = times[None, :] - p[:, 0:1]
        v, h = p[:, 4:5], p[:, 3:4]
        out = np.zeros((len(p), len(times), 5))
        out[:, :, 0] = p[:, 1:2] + v * np.cos(h) * tau
        out[:, :, 1] = p[:, 2:3] + v * np.sin(h) * tau
        out[:, :, 2] = h
        out[:, :, 3] = v
        return out


class WrongShape(ConstantVelocity):
    def predict(self, scene, times):
        return np.zeros((len(scene), len(times), 3))


class Raises(ConstantVelocity):
    def predict(self, scene, times):
        raise RuntimeError("no forecast today")


safelane.register_variant("py-cv", ConstantVelocity())
safelane.register_variant("py-cv-factory", ConstantVelocity)  # a new predictor per episode
safelane.register_variant("py-wrong-shape", WrongShape())
safelane.register_variant("py-raises", Raises())


def scene():
    # Two vehicles, 3 s of history at 5 Hz, one of them heading 0.05 rad off the road.
    t = np.arange(-3.0, 0.01, 0.2)
    a = np.column_stack([t, 10 + 25 * t, np.zeros_like(t), np.zeros_like(t), np.full_like(t, 25), np.zeros_like(t)])
    b = np.column_stack([t, -20 + 30 * t, 3.75 + 0.05 * 30 * t, np.full_like(t, 0.05), np.full_like(t, 30),
                         np.zeros_like(t)])
    return safelane.Scene(0.0, [a, b], ids=[3, 7], length_m=[4.5, 12.0], width_m=[1.8, 2.5])


def test_python_cv_forecasts_the_builtin_cvs():
    s = scene()
    assert list(s.ids) == [3, 7] and s.present.shape == (2, 6) and s.history(1).shape == (16, 8)
    times = np.arange(1, 31) * 0.1
    builtin = safelane.load_predictor("cv").predict(s, times)
    ours = ConstantVelocity().predict(s, times)
    assert builtin.shape == (2, 30, 5)
    np.testing.assert_allclose(ours, builtin, rtol=FORECAST_RTOL, atol=FORECAST_ATOL_M)
    # Called through the C++ interface (the trampoline), as the closed loop calls it.
    assert isinstance(ConstantVelocity(), safelane.Predictor)
    np.testing.assert_allclose(safelane.Predictor.predict(ConstantVelocity(), s, times), builtin,
                               rtol=FORECAST_RTOL, atol=FORECAST_ATOL_M)


def test_python_cv_as_a_variant_drives_as_the_builtin_cv():
    r = safelane.simulate(short_scenario(), variants=["cv", "py-cv", "py-cv-factory"])
    cv = r.forecasts(variant="cv")
    for name in ["py-cv", "py-cv-factory"]:
        ours = r.forecasts(variant=name)
        for column in ["x_m", "y_m", "heading_rad", "speed_mps"]:
            np.testing.assert_allclose(np.asarray(ours[column]), np.asarray(cv[column]), rtol=FORECAST_RTOL,
                                       atol=FORECAST_ATOL_M)
        a, b = r.timeseries(variant="cv"), r.timeseries(variant=name)
        np.testing.assert_allclose(np.asarray(b["x_m"]), np.asarray(a["x_m"]), rtol=1e-9)
        np.testing.assert_allclose(np.asarray(b["accel_mps2"]), np.asarray(a["accel_mps2"]), atol=1e-6)
        m = r.metrics[r.scenarios[0]]
        assert m[name]["variant_spec"]["kind"] == "registered"
        assert m[name]["predictor"] == name
        assert m[name]["prediction_fault_steps"] == 0


def test_a_failing_python_predictor_is_replaced_as_a_failing_cpp_one():
    r = safelane.simulate(short_scenario(), variants=["cv", "py-wrong-shape", "py-raises"])
    m = r.metrics[r.scenarios[0]]
    steps = r.run(variant="cv").steps
    for name in ["py-wrong-shape", "py-raises"]:
        # Every step's forecast replaced by constant velocity (MpcControllerOptions): cv's episode.
        assert m[name]["prediction_fault_steps"] == steps, name
        assert without_timing(m[name])["max_rai_gap"] == m["cv"]["max_rai_gap"]


def test_python_predictor_in_a_monte_carlo_of_two_episodes(tmp):
    result = safelane.benchmark_closed_loop("lane-change", episodes=2, seed=3, duration_s=2.0, jobs=2,
                                            variants=["cv", "py-cv"], out=tmp / "mc.json")
    assert result.errors == []
    assert result.outcome.state == "complete" and result.outcome.processes == 2
    records = result.result["episode_records"]
    assert [r["episode"] for r in records] == [0, 1]
    for r in records:
        cv, ours = without_timing(r["variants"]["cv"]), without_timing(r["variants"]["py-cv"])
        assert ours["prediction_fault_steps"] == 0
        for key in ["prediction_ade_m", "prediction_fde_m", "max_rai_gap", "min_gap_m", "distance_m"]:
            assert ours[key] == pytest.approx(cv[key], rel=1e-9, abs=1e-12), key
    assert json.loads((tmp / "mc.json").read_text()) == result.result
    assert (tmp / "mc.episodes.csv").read_text() == result.outcome.episodes_csv
    assert len(result.episodes) == 4  # 2 episodes x 2 variants
    assert not os.path.exists(str(tmp / "mc.json.partial.jsonl"))


def test_threads_running_python_predictors_and_an_mpc_do_not_deadlock():
    # Two simulations with a Python predictor and an MPC made meanwhile, each in its own thread:
    # the closed loop runs without the GIL and waits for the Ipopt lock without it, the trampoline
    # takes the GIL for predict. Deadlock-prone orders: a thread waiting for the Ipopt lock while
    # holding the GIL, a predictor waiting for the GIL held by such a thread.
    import gc
    import threading
    # A safelane.Mpc holds the Ipopt lock for its life: one of an earlier test kept in a reference
    # cycle (a frame held by an exception's traceback) would make these threads wait for the
    # garbage collector, and the main thread that made it never collects while it waits here.
    gc.collect()
    expected = safelane.simulate(short_scenario(), variants=["py-cv"]).metrics
    results, errors = [], []

    def simulate():
        try:
            results.append(safelane.simulate(short_scenario(), variants=["py-cv"]).metrics)
        except Exception as e:  # reported below
            errors.append(e)

    def solve():
        try:
            results.append(safelane.Mpc().solve([0, 0, 0, 25, 0, 0], start="cold")["status"])
        except Exception as e:
            errors.append(e)

    threads = [threading.Thread(target=f, daemon=True) for f in (simulate, solve, simulate)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)  # the episodes take about 0.3 s each
    assert not any(t.is_alive() for t in threads), "threads still running after 120 s: deadlock"
    assert errors == []
    assert len(results) == 3 and results.count("solved_acceptable") == 1
    for m in (r for r in results if isinstance(r, dict)):
        assert without_timing(m) == without_timing(expected)


def test_a_sweep_runs_while_an_mpc_is_alive():
    # A safelane.Mpc holds the process-wide Ipopt lock for its life (also one kept alive by a
    # reference cycle until the garbage collector runs): the sweep's forked workers start with the
    # lock free (RunInWorkers), else their first controller would wait for it forever.
    mpc = safelane.Mpc()
    mc = safelane.benchmark_closed_loop("lane-change", episodes=2, seed=5, duration_s=2.5, jobs=2, variants=["py-cv"])
    assert mc.errors == [] and mc.outcome.state == "complete"
    assert mpc.solve([0, 0, 0, 25, 0, 0], start="cold")["solved"]
