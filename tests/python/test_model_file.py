"""Prediction model files from Python (safelane.models.model_file, docs/prediction.md "Model
files"): the documented checksum reproduces every shipped model's, the reader accepts them, a
content written and read back is the same, a tiny NIO model written with Python's own number
formatting is read by the C++ loader (safelane simulate runs it as the variant tiny=FILE and
records the file's SHA-256), and files with a wrong checksum or a missing or invalid field are
refused by both readers with a message naming the field."""
import copy
import glob
import hashlib
import json
import os
import subprocess

import pytest

from safelane.models import ModelFileError, checksum, read_model_file, write_model_file
from safelane.models.model_file import model_file_bytes, parameter_layout, raw_member

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_documented_worked_example():
    assert checksum(b"{}") == "9bf65e00c699fdaf"


def test_documented_checksum_reproduces_the_shipped_models():
    files = glob.glob(os.path.join(ROOT, "models", "*.json"))
    assert len(files) >= 6
    for path in files:
        raw = open(path, "rb").read()
        stored = json.loads(raw)["checksum_fnv1a64"]
        # The bytes of the value of "content" as they stand in the file.
        begin = raw.index(b'"content":') + len(b'"content":')
        end = raw.index(b',"format":"safelane-prediction-model"')
        assert raw_member(raw, "content") == raw[begin:end], path
        assert checksum(raw[begin:end]) == stored, path
        # Python's re-serialisation writes some numbers differently (17 digits in the file where
        # repr has 9), which is why the checksum is over the file's bytes, not a re-serialisation.
        again = json.dumps(json.loads(raw)["content"], sort_keys=True, separators=(",", ":"), ensure_ascii=False)
        assert checksum(again.encode("utf-8")) != stored, path
        content = read_model_file(path)
        assert [(b["name"], b["rows"], b["cols"]) for b in content["parameters"]] == \
            parameter_layout(content["kind"], content["architecture"]), path


def test_a_content_written_and_read_back_is_the_same(tmp_path):
    content = read_model_file(os.path.join(ROOT, "models", "lstm-sim.json"))
    path = tmp_path / f"again-{os.getpid()}.json"
    write_model_file(path, content)
    raw = path.read_bytes()
    assert read_model_file(path) == content
    assert json.loads(raw)["checksum_fnv1a64"] == checksum(raw_member(raw, "content"))
    assert json.loads(raw)["format"] == "safelane-prediction-model" and json.loads(raw)["format_version"] == 1
    # written atomically: no temporary file left beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == [path.name]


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
    write_model_file(model, tiny_nio())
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


def _without(content, *keys):
    c = copy.deepcopy(content)
    node = c
    for k in keys[:-1]:
        node = node[k]
    del node[keys[-1]]
    return c


def _with(content, value, *keys):
    c = copy.deepcopy(content)
    node = c
    for k in keys[:-1]:
        node = node[k]
    node[keys[-1]] = value
    return c


# (what is wrong, the content, a text both readers' messages contain): each file has a valid
# checksum of its (bad) content, so only the field check can refuse it.
BAD_CONTENTS = [
    ("no kind", lambda c: _without(c, "kind"), "kind"),
    ("no encoder size", lambda c: _without(c, "architecture", "encoder_hidden"), "encoder_hidden"),
    ("no target scale", lambda c: _without(c, "normalisation", "target_scale_m"), "target_scale_m"),
    ("negative target scale", lambda c: _with(c, -1.0, "normalisation", "target_scale_m"), "target_scale_m"),
    ("8 features", lambda c: _with(c, 8, "architecture", "features"), "features"),
    ("no protocol highway", lambda c: _without(c, "protocol", "highway"), "highway"),
    ("a zero frame stride", lambda c: _with(c, 0, "protocol", "frame_stride"), "frame_stride"),
    ("fractions above 1", lambda c: _with(c, 0.5, "protocol", "validation_fraction"), "validation_fraction"),
    ("a weight block renamed", lambda c: _with(c, "decoder.Wx", "parameters", 2, "name"), "weight block 2"),
    ("a weight block without values", lambda c: _without(c, "parameters", 5, "values"), "values"),
]


