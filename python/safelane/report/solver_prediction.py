"""The NMPC benchmark (``safelane benchmark nmpc --json F``) and prediction accuracy
(``safelane evaluate ... --json F``) result files: readers and their tables.

No statistics are computed here: every cell is a value the file holds (formatted), so the
tables show one run's figures; the captions say how the benchmark or the evaluation measured
them. Bad input is an ``InputError`` naming the file and the field."""
import math
import os

from .results import InputError, refuse_or_warn
from .tables import Table, number

# The cases of a problem in the benchmark file, in table order.
NMPC_CASES = ["cold", "closed_loop_warm", "closed_loop_cold"]
_NMPC_CASE_FIELDS = ["solves", "solved", "iterations_total", "iterations_median", "iterations_max", "objective",
                     "over_controller_limit", "over_period"]
_NMPC_SOLVE_MS = ["median", "p90", "p99", "max"]


def _num(v, where, integer=False):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or (isinstance(v, float) and not math.isfinite(v)):
        raise InputError(f"{where}: expected a {'whole ' if integer else ''}number, got {v!r}")
    if integer and v != int(v):
        raise InputError(f"{where}: expected a whole number, got {v!r}")
    return int(v) if integer else float(v)


def _get(d, key, where):
    if not isinstance(d, dict) or key not in d:
        raise InputError(f"{where}: missing field {key}")
    return d[key]


def _commit(j):
    prov = j.get("provenance") if isinstance(j.get("provenance"), dict) else {}
    return prov.get("commit", j.get("commit"))


def is_nmpc(j):
    s = j.get("settings")
    return isinstance(s, dict) and "cold_repeats" in s and "closed_loop_steps" in s


def is_evaluation(j):
    return "rmse_m" in j and "horizons_s" in j


def is_evaluation_shard(j):
    return j.get("format") == "safelane-evaluation-shard"


class NmpcCase:
    __slots__ = ("name", "values", "solve_ms", "statuses", "eval_fraction")


class NmpcFile:
    """One ``safelane benchmark nmpc --json`` run: per problem (reference, default) the cold t0
    solve repeated ``settings.cold_repeats`` times and the closed loops of
    ``settings.closed_loop_steps`` steps with warm and cold starts."""
    kind = "nmpc"

    def __init__(self, path, j):
        self.path = path
        self.config = j.get("config")
        self.provenance = j.get("provenance") if isinstance(j.get("provenance"), dict) else {}
        self.commit = _commit(j)
        self.settings = j["settings"]
        self.machine = self.provenance.get("machine", j.get("machine"))
        self.problems = {}
        for name, p in j.items():
            if not (isinstance(p, dict) and any(c in p for c in NMPC_CASES)):
                continue
            where = f"{path}: {name}"
            cases = []
            for c in NMPC_CASES:
                r = _get(p, c, where)
                w = f"{where}.{c}"
                case = NmpcCase()
                case.name = c
                case.values = {}
                for k in _NMPC_CASE_FIELDS:
                    case.values[k] = _num(_get(r, k, w), f"{w}.{k}", integer=(k != "objective" and k != "iterations_median"))
                ms = _get(r, "solve_ms", w)
                case.solve_ms = {k: _num(_get(ms, k, w + ".solve_ms"), f"{w}.solve_ms.{k}") for k in _NMPC_SOLVE_MS}
                st = r.get("statuses", {})
                if not isinstance(st, dict):
                    raise InputError(f"{w}.statuses: expected an object")
                case.statuses = {k: _num(v, f"{w}.statuses.{k}", integer=True) for k, v in st.items()}
                ef = r.get("eval_fraction")
                case.eval_fraction = None if ef is None else _num(ef, f"{w}.eval_fraction")
                cases.append(case)
            dl = _get(p, "deadlines", where)
            limits = (_num(_get(dl, "controller_limit_s", where + ".deadlines"), where + ".deadlines.controller_limit_s"),
                      _num(_get(dl, "period_s", where + ".deadlines"), where + ".deadlines.period_s"))
            self.problems[name] = (cases, limits, p.get("model"))
        if not self.problems:
            raise InputError(f"{path}: no benchmark problem in the file (an object with cases "
                             f"{', '.join(NMPC_CASES)}): not a complete benchmark nmpc result")


