"""Reading safelane result files for the report, and refusing to combine runs that differ.

Kinds read:
- Monte-Carlo results of ``safelane benchmark closed-loop --json`` and ``safelane merge`` (and
  shard files of ``--shard I/N``): every episode's record (``episode_records``, or a shard's
  ``episodes``), the sweep identity (``sweep``: scenario, seed, config_hash, commit, ...),
  ``config`` and ``provenance``.
- ``safelane simulate`` outputs: ``<out>/summary.json`` (or the folder ``<out>``) with
  ``scenarios``, ``settings``, ``config``, ``provenance`` and per scenario and variant
  ``<out>/<scenario>/<variant>/timeseries.csv``.
- ``safelane benchmark nmpc --json`` results and ``safelane evaluate --json`` results (and
  their merges): read by solver_prediction.py (one table each, of the values the file holds).

Files of one scenario's Monte-Carlo are pooled (their episodes must be distinct); every file
must come from the same commit, files of one kind must have the same configuration, and pooled
Monte-Carlo files the same ``sweep.config_hash`` (scenario definition, models, variants,
configuration). A difference is an ``InputError`` naming both files and the differing fields,
unless ``allow_mixed``: then it is a warning, and the report's captions say what was mixed.
"""
import csv
import json
import math
import os

from . import metrics as M


class InputError(Exception):
    """Bad input: a file that cannot be read, or runs that must not be combined (exit 3)."""


def _load_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}") from None
    except ValueError as e:
        raise InputError(f"{path}: not valid JSON: {e}") from None


def _field(j, path, source):
    cur = j
    for k in path.split("."):
        if not isinstance(cur, dict) or k not in cur:
            raise InputError(f"{source}: missing field {path}")
        cur = cur[k]
    return cur


def json_differences(a, b, prefix="", limit=8):
    """Paths where two JSON values differ, with both values: ["config.x.y: 1 vs 2", ...]."""
    out = []

    def walk(x, y, p):
        if len(out) >= limit:
            return
        if isinstance(x, dict) and isinstance(y, dict):
            for k in sorted(set(x) | set(y)):
                q = f"{p}.{k}" if p else k
                if k not in x:
                    out.append(f"{q}: absent vs {json.dumps(y[k])[:60]}")
                elif k not in y:
                    out.append(f"{q}: {json.dumps(x[k])[:60]} vs absent")
                else:
                    walk(x[k], y[k], q)
                if len(out) >= limit:
                    return
        elif x != y:
            out.append(f"{p}: {json.dumps(x)[:60]} vs {json.dumps(y)[:60]}")

    walk(a, b, prefix)
    return out


def _number(v):
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v) if math.isfinite(v) else None


class Episode:
    __slots__ = ("seed", "index", "source", "sampled", "error", "variants")

    def __init__(self, seed, index, source, sampled, error, variants):
        self.seed, self.index, self.source = seed, index, source
        self.sampled, self.error, self.variants = sampled, error, variants


