"""PyTorch twins of the C++ predictors (safelane.models.torch_modules, docs/pytorch.md): a closed
LSTM case that fixes the gate order; the shipped models loaded into torch give the C++ forecasts
on the NGSIM test windows; a torch module written as a model file gives the C++ side the torch
forecasts and runs in `simulate --variant mine=FILE`; weights survive a file round trip. Without
PyTorch the tests skip."""
import hashlib
import json
import math
import os
import subprocess

import numpy as np
import pytest

try:
    import torch
except ImportError:
    pytest.skip("needs PyTorch (Debian's python3-torch, optional: not installed by scripts/install-deps.sh)",
                allow_module_level=True)

from safelane.models import read_model_file
from safelane.models import torch_modules as tm
from safelane.models.windows import read_window_forecasts

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MODELS = os.path.join(ROOT, "models")
# The C++ runs the networks in float32 (AVX2/FMA where the CPU has them) and PyTorch in float32
# with another order of additions: their forecasts differ by float rounding, measured at most
# 5.3e-6 m (lstm-ngsim, 14,352 test windows). The bound the conversion must keep:
FORECAST_TOL_M = 1e-5

torch.set_num_threads(min(2, torch.get_num_threads()))


def cli():
    path = os.environ.get("SAFELANE_CLI") or os.path.join(ROOT, "build", "bin", "safelane")
    if not os.path.exists(path):
        pytest.skip("no safelane program (ctest sets SAFELANE_CLI)")
    return path


def ngsim_tracks():
    shared = os.environ.get("SAFELANE_SHARED_DATA")
    if not shared:
        pytest.skip("SAFELANE_SHARED_DATA is not set (the NGSIM subset)")
    tracks = os.path.join(shared, "ngsim-us101-subset", "tracks")
    assert os.path.isdir(tracks), f"SAFELANE_SHARED_DATA is set but {tracks} is missing"
    return tracks


