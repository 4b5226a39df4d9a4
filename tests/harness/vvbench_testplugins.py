"""Analyzers of the harness tests: two honest ones and one per kind of fault.

A plugin module like any other (``@hookimpl vvbench_analyzers``); the tests
hand it to :func:`vvbench.harness.load_registry` or name it in
``VVBENCH_PLUGINS`` for the command line.
"""

from __future__ import annotations

import ctypes
import math
import os
import time

import numpy as np

from vvbench import Analyzer, Result, hookimpl


def sample(problem, rng, n):
    """Best of ``n`` random points of the box and band: (value, witness)."""
    best = (-math.inf, None)
    lo, hi = problem.band or (0.0, 0.0)
    for _ in range(n):
        x = {p.name: float(rng.uniform(p.low, p.high)) for p in problem.parameters}
        w = float(rng.uniform(lo, hi)) if problem.norm == "hinf" else None
        v = problem.value(x, frequency=w)
        if v > best[0]:
            best = (v, {"parameters": x, "frequency": w})
    return best


class Sampler(Analyzer):
    """Random points of the box.

    Parameters
    ----------
    points : int
        Points drawn when the budget sets no evaluation limit.
    """

    name = "test-sampler"
    description = "random points of the box; per member on a family"

    def __init__(self, points=50):
        self.points = points

    def run(self, problem, budget):
        rng = np.random.default_rng(budget.seed)
        n = budget.max_evaluations or self.points
        if problem.is_family:
            members = {}
            for m in problem.members:
                v, wit = sample(m, rng, n)
                members[m.id] = Result(lower_bound=v, witness=wit, evaluations=n)
            return Result(members=members, evaluations=n * len(members))
        v, wit = sample(problem, rng, n)
        return Result(lower_bound=v, witness=wit, evaluations=n)


class Bounder(Analyzer):
    """Upper bounds from the fake problem's known worst case, with a checkable certificate."""

    name = "test-bounder"

    def supports(self, problem):
        return hasattr(problem, "worst_case")

    def run(self, problem, budget):
        if problem.is_family:
            return Result(members={m.id: Result(upper_bound=m.worst_case() * 1.01,
                                                certificate={"kind": "test-exact"})
                                   for m in problem.members})
        return Result(upper_bound=problem.worst_case() * 1.01, certificate={"kind": "test-exact"})


class FalseLowerBound(Analyzer):
    name = "fault-false-lb"

    def run(self, problem, budget):
        v, wit = sample(problem, np.random.default_rng(0), 5)
        return Result(lower_bound=v * 1.1, witness=wit)


class Raises(Analyzer):
    name = "fault-raise"

    def run(self, problem, budget):
        raise RuntimeError("this analyzer always fails")


class Hangs(Analyzer):
    name = "fault-hang"

    def run(self, problem, budget):
        while True:
            time.sleep(1)


class Garbage(Analyzer):
    name = "fault-garbage"

    def run(self, problem, budget):
        return {"lower_bound": "lots"}


class Exits(Analyzer):
    name = "fault-exit"

    def run(self, problem, budget):
        os._exit(3)


class Segfaults(Analyzer):
    name = "fault-segfault"

    def run(self, problem, budget):
        ctypes.string_at(0)


class Slow(Analyzer):
    """Takes a while and logs every run it starts, for the interrupt/resume test."""

    name = "test-slow"

    def run(self, problem, budget):
        with open(os.environ["VVBENCH_TEST_LOG"], "a") as fh:
            fh.write(f"{problem.id} {budget.seed}\n")
        time.sleep(float(os.environ.get("VVBENCH_TEST_SLEEP", "0.3")))
        v, wit = sample(problem, np.random.default_rng(budget.seed), 5)
        return Result(lower_bound=v, witness=wit, evaluations=5)


FAULTS = [FalseLowerBound, Raises, Hangs, Garbage, Exits, Segfaults]


@hookimpl
def vvbench_analyzers():
    return [Sampler, Bounder, Slow, *FAULTS]


@hookimpl
def vvbench_check_certificate(problem, result):
    if not isinstance(result.certificate, dict) or result.certificate.get("kind") != "test-exact":
        return None
    exact = problem.worst_case()
    return (result.upper_bound >= exact, f"exact worst case {exact:.6g}")
