#!/usr/bin/python3
"""scripts/compare_results.py: equal trees pass, timing and provenance are ignored, and any other
changed value, missing file, extra row or changed type is reported with exit status 1."""

import copy
import json
import os
import subprocess
import sys
import tempfile
import unittest

SCRIPT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "scripts", "compare_results.py")

SUMMARY = {
    "provenance": {"commit": "abc", "compiler": "g++ 12.2.0"},
    "scenarios": {"lane-change": {"cv": {"collision": False, "min_gap_m": 17.44, "iterations_median": 2.0,
                                         "solve_ms_median": 3.0, "wall_s": 0.4, "realtime_factor": 50.0}}},
}
RUN = {"metrics": {"max_rai_gap": 0.061, "solve_ms_p99": 25.1},
       "timing": {"simulated_s": 20.0, "wall_s": 0.4, "plant_wall_s": 0.1, "real_time_factor": 50.0}}
TIMESERIES = "t_s,x_m,solve_ms,iterations\n0,0,1.25,3\n0.1,2.5,0.75,2\n"


def write_tree(root, summary, run, timeseries):
    os.makedirs(os.path.join(root, "lane-change", "cv"))
    with open(os.path.join(root, "summary.json"), "w") as f:
        json.dump(summary, f)
    with open(os.path.join(root, "lane-change", "cv", "summary.json"), "w") as f:
        json.dump(run, f)
    with open(os.path.join(root, "lane-change", "cv", "timeseries.csv"), "w") as f:
        f.write(timeseries)


class CompareResults(unittest.TestCase):
    def run_on(self, summary=SUMMARY, run=RUN, timeseries=TIMESERIES, remove=None):
        with tempfile.TemporaryDirectory() as d:
            a, b = os.path.join(d, "a"), os.path.join(d, "b")
            write_tree(a, SUMMARY, RUN, TIMESERIES)
            write_tree(b, summary, run, timeseries)
            if remove:
                os.remove(os.path.join(b, remove))
            p = subprocess.run([sys.executable, SCRIPT, a, b], capture_output=True, text=True)
            return p.returncode, p.stdout

    def test_equal_trees_pass(self):
        self.assertEqual(self.run_on()[0], 0)

    def test_timing_and_provenance_are_ignored(self):
        s, r = copy.deepcopy(SUMMARY), copy.deepcopy(RUN)
        s["provenance"]["commit"] = "def"
        cv = s["scenarios"]["lane-change"]["cv"]
        cv["solve_ms_median"], cv["wall_s"], cv["realtime_factor"] = 9.0, 9.0, 9.0
        r["metrics"]["solve_ms_p99"] = 9.0
        r["timing"]["wall_s"], r["timing"]["plant_wall_s"], r["timing"]["real_time_factor"] = 9.0, 9.0, 9.0
        ts = TIMESERIES.replace("1.25", "9.5")
        code, out = self.run_on(s, r, ts)
        self.assertEqual(code, 0, out)

    def test_a_changed_value_fails_and_is_named(self):
        s = copy.deepcopy(SUMMARY)
        s["scenarios"]["lane-change"]["cv"]["min_gap_m"] = 17.440000000000001 + 1e-12  # one bit is enough
        code, out = self.run_on(summary=s)
        self.assertEqual(code, 1)
        self.assertIn("min_gap_m", out)

    def test_a_changed_simulated_time_fails(self):
        r = copy.deepcopy(RUN)
        r["timing"]["simulated_s"] = 19.9
        code, out = self.run_on(run=r)
        self.assertEqual(code, 1)
        self.assertIn("simulated_s", out)

    def test_int_and_float_differ(self):
        s = copy.deepcopy(SUMMARY)
        s["scenarios"]["lane-change"]["cv"]["iterations_median"] = 2
        self.assertEqual(self.run_on(summary=s)[0], 1)

    def test_a_changed_csv_cell_fails(self):
        code, out = self.run_on(timeseries=TIMESERIES.replace("2.5,", "2.50000001,"))
        self.assertEqual(code, 1)
        self.assertIn("column x_m", out)

    def test_an_extra_row_fails(self):
        self.assertEqual(self.run_on(timeseries=TIMESERIES + "0.2,5,1,1\n")[0], 1)

    def test_a_missing_file_fails(self):
        code, out = self.run_on(remove=os.path.join("lane-change", "cv", "timeseries.csv"))
        self.assertEqual(code, 1)
        self.assertIn("only in A", out)


