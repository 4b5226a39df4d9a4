"""The harness: plugin registry, runner, verification, scoring, baselines and reports.

Layers look down only: the harness uses the benchmark's problems
(:func:`vvbench.problem`) and the plugins' analyzers; nothing below knows
about it.  Modules, one idea each:

``analyzer``      the :class:`Analyzer` contract and its :class:`Budget`
``result``        :class:`Result`, what a method can claim
``registry``      plugins through the ``vvbench`` entry-point group
``seeds``         seeds derived from names
``isolation``     a run in a forked process with a time limit
``verification``  lower bounds re-evaluated at their witnesses
``certificates``  upper-bound certificates, through a hook
``runner``        planning and executing runs, locally or on Dask
``campaign``      :func:`run`, a campaign end to end
``store``         rows on disk, :func:`load_results`
``scoring``       soundness and ranking
``baselines``     the paper's results and the best known worst cases
``leaderboard``   markdown, HTML and plots
``conformance``   :func:`check_analyzer` for plugin authors
"""

from vvbench.harness.analyzer import Analyzer, Budget
from vvbench.harness.campaign import run
from vvbench.harness.conformance import check_analyzer
from vvbench.harness.registry import load_registry
from vvbench.harness.result import MalformedResult, ProbabilityBounds, Result
from vvbench.harness.runner import CampaignError
from vvbench.harness.store import load_results

__all__ = ["Analyzer", "Budget", "CampaignError", "MalformedResult", "ProbabilityBounds", "Result",
           "check_analyzer", "load_registry", "load_results", "run"]