class EvaluationFile:
    """One ``safelane evaluate --json`` result (or a ``safelane merge`` of its shards)."""
    kind = "evaluation"

    def __init__(self, path, j):
        self.path = path
        self.config = j.get("config")
        self.provenance = j.get("provenance") if isinstance(j.get("provenance"), dict) else {}
        self.commit = _commit(j)
        self.model = _get(j, "model", path)
        if not isinstance(self.model, str):
            raise InputError(f"{path}: model: expected a string")
        self.split = j.get("split", (j.get("settings") or {}).get("split"))
        self.data = j.get("data")
        self.samples = _num(_get(j, "samples", path), f"{path}: samples", integer=True)
        self.horizons_s = [_num(h, f"{path}: horizons_s[{i}]") for i, h in enumerate(_list(j, "horizons_s", path))]
        self.rmse_m = [_num(v, f"{path}: rmse_m[{i}]") for i, v in enumerate(_list(j, "rmse_m", path))]
        if len(self.rmse_m) != len(self.horizons_s) or not self.horizons_s:
            raise InputError(f"{path}: rmse_m has {len(self.rmse_m)} values for {len(self.horizons_s)} horizons_s")
        self.ade_m = _num(_get(j, "ade_m", path), f"{path}: ade_m")
        self.fde_m = _num(_get(j, "fde_m", path), f"{path}: fde_m")
        self.intention = None
        if "intention" in j:
            it = j["intention"]
            w = f"{path}: intention"
            leads = _list(it, "lead_times_s", w)
            rows = []
            for i, L in enumerate(leads):
                row = {"lead_time_s": _num(L, f"{w}.lead_times_s[{i}]")}
                for k in ("accuracy", "precision_left", "recall_left", "precision_right", "recall_right"):
                    row[k] = _num(_at(it, k, i, w), f"{w}.{k}[{i}]")
                for k in ("samples", "left_changes", "right_changes", "keep_samples"):
                    row[k] = _num(_at(it, k, i, w), f"{w}.{k}[{i}]", integer=True)
                rows.append(row)
            self.intention = rows

    def identity(self):
        """What must agree for files to share a table."""
        return {"data": self.data, "split": self.split, "horizons_s": self.horizons_s}


def _list(d, key, where):
    v = _get(d, key, where)
    if not isinstance(v, list):
        raise InputError(f"{where}: {key}: expected an array")
    return v


def _at(d, key, i, where):
    v = _list(d, key, where)
    if i >= len(v):
        raise InputError(f"{where}: {key} has {len(v)} values, fewer than lead_times_s")
    return v[i]


# ----------------------------------------------------------------------------------------------
# NMPC tables

_CASE_LABELS = {"cold": "cold t0 ({n}x)", "closed_loop_warm": "closed loop warm ({n} steps)",
                "closed_loop_cold": "closed loop cold ({n} steps)"}


def _ms(x):
    return number(x, 2)


def _limit_ms(s):
    return f"{s * 1000:g} ms"