class CompareSweepExecution(unittest.TestCase):
    """The execution record of a sweep (processes, MPI ranks, shards, resumed episodes) says how
    the result was made, not what it is: a merged, resumed run equals one process."""
    SINGLE = {"episodes": 2, "variants": {"cv": {"max_rai_gap": {"mean": 0.02}}},
              "execution": {"jobs": 1, "mpi_ranks": 1, "shard": "0/1", "new_episodes": 2, "resumed_episodes": 0}}

    def run_on(self, b):
        with tempfile.TemporaryDirectory() as d:
            pa, pb = os.path.join(d, "a.json"), os.path.join(d, "b.json")
            with open(pa, "w") as f:
                json.dump(self.SINGLE, f)
            with open(pb, "w") as f:
                json.dump(b, f)
            p = subprocess.run([sys.executable, SCRIPT, pa, pb], capture_output=True, text=True)
            return p.returncode, p.stdout

    def test_a_merged_resumed_run_passes(self):
        merged = copy.deepcopy(self.SINGLE)
        merged["execution"] = {"merged_shards": 2, "shards": [{"shard": "0/2", "resumed_episodes": 1},
                                                              {"shard": "1/2", "resumed_episodes": 0}]}
        code, out = self.run_on(merged)
        self.assertEqual(code, 0, out)

    def test_a_changed_result_beside_it_fails(self):
        other = copy.deepcopy(self.SINGLE)
        other["variants"]["cv"]["max_rai_gap"]["mean"] = 0.03
        code, out = self.run_on(other)
        self.assertEqual(code, 1)
        self.assertIn("max_rai_gap.mean", out)


class CompareEpisodeRecords(unittest.TestCase):
    RECORDS = [{"episode": k, "seed": k + 1, "variants": {"cv": {"max_rai_gap": 0.01 * k, "solve_ms_p99": 20.0 + k}}}
               for k in range(4)]

    def run_on(self, a_records, b_records):
        with tempfile.TemporaryDirectory() as d:
            a, b = os.path.join(d, "a.json"), os.path.join(d, "b.json")
            with open(a, "w") as f:
                json.dump({"episodes": len(a_records), "episode_records": a_records}, f)
            with open(b, "w") as f:
                json.dump({"episodes": len(b_records), "episode_records": b_records}, f)
            p = subprocess.run([sys.executable, SCRIPT, "--episodes", a, b], capture_output=True, text=True)
            return p.returncode, p.stdout

    def test_a_prefix_run_with_the_same_records_passes(self):
        short = copy.deepcopy(self.RECORDS[:2])
        short[1]["variants"]["cv"]["solve_ms_p99"] = 99.0  # timing: ignored
        code, out = self.run_on(self.RECORDS, short)
        self.assertEqual(code, 0, out)

    def test_a_changed_metric_of_a_common_episode_fails(self):
        short = copy.deepcopy(self.RECORDS[:2])
        short[1]["variants"]["cv"]["max_rai_gap"] = 0.5
        code, out = self.run_on(self.RECORDS, short)
        self.assertEqual(code, 1)
        self.assertIn("episode 1.variants.cv.max_rai_gap", out)

    def test_files_without_records_are_refused(self):
        with tempfile.TemporaryDirectory() as d:
            a = os.path.join(d, "a.json")
            with open(a, "w") as f:
                json.dump({"episodes": 2}, f)
            p = subprocess.run([sys.executable, SCRIPT, "--episodes", a, a], capture_output=True, text=True)
            self.assertEqual(p.returncode, 1)
            self.assertIn("no episode_records", p.stdout)


if __name__ == "__main__":
    unittest.main()
