"""vvbench: a benchmark harness for V&V algorithms of robust control.

The top level holds the benchmark (:func:`problem`), the analyzer contract
(:class:`Analyzer`, :class:`Budget`, :class:`Result`) and campaigns
(:func:`run`).  The kernels an analyzer is written with are public in the
subpackages: :mod:`vvbench.analysis` (the toolkit), :mod:`vvbench.mu`,
:mod:`vvbench.numerics`, :mod:`vvbench.lft` and :mod:`vvbench.certificates`.

>>> import vvbench
>>> p = vvbench.problem("req2")
>>> p.bound, p.norm, p.band
(1.5, 'hinf', (0.0, 12.0))
"""

__version__ = "0.1.0"

from .benchmark import PAPER_PROBLEMS, PROBABILISTIC_PROBLEMS, Problem, problem, problem_ids
from .lft import LFR, Parameter

# --- harness API: the plugin contract, campaigns and stored results ---
from vvbench.hookspecs import hookimpl  # noqa: E402
from vvbench.harness import (  # noqa: E402
    Analyzer,
    Budget,
    ProbabilityBounds,
    Result,
    check_analyzer,
    load_results,
    run,
)

__all__ = [
    "LFR", "PAPER_PROBLEMS", "PROBABILISTIC_PROBLEMS", "Analyzer", "Budget", "Parameter", "ProbabilityBounds",
    "Problem", "Result", "check_analyzer", "hookimpl", "load_results", "problem", "problem_ids", "run",
]
