"""A mu analyzer written as a stranger would: only vvbench's public API, nothing of the shipped plugins.

Its lower bound is the nominal point's exact band norm; its upper bound a
D-G cover of the whole band (:func:`vvbench.mu.cover_band`) at 2 % above it,
with the cover's ``"dg-intervals"`` certificate for the harness to check.
"""

from __future__ import annotations

import time

import vvbench
from vvbench import Analyzer, Result, hookimpl
from vvbench.mu import Sweeper, cover_band, cover_certificate


class BandCover(Analyzer):
    """Nominal lower bound, certified D-G band cover upper bound."""

    name = "thirdparty-band-cover"
    description = "nominal exact norm + a D-G cover of the band (third-party style, public API only)"

    def __init__(self, slack: float = 0.02):
        self.slack = slack

    def supports(self, problem) -> bool:
        return problem.norm == "hinf" and not problem.is_family and problem.id.startswith("req1/theta=")

    def run(self, problem, budget) -> Result:
        x = problem.nominal()
        lower, w = problem.hinfnorm(x)
        sweeper = Sweeper(problem.lft)
        deadline = time.monotonic() + 0.85 * budget.time_limit_s
        cover = cover_band(sweeper, problem.band, (1 + self.slack) * lower, deadline)
        out = Result(lower_bound=lower, witness={"parameters": {**x, **problem.fixed}, "frequency": w},
                     evaluations=1 + cover.solves + cover.reused, messages=[cover.message] if cover.message else [])
        if cover.complete:
            out.upper_bound = cover.value
            out.certificate = cover_certificate(cover, sweeper.structure, sweeper.n_out, sweeper.n_in)
        return out


@hookimpl
def vvbench_analyzers():
    return [BandCover]


assert vvbench.__version__  # the package under test, imported as a plugin author would
