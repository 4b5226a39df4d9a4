"""The corners of a problem's box, times a grid of its angles.

Vertex enumeration evaluates a requirement at the ``2^k`` corners of the
box of the parameters (the classical baseline of robustness analysis, e.g.
Barmish, *New Tools for Robustness of Linear Systems*, 1994, ch. 4): exact at
every point, with no claim that the worst case sits at a corner.  An angle
(a parameter whose map is ``"tan4"`` or ``"tan2"``, :class:`vvbench.Parameter`) has no
meaningful corners -- the ends of its range may even be the same angle -- so
it is gridded instead, in its physical value, and normalized by
:meth:`vvbench.Parameter.normalize`.
"""

from __future__ import annotations

import itertools
import math

import numpy as np


def angle_values(parameter, n: int) -> np.ndarray:
    """``n`` equally spaced physical values of an angle parameter.

    Parameters
    ----------
    parameter : vvbench.Parameter
        Its range ``[low, high]`` is gridded.
    n : int
        How many values, ``>= 1``.

    Returns
    -------
    ndarray, shape (n,)
        On a range of one full turn (``high - low = 2 pi``), or of one period
        the parameter declares (:attr:`vvbench.Parameter.period`), the two ends
        are the same system: ``low + k (high - low) / n`` for ``k = 1 .. n`` (so
        ``high`` is kept, ``low`` is not).  On a shorter range both ends are
        kept: ``linspace(low, high, n)`` (the midpoint when ``n = 1``).

    Examples
    --------
    >>> import math
    >>> from vvbench import Parameter
    >>> theta = Parameter("theta", 0.0, -math.pi, math.pi, "rad", "tan4")
    >>> [round(math.degrees(v)) for v in angle_values(theta, 4)]
    [-90, 0, 90, 180]
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"parameter {parameter.name!r}: the number of angle values must be an integer >= 1, "
                         f"got {n!r}")
    lo, hi = parameter.low, parameter.high
    turn = math.isclose(hi - lo, 2 * math.pi, rel_tol=0, abs_tol=1e-12)
    if turn or (parameter.period and math.isclose(hi - lo, parameter.period, rel_tol=0, abs_tol=1e-12)):
        return lo + (hi - lo) * np.arange(1, n + 1) / n
    if n == 1:
        return np.array([0.5 * (lo + hi)])
    return np.linspace(lo, hi, n)


def _product(axes) -> np.ndarray:
    """Rows of the Cartesian product of ``axes`` (the last fastest); one empty row for no axis."""
    if not axes:
        return np.zeros((1, 0))
    return np.array(list(itertools.product(*axes)), dtype=float)


def vertex_points(problem, angles: int = 72) -> np.ndarray:
    """Normalized corners of a problem's box, times a grid of its angle parameters.

    Parameters
    ----------
    problem
        Has ``parameters``, a sequence of :class:`vvbench.Parameter` in the
        order of the normalized coordinates (a :class:`vvbench.Problem`).
    angles : int
        Values per angle parameter (map ``"tan4"`` or ``"tan2"``), equally spaced over
        its range (:func:`angle_values`); the default 72 is every 5 degrees on
        a full turn.

    Returns
    -------
    ndarray, shape (V, k)
        One row per point, in ``[-1, 1]``: every other parameter at ``-1`` or
        ``+1`` (its normalized ends), the angles at their normalized grid
        values.  The rows run through the corners fastest, then through the
        angle grid (the first angle parameter slowest); ``V = 2^a * angles^t``
        with ``a`` other and ``t`` angle parameters.  A problem with no free
        parameter has one point with no coordinate.

    Examples
    --------
    >>> import numpy as np, vvbench
    >>> pts = vertex_points(vvbench.problem("req2"), angles=36)
    >>> pts.shape, bool(np.all(np.abs(pts[:, :7]) == 1))
    ((4608, 8), True)
    """
    params = tuple(problem.parameters)
    angle = [i for i, p in enumerate(params) if p.map != "affine"]
    others = [i for i, p in enumerate(params) if p.map == "affine"]
    corners = _product([(-1.0, 1.0)] * len(others))
    combos = _product([np.atleast_1d(params[i].normalize(angle_values(params[i], angles))) for i in angle])
    out = np.zeros((len(combos) * len(corners), len(params)))
    out[:, others] = np.tile(corners, (len(combos), 1))
    out[:, angle] = np.repeat(combos, len(corners), axis=0)
    return out