def cpp_forecasts(data, model, out, split="test"):
    """The C++ side's windows and forecasts of `model` (evaluate --forecasts)."""
    run = subprocess.run([cli(), "evaluate", "--quiet", "--data", data, "--model", model, "--split", split,
                          "--forecasts", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return read_window_forecasts(out)


def torch_forecasts(module, windows):
    with torch.no_grad():
        return module(windows.features, windows.present[:, 3], windows.present[:, 2]).numpy()


def test_closed_form_lstm_fixes_the_gate_order(tmp_path):
    # Zero matrices; biases: forget -30, input +30, output +30, candidate b_a. Then every step
    # gives c_t = tanh(b_a) (nothing kept, all written) and h_t = tanh(tanh(b_a)) (to 1e-12).
    # With the forget and input gates swapped c_t would be ~0; with the candidate and output
    # swapped h_t = sigmoid(b_a) tanh(tanh(30)).
    content = read_model_file(os.path.join(MODELS, "lstm-sim.json"))
    H = content["architecture"]["encoder_hidden"]
    b_enc, b_dec = 0.3, -0.7
    for block in content["parameters"]:
        block["values"] = [0.0] * len(block["values"])
        if block["name"] in ("encoder.b", "decoder.b"):
            a = b_enc if block["name"] == "encoder.b" else b_dec
            block["values"] = [-30.0] * H + [30.0] * H + [a] * H + [30.0] * H  # file order f, i, a, o
        if block["name"] == "output.W":  # x from the first decoder unit, y from the second (column-major 2 x H)
            block["values"][0] = 1.0
            block["values"][3] = 1.0
    content["normalisation"]["target_scale_m"] = 2.0
    module = tm.from_content(content)
    speed, heading = np.array([20.0, 5.0]), np.array([0.0, 0.1])
    features = np.zeros((2, 16, 9), dtype=np.float32)
    with torch.no_grad():
        out = module(features, speed, heading).numpy()
    h = math.tanh(math.tanh(b_dec))  # the decoder's state whatever its (constant) input
    t = 0.2 * np.arange(1, 26)
    for j in range(2):
        np.testing.assert_allclose(out[j, :, 0], speed[j] * math.cos(heading[j]) * t + 2.0 * h, atol=1e-6)
        np.testing.assert_allclose(out[j, :, 1], speed[j] * math.sin(heading[j]) * t + 2.0 * h, atol=1e-6)


@pytest.mark.parametrize("model", ["lstm-ngsim", "nio-ngsim", "intention-ngsim"])
def test_a_shipped_model_in_torch_gives_the_cpp_forecasts_on_the_ngsim_test_windows(tmp_path, model):
    windows = cpp_forecasts(ngsim_tracks(), model, tmp_path / f"{model}-{os.getpid()}.csv")
    assert len(windows) == 14352  # the subset's test split (docs/prediction.md)
    assert set(windows.split) == {"test"}
    module = tm.from_model_file(os.path.join(MODELS, model + ".json"))
    diff = np.abs(torch_forecasts(module, windows) - windows.forecast_m)
    assert diff.max() <= FORECAST_TOL_M, f"max |torch - C++| = {diff.max():.3g} m"
    # and the comparison is not empty: the network is far from constant velocity
    cv = tm.LstmPredictor().cv_offsets(windows.present[:, 3], windows.present[:, 2]).numpy()
    assert np.abs(windows.forecast_m - cv).max() > 1.0


def generated_tracks(tmp_path):
    out = tmp_path / "data"
    run = subprocess.run([cli(), "generate-dataset", "--out", str(out), "--episodes", "1", "--duration", "20", "--seed", "3",
                          "--quiet"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return str(out / "tracks")


@pytest.mark.parametrize("kind", ["lstm", "nio", "intention"])
def test_a_torch_module_written_as_a_model_file_gives_cpp_its_forecasts(tmp_path, kind):
    data = generated_tracks(tmp_path)
    # The windows (and their features) of the generated data, with a CV pass.
    windows = cpp_forecasts(data, "cv", tmp_path / "cv.csv", split="all")
    assert len(windows) > 1000
    torch.manual_seed(7)
    arch = {"encoder_hidden": 16, "decoder_hidden": 12, "nio_hidden": 10, "nio_delays": 3, "classifier_hidden": 8}
    cls = {"lstm": tm.LstmPredictor, "nio": tm.NioPredictor, "intention": tm.IntentionPredictor}[kind]
    module = cls(arch, protocol=tm.protocol_of(os.path.join(MODELS, "lstm-sim.json")), name=f"torch-{kind}-test")
    f = windows.features.reshape(-1, 9).astype(np.float64)
    module.set_normalisation(f.mean(axis=0), np.maximum(f.std(axis=0), 1e-3), 1.7)
    with torch.no_grad():  # weights away from PyTorch's small initial ones, two biases each
        for p in module.parameters():
            p.normal_(0.0, 0.4)
    path = tmp_path / f"torch-{kind}-{os.getpid()}.json"
    tm.to_model_file(module, path, training={"note": "seeded random weights, tests/python/test_torch_interop.py"})
    cpp = cpp_forecasts(data, str(path), tmp_path / "net.csv", split="all")
    np.testing.assert_array_equal(cpp.features, windows.features)
    mine = torch_forecasts(module, cpp)
    diff = np.abs(mine - cpp.forecast_m)
    assert diff.max() <= FORECAST_TOL_M, f"max |torch - C++| = {diff.max():.3g} m"
    assert np.abs(mine - windows.forecast_m).max() > 1.0  # not constant velocity
    # read back into torch: the same weights to float32 (the file holds them rounded to float)
    again = tm.from_model_file(path)
    for (name, a), (_, b) in zip(module.state_dict().items(), again.state_dict().items()):
        if ".bias_" in name:
            continue  # the two biases are stored as their sum
        assert torch.equal(a.to(torch.float32), b.to(torch.float32)), name
    with torch.no_grad():
        np.testing.assert_allclose(torch_forecasts(again, cpp), mine, atol=FORECAST_TOL_M, rtol=0)
    # and the closed loop runs it as a variant (the same NetworkPredictor as evaluate's)
    scenario = json.load(open(os.path.join(ROOT, "scenarios", "lane-change.json")))
    scenario["duration_s"], scenario["events"] = 2.5, []  # past its lane request at 2 s
    (tmp_path / "short.json").write_text(json.dumps(scenario))
    run = subprocess.run([cli(), "simulate", "--quiet", "--scenario", str(tmp_path / "short.json"), "--variant",
                          f"mine={path}", "--out", str(tmp_path / "sim")], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    spec = json.load(open(tmp_path / "sim" / "summary.json"))["settings"]["variant_specs"]["mine"]
    assert spec["kind"] == "model-file" and spec["predictor"] == f"torch-{kind}-test"
    assert spec["model_sha256"] == hashlib.sha256(path.read_bytes()).hexdigest()


def test_shipped_weights_survive_torch_and_back(tmp_path):
    for model in ("lstm-ngsim", "nio-ngsim", "intention-ngsim"):
        path = os.path.join(MODELS, model + ".json")
        out = tmp_path / f"{model}-{os.getpid()}.json"
        tm.to_model_file(tm.from_model_file(path), out)
        a, b = read_model_file(path), read_model_file(out)
        assert a["parameters"] == b["parameters"], model
        for key in ("name", "kind", "architecture", "protocol", "normalisation", "training", "metrics"):
            assert a[key] == b[key], (model, key)
