"""Shared by the tests of the compiled package (safelane._core): the command line to compare
with, a short scenario, temporary folders and the rule for timing fields."""
import json
import os
import subprocess

import pytest

import safelane

collect_ignore_glob = []
if safelane._core is None:  # built without SAFELANE_PYTHON, or PYTHONPATH lacks <build>/python
    if os.environ.get("SAFELANE_EXPECT_CORE"):  # ctest: the module was built, so it must import
        raise ImportError(f"safelane._core was built but does not import: {safelane._core_error}")
    collect_ignore_glob = ["test_*.py"]  # the test files subclass safelane.Predictor when imported


def pytest_report_header(config):
    if safelane._core is None:
        return f"tests of safelane._core not collected: {safelane._core_error}"
    return None

# Fields that hold wall-clock figures (src/experiment/sweep.cpp, NonDeterministicResultKeys).
TIMING_KEYS = {"wall_s", "execution", "timing", "solve_ms_median", "solve_ms_p99", "solve_ms_max", "solve_ms_p999",
               "realtime_factor", "steps_over_half_period", "steps_over_period", "slowest_step_t_s"}


def without_timing(j):
    if isinstance(j, dict):
        return {k: without_timing(v) for k, v in j.items() if k not in TIMING_KEYS}
    if isinstance(j, list):
        return [without_timing(v) for v in j]
    return j


@pytest.fixture
def cli():
    path = os.environ.get("SAFELANE_CLI")
    if not path:
        pytest.skip("SAFELANE_CLI (the safelane program) is not set")

    def run(*args):
        done = subprocess.run([path, *map(str, args)], capture_output=True, text=True)
        return done.returncode, done.stdout, done.stderr
    return run


@pytest.fixture
def tmp(tmp_path_factory):
    # pytest's folders are per run and per process; the pid in the name keeps parallel runs apart.
    return tmp_path_factory.mktemp(f"safelane-py-{os.getpid()}")


def short_scenario(seconds=3.0):
    """The lane change for `seconds` (its lane request at 2 s; the brake event at 5 s left out)."""
    d = json.loads(safelane.Scenario("lane-change").to_json())
    d["duration_s"] = seconds
    d["events"] = [e for e in d["events"] if e["time_s"] < seconds]
    return safelane.Scenario.from_json(json.dumps(d), "short")
