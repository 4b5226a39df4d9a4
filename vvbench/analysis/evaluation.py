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
certified as the point's band norm.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..harness.result import Result
from ..numerics import h2_norm, hinf_norm_batch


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
        peak]`` (the Hamiltonian iteration).  ``False``: the modal sweep's
        value alone (:func:`vvbench.numerics.hinf_norm_batch` with
        ``method="modal"``), the gain at a frequency of the band, so a lower
        bound of the band norm, exact where it was evaluated but not
        certified as the peak, at about a third of the cost: for a search
        whose sampled values only guide it.  H2 values are exact either way.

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

    def __init__(self, problem, certified: bool = True):
        if problem.norm not in ("hinf", "h2"):
            raise ValueError(f"an Evaluator needs an 'hinf' or 'h2' requirement, got norm {problem.norm!r}")
        if not isinstance(certified, bool):
            raise ValueError(f"certified must be true or false, got {certified!r}")
        self.method = "hamiltonian" if certified else "modal"
        # A normalized point's columns are the LFR's parameters in its order; a method that maps
        # physical values through ``problem.parameters`` relies on the same order.
        names = [p.name for p in getattr(problem, "parameters", None) or ()]
        blocks = [n for n, _ in problem.lft.parameter_blocks]
        if names and names != blocks:
            raise ValueError(f"the problem's parameters {names} are not its LFR's, in the LFR's order {blocks}")
        self.problem = problem
        self.lft = problem.lft
        self.evaluations = 0

    def __call__(self, deltas):
        """Values at the rows of ``deltas`` (N, k) in [-1, 1].

        Returns
        -------
        values, frequencies : (N,) arrays
            The band norm and its frequency (H-infinity) or the H2 norm and
            ``nan``; ``(inf, nan)`` where the closed loop is unstable.
        """
        d = np.atleast_2d(np.asarray(deltas, dtype=float))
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
    if not isinstance(fold, bool):
        raise ValueError(f"fold must be true or false, got {fold!r}")
    folded = getattr(problem, "folded", None) if fold else None
    return bound(problem) if folded is None else folded_result(problem, folded, bound(folded))

