"""Certified upper bounds of a problem's band gain, from a verified lower bound.

What the mu analyzers share around the cover kernel
(:func:`vvbench.mu.cover_band`): start from the worst-case search's
verified lower bound (:func:`search_first`), certify ``lower * (1 + tol)``
on the whole band with D-G intervals (:func:`certify`), and raise the lower
bound on the way wherever a D-G bound exceeds the target, by the mu lower
bound at that frequency re-evaluated exactly (:func:`local_witness`).  The
result is a :class:`vvbench.Result` whose upper bound carries its
``"dg-intervals"`` certificate, which the harness re-verifies.
"""

from __future__ import annotations

import math

import numpy as np

from vvbench.harness.analyzer import Budget
from vvbench.harness.result import Result
from vvbench.mu import Sweeper, cover_band, cover_certificate, worst_case_gain_lower_bound

from .evaluation import Clock
from ..harness.checks import check_number
from .search import worst_case_search

__all__ = ["DEFAULT_TOL", "certify", "local_witness", "search_first", "solves_left"]

#: Relative slack of the certified level over the lower bound.
DEFAULT_TOL = 1e-3


def local_witness(problem, lfr, w, M, seed=0):
    """A verified point from the mu lower bound at one frequency: ``(value, witness)`` or None.

    :func:`vvbench.mu.worst_case_gain_lower_bound` (power iteration of
    Packard, Fan & Doyle, CDC 1988, with vertex search) on ``M(jw)`` gives
    normalized values per block of ``lfr`` (which may be ``problem.lft``
    restricted to a sub-box); they are mapped to physical values and the
    value is recomputed exactly on ``problem`` (stability included).
    """
    n_out, n_in = lfr.shape
    lb = worst_case_gain_lower_bound(M, lfr.structure, n_out, n_in, n_random=2, max_vertices=6, iters=40, seed=seed)
    by = {p.name: p for p in lfr.parameters}
    params = {b.name: float(by[b.name].denormalize(float(np.real(v)))) for b, v in zip(lfr.structure, lb.values)}
    try:
        value = problem.value(params, frequency=w)
    except ValueError:
        return None
    if not math.isfinite(value):
        return None
    return value, {"parameters": {**params, **problem.fixed}, "frequency": float(w)}


def certify(problem, lower, deadline, tol=DEFAULT_TOL, dg=None, hints=(), lfr=None, seed=0, max_failures=None,
            max_solves=None):
    """Certified upper bound on ``problem``'s band, raising ``lower`` on the way.

    Parameters
    ----------
    problem : vvbench.Problem
        An H-infinity problem (a grid member, or the full set).
    lower : vvbench.Result
        A verified lower bound with its witness (may be empty).
    deadline : float
        ``time.monotonic()`` after which the cover stops, incomplete.
    tol : float
        Relative slack of the target over the lower bound.
    dg : vvbench.mu.DGProblem, optional
        A compiled D-G problem of the same structure to share.
    hints : iterable of vvbench.mu.Certificate
        Scalings to try before solving (a neighbour's or a parent box's).
    lfr : LFR, optional
        The LFR to cover (default ``problem.lft``; a sub-box of it in a branch and bound).
    seed : int
        Seed of the local lower-bound searches.
    max_failures, max_solves : int, optional
        Passed to :func:`vvbench.mu.cover_band` (``max_solves``: what is
        left of the run's ``max_evaluations``).

    Returns
    -------
    result : vvbench.Result
        Lower bound (the best of ``lower`` and the local searches) and, when
        the band is covered, the upper bound and its ``"dg-intervals"``
        certificate.
    cover : vvbench.mu.Cover
    """
    check_number("tol", tol, low=0.0, note=" (the slack of the certified level over the lower bound)")
    lfr = problem.lft if lfr is None else lfr
    best = {"value": lower.lower_bound if lower.lower_bound is not None else 0.0, "witness": lower.witness}
    if lower.lower_bound is None:  # at least the centre of the box, exactly
        centre = {p.name: p.mid if p.map == "affine" else p.denormalize(0.0) for p in lfr.parameters}
        value, w = problem.hinfnorm(centre)
        if math.isfinite(value):
            best = {"value": value, "witness": {"parameters": {**centre, **problem.fixed}, "frequency": float(w)}}

    def on_excess(w, M, value):
        found = local_witness(problem, lfr, w, M, seed)
        if found and found[0] > best["value"]:
            best["value"], best["witness"] = found
        return best["value"] * (1 + tol) if best["value"] > 0 else None

    target = best["value"] * (1 + tol) if best["value"] > 0 else 0.0
    sweeper = Sweeper(lfr, dg)
    cover = cover_band(sweeper, problem.band, target, deadline, hints, on_excess, max_failures, max_solves)
    msgs = [f"{problem.id}: {cover.message}"] if cover.message else []
    ub = cert = None
    if cover.complete:
        ub = cover.value
        cert = cover_certificate(cover, lfr.structure, *lfr.shape)
    res = Result(lower_bound=best["value"] if best["witness"] else None, witness=best["witness"],
                 upper_bound=ub, certificate=cert, evaluations=lower.evaluations + cover.solves + cover.reused,
                 messages=msgs)
    return res, cover


def search_first(problem, budget, share):
    """The worst-case search on ``share`` of the budget, and the run's deadline (:class:`Clock`'s).

    Every mu analyzer starts from its verified lower bound
    (:func:`vvbench.analysis.worst_case_search`): the target of the band
    covers, and the witness the harness re-evaluates.  ``share`` applies to
    the time and to ``max_evaluations`` alike; what the search leaves of the
    evaluations is the covers' (:func:`solves_left`).
    """
    deadline = Clock(budget).deadline
    cap = None if budget.max_evaluations is None else max(1, int(share * budget.max_evaluations))
    search = worst_case_search(problem, Budget(time_limit_s=share * budget.time_limit_s,
                                               max_evaluations=cap, seed=budget.seed, workers=budget.workers))
    return deadline, search


def solves_left(budget, spent: int) -> int | None:
    """D-G solves a run may still make under ``budget.max_evaluations`` (None: no cap).

    ``spent``: the evaluations so far (the search's, and each earlier cover's
    solves and reused certificates).  The cap is on solves, the costly part:
    a cover's reused certificates (an eigenvalue test and a pencil each) are
    counted in its evaluations but may take it past the cap.
    """
    if budget.max_evaluations is None:
        return None
    return max(0, budget.max_evaluations - int(spent))