def nmpc_table(f, mixed=False):
    limits = {lim for _, lim, _ in f.problems.values()}
    same = len(limits) == 1
    over = (f"over {_limit_ms(next(iter(limits))[0])} / {_limit_ms(next(iter(limits))[1])}" if same
            else "over limit / period")
    header = ["problem", "case", "solved", "iterations total / median / max", "J (first solve)",
              "solve median [ms]", "p90 [ms]", "p99 [ms]", "max [ms]", "evaluation [% of solve]", over]
    rows = []
    order = sorted(f.problems, key=lambda n: (["reference", "default"].index(n) if n in ("reference", "default") else 2, n))
    for name in order:
        cases, lim, _model = f.problems[name]
        for c in cases:
            v = c.values
            n = f.settings.get("cold_repeats") if c.name == "cold" else f.settings.get("closed_loop_steps")
            label = _CASE_LABELS[c.name].format(n=n if n is not None else v["solves"])
            solved = f"{v['solved']}/{v['solves']}"
            others = {k: s for k, s in c.statuses.items() if k != "solved" and s}
            if others:
                solved += " (" + ", ".join(f"{s} {k.replace('_', ' ')}" for k, s in sorted(others.items())) + ")"
            rows.append([name, label, solved,
                         f"{v['iterations_total']} / {v['iterations_median']:g} / {v['iterations_max']}",
                         f"{v['objective']:.8g}", _ms(c.solve_ms["median"]), _ms(c.solve_ms["p90"]),
                         _ms(c.solve_ms["p99"]), _ms(c.solve_ms["max"]),
                         "n/a" if c.eval_fraction is None else f"{100 * c.eval_fraction:.1f}",
                         f"{v['over_controller_limit']} / {v['over_period']}" +
                         ("" if same else f" ({_limit_ms(lim[0])} / {_limit_ms(lim[1])})")])
    commit = (f.commit or "unknown")[:10]
    warm = f.settings.get("warm_start")
    tl = f.settings.get("time_limit_s")
    caption = ("NMPC benchmark (safelane benchmark nmpc): per problem, the cold t0 solve repeated and the closed "
               "loops with warm and with cold starts, one run. Solved: solves that ended solved (the other statuses "
               "in brackets); iterations: Ipopt iterations over all solves, median and maximum per solve; J: the "
               "objective of the first solve; solve: wall time per solve in ms, median and percentiles "
               "over the solves; evaluation: share of the solve time spent evaluating the NLP's functions and "
               "derivatives; over: solves whose wall time exceeded the controller's limit / the control period. "
               "Times and over-limit counts depend on the machine and its load; solved counts, iterations and J do "
               "not" + (" (no wall-clock limit on the solves)" if tl is None else f" (solves limited to {tl} s)") +
               f". Warm start {warm}; machine {f.machine}; commit {commit}; from {os.path.basename(f.path)}"
               f"{'; combines runs that differ (--allow-mixed)' if mixed else ''}.")
    stem = os.path.splitext(os.path.basename(f.path))[0]
    return Table(stem if stem.startswith("nmpc") else f"nmpc-{stem}", caption, header, rows, align="llrrrrrrrrr", wide=True)


# ----------------------------------------------------------------------------------------------
# Prediction tables

def check_evaluations(files, allow_mixed, warn):
    """Files of one prediction table: one per model, same data, split and horizons."""
    problems = []
    seen = {}
    for f in files:
        if f.model in seen:
            raise InputError(f"{f.path}: model {f.model} is also in {seen[f.model]} (give each evaluation once)")
        seen[f.model] = f.path
    for f in files[1:]:
        a, b = files[0].identity(), f.identity()
        d = [f"{k}: {a[k]} vs {b[k]}" for k in a if a[k] != b[k]]
        if d:
            problems.append(f"{files[0].path} and {f.path} are evaluations that differ in " + "; ".join(d))
    return refuse_or_warn(problems, allow_mixed, warn)


_MODEL_ORDER = ["cv", "ca"]


def ordered_evaluations(files):
    """cv and ca first, then the others in the order given."""
    order = {id(f): i for i, f in enumerate(files)}
    return sorted(files, key=lambda f: (_MODEL_ORDER.index(f.model) if f.model in _MODEL_ORDER else len(_MODEL_ORDER),
                                        order[id(f)]))


def _describe_evaluations(files, mixed):
    f0 = files[0]
    commits = sorted({(f.commit or "unknown")[:10] for f in files})
    data = os.path.basename(os.path.normpath(f0.data)) if isinstance(f0.data, str) else "unknown data"
    if data == "tracks" and isinstance(f0.data, str):
        data = os.path.basename(os.path.dirname(os.path.normpath(f0.data))) + "/tracks"
    names = ", ".join(os.path.basename(f.path) for f in files)
    text = f"safelane evaluate on {data}, split {f0.split}, commit {', '.join(commits)}; from {names}"
    if mixed:
        text += "; combines runs that differ (--allow-mixed): see the report's warnings"
    return text


