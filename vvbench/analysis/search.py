"""Worst-case search by multi-start local optimization over the box and the frequency.

What MATLAB's ``wcgain`` does for its lower bound (Balas et al., *Robust
Control Toolbox User's Guide*, 2021; Packard, Balas et al., "A collection of
robust control problems leading to LMIs" for the power-iteration variant),
here as a direct search of the worst-case gain

    max over delta in [-1, 1]^k of  f(delta) = max over w in band of sigma_max(H(jw, delta))

(or the H2 norm for an H2 requirement):

1. screening of the corners of the box times a grid of the angle parameters
   (:func:`vvbench.analysis.vertex_points`) and of random points, by a
   coarse batched frequency sweep;
2. exact evaluation of the best candidates (Bruinsma-Steinbuch band norm,
   :class:`vvbench.analysis.Evaluator`);
3. L-BFGS-B from the best distinct candidates (Byrd, Lu, Nocedal and Zhu,
   SIAM J. Sci. Comput. 16(5), 1995), with the gradient of ``f`` from the
   LFT at the peak frequency (envelope theorem; :func:`vvbench.lft.gain_gradient`),
   central differences for the H2 norm.

Every value returned is the exact norm at its witness, which the harness
re-evaluates.  The mu analyzers start from this lower bound.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..harness.result import Result
from ..lft import gain_gradient
from ..numerics import freqresp_batch, h2_norm, is_stable
from .evaluation import Evaluator
from .grids import vertex_points
from ..harness.checks import check_count
from .workers import run_in_workers

H2_STEP = 1e-6  # central-difference step of the H2 gradient, in normalized units
SCREEN_CHUNK = 256  # points per batched screening sweep


@dataclass(frozen=True)
class _Settings:
    angles: int
    random_points: int
    local_starts: int
    screen_frequencies: int
    family_screen_points: int


class _Objective:
    """The exact worst-case value at normalized points, with counting and a gradient."""

    def __init__(self, problem, screen_frequencies: int):
        self.p = problem
        self.L = problem.lft
        self._exact = Evaluator(problem)
        self.screen_frequencies = screen_frequencies
        self.evaluations = 0
        self.best = (-math.inf, None, None)  # value, deltas, frequency

    def exact(self, d):
        """(value, frequency) at one normalized point; ``inf`` if unstable."""
        vals, ws = self._exact(np.asarray(d, dtype=float)[None])
        self.evaluations += 1
        val, w = float(vals[0]), (float(ws[0]) if np.isfinite(ws[0]) else None)
        if val > self.best[0] and math.isfinite(val):
            self.best = (float(val), np.array(d, dtype=float), w)
        return float(val), w

    def value_and_grad(self, d):
        """Negated value and gradient, for a minimizer."""
        d = np.clip(d, -1.0, 1.0)
        val, w = self.exact(d)
        if not math.isfinite(val):
            return 1e6, np.zeros_like(d)
        if self.p.norm == "h2":
            g = np.zeros_like(d)
            for i in range(len(d)):
                e = np.zeros_like(d)
                e[i] = H2_STEP
                g[i] = (self.exact(np.clip(d + e, -1, 1))[0] - self.exact(np.clip(d - e, -1, 1))[0]) / (2 * H2_STEP)
            return -val, -g
        gg = gain_gradient(self.L, d, w)
        return -val, -gg.d_delta

    def screen(self, D, deadline: float = math.inf):
        """Approximate values at many points (coarse sweep / exact H2), for ranking only.

        Points not reached before ``deadline`` keep ``-inf``; the first chunk
        is screened whatever the time, so that a search has a start.
        """
        out = np.full(len(D), -np.inf)
        lo, hi = self.p.band or (0.0, 0.0)
        w = np.linspace(lo, hi, self.screen_frequencies)
        for s in range(0, len(D), SCREEN_CHUNK):
            if s and time.monotonic() > deadline:
                break
            A, B, C, Dm = self.L.statespace_batch(D[s : s + SCREEN_CHUNK])
            self.evaluations += len(A)
            stable = np.atleast_1d(is_stable(A))
            idx = np.flatnonzero(stable)
            if self.p.norm == "h2":
                for k in idx:
                    out[s + k] = h2_norm(A[k], B[k], C[k], Dm[k])
                continue
            if idx.size:
                H = freqresp_batch(A[idx], B[idx], C[idx], Dm[idx], w, method="eig", max_cond=1e8)
                out[s + idx] = np.linalg.svd(H, compute_uv=False)[..., 0].max(axis=1)
        return out


def _candidates(problem, rng, cfg: _Settings) -> np.ndarray:
    """Corners x the angle grid, then uniform random points, normalized."""
    vert = vertex_points(problem, angles=cfg.angles)
    rand = rng.uniform(-1, 1, (cfg.random_points, vert.shape[1]))
    return np.vstack([vert, rand])


def _coarse_to_fine(n: int) -> list[int]:
    """Indices 0..n-1 in van der Corput order, so that a screening cut short covers the whole grid."""
    def vdc(k):
        x, b = 0.0, 0.5
        while k:
            x += b * (k & 1)
            k >>= 1
            b /= 2
        return x

    return sorted(range(n), key=vdc)


def _cap(D, max_evaluations):
    """At most half the evaluation budget goes to the screening (vertices first)."""
    if max_evaluations is None:
        return D
    return D[: max(1, max_evaluations // 2)]


def _local(obj: _Objective, starts, deadline: float, max_evals: int | None):
    for d0 in starts:
        if time.monotonic() > deadline or (max_evals and obj.evaluations >= max_evals):
            break
        remaining = None if not max_evals else max(1, max_evals - obj.evaluations)

        def stop_at_deadline(intermediate_result):
            # SciPy >= 1.11 ends the minimization cleanly on StopIteration
            if time.monotonic() > deadline:
                raise StopIteration

        minimize(
            obj.value_and_grad,
            d0,
            jac=True,
            method="L-BFGS-B",
            bounds=[(-1.0, 1.0)] * len(d0),
            options={"maxiter": 60, "maxfun": remaining or 15000, "ftol": 1e-12, "gtol": 1e-10},
            callback=stop_at_deadline,
        )


def _distinct_best(D, vals, m, min_dist=0.25):
    """The ``m`` best finite points at least ``min_dist`` apart (max norm), best first."""
    order = np.argsort(-vals)
    picked = []
    for i in order:
        if not np.isfinite(vals[i]):
            continue
        if all(np.abs(D[i] - D[j]).max() > min_dist for j in picked):
            picked.append(i)
        if len(picked) == m:
            break
    return [D[i] for i in picked]


def _witness(problem, obj: _Objective) -> tuple[float, dict]:
    val, d, w = obj.best
    params = problem.denormalize(d)[0]
    return val, {"parameters": {**params, **problem.fixed}, "frequency": w}


def _screen_members(objs, D, members, until):
    """Screening values of ``members`` (indices into ``objs``), in order, until ``until``."""
    out = {}
    for i in members:
        if time.monotonic() > until:
            break
        out[i] = objs[i].screen(D, until).tolist()
    return out


def _screen_points(obj, D, j, k, until):
    """Screening values of the points ``D[j::k]``: share ``j`` of ``k``."""
    return {j: obj.screen(D[j::k], until).tolist()}


def _search_members(objs, members, starts, deadline, left):
    """Local searches of ``members`` from their ``starts``, each with ``left`` more evaluations."""
    for i in members:
        if time.monotonic() > deadline or left == 0:
            break
        o = objs[i]
        _local(o, starts[i], deadline, None if left is None else o.evaluations + left)
    return {}


def _in_workers(fn, objs, tasks, deadline):
    """``fn(*task)`` for each task in :func:`vvbench.analysis.run_in_workers`, merged.

    Each task's ``fn`` returns a dict; what it changed in ``objs`` (their
    best points and evaluation counts) is carried back from the forked
    workers with it.  A worker that failed costs only its members' results.
    """
    def job(*task):
        before = [o.evaluations for o in objs]
        answer = fn(*task)
        changed = {i: [o.evaluations - n, o.best[0], None if o.best[1] is None else o.best[1].tolist(), o.best[2]]
                   for i, (o, n) in enumerate(zip(objs, before)) if o.evaluations != n}
        return {"answer": {str(i): v for i, v in answer.items()}, "objs": changed}

    if len(tasks) == 1:
        return fn(*tasks[0])
    out = {}
    outcomes = run_in_workers(job, tasks, max(1.0, deadline - time.monotonic()) + 30)
    for k, outcome in enumerate(outcomes):
        if outcome.kind != "ok":
            continue
        out.update({int(i): v for i, v in outcome.value["answer"].items()})
        if k == 0:  # the first task ran here: the objectives are up to date
            continue
        for i, (n, val, d, w) in outcome.value["objs"].items():
            o = objs[int(i)]
            o.evaluations += n
            if d is not None and val > o.best[0]:
                o.best = (val, np.array(d, float), w)
    return out


def worst_case_search(problem, budget, *, angles: int = 36, random_points: int = 256,
                      local_starts: int = 8, screen_frequencies: int = 240,
                      family_screen_points: int = 15_000) -> Result:
    """A verified lower bound of a problem's worst case, with its witness (module docstring).

    Parameters
    ----------
    problem : vvbench.Problem
        An ``"hinf"`` or ``"h2"`` requirement, or a family of them (a grid of
        an angle): every member is screened with the same candidates, then
        the most critical members are searched.
    budget : vvbench.Budget
        85 % of ``time_limit_s`` is used; at most half of ``max_evaluations``
        goes to the screening.  ``seed`` draws the random points.
    angles : int
        Values per angle parameter in the screening (36: every 10 degrees on
        a full turn).
    random_points : int
        Uniform random points screened after the corners.
    local_starts : int
        L-BFGS-B starts (on a family: members searched, half as many starts each).
    screen_frequencies : int
        Uniform frequencies of the coarse screening sweep of the band.
    family_screen_points : int
        Screening points over all members of a family (corners first).

    Returns
    -------
    vvbench.Result
        ``lower_bound`` and ``witness`` (the message ``"no stable point
        found"`` and no bound if every point was unstable); on a family the
        per-member results in ``members`` and the best member's id in the
        witness.
    """
    cfg = _Settings(check_count("angles", angles, 1), check_count("random_points", random_points, 0),
                    check_count("local_starts", local_starts, 1),
                    check_count("screen_frequencies", screen_frequencies, 2),
                    check_count("family_screen_points", family_screen_points, 1))
    if problem.norm not in ("hinf", "h2"):
        raise ValueError(f"worst_case_search: needs an 'hinf' or 'h2' requirement, got norm {problem.norm!r}")
    deadline = time.monotonic() + 0.85 * budget.time_limit_s
    rng = np.random.default_rng(budget.seed)
    if problem.is_family:
        return _search_family(problem, budget, rng, deadline, cfg)
    obj = _Objective(problem, cfg.screen_frequencies)
    D = _cap(_candidates(problem, rng, cfg), budget.max_evaluations)
    k = max(1, budget.workers)
    # interleaved shares of the candidates (corners first in each), one per worker
    parts = _in_workers(_screen_points, [obj], [(obj, D, j, k, deadline) for j in range(k)], deadline)
    vals = np.full(len(D), -np.inf)
    for j, v in parts.items():
        vals[j::k] = v
    starts = _distinct_best(D, vals, cfg.local_starts)
    msgs = []
    if obj.evaluations < len(D):  # each screened point counts one evaluation
        msgs.append(f"screened {obj.evaluations} of {len(D)} candidate points: time ran out")
    left = None if budget.max_evaluations is None else max(0, budget.max_evaluations - obj.evaluations) // k
    _in_workers(_search_members, [obj], [([obj], [0], {0: starts[j::k]}, deadline, left) for j in range(k)],
                deadline)
    if obj.best[1] is None and starts:
        # no search ran (the screening took all the time): the best screened point's exact value is
        # still a lower bound (as on a family, each member's best candidate); a search that ran
        # evaluated it first, as its start
        obj.exact(starts[0])
    if obj.best[1] is None:
        return Result(evaluations=obj.evaluations, messages=msgs + ["no stable point found"])
    val, wit = _witness(problem, obj)
    return Result(lower_bound=val, witness=wit, evaluations=obj.evaluations, messages=msgs)


def _search_family(problem, budget, rng, deadline, cfg: _Settings) -> Result:
    """Screen every member with the same candidates, then search the most critical members."""
    members = problem.members
    objs = [_Objective(m, cfg.screen_frequencies) for m in members]
    cap = None if budget.max_evaluations is None else max(1, budget.max_evaluations // (2 * len(members)))
    D = _cap(_candidates(members[0], rng, cfg), cap)
    if len(members) * len(D) > cfg.family_screen_points:
        D = D[: max(1, cfg.family_screen_points // len(members))]  # vertices first
    t0 = time.monotonic()
    screen_until = t0 + 0.6 * (deadline - t0)  # leave time for the exact values and the local searches
    k = max(1, min(budget.workers, len(members)))
    # each worker a coarse-to-fine share of the grid, so that a screening cut short still covers it
    order = _coarse_to_fine(len(members))
    screened = _in_workers(_screen_members, objs, [(objs, D, order[j::k], screen_until) for j in range(k)],
                           screen_until)
    screened = {i: np.asarray(v, float) for i, v in screened.items()}
    # exact value of every screened member at its best candidate: a lower bound per member
    for i, v in screened.items():
        objs[i].exact(D[int(np.argmax(v))])
    order = sorted(screened, key=lambda i: -objs[i].best[0])[:cfg.local_starts]
    per_member = max(1, cfg.local_starts // 2)
    # the evaluations left for the local searches, shared evenly by the members searched
    left = None
    if budget.max_evaluations is not None:
        left = max(0, budget.max_evaluations - sum(o.evaluations for o in objs)) // max(1, len(order))
    starts = {i: _distinct_best(D, screened[i], per_member) for i in order}
    _in_workers(_search_members, objs, [(objs, order[j::k], starts, deadline, left) for j in range(k)], deadline)
    results = {}
    for m, o in zip(members, objs):
        if o.best[1] is None:
            continue
        val, wit = _witness(m, o)
        results[m.id] = Result(lower_bound=val, witness=wit, evaluations=o.evaluations)
    total = sum(o.evaluations for o in objs)
    if not results:
        return Result(evaluations=total, messages=["no stable point found"])
    best_id = max(results, key=lambda k: results[k].lower_bound)
    best = results[best_id]
    wit = dict(best.witness, member=best_id)
    msgs = [f"screened {len(screened)} of {len(members)} members ({len(D)} points each); "
            f"searched {min(cfg.local_starts, len(screened))}"]
    return Result(lower_bound=best.lower_bound, witness=wit, evaluations=total, members=results, messages=msgs)
