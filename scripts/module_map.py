#!/usr/bin/python3
"""The module map of the library: each module's public-header and source line counts and its
direct dependencies, read from the tree (include/safelane/<module>/, src/<module>/ and the
DEPS of src/<module>/CMakeLists.txt).

    scripts/module_map.py --markdown                 # the table of docs/architecture.md
    scripts/module_map.py --dot | dot -Tsvg > docs/figures/modules.svg

Standard library only (Debian's /usr/bin/python3); `dot` is Debian's graphviz.
"""

import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
# Data-flow order (src/CMakeLists.txt), then the program on top.
MODULES = ["core", "dynamics", "prediction", "safety", "planning", "control", "traffic", "sim", "experiment", "analysis"]
WHAT = {
    "core": "geometry, highway, trajectories, statistics, provenance, field lists, errors, atomic writes",
    "dynamics": "kinematic and dynamic bicycle models, tyres, vehicle parameters, CVODE integrator",
    "prediction": "NGSIM readers, data protocol, CV/CA/NIO/LSTM/intention predictors, training, evaluation",
    "safety": "Gipps distance with body length, RSS, RAI, surrogate measures, collision test",
    "planning": "cubic lane-change path and its NLopt tuning; the learned (LSTM) lane-change planner; the lane-change decision layer (gap acceptance, abort, point of no return, corridor, car following)",
    "control": "nonlinear MPC on Ipopt (NLP, derivatives, warm starts, fallbacks, real-time mode)",
    "traffic": "IDM, MOBIL, drivers and their distributions, the traffic world, scenarios and randomised families",
    "sim": "the closed loop: ego plant, observer, controllers (IDM baseline, MPC with its predictor), oracle predictor, episodes",
    "experiment": "comparison of variants and its metrics, Monte-Carlo sweeps (journal, resume, shards, merge, workers, MPI), traffic data sets, configuration files",
    "analysis": "planned lane changes against NGSIM drivers, training data and comparison of the learned planner, gap sweeps",
}


def lines(paths):
    n = 0
    for p in paths:
        with open(p, encoding="utf-8") as f:
            n += sum(1 for _ in f)
    return n


def files(folder, exts):
    out = []
    for d, _, names in os.walk(folder):
        out += [os.path.join(d, x) for x in names if x.endswith(exts)]
    return out


def deps(module):
    path = os.path.join(ROOT, "src", module, "CMakeLists.txt")
    with open(path, encoding="utf-8") as f:
        text = f.read()
    found = set(re.findall(r"safelane::(\w+)", text)) - {module, "all"}
    return [m for m in MODULES if m in found]


def table():
    rows = ["| module | what | public headers [lines] | sources [lines] | uses directly |", "|---|---|---:|---:|---|"]
    for m in MODULES:
        h = lines(files(os.path.join(ROOT, "include", "safelane", m), (".hpp",)))
        s = lines(files(os.path.join(ROOT, "src", m), (".cpp", ".hpp")))
        rows.append(f"| `{m}` | {WHAT[m]} | {h} | {s} | {', '.join(deps(m)) or '-'} |")
    cli = lines(files(os.path.join(ROOT, "src", "cli"), (".cpp", ".hpp")))
    report = lines(files(os.path.join(ROOT, "python", "safelane", "report"), (".py",)))
    report += lines(files(os.path.join(ROOT, "python", "safelane", "models"), (".py",)))
    package = os.path.join(ROOT, "python", "safelane")
    bindings = lines(files(os.path.join(ROOT, "python", "bindings"), (".cpp", ".hpp")))
    bindings += lines([os.path.join(package, x) for x in os.listdir(package) if x.endswith(".py")])
    rows.append(f"| `src/cli` | the `safelane` program: flags, calls into the library, printing | - | {cli} | all modules |")
    rows.append(f"| `python/bindings`, `python/safelane/*.py` | the Python package: the library from Python (pybind11 "
                f"module `safelane._core`: scenarios, simulate, predictors in Python as variants, sweeps, data sets, "
                f"one MPC solve; [docs/python.md](python.md)) | - | {bindings} | all modules |")
    rows.append(f"| `python/safelane/report`, `python/safelane/models` | `safelane report`: statistics (scipy), tables, figures; "
                f"`safelane.models`: model files, window exports, PyTorch twins (docs/pytorch.md) | - | {report} | result files, model files |")
    return "\n".join(rows)


def dot():
    out = ["digraph modules {", '  rankdir=LR; node [shape=box, fontname="Helvetica", fontsize=11];']
    for m in MODULES:
        out.append(f'  {m} [label="{m}"];')
    out.append('  cli [label="safelane (src/cli)", style=rounded];')
    out.append('  report [label="safelane report (python/)", style=rounded];')
    out.append('  python [label="safelane (Python, python/bindings)", style=rounded];')
    for m in MODULES:
        for d in deps(m):
            out.append(f"  {d} -> {m};")
    out.append("  analysis -> cli; experiment -> cli; analysis -> python; experiment -> python;")
    out.append('  cli -> report [style=dashed, label="result files"];')
    out.append("}")
    return "\n".join(out)


def main(argv):
    if argv[1:] == ["--markdown"]:
        print(table())
    elif argv[1:] == ["--dot"]:
        print(dot())
    else:
        print(__doc__.strip())
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
