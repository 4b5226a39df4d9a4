"""``wcsearch``: worst-case search by multi-start local optimization over the box and frequency.

The search itself is :func:`vvbench.analysis.worst_case_search`: screening
of the corners of the box (times a grid of the angle parameters) and of
random points, exact band norms of the best candidates, then L-BFGS-B (Byrd,
Lu, Nocedal and Zhu, SIAM J. Sci. Comput. 16(5), 1995) with analytic LFT
gradients at the peak frequency, as MATLAB's ``wcgain`` does for its lower
bound.  Every value returned is the exact norm at its witness, which the
harness re-evaluates.
"""

from __future__ import annotations

from vvbench import Analyzer, Result, hookimpl
from vvbench.analysis import worst_case_search


class WorstCaseSearch(Analyzer):
    """Multi-start local search of the worst case (a verified lower bound)."""

    name = "wcsearch"
    description = (
        "worst-case search: vertex and random screening, then L-BFGS-B over the box with "
        "analytic LFT gradients at the peak frequency (lower bound with witness)"
    )

    def supports(self, problem) -> bool:
        return problem.norm in ("hinf", "h2")

    def run(self, problem, budget) -> Result:
        return worst_case_search(problem, budget)


@hookimpl
def vvbench_analyzers():
    return [WorstCaseSearch]
