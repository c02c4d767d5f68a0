"""A predictor computed with PyTorch (optional: skipped when torch does not import) in the closed
loop and in a sweep's forked workers: the constant-velocity forecast as a torch computation in
float64 gives cv's forecasts to rounding, and runs in two worker processes after
torch.set_num_threads(1) (docs/python.md: threads a predictor started are not forked)."""
import numpy as np
import pytest

import safelane
from conftest import short_scenario, without_timing
from test_predictor import FORECAST_ATOL_M, FORECAST_RTOL

torch = pytest.importorskip("torch", reason="PyTorch (python3-torch) is optional and not installed")


class TorchConstantVelocity(safelane.Predictor):
    def __init__(self):
        super().__init__()

    def name(self):
        return "torch-cv"

    def predict(self, scene, times):
        p = torch.from_numpy(scene.present)
        t = torch.from_numpy(times)
        tau = t[None, :] - p[:, 0:1]
        v, h = p[:, 4:5], p[:, 3:4]
        out = torch.zeros((p.shape[0], t.shape[0], 4), dtype=torch.float64)
        out[:, :, 0] = p[:, 1:2] + v * torch.cos(h) * tau
        out[:, :, 1] = p[:, 2:3] + v * torch.sin(h) * tau
        out[:, :, 2] = h
        out[:, :, 3] = v
        return out.numpy()


safelane.register_variant("torch-cv", TorchConstantVelocity())


def test_a_torch_predictor_in_the_closed_loop_and_a_sweep(tmp):
    r = safelane.simulate(short_scenario(), variants=["cv", "torch-cv"])
    for column in ["x_m", "y_m", "speed_mps"]:
        np.testing.assert_allclose(np.asarray(r.forecasts(variant="torch-cv")[column]),
                                   np.asarray(r.forecasts(variant="cv")[column]), rtol=FORECAST_RTOL,
                                   atol=FORECAST_ATOL_M)
    torch.set_num_threads(1)
    mc = safelane.benchmark_closed_loop("lane-change", episodes=2, seed=3, duration_s=2.0, jobs=2,
                                        variants=["cv", "torch-cv"])
    assert mc.errors == [] and mc.outcome.state == "complete"
    for rec in mc.result["episode_records"]:
        ours, cv = without_timing(rec["variants"]["torch-cv"]), without_timing(rec["variants"]["cv"])
        assert ours["prediction_fault_steps"] == 0
        assert ours["prediction_ade_m"] == pytest.approx(cv["prediction_ade_m"], rel=1e-9)
