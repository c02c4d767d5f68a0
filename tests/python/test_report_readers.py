"""safelane.report's readers of the NMPC benchmark (benchmark nmpc --json) and prediction
(evaluate --json) results: the table cells are the values the file holds; bad or unknown input is
an InputError naming the file. Run by ctest (tests/CMakeLists.txt) with /usr/bin/python3 -m pytest."""
import copy
import json
import os

import pytest

from safelane.report import __main__ as report_main
from safelane.report import results as R
from safelane.report import solver_prediction as SP


def _case(solves, solved, it_total, it_median, it_max, objective, ms, over, eval_fraction, statuses=None):
    return {"solves": solves, "solved": solved, "iterations_total": it_total, "iterations_median": it_median,
            "iterations_max": it_max, "iterations_first": 8, "objective": objective,
            "solve_ms": dict(zip(("min", "median", "p90", "p99", "max"), ms)),
            "over_controller_limit": over[0], "over_period": over[1], "eval_fraction": eval_fraction,
            "statuses": statuses or {"solved": solved}, "status": "solved"}


NMPC = {
    "commit": "abc1234def", "config": {"ipopt": {}}, "machine": "test machine",
    "provenance": {"commit": "abc1234def", "machine": "test machine"},
    "settings": {"closed_loop_steps": 10, "cold_repeats": 5, "ipopt_defaults": False, "ipopt_options": [],
                 "time_limit_s": None, "warm_start": "default"},
    "reproducibility": {"machine_independent": ["solves"], "timing": ["solve_ms"]},
    "reference": {
        "deadlines": {"controller_limit_s": 0.08, "period_s": 0.1}, "model": "kinematic_bicycle",
        "cold": _case(5, 5, 40, 8, 8, 40.76283778, (6.0, 6.25, 6.5, 9.126, 11.5), (0, 0), 0.047),
        "closed_loop_warm": _case(10, 10, 78, 5.5, 24, 40.76283778, (1.0, 5.0, 20.0, 23.0, 24.0), (0, 0), 0.041),
        "closed_loop_cold": _case(10, 7, 276, 13, 203, 40.76283778, (4.0, 10.5, 94.0, 178.0, 214.0), (2, 1), 0.043,
                                  {"solved": 7, "infeasible": 3}),
    },
}


def _write(tmp_path, name, j):
    p = os.path.join(tmp_path, name)
    with open(p, "w", encoding="utf-8") as f:
        json.dump(j, f)
    return p


def test_nmpc_table_cells_are_the_file_values(tmp_path):
    f = R.load(_write(tmp_path, "nmpc.json", NMPC))
    assert f.kind == "nmpc" and f.commit == "abc1234def"
    t = SP.nmpc_table(f)
    assert t.header[-1] == "over 80 ms / 100 ms"
    assert [r[:3] for r in t.rows] == [["reference", "cold t0 (5x)", "5/5"],
                                       ["reference", "closed loop warm (10 steps)", "10/10"],
                                       ["reference", "closed loop cold (10 steps)", "7/10 (3 infeasible)"]]
    cold, warm, loop_cold = t.rows
    assert cold[3:] == ["40 / 8 / 8", "40.762838", "6.25", "6.50", "9.13", "11.50", "4.7", "0 / 0"]
    assert warm[3] == "78 / 5.5 / 24"
    assert loop_cold[3:] == ["276 / 13 / 203", "40.762838", "10.50", "94.00", "178.00", "214.00", "4.3", "2 / 1"]
    assert "ms" in t.caption and "median" in t.caption and "nmpc.json" in t.caption and "abc1234def" in t.caption
    md, tex = t.markdown(), t.latex()
    assert "| reference | closed loop cold (10 steps) | 7/10 (3 infeasible) |" in md
    assert "\\toprule" in tex and "evaluation [\\% of solve]" in tex


def test_nmpc_missing_or_bad_field_names_the_file_and_field(tmp_path):
    j = copy.deepcopy(NMPC)
    del j["reference"]["closed_loop_warm"]["solve_ms"]["p99"]
    p = _write(tmp_path, "broken.json", j)
    with pytest.raises(R.InputError, match=r"broken\.json: reference\.closed_loop_warm\.solve_ms: missing field p99"):
        R.load(p)
    j = copy.deepcopy(NMPC)
    j["reference"]["cold"]["solved"] = "five"
    with pytest.raises(R.InputError, match=r"bad\.json: reference\.cold\.solved: expected a whole number"):
        R.load(_write(tmp_path, "bad.json", j))
    j = copy.deepcopy(NMPC)
    del j["reference"]
    with pytest.raises(R.InputError, match=r"empty\.json: no benchmark problem"):
        R.load(_write(tmp_path, "empty.json", j))


