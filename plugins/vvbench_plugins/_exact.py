"""Exact norms at batches of parameter points, shared by ``montecarlo`` and ``vertex``.

The H-infinity norm on the band is Bruinsma and Steinbuch's algorithm
(Systems & Control Letters 14(4), 1990; :mod:`vvbench.numerics.hinf`) started
from a better lower bound than :func:`vvbench.numerics.hinf_norm_batch` finds alone
(its ``start_w``):

1. one eigendecomposition ``A = V diag(lambda) V^-1`` per point (it is also
   the stability test);
2. a cheap modal sweep ``(C V) diag(1 / (jw - lambda)) (V^-1 B) + D`` at the
   band edges, a 32-point uniform grid (for the broad peaks) and the
   frequencies ``|Im lambda|`` of the poles in the band (where the peaks of
   the modes damped at 0.005 sit), then refinement of every sampled local
   maximum within 1 % of the best by regula falsi on the analytic slope;
3. the best frequency is re-evaluated with the backward-stable solve of
   :mod:`vvbench.numerics` and handed to Bruinsma and Steinbuch's iteration,
   which certifies it (no crossing of ``(1 + 2 tol) peak`` in the band) or
   climbs from it to the true norm.

The start only saves iterations: correctness rests on step 3 alone, from any
lower bound.  On ``req2`` samples it leaves one Hamiltonian eigenvalue
problem (order 78) per point instead of four or five, about twice as fast as
``hinf_norm_batch`` (``benchmarks/bench_analyzers.py``); the results agree to
the tolerance (``tests/plugins/test_montecarlo.py``).  The H2 norm is the
Gramian one (:func:`vvbench.numerics.h2_norm`).  Unstable points get ``inf``.
"""

from __future__ import annotations

import math
import time

import numpy as np

from vvbench import Result
from vvbench.numerics import h2_norm, hinf_norm_batch
# The iteration itself, reused with our start (hinf_norm_batch has no start argument).

TOL = 1e-9  # the band norm lies in [peak, (1 + 2 TOL) peak]
GRID = 32  # uniform grid of the modal sweep
REFINE_WITHIN = 0.99  # refine sampled local maxima within this factor of the best


def _modal_sigma(CV, lam, ViB, D, w):
    """``sigma_max`` of the modal form at ``w[k]`` for system ``k`` of the (indexed) stacks."""
    H = np.einsum("kpi,ki,kim->kpm", CV, 1.0 / (1j * w[:, None] - lam), ViB) + D
    if H.shape[1] > H.shape[2]:
        H = np.swapaxes(H, 1, 2)
    s = np.sqrt(np.abs(np.linalg.eigvalsh(H @ np.swapaxes(H.conj(), 1, 2))[:, -1]))
    return np.where(np.isfinite(s), s, -np.inf)


def _modal_slope(CV, lam, ViB, D, w):
    """``sigma_max`` of the modal form and its derivative in ``w``, ``Re(u^H H'(jw) v)``.

    ``H'(jw) = (C V) diag(-j / (jw - lambda)^2) (V^-1 B)``; ``u``, ``v`` the top
    singular vectors (the derivative of a simple singular value).
    """
    r = 1.0 / (1j * w[:, None] - lam)
    H = np.einsum("kpi,ki,kim->kpm", CV, r, ViB) + D
    dH = np.einsum("kpi,ki,kim->kpm", CV, -1j * r * r, ViB)
    U, sv, Vh = np.linalg.svd(H)
    slope = np.einsum("kp,kpm,km->k", U[:, :, 0].conj(), dH, Vh[:, 0, :].conj()).real
    ok = np.isfinite(sv[:, 0]) & np.isfinite(slope)
    return np.where(ok, sv[:, 0], -np.inf), np.where(ok, slope, 0.0)


