"""scripts/paired_runs.py, the paired comparison of two runs of one family that differ in their
configuration: the committed comparison of the lane-change planners
(docs/results/monte-carlo/lstm-planner/paired.md) is what the script makes of the committed
result files, and runs of different families are refused. Run by ctest with /usr/bin/python3 -m pytest."""
import os
import subprocess
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
SCRIPT = os.path.join(ROOT, "scripts", "paired_runs.py")
MC = os.path.join(ROOT, "docs", "results", "monte-carlo")


def _run(*args):
    return subprocess.run([sys.executable, SCRIPT, *args], cwd=MC, capture_output=True, text=True)


def test_the_committed_planner_comparison_is_what_the_script_makes():
    r = _run(os.path.join("lstm-planner", "cubic.json"), os.path.join("lstm-planner", "lane-change.json"))
    assert r.returncode == 0, r.stderr
    with open(os.path.join(MC, "lstm-planner", "paired.md"), encoding="utf-8") as f:
        assert r.stdout == f.read()
    # The configurations' difference is named, and every variant has its table.
    assert 'lane_change_planner: "cubic" vs "lstm"' in r.stdout
    for v in ("LSTM-MPC", "NIO-MPC", "CV-MPC", "oracle-MPC"):
        assert f"### {v}: other - baseline" in r.stdout


def test_runs_of_different_families_are_refused():
    r = _run("lane-change.json", "emergency-braking.json")
    assert r.returncode == 3
    assert "different scenario families" in r.stderr
