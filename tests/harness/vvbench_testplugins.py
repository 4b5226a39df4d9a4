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


class Claims(Analyzer):
    """An upper bound just above the exact worst case, with no certificate: true, but unproved."""

    name = "test-claims"

    def supports(self, problem):
        return hasattr(problem, "worst_case") and not problem.is_family

    def run(self, problem, budget):
        return Result(upper_bound=problem.worst_case() * 1.00007)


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


class LeavesAGrandchild(Analyzer):
    """Answers at once, but leaves a process behind that holds the answer's pipe and sleeps
    (a solver's server, a pool not closed); its pid goes to ``$VVBENCH_TEST_LOG`` if set."""

    name = "fault-grandchild"

    def run(self, problem, budget):
        pid = os.fork()
        if pid == 0:
            try:
                time.sleep(600)
            finally:
                os._exit(0)
        if os.environ.get("VVBENCH_TEST_LOG"):
            with open(os.environ["VVBENCH_TEST_LOG"], "a") as fh:
                fh.write(f"grandchild {pid}\n")
        v, wit = sample(problem, np.random.default_rng(0), 5)
        return Result(lower_bound=v, witness=wit, evaluations=5)


class MemoryHog(Analyzer):
    """Allocates 4 GB and touches it."""

    name = "fault-memory"

    def run(self, problem, budget):
        x = np.ones(2**29)
        return Result(lower_bound=float(x.sum()))


class Floods(Analyzer):
    """An honest result with 10 000 messages (about 1 MB)."""

    name = "fault-flood"

    def run(self, problem, budget):
        v, wit = sample(problem, np.random.default_rng(0), 5)
        return Result(lower_bound=v, witness=wit, messages=[f"message {i}: " + "x" * 90 for i in range(10_000)])


class IgnoresSigterm(Analyzer):
    """Hangs with SIGTERM ignored: only a SIGKILL ends it."""

    name = "fault-sigterm"

    def run(self, problem, budget):
        import signal

        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        while True:
            time.sleep(1)


class NaNBound(Analyzer):
    name = "fault-nan"

    def run(self, problem, budget):
        return Result(lower_bound=float("nan"))


class WitnessOutside(Analyzer):
    """A witness with every parameter past the top of its range."""

    name = "fault-outside"

    def run(self, problem, budget):
        x = {p.name: p.high + abs(p.high - p.low) for p in problem.parameters}
        lo, hi = problem.band or (0.0, 0.0)
        return Result(lower_bound=2.0, witness={"parameters": x, "frequency": 0.5 * (lo + hi)})


class BelowWorstCase(Analyzer):
    """An upper bound below the worst case, with no certificate."""

    name = "fault-low-ub"

    def run(self, problem, budget):
        return Result(upper_bound=1e-3)


class ForgedCertificate(Analyzer):
    """A D-G certificate that proves nothing (D = I, G = 0 at the value 1), for an upper bound
    (1.6) that may well be true: a checker must reject the proof, not the number."""

    name = "fault-forged"

    def run(self, problem, budget):
        blocks = [{"name": b.name, "kind": b.kind, "rows": b.rows, "cols": b.cols} for b in problem.lft.structure]
        eye = [{"re": np.eye(b.rows if b.kind != "full" else 1).tolist(),
                "im": np.zeros((b.rows if b.kind != "full" else 1,) * 2).tolist()} for b in problem.lft.structure]
        lo, hi = problem.band
        n_out, n_in = problem.lft.shape
        cert = {"kind": "dg-intervals", "version": 1, "value": 1.0, "band": [lo, hi], "n_out": n_out,
                "n_in": n_in, "structure": blocks,
                "intervals": [{"lo": lo, "hi": hi, "w0": lo, "value": 1.0, "scaling": [1.0] * len(blocks),
                               "D": eye, "G": [None] * len(blocks)}]}
        return Result(upper_bound=1.6, certificate=cert)


class Slow(Analyzer):
    """Takes a while and logs every run it starts, for the interrupt/resume test."""

    name = "test-slow"

    def run(self, problem, budget):
        with open(os.environ["VVBENCH_TEST_LOG"], "a") as fh:
            fh.write(f"{problem.id} {budget.seed}\n")
        time.sleep(float(os.environ.get("VVBENCH_TEST_SLEEP", "0.3")))
        v, wit = sample(problem, np.random.default_rng(budget.seed), 5)
        return Result(lower_bound=v, witness=wit, evaluations=5)


FAULTS = [FalseLowerBound, Raises, Hangs, Garbage, Exits, Segfaults, LeavesAGrandchild, MemoryHog, Floods,
          IgnoresSigterm, NaNBound, WitnessOutside, BelowWorstCase, ForgedCertificate]


@hookimpl
def vvbench_analyzers():
    return [Sampler, Bounder, Claims, Slow, *FAULTS]


@hookimpl
def vvbench_check_certificate(problem, result):
    if not isinstance(result.certificate, dict) or result.certificate.get("kind") != "test-exact":
        return None
    exact = problem.worst_case()
    return (result.upper_bound >= exact, f"exact worst case {exact:.6g}")
