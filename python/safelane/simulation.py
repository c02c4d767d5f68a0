"""``safelane.simulate`` and ``safelane.benchmark_closed_loop``: the library's RunSimulation and
RunMonteCarlo (the code behind ``safelane simulate`` and ``safelane benchmark closed-loop``), with
their results as dicts, NumPy arrays and, when pandas is importable, DataFrames (docs/python.md)."""
import csv
import io
import json
import os

from . import _core

try:
    import pandas as _pandas
except ImportError:  # pandas is optional: dicts of arrays instead
    _pandas = None


def load_scenario(name_or_path):
    """A built-in scenario by name ("lane-change", "emergency-braking") or a scenario file."""
    return _core.Scenario(os.fspath(name_or_path))


def _scenario_list(scenario):
    if scenario is None or scenario == "all":
        return [_core.Scenario.builtin(n) for n in _core.Scenario.builtin_names()]
    if isinstance(scenario, _core.Scenario):
        return [scenario]
    if isinstance(scenario, (str, os.PathLike)):
        return [load_scenario(scenario)]
    return [s if isinstance(s, _core.Scenario) else load_scenario(s) for s in scenario]


def _variant_list(variants):
    if variants is None:
        return []
    if isinstance(variants, str):
        return [v for v in variants.split(",")]
    return list(variants)


def _table(columns):
    return _pandas.DataFrame(columns) if _pandas is not None else columns


class SimulationResult:
    """What ``simulate`` returns.

    ``metrics[scenario][variant]``: the metrics of the combined summary.json (a dict);
    ``summary``: that whole file as a dict; ``timeseries(scenario, variant)``: timeseries.csv's
    columns at full precision (a DataFrame, or a dict of arrays without pandas);
    ``forecasts(scenario, variant)``: forecasts.csv's columns; ``run(scenario, variant)``: the
    run itself (status, steps, wall times)."""

    def __init__(self, core_result):
        self._core = core_result
        self.summary = json.loads(core_result.summary_text)
        self.metrics = self.summary["scenarios"]
        self.scenarios = list(core_result.scenario_names)
        self.variants = list(core_result.variant_names)

    def run(self, scenario=None, variant=None):
        i = self.scenarios.index(scenario) if scenario is not None else 0
        j = self.variants.index(variant) if variant is not None else 0
        return self._core.run(i, j)

    def timeseries(self, scenario=None, variant=None):
        return _table(self.run(scenario, variant).timeseries())

    def forecasts(self, scenario=None, variant=None):
        return _table(self.run(scenario, variant).forecasts())

    def __repr__(self):
        return f"<safelane.SimulationResult {self.scenarios} x {self.variants}>"


def simulate(scenario="all", variants=None, config=None, out=None, seed=None, models=None):
    """Closed-loop episodes of `scenario` with each variant, as ``safelane simulate`` runs them.

    scenario: a Scenario, a built-in name, a scenario file, a list of those, or "all".
    variants: specs as ``--variant`` takes them ("cv", "lstm", "mine=my-model.json", a name given to
    register_variant, "all"), a list or a comma list; None: the built-ins.
    config: a configuration file (its closed_loop section, or the configuration a result file
    records) or a dict {"closed_loop": {...}}; models: "sim" or "ngsim" (``--models``).
    out: a folder to write the files ``--out`` gets (same layout and content); None: no files.
    seed: run the member of each scenario's randomised family drawn with this seed (``--seed``).
    """
    result = _core.run_simulation(_scenario_list(scenario), _variant_list(variants), out,
                                  -1 if seed is None else int(seed), config, models)
    return SimulationResult(result)


class MonteCarloResult:
    """What ``benchmark_closed_loop`` returns: ``result`` (the result file's content as a dict,
    per-variant aggregates under "variants"), ``episodes`` (FILE.episodes.csv's rows: a DataFrame,
    or a dict of column lists without pandas), ``outcome`` (state, wall time, errors)."""

    def __init__(self, outcome):
        self.outcome = outcome
        self.result = json.loads(outcome.result_text) if outcome.result_text else None
        self.episodes = None
        if outcome.episodes_csv:
            if _pandas is not None:
                self.episodes = _pandas.read_csv(io.StringIO(outcome.episodes_csv))
            else:
                rows = list(csv.DictReader(io.StringIO(outcome.episodes_csv)))
                self.episodes = {k: [r[k] for r in rows] for k in (rows[0].keys() if rows else [])}

    @property
    def errors(self):
        return list(self.outcome.errors)

    def __repr__(self):
        return (f"<safelane.MonteCarloResult {self.outcome.scenario}: {self.outcome.state}, "
                f"{self.outcome.recorded} episodes x {list(self.outcome.variants)}>")


def benchmark_closed_loop(scenario="lane-change", episodes=20, seed=1, variants=None, jobs=1, out=None,
                          shard="0/1", resume=False, max_new_episodes=0, duration_s=0.0, config=None,
                          models=None):
    """A Monte-Carlo sweep over the scenario's randomised family, as ``safelane benchmark
    closed-loop`` runs it (episode i is the member drawn with seed + i, run under every variant, in
    `jobs` forked worker processes). out: the result file (the same file the command writes, with
    FILE.episodes.csv and the journal for resume); None: nothing written. Variants registered
    from Python run in the forked workers, which inherit them."""
    outcome = _core.run_monte_carlo(os.fspath(scenario), int(episodes), int(seed), _variant_list(variants), int(jobs),
                                    out, shard, bool(resume), int(max_new_episodes), float(duration_s), config,
                                    models)
    return MonteCarloResult(outcome)


monte_carlo = benchmark_closed_loop