def _refine(stacks, a, b, best_x, best_f, xtol=1e-10, maxiter=40):
    """Local maxima of ``sigma_max`` on brackets ``[a, b]``: Illinois regula falsi on its slope.

    Where the slope is > 0 at ``a`` and < 0 at ``b`` the bracket holds a
    local maximum; the Illinois variant of regula falsi (Dowell and Jarratt,
    BIT 11(2), 1971) converges to it superlinearly.  Returns the best point
    and value seen per bracket (the sampled ``best_x, best_f`` otherwise).
    """
    (fa, ga), (fb, gb) = _modal_slope(*stacks, a), _modal_slope(*stacks, b)
    go = (ga > 0) & (gb < 0)
    side = np.zeros(a.shape, dtype=int)  # which end moved last: -1 a, +1 b
    for _ in range(maxiter):
        if not go.any():
            break
        with np.errstate(divide="ignore", invalid="ignore"):  # finished brackets: 0 / 0
            x = b - gb * (b - a) / (gb - ga)
        x = np.where(np.isfinite(x) & (x > a) & (x < b), x, 0.5 * (a + b))
        fx, gx = _modal_slope(*stacks, x)
        up = go & (fx > best_f)
        best_f, best_x = np.where(up, fx, best_f), np.where(up, x, best_x)
        right = gx < 0  # the maximum is in [a, x]
        ga = np.where(right & (side == 1), 0.5 * ga, ga)
        gb = np.where(~right & (side == -1), 0.5 * gb, gb)
        b, gb = np.where(right, x, b), np.where(right, gx, gb)
        a, ga = np.where(right, a, x), np.where(right, ga, gx)
        side = np.where(right, 1, -1)
        go &= (b - a) > xtol * np.maximum(x, 1.0)
    return best_x, best_f


def _modal_start(A, B, C, D, lam, V, wmin, wmax):
    """Frequency of the best modal-sweep value per system (``wmin`` where it fails)."""
    N = A.shape[0]
    w0 = np.full(N, wmin)
    ViB = np.linalg.solve(V, B.astype(complex))
    CV = C @ V
    ws = np.sort(np.concatenate([
        np.broadcast_to([wmin, wmax], (N, 2)),
        np.broadcast_to(np.linspace(wmin, wmax, GRID), (N, GRID)),
        np.clip(np.abs(lam.imag), wmin, wmax),
    ], axis=1), axis=1)
    K = ws.shape[1]
    rep = np.repeat(np.arange(N), K)
    s = _modal_sigma(CV[rep], lam[rep], ViB[rep], D[rep], ws.ravel()).reshape(N, K)
    pad = np.full((N, 1), -np.inf)
    left, right = np.hstack([pad, s[:, :-1]]), np.hstack([s[:, 1:], pad])
    sysi, i = np.nonzero((s > left) & (s >= right) & (s >= REFINE_WITHIN * s.max(axis=1)[:, None]))
    # brackets end at the nearest *different* samples (pole frequencies repeat)
    prev = np.stack([np.searchsorted(row, row, side="left") - 1 for row in ws])
    nxt = np.stack([np.searchsorted(row, row, side="right") for row in ws])
    a = ws[sysi, np.maximum(prev[sysi, i], 0)]
    b = ws[sysi, np.minimum(nxt[sysi, i], K - 1)]
    best_x, best_f = _refine((CV[sysi], lam[sysi], ViB[sysi], D[sysi]), a, b, ws[sysi, i], s[sysi, i])
    order = np.lexsort((best_f, sysi))  # per system, the last is the best
    last = np.r_[sysi[order][1:] != sysi[order][:-1], True] if sysi.size else np.zeros(0, bool)
    k = sysi[order][last]
    w0[k] = best_x[order][last]
    return w0


def band_norms(A, B, C, D, band, tol=TOL):
    """Exact H-infinity norms on ``band`` of a batch of systems (module docstring).

    Returns
    -------
    peak, w : (N,) arrays
        ``sigma_max(H(j w))`` with the band norm in ``[peak, (1 + 2 tol) peak]``;
        ``(inf, nan)`` where ``A`` is not Hurwitz.
    """
    wmin, wmax = (float(x) for x in band)
    N = A.shape[0]
    peak, w = np.full(N, np.inf), np.full(N, np.nan)
    lam, V = np.linalg.eig(A)
    ok = lam.real.max(axis=1) < 0
    if not ok.any():
        return peak, w
    A, B, C, D, lam, V = A[ok], B[ok], C[ok], D[ok], lam[ok], V[ok]
    if not np.isfinite(wmax):
        peak[ok], w[ok] = hinf_norm_batch(A, B, C, D, band=(wmin, wmax), tol=tol)
        return peak, w
    try:
        w0 = _modal_start(A, B, C, D, lam, V, wmin, wmax)
    except np.linalg.LinAlgError:  # a defective A (singular V): start from the band edge
        w0 = np.full(len(A), wmin)
    peak[ok], w[ok] = hinf_norm_batch(A, B, C, D, band=(wmin, wmax), tol=tol, start_w=w0)
    return peak, w