def _h(h):
    return f"{h:g} s"


def rmse_table(files, mixed=False):
    files = ordered_evaluations(files)
    horizons = files[0].horizons_s
    header = ["model", "samples"] + [f"RMSE {_h(h)} [m]" for h in horizons] + ["ADE [m]", f"FDE [m]"]
    rows = []
    for f in files:
        rmse = f.rmse_m + [None] * (len(horizons) - len(f.rmse_m))
        rows.append([f.model, str(f.samples)] + [number(x, 2) for x in rmse[:len(horizons)]] +
                    [number(f.ade_m, 2), number(f.fde_m, 2)])
    caption = ("Prediction error per model on every window with a full history and future: RMSE at horizon h = "
               "sqrt(mean(dx^2 + dy^2)) of the predicted position at h, ADE the mean Euclidean error over the "
               f"predicted steps, FDE the Euclidean error at the last horizon ({_h(horizons[-1])}); "
               f"{_describe_evaluations(files, mixed)}.")
    return Table("prediction-rmse", caption, header, rows, wide=len(horizons) > 3)


def ratio_table(files, mixed=False):
    """RMSE, ADE and FDE as ratios to the constant-velocity model's (None without a cv file)."""
    files = ordered_evaluations(files)
    cv = next((f for f in files if f.model == "cv"), None)
    if cv is None or len(files) < 2:
        return None
    horizons = cv.horizons_s
    header = ["model"] + [f"RMSE {_h(h)} / CV" for h in horizons] + ["ADE / CV", "FDE / CV"]

    def ratio(a, b):
        return None if a is None or not b else a / b

    rows = []
    for f in files:
        if f is cv:
            continue
        rows.append([f.model] + [number(ratio(a, b), 2) for a, b in zip(f.rmse_m, cv.rmse_m)] +
                    [number(ratio(f.ade_m, cv.ade_m), 2), number(ratio(f.fde_m, cv.fde_m), 2)])
    caption = ("Prediction error as a ratio to the constant-velocity model's (cv) on the same windows: each of "
               f"the table above's RMSE, ADE and FDE divided by cv's (below 1: better than cv); "
               f"{_describe_evaluations(files, mixed)}.")
    return Table("prediction-ratio-to-cv", caption, header, rows, wide=len(horizons) > 3)


def intention_table(files, mixed=False):
    files = [f for f in ordered_evaluations(files) if f.intention]
    if not files:
        return None
    header = ["model", "lead time [s]", "samples (left / right / keep)", "accuracy", "precision left",
              "recall left", "precision right", "recall right"]
    rows = []
    for f in files:
        for r in f.intention:
            rows.append([f.model, f"{r['lead_time_s']:g}",
                         f"{r['samples']} ({r['left_changes']} / {r['right_changes']} / {r['keep_samples']})"] +
                        [f"{r[k]:.3f}" for k in ("accuracy", "precision_left", "recall_left", "precision_right",
                                                  "recall_right")])
    window = None
    protocol = (files[0].config or {}).get("protocol") if isinstance(files[0].config, dict) else None
    if isinstance(protocol, dict) and isinstance(protocol.get("intention_horizon_s"), (int, float)):
        window = f"{protocol['intention_horizon_s']:g} s"
    caption = ("Lane-change intention per lead time L: one sample per lane change (the last sample at or before "
               "the lane crossing minus L, with a full history) and every lane-keeping sample with no crossing "
               f"within {window or 'the intention horizon'} before or after it; the predicted class is the most probable one; accuracy over all samples, precision and "
               f"recall of the left and right classes (fractions, not percent); {_describe_evaluations(files, mixed)}.")
    return Table("prediction-intention", caption, header, rows, align="lrrrrrrr", wide=True)