class MonteCarloFile:
    kind = "monte-carlo"

    def __init__(self, path, j):
        self.path = path
        sweep = _field(j, "sweep", path)
        self.scenario = _field(sweep, "scenario", path + ": sweep")
        self.sweep = sweep
        self.config = j.get("config")
        self.scenario_definition = j.get("scenario_definition")  # the family: what makes two runs pairable
        self.provenance = j.get("provenance") or {}
        self.commit = self.provenance.get("commit", sweep.get("commit"))
        if j.get("format") == "safelane-sweep-shard":
            records = _field(j, "episodes", path)
        elif "episode_records" in j:
            records = j["episode_records"]
        else:
            raise InputError(f"{path}: missing field episode_records: a Monte-Carlo result without per-episode "
                             "records (made by an older safelane); run the sweep again")
        if not isinstance(records, list):
            raise InputError(f"{path}: episode records: expected an array")
        self.variants = list(_field(sweep, "variants", path + ": sweep"))
        # What each variant ran (kind, predictor, model file, SHA-256); absent in files of older
        # versions.
        self.variant_specs = variant_specs(j.get("variant_specs") or sweep.get("variant_specs"), path)
        self.episodes = []
        for i, r in enumerate(records):
            where = f"{path}: episode record {i}"
            if not isinstance(r, dict) or not isinstance(r.get("seed"), int) or not isinstance(r.get("episode"), int):
                raise InputError(f"{where}: expected an object with integer episode and seed")
            vs = r.get("variants", {})
            if not isinstance(vs, dict):
                raise InputError(f"{where}: variants: expected an object")
            for v, m in vs.items():
                if not isinstance(m, dict):
                    raise InputError(f"{where}: variants.{v}: expected an object of metrics")
                for name in M.BY_NAME:
                    if name in m and m[name] is not None and _number(m[name]) is None:
                        raise InputError(f"{where}: variants.{v}.{name}: expected a number or null, got {m[name]!r}")
            self.episodes.append(Episode(r["seed"], r["episode"], path, r.get("sampled"), r.get("error"), vs))

    def identity(self):
        sha = {v: s.get("model_sha256") for v, s in sorted(self.variant_specs.items())}
        return {"provenance.commit": self.commit, "sweep.config_hash": self.sweep.get("config_hash"),
                "sweep.models": self.sweep.get("models"), "sweep.scenario": self.scenario,
                "variant model files (SHA-256)": sha or None}


def variant_specs(specs, path):
    """{variant: {"name", "spec", "kind", "predictor", "model_file", "model_sha256"}} from the
    object (simulate's settings, the Monte-Carlo result) or list (the sweep identity) of a
    result file; {} when absent (files of older versions)."""
    if specs is None:
        return {}
    if isinstance(specs, list):
        specs = {s.get("name"): s for s in specs if isinstance(s, dict)}
    if not isinstance(specs, dict) or not all(isinstance(s, dict) for s in specs.values()):
        raise InputError(f"{path}: variant_specs: expected an object of objects")
    return specs


class SimulateFile:
    kind = "simulate"

    def __init__(self, path, j, folder):
        self.path, self.folder = path, folder
        self.scenarios = _field(j, "scenarios", path)
        if not isinstance(self.scenarios, dict) or not self.scenarios:
            raise InputError(f"{path}: scenarios: expected a non-empty object")
        self.settings = j.get("settings", {})
        self.variant_specs = variant_specs(self.settings.get("variant_specs"), path)
        self.config = j.get("config")
        self.provenance = j.get("provenance") or {}
        self.commit = self.provenance.get("commit")
        self.definitions = j.get("scenario_definitions", {})

    def timeseries(self, scenario, variant):
        """Columns of <folder>/<scenario>/<variant>/timeseries.csv as floats (NaN where not a number)."""
        p = os.path.join(self.folder, scenario, variant, "timeseries.csv")
        try:
            with open(p, newline="", encoding="utf-8") as f:
                rows = list(csv.DictReader(f))
        except OSError as e:
            raise InputError(f"{p}: cannot read: {e.strerror}") from None
        if not rows:
            raise InputError(f"{p}: no rows")
        cols = {}
        for k in rows[0]:
            vals = []
            for r in rows:
                try:
                    vals.append(float(r[k]))
                except (TypeError, ValueError):
                    vals.append(float("nan"))
            cols[k] = vals
        for need in ("t_s", "y_m", "vx_mps", "rai_gap_actual"):
            if need not in cols:
                raise InputError(f"{p}: missing column {need}")
        return cols


def load(path):
    """A result file (or a simulate output folder) as MonteCarloFile or SimulateFile."""
    folder = None
    if os.path.isdir(path):
        folder, path = path, os.path.join(path, "summary.json")
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    j = _load_json(path)
    if not isinstance(j, dict):
        raise InputError(f"{path}: expected a JSON object")
    from . import solver_prediction as SP
    if "sweep" in j:
        return MonteCarloFile(path, j)
    if SP.is_evaluation_shard(j):
        raise InputError(f"{path}: a shard of an evaluation (evaluate --shard): merge the shards first "
                         "(safelane merge OUT.json SHARD...) and report the merged file")
    if SP.is_evaluation(j):
        return SP.EvaluationFile(path, j)
    if SP.is_nmpc(j):
        return SP.NmpcFile(path, j)
    if "scenarios" in j and "settings" in j:
        return SimulateFile(path, j, folder or os.path.dirname(path) or ".")
    raise InputError(f"{path}: not a result file that safelane report reads (a Monte-Carlo result of "
                     "benchmark closed-loop or merge, a shard of one, simulate's summary.json, a benchmark nmpc --json result "
                     "or an evaluate --json result)")


