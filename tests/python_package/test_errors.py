"""Bad input raises the library's exceptions with its messages: safelane.InputError (file, line)
and safelane.InvalidParameter (field), the messages the command line prints."""
import json

import pytest

import safelane
from conftest import short_scenario


def test_a_bad_scenario_file_names_the_file_and_the_key(tmp, cli):
    d = json.loads(safelane.Scenario("lane-change").to_json())
    d["ego"]["lanee"] = 2
    path = tmp / "bad.json"
    path.write_text(json.dumps(d, indent=2))
    with pytest.raises(safelane.InputError) as e:
        safelane.Scenario(str(path))
    assert e.value.file == str(path)
    assert "lanee" in str(e.value)
    code, _, err = cli("simulate", "--quiet", "--scenario", path, "--variant", "cv", "--out", tmp / "out")
    assert code == 3
    assert str(e.value) in err  # the command's message


def test_bad_json_names_the_line(tmp):
    path = tmp / "broken.json"
    path.write_text('{\n  "name": "x",\n  "duration_s": ,\n}\n')
    with pytest.raises(safelane.InputError) as e:
        safelane.load_scenario(path)
    assert e.value.line == 3
    assert str(e.value).startswith(f"{path}:3:")


def test_an_invalid_field_after_a_change_names_the_key():
    s = short_scenario()
    s.ego.lane = 7
    with pytest.raises(safelane.InputError, match=r"ego\.lane"):
        s.validate()
    with pytest.raises(safelane.InputError, match=r"ego\.lane"):
        safelane.simulate(s, variants=["cv"])


def test_bad_variants_and_configurations(tmp):
    with pytest.raises(safelane.InvalidParameter) as e:
        safelane.simulate(short_scenario(), variants=["cv", "nope"])
    assert e.value.field == "variant" and 'unknown variant "nope"' in str(e.value)
    with pytest.raises(safelane.InputError, match=r"closed_loop\.controller\.mpc\.weights\.heading: must be >= 0"):
        safelane.simulate(short_scenario(), variants=["cv"],
                          config={"closed_loop": {"controller": {"mpc": {"weights": {"heading": -1.0}}}}})
    with pytest.raises(safelane.InputError, match='section "rai" is not read'):
        safelane.simulate(short_scenario(), variants=["cv"], config={"rai": {}})
    with pytest.raises(safelane.InvalidParameter) as e:
        safelane.register_variant("all", lambda: None)
    assert e.value.field == "variant"
    with pytest.raises(safelane.InvalidParameter) as e:
        safelane.benchmark_closed_loop("lane-change", episodes=0)
    assert e.value.field == "episodes"
    # An existing folder of the user's is not replaced.
    (tmp / "mine").mkdir()
    (tmp / "mine" / "notes.txt").write_text("keep")
    with pytest.raises(safelane.InvalidParameter) as e:
        safelane.simulate(short_scenario(), variants=["cv"], out=tmp / "mine")
    assert e.value.field == "out_dir"
    assert (tmp / "mine" / "notes.txt").read_text() == "keep"
    # InputError and InvalidParameter are ValueErrors.
    assert issubclass(safelane.InputError, ValueError) and issubclass(safelane.InvalidParameter, ValueError)
