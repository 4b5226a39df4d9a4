"""Where prob-mu splits a box: along the axes its values depend on.

The box is halved at its midpoint along one axis, chosen by :func:`split_axis`:

``"regression"`` (default)
    the axis along which the values of the box's points (its own and
    those its parent had inside it) vary most, by least squares in the box's
    normalized coordinates, a widest-side term breaking ties (on Req2 loop 2
    that finds w1, theta and JByy: mB, JBxx, JBzz and w2 have no effect on
    ``S22`` there).  After a failed bad attempt the fit is on ``sigma_min``
    at that attempt's frequency.  A mixed box (some points violate) is split
    along a relevant axis whose half holds no violating point.
``"sensitivity"``
    the first-order change of the gain at the centre's peak
    (:func:`vvbench.lft.gain_gradient`);
``"widest"``
    the widest side, in units of the full range.

After a bad attempt that reached the vertices, the axis of
:func:`bad_split` is taken instead.
"""

from __future__ import annotations

import math

import numpy as np

from vvbench.lft import gain_gradient

RULES = ("regression", "widest", "sensitivity")


def span(box, full: np.ndarray) -> np.ndarray:
    """The box's sides relative to the full box's (``full``: ``(n, 2)`` ranges)."""
    return (box.hi - box.lo) / (full[:, 1] - full[:, 0])


def bad_split(box, X, G) -> int | None:
    """The axis whose halves come nearest to a single-frequency bad proof each.

    For each axis, the points and vertices ``X`` in each half, and
    ``max_w min_k sigma_min(F_k(jw))`` over them (``G``: the gains at the
    candidate frequencies); the axis whose worse half scores highest.  The
    frequency-shifting axes win: the half without the worst vertex of such
    an axis is above the bound at one frequency.
    """
    mid = box.centre
    best, top = None, -math.inf
    for j in range(len(box.lo)):
        if not box.hi[j] > box.lo[j]:
            continue
        halves = (X[:, j] <= mid[j], X[:, j] >= mid[j])
        score = min(G[:, h].min(axis=1).max() if h.any() else math.inf for h in halves)
        if score > top:
            best, top = j, score
    return best


def split_axis(box, sub, rule: str, bound: float, full: np.ndarray) -> int:
    """The axis to halve ``box`` along (module docstring); sets ``box.active`` by the regression."""
    sp = span(box, full)
    if not len(box.names):
        return 0
    if box.bad_axis is not None and np.all(box.vals > bound):
        return box.bad_axis
    if rule == "regression" and len(box.X) > len(box.names) + 1:
        j = _regression_axis(box, bound, sp)
        if j is not None:
            return j
    if rule == "sensitivity":
        j = _sensitivity_axis(box, sub, sp)
        if j is not None:
            return j
    return int(np.argmax(sp))


def _regression_axis(box, bound, sp) -> int | None:
    # After a bad attempt, what must rise above the bound is sigma_min at its one frequency
    # (the peak moves across the box); else the band values.  Clipped at twice the bound:
    # an unstable point (inf) must not swamp the fit.
    v = box.gains if box.gains is not None and len(box.gains) == len(box.X) else box.vals
    v = np.minimum(np.where(np.isfinite(v), v, np.inf), 2.0 * bound)
    U = 2.0 * (box.X - box.lo) / np.where(box.hi > box.lo, box.hi - box.lo, 1.0) - 1.0
    coef, *_ = np.linalg.lstsq(np.column_stack([np.ones(len(U)), U]), v, rcond=None)
    slope = np.abs(coef[1:])
    if not (np.all(np.isfinite(slope)) and slope.max() > 0):
        return None
    box.active = int(np.sum(slope > 0.2 * slope.max()))
    score = slope + 1e-2 * sp / sp.max() * slope.max()
    viol = box.vals > bound
    if viol.any() and not viol.all():
        # A mixed box: among the axes the values depend on, one whose split leaves a half
        # without a violating point (that half may be proved good).  With a dozen points an
        # axis of no influence has such a half by chance: hence the slope.
        mid = box.centre
        clean = [j for j in range(len(box.names)) if slope[j] >= 0.25 * slope.max() and any(
            h.any() and not viol[h].any() for h in (box.X[:, j] <= mid[j], box.X[:, j] > mid[j]))]
        if clean:
            return max(clean, key=lambda j: score[j])
    return int(np.argmax(score))


def _sensitivity_axis(box, sub, sp) -> int | None:
    w0 = float(box.freqs[0])
    try:
        if not math.isfinite(w0):
            raise ValueError("no peak frequency")
        g = gain_gradient(sub, np.zeros(len(sub.parameter_blocks)), w0).d_delta
        by = dict(zip((n for n, _ in sub.parameter_blocks), np.abs(g)))
        score = np.array([by.get(n, 0.0) for n in box.names]) + 1e-3 * sp * np.max(np.abs(g))
        if np.all(np.isfinite(score)) and score.max() > 0:
            return int(np.argmax(score))
    except (ValueError, np.linalg.LinAlgError):
        pass
    return None