def refuse_or_warn(problems, allow_mixed, warn):
    """The one rule for results that differ: an InputError listing them, or with --allow-mixed a
    warning for each (when `warn` is given). Returns the problems."""
    if problems and not allow_mixed:
        raise InputError("refusing to combine results that differ (pass --allow-mixed to combine them anyway):\n  " +
                         "\n  ".join(problems))
    for p in problems:
        if warn:
            warn("warning: combining anyway (--allow-mixed): " + p)
    return problems


def check_compatible(files, allow_mixed=False, warn=None):
    """Refuses (InputError) or, with allow_mixed, warns about files that must not be combined.
    Returns the list of differences (empty when all agree)."""
    problems = []
    first = files[0]
    for f in files[1:]:
        if f.commit != first.commit:
            problems.append(f"{first.path} and {f.path} differ in provenance.commit: {first.commit} vs {f.commit}")
    by_kind = {}
    for f in files:
        by_kind.setdefault(f.kind, []).append(f)
    for group in by_kind.values():
        for f in group[1:]:
            d = json_differences(group[0].config, f.config, "config")
            if d:
                problems.append(f"{group[0].path} and {f.path} differ in their configuration: " + "; ".join(d))
    scenarios = {}
    for f in by_kind.get("monte-carlo", []):
        scenarios.setdefault(f.scenario, []).append(f)
    for group in scenarios.values():
        for f in group[1:]:
            a, b = group[0].identity(), f.identity()
            d = [f"{k}: {a[k]} vs {b[k]}" for k in a if a[k] != b[k] and k != "provenance.commit"]
            if d:
                extra = json_differences(group[0].sweep, f.sweep, "sweep")
                extra = [x for x in extra if not x.startswith(("sweep.seed", "sweep.episodes", "sweep.commit"))]
                problems.append(f"{group[0].path} and {f.path} are runs of {f.scenario} that differ in " +
                                "; ".join(d + extra))
    return refuse_or_warn(problems, allow_mixed, warn)


class MonteCarloSet:
    """The pooled episodes of one scenario's Monte-Carlo files, keyed by episode seed."""

    def __init__(self, files):
        self.files = files
        self.scenario = files[0].scenario
        names = []
        for f in files:
            names += [v for v in f.variants if v not in names]
        self.variants = M.ordered_variants(names)
        seen = {}
        self.episodes = []
        for f in files:
            for e in f.episodes:
                if e.seed in seen:
                    raise InputError(f"{f.path}: the episode of seed {e.seed} is also in {seen[e.seed]} "
                                     "(the same episode twice: give each sweep once, or sweeps of different seeds)")
                seen[e.seed] = f.path
                self.episodes.append(e)
        self.episodes.sort(key=lambda e: e.seed)
        self.commit = files[0].commit
        self.models = files[0].sweep.get("models")
        self.variant_specs = {}
        for f in files:
            for v, spec in f.variant_specs.items():
                self.variant_specs.setdefault(v, spec)
        self.errors = [e for e in self.episodes if e.error]

    def seeds_text(self):
        seeds = [e.seed for e in self.episodes]
        if seeds and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
            return f"seeds {seeds[0]}-{seeds[-1]}"
        return f"{len(seeds)} seeds"

    def values(self, variant, metric):
        """The metric per episode (None where undefined or the episode failed), in episode order."""
        out = []
        for e in self.episodes:
            m = e.variants.get(variant)
            out.append(None if m is None or e.error else _number(m.get(metric)))
        return out

    def flags(self, variant, key):
        """Per episode the metric record's value of `key` (None where the variant did not run)."""
        return [None if (e.variants.get(variant) is None or e.error) else e.variants[variant].get(key)
                for e in self.episodes]