def _evaluation(model, rmse, ade, fde, commit="abc1234def", split="test", intention=None):
    j = {"model": model, "model_source": model, "split": split, "samples": 1000, "horizons_s": [1.0, 2.0],
         "rmse_m": rmse, "ade_m": ade, "fde_m": fde, "wall_time_s": 0.1, "data": "data/tracks",
         "settings": {"split": split}, "config": {"protocol": {"intention_horizon_s": 4.0}},
         "provenance": {"commit": commit}}
    if intention:
        j["intention"] = intention
    return j


INTENTION = {"lead_times_s": [1.0, 2.0], "accuracy": [0.995, 0.9931], "precision_left": [0.5, 0.25],
             "recall_left": [0.75, 0.125], "precision_right": [0.4, 0.0], "recall_right": [0.2, 0.0],
             "samples": [120, 118], "left_changes": [4, 3], "right_changes": [5, 4], "keep_samples": [111, 111]}


def test_evaluation_tables_cells_are_the_file_values(tmp_path):
    lstm = R.load(_write(tmp_path, "lstm.json", _evaluation("lstm-x", [0.5, 1.2], 0.9, 1.2, intention=INTENTION)))
    cv = R.load(_write(tmp_path, "cv.json", _evaluation("cv", [1.0, 2.0], 1.5, 2.0)))
    assert lstm.kind == cv.kind == "evaluation"
    files = [lstm, cv]
    assert SP.check_evaluations(files, False, None) == []
    R.check_compatible(files)
    t = SP.rmse_table(files)
    assert t.header == ["model", "samples", "RMSE 1 s [m]", "RMSE 2 s [m]", "ADE [m]", "FDE [m]"]
    assert t.rows == [["cv", "1000", "1.00", "2.00", "1.50", "2.00"], ["lstm-x", "1000", "0.50", "1.20", "0.90", "1.20"]]
    assert "RMSE" in t.caption and "split test" in t.caption and "lstm.json" in t.caption
    r = SP.ratio_table(files)
    assert r.rows == [["lstm-x", "0.50", "0.60", "0.60", "0.60"]]
    i = SP.intention_table(files)
    assert i.rows == [["lstm-x", "1", "120 (4 / 5 / 111)", "0.995", "0.500", "0.750", "0.400", "0.200"],
                      ["lstm-x", "2", "118 (3 / 4 / 111)", "0.993", "0.250", "0.125", "0.000", "0.000"]]
    assert "4 s" in i.caption
    assert SP.intention_table([cv]) is None and SP.ratio_table([lstm]) is None


def test_evaluations_that_differ_are_refused_naming_the_files(tmp_path):
    a = R.load(_write(tmp_path, "a.json", _evaluation("cv", [1.0, 2.0], 1.5, 2.0)))
    b = R.load(_write(tmp_path, "b.json", _evaluation("lstm", [1.0, 2.0], 1.5, 2.0, split="all")))
    with pytest.raises(R.InputError, match=r"a\.json and .*b\.json are evaluations that differ in split: test vs all"):
        SP.check_evaluations([a, b], False, None)
    assert SP.check_evaluations([a, b], True, lambda s: None)
    c = R.load(_write(tmp_path, "c.json", _evaluation("lstm", [1.0, 2.0], 1.5, 2.0, commit="other")))
    with pytest.raises(R.InputError, match=r"a\.json and .*c\.json differ in provenance\.commit"):
        R.check_compatible([a, c])
    d = R.load(_write(tmp_path, "d.json", _evaluation("cv", [1.0, 2.0], 1.5, 2.0)))
    with pytest.raises(R.InputError, match=r"d\.json: model cv is also in .*a\.json"):
        SP.check_evaluations([a, d], True, None)


def test_bad_evaluation_and_unknown_input_name_the_file(tmp_path):
    j = _evaluation("cv", [1.0], 1.5, 2.0)
    with pytest.raises(R.InputError, match=r"short\.json: rmse_m has 1 values for 2 horizons_s"):
        R.load(_write(tmp_path, "short.json", j))
    j = _evaluation("cv", [1.0, None], 1.5, 2.0)
    with pytest.raises(R.InputError, match=r"null\.json: rmse_m\[1\]: expected a number"):
        R.load(_write(tmp_path, "null.json", j))
    with pytest.raises(R.InputError, match=r"shard\.json: a shard of an evaluation"):
        R.load(_write(tmp_path, "shard.json", {"format": "safelane-evaluation-shard", "identity": {}}))
    with pytest.raises(R.InputError, match=r"other\.json: not a result file that safelane report reads"):
        R.load(_write(tmp_path, "other.json", {"x": 1}))


