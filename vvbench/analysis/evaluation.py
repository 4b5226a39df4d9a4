"""Exact values of a requirement at batches of points, the best point so far, the run's budget.

The value of an H-infinity requirement at a parameter point is the band norm
of Bruinsma and Steinbuch ("A fast algorithm to compute the H-infinity norm
of a transfer function matrix", Systems & Control Letters 14(4), 1990) from
the modal start of :func:`vvbench.numerics.hinf_norm_batch`; that of an H2
requirement the Gramian norm (Zhou, Doyle and Glover, *Robust and Optimal
Control*, 1996, sec. 4.6; :func:`vvbench.numerics.h2_norm`).  Both are exact
(the band norm to its certificate ``[peak, (1 + 2 tol) peak]``), so the worst
value an analyzer finds with them is a lower bound of the worst case that the
harness can re-evaluate at its witness.  An evaluator that is not
``certified`` gives, for H-infinity, the gain at the modal sweep's best
frequency: still a lower bound of the worst case at its witness, but not
certified as the point's band norm; with ``sweep="response"``, the largest
gain found by :func:`response_peaks`, cheaper still and with no stability
test.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..harness.result import Result
from ..numerics import h2_norm, hinf_norm_batch
from ..harness.checks import check_choice, check_flag

#: How an uncertified H-infinity value is found (:class:`Evaluator`).
SWEEPS = ("modal", "response")
#: Uniform frequencies of the response sweep over the band, its edges included.
RESPONSE_GRID = 16
#: Successive parabolic steps of the response sweep about each sampled maximum it refines.
RESPONSE_STEPS = 2
#: The response sweep refines the sampled local maxima within this factor of the point's best.
RESPONSE_REFINE_WITHIN = 0.99


def _sigma_max(F) -> np.ndarray:
    """Largest singular value of each matrix of a stack ``(..., p, m)`` (a vector's Euclidean norm)."""
    if min(F.shape[-2:]) == 1:
        return np.sqrt(np.sum(np.abs(F) ** 2, axis=(-2, -1)))
    return np.linalg.svd(F, compute_uv=False)[..., 0]


def _gains_or_inf(response, d, w, pairs: bool = False) -> np.ndarray:
    """``sigma_max`` of ``response(d, w)``, ``(N, len(w))`` (``(N,)`` for ``pairs``: point ``i`` at
    ``w[i]``), ``inf`` where a point's closure ``I - M11 Delta`` is singular at a frequency (its
    closed loop has a pole there: the solve fails), NaN left as it comes.  The batch first; where
    it fails (rarely: a point exactly at a pole), each point at each frequency alone."""
    def one(i, wk):
        try:
            return float(np.ravel(_sigma_max(response(d[i:i + 1], np.array([wk]))))[0])
        except np.linalg.LinAlgError:
            return math.inf

    with np.errstate(all="ignore"):
        try:
            return _sigma_max(response(d, w))
        except np.linalg.LinAlgError:
            if pairs:
                return np.array([one(i, w[i]) for i in range(len(d))])
            return np.array([[one(i, wk) for wk in w] for i in range(len(d))])


def _parabola_vertex(x, f) -> np.ndarray:
    """Abscissa of the maximum of the parabola through three points per row (``x``, ``f``: ``(P, 3)``),
    ``nan`` where the parabola has no maximum (convex or degenerate)."""
    a, b, c = x.T
    fa, fb, fc = f.T
    with np.errstate(all="ignore"):
        curvature = ((fc - fb) / (c - b) - (fb - fa) / (b - a)) / (c - a)
        v = b - 0.5 * ((b - a) ** 2 * (fb - fc) - (b - c) ** 2 * (fb - fa)) / ((b - a) * (fb - fc) - (b - c) * (fb - fa))
    return np.where(curvature < 0, v, np.nan)


def response_peaks(lfr, deltas, band, frequencies=(), grid: int = RESPONSE_GRID, steps: int = RESPONSE_STEPS):
    """The largest gain ``sigma_max(F(jw))`` found on a band at each point, from the frequency response.

    The responses of all the points on a uniform grid of ``grid`` frequencies
    over the band (its edges included) and at ``frequencies`` (e.g. the peak
    frequencies of nearby points, which the grid may fall between) come from
    ``M(jw)`` (:meth:`vvbench.lft.LFR.frequency_response`: the states closed
    once per frequency, one solve of the parameter channels per point).  Every
    sampled local maximum within :data:`RESPONSE_REFINE_WITHIN` of a point's
    best is then refined by ``steps`` steps of successive parabolic
    interpolation (Brent, *Algorithms for Minimization without Derivatives*,
    1973, ch. 5) inside its bracket of samples, each step one response per
    point at its own frequency (:meth:`vvbench.lft.LFR.frequency_response_pairs`).

    A value is the gain at its returned frequency, evaluated there: at a
    stable point a lower bound of the band norm (equal to it where the peak
    was found), at an unstable one below its requirement's value (infinite).
    No stability test is made.

    Parameters
    ----------
    lfr : vvbench.LFR
    deltas : (N, k) array
        Normalized points.
    band : (wmin, wmax)
        Finite: ``0 <= wmin < wmax < inf``.
    frequencies : array_like
        More frequencies to sample (those outside the band are ignored).
    grid, steps : int

    Returns
    -------
    values, freqs : (N,) arrays
        The largest gain found and its frequency; ``inf`` where ``M(jw)``
        has a pole at a sampled frequency at that point.
    """
    lo, hi = float(band[0]), float(band[1])
    if not (0 <= lo < hi < math.inf):  # NaN fails too
        raise ValueError(f"the response sweep needs a finite band 0 <= wmin < wmax, got [{band[0]!r}, {band[1]!r}]")
    d = np.atleast_2d(np.asarray(deltas, dtype=float))
    extra = np.asarray(frequencies, dtype=float).ravel()
    ws = np.unique(np.concatenate([np.linspace(lo, hi, grid), extra[np.isfinite(extra) & (extra >= lo) & (extra <= hi)]]))
    N, K = len(d), len(ws)
    g = _gains_or_inf(lfr.frequency_response, d, ws)
    g = np.where(np.isnan(g), -np.inf, g)
    k = np.argmax(g, axis=1)
    best, wbest = g[np.arange(N), k], ws[k]
    if K < 3 or steps < 1:
        return best, wbest
    pad = np.full((N, 1), -np.inf)
    peak = (g >= np.hstack([pad, g[:, :-1]])) & (g >= np.hstack([g[:, 1:], pad])) & np.isfinite(g)
    pt, i = np.nonzero(peak & (g >= RESPONSE_REFINE_WITHIN * best[:, None]))
    # the parabola through the sampled maximum and its neighbours (at an edge, the three nearest
    # samples), its vertex kept inside the maximum's bracket of samples
    j = np.clip(i, 1, K - 2)
    X = np.stack([ws[j - 1], ws[j], ws[j + 1]], axis=1)
    F = np.stack([g[pt, j - 1], g[pt, j], g[pt, j + 1]], axis=1)
    left, right = ws[np.maximum(i - 1, 0)], ws[np.minimum(i + 1, K - 1)]
    tiny = 1e-12 * (hi - lo)
    rows = np.arange(len(pt))
    for _ in range(steps):
        x = _parabola_vertex(X, F)
        # where the parabola has no maximum inside the bracket (a sampled maximum at the band's
        # edge, or the wrong curvature) or only at a sample already taken (where parabolic steps
        # stall), halve the interval between the best sample and its better neighbour instead,
        # as Brent's method falls back on a section step
        b = np.argmax(F, axis=1)
        lower, upper = F[rows, np.maximum(b - 1, 0)], F[rows, np.minimum(b + 1, 2)]
        nb = np.where((b == 2) | ((b > 0) & (lower >= upper)), b - 1, b + 1)
        mid = 0.5 * (X[rows, b] + X[rows, nb])
        fresh = np.all(np.abs(x[:, None] - X) > tiny, axis=1)
        x = np.where(np.isfinite(x) & (x > left) & (x < right) & fresh, x, mid)
        ok = (x > left) & (x < right) & np.all(np.abs(x[:, None] - X) > tiny, axis=1)
        if not ok.any():
            break
        rows = rows[:ok.sum()]
        X, F, x, pt, left, right = X[ok], F[ok], x[ok], pt[ok], left[ok], right[ok]
        fx = _gains_or_inf(lfr.frequency_response_pairs, d[pt], x, pairs=True)
        fx = np.where(np.isnan(fx), -np.inf, fx)
        top = best.copy()
        np.maximum.at(top, pt, fx)
        hit = (fx == top[pt]) & (fx > best[pt])
        wbest[pt[hit]] = x[hit]
        best = top
        # the next parabola: the best of the four samples and its neighbours, in order of frequency
        X4, F4 = np.hstack([X, x[:, None]]), np.hstack([F, fx[:, None]])
        o = np.argsort(X4, axis=1)
        X4, F4 = np.take_along_axis(X4, o, axis=1), np.take_along_axis(F4, o, axis=1)
        s = np.clip(np.argmax(F4, axis=1) - 1, 0, 1)[:, None] + np.arange(3)
        X, F = np.take_along_axis(X4, s, axis=1), np.take_along_axis(F4, s, axis=1)
    return best, wbest


class Evaluator:
    """The exact value of a problem's requirement at batches of normalized points.

    Parameters
    ----------
    problem
        Has ``lft`` (with ``statespace_batch``), ``norm`` (``"hinf"`` or
        ``"h2"``) and, for ``"hinf"``, ``band``: a :class:`vvbench.Problem` or
        any object with these.
    certified : bool
        ``True`` (default): the band norm certified to ``[peak, (1 + 2 tol)
        peak]`` (the Hamiltonian iteration).  ``False``: the value of the
        ``sweep`` alone, the gain at a frequency of the band, so a lower
        bound of the band norm, exact where it was evaluated but not
        certified as the peak: for a search whose sampled values only guide
        it.  H2 values are exact either way.
    sweep : {"modal", "response"}
        How an uncertified H-infinity value is found.  ``"modal"`` (the
        default, and the start of the certified iteration): the modal sweep
        of :func:`vvbench.numerics.hinf_norm_batch` with ``method="modal"``
        (an eigendecomposition per point, which also tests its stability;
        unstable points get ``inf``), about a third of the certified cost.
        ``"response"`` (``certified=False`` only, a finite band):
        :func:`response_peaks`, the frequency response sampled through
        ``M(jw)`` and refined about its maxima, with *no* stability test:
        an unstable point gets the gain it has on the band (below its true
        value, ``inf``).  On Req2 with the band ``[11, 12]`` rad/s (the
        folded loop 2 and 3x3 input sensitivity, 25 points in each of 40
        boxes of half-width 0.03, one BLAS thread: ``benchmarks/bench_norms.py
        -k evaluator_sweeps``) it costs 8.1 against 14.1 ms a box (loop 2)
        and 9.9 against 21.8 ms (3x3), and falls short of the modal values
        by 1.6e-5 relative at worst; on boxes of half-widths 0.3 to 0.01,
        by 1e-7 at 90 % of the points and 7e-6 at 99 % (each refining step
        costs about 1.5 ms and gains an order of magnitude).  More
        ``frequencies`` (the peaks of nearby points) help where the band
        holds lightly damped modes, whose peaks a grid of
        :data:`RESPONSE_GRID` may miss.

    Attributes
    ----------
    evaluations : int
        Points evaluated so far.

    Examples
    --------
    >>> import numpy as np, vvbench
    >>> p = vvbench.problem("req2/theta=-15deg")
    >>> vals, freqs = Evaluator(p)(np.zeros((1, len(p.parameters))))
    >>> bool(np.isclose(vals[0], p.hinfnorm({})[0], rtol=1e-12))
    True
    """

    def __init__(self, problem, certified: bool = True, sweep: str = "modal"):
        if problem.norm not in ("hinf", "h2"):
            raise ValueError(f"an Evaluator needs an 'hinf' or 'h2' requirement, got norm {problem.norm!r}")
        check_flag("certified", certified)
        check_choice("sweep", sweep, SWEEPS)
        if certified and sweep != "modal":
            raise ValueError(f"the {sweep!r} sweep is not certified: it needs certified=False")
        if sweep == "response" and problem.norm == "hinf" and not (0 <= problem.band[0] < problem.band[1] < math.inf):
            raise ValueError(f"the response sweep needs a finite band, got {list(problem.band)}")
        self.method = "hamiltonian" if certified else "modal"
        self.sweep = sweep
        # A normalized point's columns are the LFR's parameters in its order; a method that maps
        # physical values through ``problem.parameters`` relies on the same order.
        names = [p.name for p in getattr(problem, "parameters", None) or ()]
        blocks = [n for n, _ in problem.lft.parameter_blocks]
        if names and names != blocks:
            raise ValueError(f"the problem's parameters {names} are not its LFR's, in the LFR's order {blocks}")
        self.problem = problem
        self.lft = problem.lft
        self.evaluations = 0

    def __call__(self, deltas, frequencies=()):
        """Values at the rows of ``deltas`` (N, k) in [-1, 1].

        Parameters
        ----------
        deltas : (N, k) array
        frequencies : array_like
            More frequencies for the response sweep to sample
            (:func:`response_peaks`); the other methods find their own.

        Returns
        -------
        values, frequencies : (N,) arrays
            The band norm and its frequency (H-infinity) or the H2 norm and
            ``nan``; ``(inf, nan)`` where the closed loop is unstable (the
            response sweep tests no stability: its values are the gains found).
        """
        d = np.atleast_2d(np.asarray(deltas, dtype=float))
        if self.sweep == "response" and self.problem.norm == "hinf":
            values = response_peaks(self.lft, d, self.problem.band, frequencies)  # checks the points' shape
            self.evaluations += len(d)
            return values
        A, B, C, D = self.lft.statespace_batch(d)
        self.evaluations += len(d)
        if self.problem.norm == "hinf":
            return hinf_norm_batch(A, B, C, D, band=self.problem.band, unstable="inf", method=self.method)
        vals = np.full(len(d), np.inf)
        stable = np.linalg.eigvals(A).real.max(axis=1) < 0
        for k in np.flatnonzero(stable):
            vals[k] = h2_norm(A[k], B[k], C[k], D[k])
        return vals, np.full(len(d), np.nan)


class Best:
    """The worst finite value seen so far and where (normalized point, frequency).

    Attributes
    ----------
    value : float
        ``-inf`` until a finite value is seen.
    delta : ndarray or None
        Its normalized point.
    frequency : float or None
        Its frequency (``None`` for H2).

    Examples
    --------
    >>> import numpy as np
    >>> b = Best()
    >>> b.update(np.array([[0.1], [0.2]]), np.array([1.0, np.inf]), np.array([3.0, np.nan]))
    >>> b.value, b.delta.tolist(), b.frequency
    (1.0, [0.1], 3.0)
    """

    def __init__(self):
        self.value, self.delta, self.frequency = -math.inf, None, None

    def update(self, deltas, values, freqs):
        """Keep the largest finite of ``values`` if it beats the best so far."""
        finite = np.isfinite(values)
        if finite.any():
            k = int(np.argmax(np.where(finite, values, -np.inf)))
            if values[k] > self.value:
                self.value, self.delta = float(values[k]), np.array(deltas[k], dtype=float)
                self.frequency = None if not np.isfinite(freqs[k]) else float(freqs[k])

    def witness(self, problem) -> dict:
        """The witness of :class:`vvbench.Result`: physical parameters (fixed ones too) and frequency."""
        if self.delta is None:
            raise ValueError("no finite value seen yet: there is no witness")
        params = problem.denormalize(self.delta)[0] if len(self.delta) else {}
        return {"parameters": {**params, **problem.fixed}, "frequency": self.frequency}

    def result(self, problem, **kw) -> Result:
        """A :class:`vvbench.Result` with this value as lower bound (none if no finite value).

        Keyword arguments go to the result; without a finite value the
        message ``"no stable point: no lower bound"`` is added.
        """
        if self.delta is None:
            kw["messages"] = kw.get("messages", []) + ["no stable point: no lower bound"]
            return Result(**kw)
        return Result(lower_bound=self.value, witness=self.witness(problem), **kw)


class Clock:
    """The budget of a run: 85 % of the time limit (15 % margin, at most 30 s) and the evaluation cap.

    Parameters
    ----------
    budget : vvbench.Budget
        ``time_limit_s`` and ``max_evaluations`` are read; the clock starts now.

    Notes
    -----
    The margin leaves time to assemble and return the result before the
    harness's limit, after the last batch started before the deadline; what
    that takes does not grow with the limit, so a long run keeps 30 s, not
    15 % (of a 810 s run: 780 s of work instead of 688 s).
    """

    MARGIN = 0.85
    MAX_RESERVE_S = 30.0

    def __init__(self, budget):
        self.t0 = time.monotonic()
        limit = budget.time_limit_s
        self.deadline = self.t0 + max(self.MARGIN * limit, limit - self.MAX_RESERVE_S)
        self.max_evaluations = budget.max_evaluations

    def elapsed(self) -> float:
        """Seconds since the clock started."""
        return time.monotonic() - self.t0

    def rate(self, spent: int, unit: str) -> str:
        """A message: how many ``unit`` per second the run evaluated."""
        t = self.elapsed()
        return f"{spent / max(t, 1e-9):.1f} {unit}/s ({spent} in {t:.3g} s)"

    def left(self, spent: int) -> int | float:
        """How many more evaluations may be made after ``spent`` (0 once the time is up)."""
        if time.monotonic() > self.deadline:
            return 0
        return math.inf if self.max_evaluations is None else max(0, self.max_evaluations - spent)


def family_result(problem, members: dict, messages: list[str], **kw) -> Result:
    """A family's result: per-member results, and the best member's lower bound with its id.

    Parameters
    ----------
    problem
        The family (unused beyond the signature's symmetry with :meth:`Best.result`).
    members : dict of str to vvbench.Result
        Results of the members reached, keyed by member id.
    messages : list of str
        The family's messages.
    **kw
        More fields of the result (e.g. ``probability``); ``evaluations`` is
        the members' sum.

    Returns
    -------
    vvbench.Result
        With the largest member lower bound and its witness plus
        ``"member"``; without a bound (and with the message ``"no stable
        point: no lower bound"``) when no member has one.
    """
    kw["evaluations"] = sum(r.evaluations for r in members.values())
    bounded = {k: r for k, r in members.items() if r.lower_bound is not None}
    if not bounded:
        return Result(members=members, messages=messages + ["no stable point: no lower bound"], **kw)
    key = max(bounded, key=lambda k: bounded[k].lower_bound)
    best = bounded[key]
    return Result(lower_bound=best.lower_bound, witness=dict(best.witness, member=key),
                  members=members, messages=messages, **kw)


def folded_result(problem, folded, result: Result, verb: str = "bounded", detail: str = "") -> Result:
    """``result``, found on ``folded`` (``problem.folded``: the problem on one period of its periodic
    parameters), stated for ``problem``: its certificate wrapped as ``"folded"``
    (:meth:`vvbench.certificates.Folded.around`, whose fold the harness checks from the problem
    alone) and a first message saying on what it was found.

    A witness needs no change: a point of the folded box is a point of the problem's, with the
    same value (the period).

    Parameters
    ----------
    problem, folded : vvbench.Problem
    result : vvbench.Result
        Changed in place and returned.
    verb : str
        The message's first word (``"bounded"``, ``"run"``).
    detail : str
        Appended to the message's parenthesis (``"; 4 angle pieces"``).
    """
    from vvbench.certificates import Folded

    result.messages.insert(0, f"{verb} on one period: {folded.id} ({folded.lft.structure.rows} parameter "
                              f"channels, {problem.lft.structure.rows} unfolded{detail})")
    if result.certificate is not None:
        result.certificate = Folded.around(result, folded.id)
    return result


def on_one_period(problem, fold, bound) -> Result:
    """``bound(problem.folded)`` stated for ``problem`` (:func:`folded_result`) where ``fold`` is
    true and the problem has a folded form, else ``bound(problem)``.

    Parameters
    ----------
    problem : vvbench.Problem
    fold : bool
        An analyzer's ``fold`` setting; anything but a boolean is refused by name.
    bound : callable
        The analysis: a problem to its :class:`vvbench.Result`.

    Raises
    ------
    ValueError
        ``fold`` is not a boolean.
    """
    check_flag("fold", fold)
    folded = getattr(problem, "folded", None) if fold else None
    return bound(problem) if folded is None else folded_result(problem, folded, bound(folded))