# The social model's slot layout and pooling (social-sim.json): another layout cannot be fed.
BAD_SOCIAL_CONTENTS = [
    ("an unknown pooling", lambda c: _with(c, "max", "architecture", "neighbour_pooling"), "neighbour_pooling"),
    ("four slot features", lambda c: _with(c, ["present", "rel_x_m", "rel_y_m", "rel_speed_mps"], "architecture",
                                           "neighbour_features"), "neighbour_features"),
    ("no slot names", lambda c: _without(c, "architecture", "neighbour_slots"), "neighbour_slots"),
]


@pytest.mark.parametrize("what,change,field,model",
                         [b + ("lstm-sim",) for b in BAD_CONTENTS] + [b + ("social-sim",) for b in BAD_SOCIAL_CONTENTS],
                         ids=[b[0] for b in BAD_CONTENTS + BAD_SOCIAL_CONTENTS])
def test_a_bad_model_file_is_refused_by_both_readers_naming_the_field(tmp_path, what, change, field, model):
    content = change(read_model_file(os.path.join(ROOT, "models", model + ".json")))
    bad = tmp_path / f"bad-{os.getpid()}.json"
    bad.write_bytes(model_file_bytes(content))  # model_file_bytes does not validate
    with pytest.raises(ModelFileError) as python_error:
        read_model_file(bad)
    assert field in str(python_error.value) and str(bad) in str(python_error.value), what
    with pytest.raises(ModelFileError):
        write_model_file(tmp_path / "never.json", content)
    assert not (tmp_path / "never.json").exists()
    data = os.path.join(ROOT, "tests", "prediction", "data", "subset")
    run = subprocess.run([cli(), "evaluate", "--quiet", "--data", data, "--model", str(bad)], capture_output=True, text=True)
    assert run.returncode == 3, what
    assert field in run.stderr and str(bad) in run.stderr, run.stderr


# The learned lane-change planner's files (kind lc-planner): the same envelope, its own fields.
BAD_PLANNER_CONTENTS = [
    ("a planner of the first version (8 inputs)", lambda c: _with(c, 8, "architecture", "features"), "architecture.features"),
    ("input_used not booleans", lambda c: _with(c, [1] * 14, "normalisation", "input_used"), "normalisation.input_used"),
    ("input_used too short", lambda c: _with(c, [True] * 8, "normalisation", "input_used"), "normalisation.input_used"),
]


@pytest.mark.parametrize("what,change,field", BAD_PLANNER_CONTENTS, ids=[b[0] for b in BAD_PLANNER_CONTENTS])
def test_a_bad_planner_file_is_refused_by_both_readers_naming_the_field(tmp_path, what, change, field):
    content = change(read_model_file(os.path.join(ROOT, "models", "lc-planner-ngsim.json")))
    bad = tmp_path / f"bad-planner-{os.getpid()}.json"
    bad.write_bytes(model_file_bytes(content))
    with pytest.raises(ModelFileError) as python_error:
        read_model_file(bad)
    assert field in str(python_error.value) and str(bad) in str(python_error.value), what
    data = os.path.join(ROOT, "tests", "prediction", "data", "subset")
    out = tmp_path / "never.json"
    run = subprocess.run([cli(), "analyze", "lc-planner", "--quiet", "--data", data, "--model", str(bad), "--json", str(out)],
                         capture_output=True, text=True)
    assert run.returncode == 3, what
    assert field in run.stderr and str(bad) in run.stderr, run.stderr
    assert not out.exists()


def test_a_wrong_checksum_is_refused_by_both_readers(tmp_path):
    path = os.path.join(ROOT, "models", "lstm-sim.json")
    raw = open(path, "rb").read()
    stored = json.loads(raw)["checksum_fnv1a64"]
    bad = tmp_path / f"bad-checksum-{os.getpid()}.json"
    bad.write_bytes(raw.replace(stored.encode(), b"0123456789abcdef"))
    with pytest.raises(ModelFileError, match="checksum mismatch"):
        read_model_file(bad)
    data = os.path.join(ROOT, "tests", "prediction", "data", "subset")
    run = subprocess.run([cli(), "evaluate", "--quiet", "--data", data, "--model", str(bad)], capture_output=True, text=True)
    assert run.returncode == 3 and "checksum mismatch" in run.stderr and str(bad) in run.stderr