def test_report_writes_the_tables_and_exits_3_on_bad_input(tmp_path, capsys):
    n = _write(tmp_path, "nmpc.json", NMPC)
    cv = _write(tmp_path, "cv.json", _evaluation("cv", [1.0, 2.0], 1.5, 2.0))
    out = os.path.join(tmp_path, "out")
    assert report_main.main([n, cv, "--out", out, "--no-figures", "--quiet"]) == 0
    for p in ("nmpc/tables/solves.md", "nmpc/tables/solves.tex", "prediction/tables/rmse.md",
              "prediction/tables/rmse.tex"):
        assert os.path.isfile(os.path.join(out, p)), p
    with open(os.path.join(out, "report.md"), encoding="utf-8") as f:
        md = f.read()
    assert "## NMPC benchmark: nmpc.json" in md and "## Prediction accuracy" in md
    assert "prediction/figures/rmse-2col.svg" in md
    figs = os.path.join(tmp_path, "figs")
    assert report_main.main([cv, "--out", figs, "--quiet"]) == 0
    for w in ("1col", "2col"):
        for fmt in ("pdf", "svg", "png"):
            assert os.path.isfile(os.path.join(figs, "prediction", "figures", f"rmse-{w}.{fmt}"))
    j = copy.deepcopy(NMPC)
    j["provenance"]["commit"] = "another"
    m = _write(tmp_path, "nmpc-other.json", j)
    assert report_main.main([n, m, "--out", os.path.join(tmp_path, "bad"), "--no-figures", "--quiet"]) == 3
    err = capsys.readouterr().err
    assert "nmpc.json and" in err and "nmpc-other.json differ in provenance.commit" in err
    assert not os.path.exists(os.path.join(tmp_path, "bad"))


def _sweep_file(variant_specs, names):
    records = [{"episode": i, "seed": 1 + i, "variants": {v: {"collision": False, "max_rai_gap": 0.1 * i} for v in names}}
               for i in range(2)]
    sweep = {"scenario": "lane-change", "seed": 1, "episodes": 2, "variants": names, "models": "sim",
             "commit": "abc", "config_hash": "0123"}
    j = {"scenario": "lane-change", "sweep": sweep, "episode_records": records, "provenance": {"commit": "abc"}}
    if variant_specs is not None:
        j["variant_specs"] = variant_specs
    return j


def test_monte_carlo_variant_specs_and_unknown_variants(tmp_path):
    from safelane.report import metrics as M
    from safelane.report import tables as T
    specs = {"cv": {"name": "cv", "kind": "constant-velocity", "predictor": "cv", "model_file": None, "model_sha256": None},
             "mine": {"name": "mine", "kind": "model-file", "predictor": "lstm-sim", "model_file": "out/my.json",
                      "model_sha256": "ab" * 32}}
    f = R.load(_write(tmp_path, "mc.json", _sweep_file(specs, ["cv", "mine"])))
    mc = R.MonteCarloSet([f])
    assert mc.variants == ["cv", "mine"]  # an unknown name after the paper's order
    t = T.variants_table("lane-change-variants", mc.variants, mc.variant_specs, "the sweep")
    assert t.rows == [["CV-MPC", "constant-velocity", "cv", "-", "-"],
                      ["mine", "model-file", "lstm-sim", "out/my.json", "ab" * 32]]
    assert M.colour("mine") not in M.VARIANT_COLOURS.values()  # a spare colour
    # Files of older versions have no variant_specs: no table, still read.
    old = R.load(_write(tmp_path, "old.json", _sweep_file(None, ["cv"])))
    assert old.variant_specs == {}
    assert T.variants_table("x", ["cv"], R.MonteCarloSet([old]).variant_specs, "the sweep") is None
    # Two sweeps whose "mine" ran different files are not pooled.
    other = copy.deepcopy(specs)
    other["mine"]["model_sha256"] = "cd" * 32
    j2 = _sweep_file(other, ["cv", "mine"])
    for r in j2["episode_records"]:
        r["seed"] += 10
    g = R.load(_write(tmp_path, "mc2.json", j2))
    with pytest.raises(R.InputError, match="SHA-256"):
        R.check_compatible([f, g])
