"""``vertex``: the classical vertex enumeration, a baseline.

The exact norm (:class:`vvbench.analysis.Evaluator`) at every corner of the
box of the parameters other than the angles (``2^7 = 128`` on the benchmark),
times the values of the angle of the problem: its fixed value on a grid
member, each member's on a family, and on a full problem (the angle free) a
grid every :data:`THETA_STEP_DEG` degrees (-175 to 180, the ``grid72``
values; :func:`vvbench.analysis.vertex_points`).  The worst vertex is a
verified lower bound with its witness; nothing says the worst case is at a
vertex (it need not be, Req2's is close to one: docs/benchmark.md, section 8).  When the
budget ends the best vertex so far is returned, with the count of vertices
reached.
"""

from __future__ import annotations

import numpy as np

from vvbench import Analyzer, Result, hookimpl
from vvbench.analysis import Best, Clock, Evaluator, family_result, vertex_points

THETA_STEP_DEG = 5
CHUNK = 128  # vertices per evaluation batch


def vertices(problem) -> np.ndarray:
    """Normalized vertices ``(V, k)``: the corners of the box x the angle grid (every 5 deg)."""
    return vertex_points(problem, angles=360 // THETA_STEP_DEG)


class _Enumeration:
    """The vertices of one problem, evaluated a chunk at a time."""

    def __init__(self, problem):
        self.problem = problem
        self.points = vertices(problem)
        self.evaluate = Evaluator(problem)
        self.best = Best()
        self.done = self.unstable = 0

    def step(self, m: int):
        d = self.points[self.done:self.done + m]
        vals, freqs = self.evaluate(d)
        self.done += len(d)
        self.unstable += int(np.sum(~np.isfinite(vals)))
        self.best.update(d, vals, freqs)

    @property
    def finished(self) -> bool:
        return self.done >= len(self.points)

    def result(self, extra=()) -> Result:
        msg = f"{self.done} of {len(self.points)} vertices; {self.unstable} unstable (value inf)"
        return self.best.result(self.problem, evaluations=self.done, messages=[msg, *extra])


class Vertex(Analyzer):
    """Vertex enumeration (x a theta grid when theta is free): worst vertex as lower bound."""

    name = "vertex"
    description = (f"vertex enumeration: exact norm at the 2^k corners of the box x theta "
                   f"(every {THETA_STEP_DEG} deg when free); worst vertex as lower bound")

    def supports(self, problem) -> bool:
        return problem.norm in ("hinf", "h2")

    def run(self, problem, budget) -> Result:
        clock = Clock(budget)
        targets = list(problem.members) if problem.is_family else [problem]
        spent = 0
        runs = []
        for t in targets:
            e = _Enumeration(t)
            runs.append(e)
            while not e.finished:
                m = int(min(CHUNK, clock.left(spent)))
                if m < 1:
                    break
                e.step(m)
                spent += m
            if not e.finished:
                break
        rate = clock.rate(spent, "vertices")
        if not problem.is_family:
            return runs[0].result([rate])
        reached = [e for e in runs if e.done]
        complete = sum(e.finished for e in reached)
        msgs = [f"{complete} of {len(targets)} members complete, {len(reached)} reached", rate]
        return family_result(problem, {e.problem.id: e.result() for e in reached}, msgs)


@hookimpl
def vvbench_analyzers():
    return [Vertex]

