"""Python side of the safelane toolkit.

``safelane.report`` reads the toolkit's result files and turns them into tables and figures (run
by the ``safelane report`` subcommand with Debian's /usr/bin/python3: numpy, scipy, statsmodels,
matplotlib). The compiled module ``safelane._core`` (pybind11, built with the C++ library when
SAFELANE_PYTHON is on) is the library itself from Python: scenarios, ``simulate``, predictors
written in Python as variants of the closed loop, Monte-Carlo sweeps, the library's predictors
(docs/python.md). Without the compiled module, ``import safelane`` still gives the report.
"""
from pkgutil import extend_path

# In a build tree the compiled module is in <build>/python/safelane/, beside no copy of this
# package: PYTHONPATH=<source>/python:<build>/python, and the package spans both folders.
__path__ = extend_path(__path__, __name__)

try:
    from . import _core
except ImportError as _error:  # not built (SAFELANE_PYTHON off) or not on the path
    _core = None
    _core_error = ("the compiled module safelane._core is not built or not on the path (from a build tree: "
                   f"PYTHONPATH=<source>/python:<build>/python; docs/python.md): {_error}")
else:
    from ._core import (  # noqa: F401
        AgentSpec,
        Dataset,
        EgoSpec,
        InputError,
        InvalidParameter,
        Mpc,
        Predictor,
        Road,
        Scenario,
        Scene,
        load_dataset,
        load_predictor,
        register_variant,
        variant_names,
    )
    from .prediction import evaluate  # noqa: F401
    from .simulation import (  # noqa: F401
        MonteCarloResult,
        SimulationResult,
        benchmark_closed_loop,
        load_scenario,
        monte_carlo,
        simulate,
    )
    __version__ = _core.__version__
