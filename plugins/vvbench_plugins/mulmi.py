"""``mu-lmi``: certified upper bound of the worst-case gain on the full uncertainty set.

All eight parameters uncertain, the angle included (``sigma4 = tan(theta/4)``,
16 repetitions in the minimal realization, 34 in all): D-G scalings with
full ``D`` and ``G`` blocks for the repeated real scalars
(:class:`vvbench.mu.DGProblem`), covering the band without gaps
(:mod:`vvbench_plugins._mu_sweep`).  Lower bound: the worst-case search of
:mod:`vvbench_plugins.wcsearch`, raised by the mu lower bound where the D-G
bound exceeds it.  This is the problem on which the paper's tools gave
1.2092 for Req1 (SMAC) and nothing for Req2.
"""

from __future__ import annotations

import time

from vvbench import Analyzer, Budget, Result, hookimpl

from ._mu_sweep import DEFAULT_TOL, certify
from .wcsearch import WorstCaseSearch

#: Share of the time budget given to the worst-case search before the certificates.
SEARCH_SHARE = 0.3


class MuLMI(Analyzer):
    """D-G (LMI) upper bound on the full set, with a verified lower bound."""

    name = "mu-lmi"
    description = ("D-G scalings (full D, G on repeated reals, theta included) covering the band "
                   "without gaps: certified upper bound on the full set, worst-case search lower bound")
    tol = DEFAULT_TOL

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and not problem.is_family

    def run(self, problem, budget) -> Result:
        deadline = time.monotonic() + 0.85 * budget.time_limit_s
        search = WorstCaseSearch().run(problem, Budget(time_limit_s=SEARCH_SHARE * budget.time_limit_s,
                                                       max_evaluations=budget.max_evaluations,
                                                       seed=budget.seed))
        res, cover = certify(problem, search, deadline, self.tol, seed=budget.seed)
        res.messages = search.messages + res.messages + [
            f"{len(cover.intervals)} intervals, {cover.solves} D-G solves, {cover.reused} reused scalings"]
        return res


@hookimpl
def vvbench_analyzers():
    return [MuLMI]
