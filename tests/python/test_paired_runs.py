"""scripts/paired_runs.py, the paired comparison of two runs of one family that differ in their
configuration: the committed comparisons of the lane-change planners
(docs/results/monte-carlo/lstm-planner/paired.md, paired-sim.md) are what the script makes of the committed
result files, and runs of different families are refused. Run by ctest with /usr/bin/python3 -m pytest."""
import os
import subprocess
import sys

import pytest

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SCRIPT = os.path.join(ROOT, "scripts", "paired_runs.py")
MC = os.path.join(ROOT, "docs", "results", "monte-carlo")


def _run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], cwd=MC, capture_output=True, text=True)


@pytest.mark.parametrize("other,table,model", [("lane-change.json", "paired.md", "lc-planner-ngsim"),
                                               ("lane-change-sim.json", "paired-sim.md", "lc-planner-sim")])
def test_the_committed_planner_comparison_is_what_the_script_makes(other, table, model):
    r = _run(os.path.join("lstm-planner", "cubic.json"), os.path.join("lstm-planner", other))
    assert r.returncode == 0, r.stderr
    with open(os.path.join(MC, "lstm-planner", table), encoding="utf-8") as f:
        assert r.stdout == f.read()
    # The configurations' difference is named, and every variant has its table.
    assert 'lane_change_planner: "cubic" vs "lstm"' in r.stdout
    # The default model is lc-planner-ngsim: only the simulation's is a difference.
    assert (f'lc_planner_model: "lc-planner-ngsim" vs "{model}"' in r.stdout) == (model != "lc-planner-ngsim")
    for v in ("LSTM-MPC", "NIO-MPC", "CV-MPC", "oracle-MPC"):
        assert f"### {v}: other - baseline" in r.stdout


def test_runs_of_different_families_are_refused():
    r = _run("lane-change.json", "emergency-braking.json")
    assert r.returncode == 3
    assert "different scenario families" in r.stderr
