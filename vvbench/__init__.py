"""vvbench: a benchmark harness for V&V algorithms of robust control."""

__version__ = "0.1.0"

# --- harness API (issue 3): the plugin contract, campaigns and stored results ---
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
