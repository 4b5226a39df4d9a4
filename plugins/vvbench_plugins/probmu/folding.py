"""Folding a parameter on its declared period: one period is analysed, each box stands for its images."""

from __future__ import annotations

import itertools
import math

import numpy as np

from vvbench.numerics import freqresp_batch


class Folding:
    """The parameters a run folds, and the images and probabilities of a box.

    A parameter is folded when it declares a ``period``
    (:class:`vvbench.Parameter`), its range is a whole number ``k >= 2`` of
    periods, and the frequency responses at ``points`` random points of the
    first period equal those ``m`` periods on (``m < k``) to ``tol``
    (relative) at frequencies in and around the band: the declaration is the
    model's (the benchmark's theta: docs/benchmark.md, section 2), the check
    guards against a wrong one.

    Parameters
    ----------
    problem : vvbench.Problem
    dist : vvbench.lft.Distribution
        The distribution of the box probabilities.
    enabled : bool
        False: nothing is folded (every box is its own only image).
    normalize : callable
        Physical points (rows) to the LFR's normalized ones.
    """

    def __init__(self, problem, dist, enabled: bool, normalize, points: int = 8, tol: float = 1e-9):
        self.problem, self.dist, self.normalize = problem, dist, normalize
        self.params = tuple(problem.parameters)
        self.names = tuple(p.name for p in self.params)
        self.full = np.array([[p.low, p.high] for p in self.params], float).reshape(-1, 2)
        #: ``{column: (period, images)}``
        self.periods: dict[int, tuple[float, int]] = {}
        self.messages: list[str] = []
        if enabled:
            self.periods, self.messages = self._check(points, tol)

    def _check(self, points, tol):
        out, msgs = {}, []
        rng = np.random.default_rng(12345)
        lfr = self.problem.lft
        lo_b, hi_b = self.problem.band
        ws = np.array([0.1, 1.0, 10.0, 100.0, lo_b, 0.5 * (lo_b + hi_b), hi_b], float)
        ws = np.unique(ws[np.isfinite(ws) & (ws > 0)])
        for j, p in enumerate(self.params):
            if not p.period:
                continue
            width = p.high - p.low
            k = int(round(width / p.period))
            if k == 1 and abs(p.period - width) <= 1e-9 * width:
                continue  # one period already (a folded problem): nothing to fold
            if k < 2 or abs(k * p.period - width) > 1e-9 * width:
                msgs.append(f"{p.name} not folded: its range [{p.low:.6g}, {p.high:.6g}] is not a whole "
                            f"number of periods {p.period:.6g}")
                continue
            X = self.full[:, 0] + rng.random((points, len(self.params))) * (self.full[:, 1] - self.full[:, 0])
            X[:, j] = p.low + rng.random(points) * p.period
            F0 = freqresp_batch(*lfr.statespace_batch(self.normalize(X)), ws)
            err = 0.0
            for m in range(1, k):
                Xm = X.copy()
                Xm[:, j] = np.minimum(Xm[:, j] + m * p.period, p.high)
                Fm = freqresp_batch(*lfr.statespace_batch(self.normalize(Xm)), ws)
                err = max(err, float(np.abs(Fm - F0).max() / max(np.abs(F0).max(), 1e-300)))
            if err <= tol:
                out[j] = (float(p.period), k)
                msgs.append(f"{p.name} folded on its period {p.period:.6g} ({k} images; checked at {points} "
                            f"points: relative difference {err:.1e})")
            else:
                msgs.append(f"{p.name} not folded: the system at {p.name} and {p.name} + {p.period:.6g} differs "
                            f"(relative difference {err:.2e} > {tol:g}): its period is not confirmed")
        return out, msgs

    def images(self, lo, hi) -> list[tuple[np.ndarray, np.ndarray, float]]:
        """``[(lo, hi, probability)]``: the box and its images under the folded periods."""
        shifts = [[(j, m * period) for m in range(k)] for j, (period, k) in self.periods.items()]
        out = []
        for combo in itertools.product(*shifts):
            a, b = np.array(lo, float), np.array(hi, float)
            for j, d in combo:
                a[j] += d
                b[j] += d
            b = np.minimum(b, self.full[:, 1])  # the last image ends at the range's end, exactly
            prob = self.dist.box_probability({n: (x, y) for n, x, y in zip(self.names, a, b)}) \
                if self.params else 1.0
            out.append((a, b, prob))
        return out

    def probability(self, lo, hi) -> float:
        """The probability of the box and its images."""
        return math.fsum(p for _, _, p in self.images(lo, hi))

    def first_period(self) -> tuple[np.ndarray, np.ndarray]:
        """The box the branch and bound runs on: the full box, folded parameters on their first period."""
        lo, hi = self.full[:, 0].copy(), self.full[:, 1].copy()
        for j, (period, _) in self.periods.items():
            hi[j] = lo[j] + period
        return lo, hi
