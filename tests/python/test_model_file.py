"""A prediction model file written from Python following docs/prediction.md ("Model files"):
the documented checksum reproduces every shipped model's, and a tiny NIO model written with
Python's own number formatting is read by the C++ loader (safelane simulate runs it as the
variant tiny=FILE and records the file's SHA-256)."""
import glob
import hashlib
import json
import os
import subprocess

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
FNV_OFFSET = 1469598103934665603  # docs/prediction.md: the project's offset basis
FNV_PRIME = 1099511628211


def fnv1a64(data):
    h = FNV_OFFSET
    for byte in data:
        h ^= byte
        h = (h * FNV_PRIME) & 0xFFFFFFFFFFFFFFFF
    return f"{h:016x}"


def model_file_text(content):
    """The documented writer: content as compact JSON, its checksum over exactly those bytes."""
    text = json.dumps(content, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    checksum = fnv1a64(text.encode("utf-8"))
    return ('{"checksum_fnv1a64":"' + checksum + '","content":' + text +
            ',"format":"safelane-prediction-model","format_version":1}\n')


def test_the_documented_worked_example():
    assert fnv1a64(b"{}") == "9bf65e00c699fdaf"


def test_documented_checksum_reproduces_the_shipped_models():
    files = glob.glob(os.path.join(ROOT, "models", "*.json"))
    assert len(files) >= 6
    for path in files:
        raw = open(path, "rb").read()
        stored = json.loads(raw)["checksum_fnv1a64"]
        # The bytes of the value of "content" as they stand in the file.
        begin = raw.index(b'"content":') + len(b'"content":')
        end = raw.index(b',"format":"safelane-prediction-model"')
        assert fnv1a64(raw[begin:end]) == stored, path
        # Python's re-serialisation writes some numbers differently (17 digits in the file where
        # repr has 9), which is why the checksum is over the file's bytes, not a re-serialisation.
        again = json.dumps(json.loads(raw)["content"], sort_keys=True, separators=(",", ":"), ensure_ascii=False)
        assert fnv1a64(again.encode("utf-8")) != stored, path


def tiny_nio():
    nio = json.load(open(os.path.join(ROOT, "models", "nio-sim.json")))["content"]
    features, hidden, future = 9, 2, 25
    arch = dict(nio["architecture"], nio_delays=1, nio_hidden=hidden, encoder_hidden=1, decoder_hidden=1,
                classifier_hidden=1)

    def block(name, rows, cols):
        # Column-major values; -0.275696099 is one that nlohmann-json writes with 17 digits.
        return {"name": name, "rows": rows, "cols": cols,
                "values": [-0.275696099 if i == 0 else round(0.01 * ((i % 7) - 3), 2) for i in range(rows * cols)]}

    return {"name": "tiny-nio", "kind": "nio", "architecture": arch, "protocol": nio["protocol"],
            "normalisation": {"input_mean": [0.0] * features, "input_std": [1.0] * features, "target_scale_m": 1.0},
            "training": {"note": "written by tests/python/test_model_file.py, µ-safe UTF-8"}, "metrics": {},
            "parameters": [block("nio.hidden.W", hidden, features * arch["nio_delays"]), block("nio.hidden.b", hidden, 1),
                           block("nio.output.W", 2 * future, hidden), block("nio.output.b", 2 * future, 1)]}


def cli():
    path = os.environ.get("SAFELANE_CLI") or os.path.join(ROOT, "build", "bin", "safelane")
    if not os.path.exists(path):
        pytest.skip("no safelane program (ctest sets SAFELANE_CLI)")
    return path


def test_a_model_file_written_from_python_is_read_by_the_toolkit(tmp_path):
    model = tmp_path / f"tiny-{os.getpid()}.json"
    model.write_bytes(model_file_text(tiny_nio()).encode("utf-8"))
    scenario = json.load(open(os.path.join(ROOT, "scenarios", "lane-change.json")))
    scenario["duration_s"] = 2.5  # its lane request at 2 s; the brake event at 5 s left out
    scenario["events"] = []
    (tmp_path / "short.json").write_text(json.dumps(scenario))
    out = tmp_path / "out"
    run = subprocess.run([cli(), "simulate", "--quiet", "--scenario", str(tmp_path / "short.json"),
                          "--variant", f"tiny={model}", "--out", str(out)], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    summary = json.load(open(out / "summary.json"))
    spec = summary["settings"]["variant_specs"]["tiny"]
    assert spec["kind"] == "model-file"
    assert spec["predictor"] == "tiny-nio"
    assert spec["model_sha256"] == hashlib.sha256(model.read_bytes()).hexdigest()

    # One weight changed without a new checksum: refused, naming the file (exit 3).
    text = model.read_text(encoding="utf-8").replace("-0.275696099", "-0.275696098", 1)
    bad = tmp_path / "bad.json"
    bad.write_text(text, encoding="utf-8")
    run = subprocess.run([cli(), "simulate", "--quiet", "--scenario", str(tmp_path / "short.json"),
                          "--variant", f"tiny={bad}", "--out", str(tmp_path / "out2")], capture_output=True, text=True)
    assert run.returncode == 3
    assert str(bad) in run.stderr and "checksum mismatch" in run.stderr
    assert not (tmp_path / "out2").exists()
