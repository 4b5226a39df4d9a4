"""vvbench: a benchmark harness for V&V algorithms of robust control.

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
