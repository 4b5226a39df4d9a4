"""Two deliberately simple analyzers: random search and a nominal frequency sweep.

Both give lower bounds only (a value some parameter point reaches), never
upper bounds: they show the contract, not a method worth publishing.
"""

from __future__ import annotations

import time

import numpy as np

from vvbench import Analyzer, Result, hookimpl

__version__ = "0.1.0"


def _frequencies(problem, n):
    """``n`` frequencies spanning the problem's band (none for an H2 requirement)."""
    if problem.norm != "hinf":
        return [None]
    lo, hi = problem.band
    return list(np.linspace(lo, hi, n))


def _best_point(problem, points, frequencies, deadline):
    """Largest value over ``points`` x ``frequencies`` before ``deadline``: (value, witness, count)."""
    best, witness, count = -np.inf, None, 0
    for values in points:
        for w in frequencies:
            if time.monotonic() > deadline:
                return best, witness, count
            v = problem.value(values, frequency=w)
            count += 1
            if v > best:
                best, witness = v, {"parameters": dict(values), "frequency": w}
    return best, witness, count


class NominalSweep(Analyzer):
    """The nominal parameters, on a frequency grid of the band."""

    name = "example-nominal"
    description = "nominal parameters on a frequency grid (lower bound)"

    def supports(self, problem):
        return not problem.is_family

    def run(self, problem, budget):
        n = min(budget.max_evaluations or 200, 200)
        nominal = {p.name: p.nominal for p in problem.parameters}
        value, witness, count = _best_point(problem, [nominal], _frequencies(problem, n),
                                            time.monotonic() + 0.5 * budget.time_limit_s)
        return Result(lower_bound=value, witness=witness, evaluations=count)


class RandomSearch(Analyzer):
    """Points drawn uniformly from the box, each on a coarse frequency grid; on a
    grid problem, the same for every member (a per-member lower bound)."""

    name = "example-random"
    description = "uniform random points of the box (lower bound, per member on grids)"

    def run(self, problem, budget):
        rng = np.random.default_rng(budget.seed)
        deadline = time.monotonic() + 0.5 * budget.time_limit_s
        n_points = 8 if budget.max_evaluations is None else max(1, budget.max_evaluations // 16)
        if problem.is_family:
            members, total = {}, 0
            # Spread the time over the members so a large grid still ends in time.
            for k, member in enumerate(problem.members):
                share = time.monotonic() + (deadline - time.monotonic()) / (len(problem.members) - k)
                value, witness, count = self._search(member, rng, n_points, share)
                total += count
                if witness is not None:
                    members[member.id] = Result(lower_bound=value, witness=witness, evaluations=count)
            return Result(members=members, evaluations=total)
        value, witness, count = self._search(problem, rng, n_points, deadline)
        return Result(lower_bound=value, witness=witness, evaluations=count)

    @staticmethod
    def _search(problem, rng, n_points, deadline):
        points = [{p.name: float(rng.uniform(p.low, p.high)) for p in problem.parameters}
                  for _ in range(n_points)]
        return _best_point(problem, points, _frequencies(problem, 16), deadline)


@hookimpl
def vvbench_analyzers():
    return [NominalSweep, RandomSearch]
