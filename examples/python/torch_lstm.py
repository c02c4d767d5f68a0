#!/usr/bin/python3
"""Trains a small LSTM predictor in PyTorch on the toolkit's own NGSIM windows, converts it to a
model file and drives the MPC with it in the lane-change family (docs/pytorch.md).

1. `safelane evaluate --model cv --forecasts` exports the train, validation and test windows
   (the 16 x 9 network input features as the C++ predictors compute them, the present state and
   the true future), so PyTorch trains on exactly the C++ windows;
2. a `safelane.models.torch_modules.LstmPredictor` (encoder and decoder of --hidden units)
   trains for --epochs epochs of Adam on the normalised residuals from constant velocity,
   normalised as `safelane train` does (feature mean and standard deviation over all steps of
   the training windows, the residuals' RMS as target_scale_m);
3. `to_model_file` writes it; `safelane evaluate --model FILE --forecasts` gives the C++
   forecasts, which must equal PyTorch's to 1e-5 m on every test window;
4. `safelane benchmark closed-loop --scenario lane-change --episodes 2 --variant cv,mine=FILE`.

Prints the test RMSE of cv and of the model at 1-5 s, the largest difference between the C++
and the PyTorch forecasts, the inference speed of both on the same test windows (the C++ side
from benchmarks/prediction/bench_model_windows, when built), and the closed-loop table. Exit code 77 (a skip for ctest) without PyTorch or without the data.

    /usr/bin/python3 examples/python/torch_lstm.py [--data DIR] [--cli build/bin/safelane]
        [--bench build/bin/bench_model_windows] [--out DIR] [--epochs 2] [--hidden 16] [--seed 1]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "python"))
SKIP = 77
FORECAST_TOL_M = 1e-5  # C++ float32 against PyTorch float32: rounding only (docs/pytorch.md)

try:
    import torch
except ImportError:
    print("torch_lstm: needs PyTorch (Debian's python3-torch, optional); skipped")
    sys.exit(SKIP)
import numpy as np

from safelane.models import torch_modules as tm
from safelane.models.windows import read_window_forecasts


def run(cmd, quiet=True):
    done = subprocess.run(cmd, capture_output=quiet, text=True)
    if done.returncode != 0:
        sys.exit(f"torch_lstm: {' '.join(cmd)} failed ({done.returncode}): {done.stderr if quiet else ''}")
    return done


def export(cli, data, model, split, out):
    """The windows of `split` with `model`'s forecasts, and evaluate's JSON (metrics, protocol)."""
    csv, js = os.path.join(out, f"{split}-{os.path.basename(model)}.csv"), os.path.join(out, f"{split}-{os.path.basename(model)}.json")
    run([cli, "evaluate", "--quiet", "--data", data, "--model", model, "--split", split, "--forecasts", csv, "--json", js])
    return read_window_forecasts(csv), json.load(open(js))


def normalisation(w):
    """safelane train's (ComputeNormalisation): per feature over every step of every training
    window, standard deviation at least 1e-3; target scale = RMS of the residuals from CV."""
    f = w.features.reshape(-1, w.features.shape[-1]).astype(np.float64)
    cv = tm.LstmPredictor().cv_offsets(w.present[:, 3], w.present[:, 2]).numpy()
    rms = float(np.sqrt(np.mean((w.truth_m - cv) ** 2)))
    return f.mean(axis=0), np.maximum(f.std(axis=0), 1e-3), max(rms, 1e-3)


def rmse_at_seconds(pred, truth):
    e2 = ((pred - truth) ** 2).sum(axis=-1)
    return [float(np.sqrt(e2[:, 5 * h - 1].mean())) for h in range(1, 6)]


def torch_blas():
    """The BLAS PyTorch actually loaded: Debian's PyTorch is much slower on the reference BLAS
    than on OpenBLAS (docs/prediction.md, "Benchmarks")."""
    with open("/proc/self/maps") as maps:
        return "OpenBLAS" if "openblas" in maps.read().lower() else "the reference BLAS (slow: see docs/pytorch.md)"


def windows_per_s(fn, n, repeats=3):
    best = float("inf")
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return n / best


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    shared = os.environ.get("SAFELANE_SHARED_DATA", "")
    ap.add_argument("--data", default=os.path.join(shared, "ngsim-us101-subset", "tracks") if shared else "",
                    help="NGSIM subset tracks (default $SAFELANE_SHARED_DATA/ngsim-us101-subset/tracks)")
    ap.add_argument("--cli", default=os.environ.get("SAFELANE_CLI", os.path.join(ROOT, "build", "bin", "safelane")))
    ap.add_argument("--bench", default=os.environ.get("SAFELANE_BENCH_MODEL_WINDOWS",
                                                      os.path.join(ROOT, "build", "bin", "bench_model_windows")),
                    help="benchmarks/prediction/bench_model_windows, for the C++ inference speed")
    ap.add_argument("--out", default="", help="folder for the windows, the model file and the results (default: a new temporary one)")
    ap.add_argument("--epochs", type=int, default=2)
    ap.add_argument("--hidden", type=int, default=16, help="encoder and decoder units")
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--lr", type=float, default=5e-3)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--episodes", type=int, default=2, help="closed-loop episodes of the lane-change family")
    a = ap.parse_args()
    if not a.data or not os.path.isdir(a.data):
        print(f"torch_lstm: no NGSIM subset (--data or SAFELANE_SHARED_DATA; got '{a.data}'); skipped")
        return SKIP
    if not os.path.exists(a.cli):
        sys.exit(f"torch_lstm: no safelane program at {a.cli} (--cli)")
    if a.out:
        os.makedirs(a.out, exist_ok=True)
        return run_example(a, a.out)
    out = tempfile.mkdtemp(prefix=f"safelane-torch-lstm-{os.getpid()}-")
    try:
        return run_example(a, out)
    finally:
        shutil.rmtree(out, ignore_errors=True)  # the exported windows are about 200 MB


def run_example(a, out):
    torch.manual_seed(a.seed)
    torch.set_num_threads(1)  # as the C++ side: one core per process

    train, train_eval = export(a.cli, a.data, "cv", "train", out)
    val, _ = export(a.cli, a.data, "cv", "validation", out)
    test, cv_eval = export(a.cli, a.data, "cv", "test", out)
    print(f"windows: train {len(train)}, validation {len(val)}, test {len(test)} (safelane evaluate --forecasts)")

    module = tm.LstmPredictor({"encoder_hidden": a.hidden, "decoder_hidden": a.hidden},
                              protocol=train_eval["config"]["protocol"], name="torch-lstm-example")
    module.set_normalisation(*normalisation(train))
    x_train = module.normalise(train.features)
    y_train = module.targets(train.truth_m, train.present[:, 3], train.present[:, 2])
    opt = torch.optim.Adam(module.parameters(), lr=a.lr)
    started = time.perf_counter()
    history = []
    for epoch in range(1, a.epochs + 1):
        order = torch.randperm(len(train))
        module.train()
        for s in range(0, len(train), a.batch):
            idx = order[s:s + a.batch]
            opt.zero_grad()
            loss = torch.nn.functional.mse_loss(module.network(x_train[idx]), y_train[idx])
            loss.backward()
            torch.nn.utils.clip_grad_norm_(module.parameters(), 1.0)  # as safelane train
            opt.step()
        module.eval()
        with torch.no_grad():
            val_rmse = rmse_at_seconds(module(val.features, val.present[:, 3], val.present[:, 2]).numpy(), val.truth_m)
        history.append({"epoch": epoch, "validation_rmse_m": val_rmse})
        print(f"epoch {epoch}: last batch loss {loss.item():.4f}, validation RMSE at 1-5 s "
              + " ".join(f"{v:.2f}" for v in val_rmse) + f" m ({time.perf_counter() - started:.1f} s)")
    train_s = time.perf_counter() - started

    path = os.path.join(out, "torch-lstm.json")
    tm.to_model_file(module, path, training={
        "trainer": "examples/python/torch_lstm.py (PyTorch " + torch.__version__ + ")", "data": a.data,
        "epochs": a.epochs, "batch": a.batch, "learning_rate": a.lr, "seed": a.seed, "hidden": a.hidden,
        "windows": len(train), "history": history, "wall_time_s": train_s})
    print(f"wrote {path}")

    cpp, cpp_eval = export(a.cli, a.data, path, "test", out)
    assert np.array_equal(cpp.features, test.features) and np.array_equal(cpp.truth_m, test.truth_m)
    with torch.no_grad():
        mine = module(cpp.features, cpp.present[:, 3], cpp.present[:, 2]).numpy()
    diff = float(np.abs(mine - cpp.forecast_m).max())
    print("test RMSE at 1-5 s [m]: cv " + " ".join(f"{v:.2f}" for v in cv_eval["rmse_m"]) +
          ", torch-lstm (C++) " + " ".join(f"{v:.2f}" for v in cpp_eval["rmse_m"]) +
          ", torch-lstm (PyTorch) " + " ".join(f"{v:.2f}" for v in rmse_at_seconds(mine, cpp.truth_m)))
    print(f"C++ against PyTorch forecasts: max |difference| {diff:.3g} m over {len(cpp)} test windows x 25 steps")
    if not diff <= FORECAST_TOL_M:
        sys.exit(f"torch_lstm: the C++ forecasts differ from PyTorch's by {diff:.3g} m (more than {FORECAST_TOL_M} m)")

    # Speed on the same test windows, same machine, one thread each: the C++ network (batches of
    # 512 and of 8, normalisation included) and its Predictor interface (PredictAll on scenes of 8
    # vehicles, the closed loop's call: resampling, features, network, trajectory), from
    # bench_model_windows, against PyTorch's normalisation and network on the same batches.
    if os.path.exists(a.bench):
        b = json.loads(run([a.bench, "--data", a.data, "--model", path, "--split", "test"]).stdout)
        assert b["windows"] == len(cpp)

        def torch_pass(batch):
            def go():
                with torch.no_grad():
                    for s in range(0, len(cpp), batch):
                        module.network(module.normalise(cpp.features[s:s + batch]))
            return go
        t512, t8 = windows_per_s(torch_pass(512), len(cpp)), windows_per_s(torch_pass(8), len(cpp))
        print(f"inference on the {len(cpp)} test windows, one thread, windows/s: network in batches of 512: "
              f"C++ {b['network_batch512_windows_per_s']:,.0f}, PyTorch {t512:,.0f} "
              f"({b['network_batch512_windows_per_s'] / t512:.1f}x); in batches of 8: C++ {b['network_batch8_windows_per_s']:,.0f}, "
              f"PyTorch {t8:,.0f} ({b['network_batch8_windows_per_s'] / t8:.1f}x); C++ PredictAll of 8 vehicles "
              f"(the closed loop's call) {b['predict_all_8_windows_per_s']:,.0f}; kernel {b['kernel'].split(' ')[0]}, "
              f"PyTorch {torch.__version__} on {torch_blas()}")
    else:
        print(f"no {a.bench}: inference speed not measured (--bench)")

    js = os.path.join(out, "closed-loop.json")
    print(f"closed loop: lane-change family, {a.episodes} episodes, variants cv and mine={path}", flush=True)
    run([a.cli, "benchmark", "closed-loop", "--scenario", "lane-change", "--episodes", str(a.episodes),
         "--variant", f"cv,mine={path}", "--json", js], quiet=False)
    result = json.load(open(js))
    spec = result["variant_specs"]["mine"]
    assert spec["kind"] == "model-file" and spec["predictor"] == module.name
    for name, v in result["variants"].items():
        m = v["metrics"]
        print(f"{name}: {v['collisions']} collisions, lane change completed {v['lane_change_completed']} of "
              f"{v['lane_change_needed']}, median min gap {m['min_gap_m']['median']:.2f} m, closed-loop prediction "
              f"ADE {m['prediction_ade_m']['median']:.2f} m" + (f" ({spec['predictor']}, sha256 {spec['model_sha256'][:12]}...)"
                                                                if name == "mine" else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