class Evaluator:
    """The exact value of a problem's requirement at batches of normalized points.

    ``evaluator(deltas)`` returns ``(values, frequencies)``: the band norm and
    its frequency (H-infinity) or the H2 norm and ``nan``; ``inf`` where the
    closed loop is unstable.  :attr:`evaluations` counts the points.
    """

    def __init__(self, problem):
        self.problem = problem
        self.lft = problem.lft
        self.evaluations = 0

    def __call__(self, deltas):
        d = np.atleast_2d(np.asarray(deltas, dtype=float))
        A, B, C, D = self.lft.statespace_batch(d)
        self.evaluations += len(d)
        if self.problem.norm == "hinf":
            return band_norms(A, B, C, D, self.problem.band)
        vals = np.full(len(d), np.inf)
        stable = np.linalg.eigvals(A).real.max(axis=1) < 0
        for k in np.flatnonzero(stable):
            vals[k] = h2_norm(A[k], B[k], C[k], D[k])
        return vals, np.full(len(d), np.nan)


class Best:
    """The worst finite value seen so far and where (normalized point, frequency)."""

    def __init__(self):
        self.value, self.delta, self.frequency = -math.inf, None, None

    def update(self, deltas, values, freqs):
        finite = np.isfinite(values)
        if finite.any():
            k = int(np.argmax(np.where(finite, values, -np.inf)))
            if values[k] > self.value:
                self.value, self.delta = float(values[k]), np.array(deltas[k], dtype=float)
                self.frequency = None if not np.isfinite(freqs[k]) else float(freqs[k])

    def witness(self, problem) -> dict:
        params = problem.denormalize(self.delta)[0] if len(self.delta) else {}
        return {"parameters": {**params, **problem.fixed}, "frequency": self.frequency}

    def result(self, problem, **kw) -> Result:
        """A :class:`Result` with this value as lower bound (none if no finite value)."""
        if self.delta is None:
            kw["messages"] = kw.get("messages", []) + ["no stable point: no lower bound"]
            return Result(**kw)
        return Result(lower_bound=self.value, witness=self.witness(problem), **kw)


class Clock:
    """The budget of a run: 85 % of the time limit (15 % margin) and the evaluation cap."""

    MARGIN = 0.85

    def __init__(self, budget):
        self.t0 = time.monotonic()
        self.deadline = self.t0 + self.MARGIN * budget.time_limit_s
        self.max_evaluations = budget.max_evaluations

    def elapsed(self) -> float:
        return time.monotonic() - self.t0

    def rate(self, spent: int, unit: str) -> str:
        """A message: how many ``unit`` per second the run evaluated."""
        t = self.elapsed()
        return f"{spent / max(t, 1e-9):.1f} {unit}/s ({spent} in {t:.3g} s)"

    def left(self, spent: int) -> int | float:
        """How many more evaluations may be made (0 once the time is up)."""
        if time.monotonic() > self.deadline:
            return 0
        return math.inf if self.max_evaluations is None else max(0, self.max_evaluations - spent)


def family_result(problem, members: dict, messages: list[str], **kw) -> Result:
    """A family's result: per-member results, and the best member's lower bound with its id."""
    kw["evaluations"] = sum(r.evaluations for r in members.values())
    bounded = {k: r for k, r in members.items() if r.lower_bound is not None}
    if not bounded:
        return Result(members=members, messages=messages + ["no stable point: no lower bound"], **kw)
    key = max(bounded, key=lambda k: bounded[k].lower_bound)
    best = bounded[key]
    return Result(lower_bound=best.lower_bound, witness=dict(best.witness, member=key),
                  members=members, messages=messages, **kw)
