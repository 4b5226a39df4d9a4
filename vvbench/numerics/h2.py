"""H2 norm of a stable, strictly proper continuous-time system.

``||H||_2^2 = (1 / 2 pi) int trace(H(jw)^* H(jw)) dw = trace(C P C^T)`` with
the controllability Gramian ``P`` solving ``A P + P A^T + B B^T = 0`` (Zhou,
Doyle and Glover, *Robust and Optimal Control*, Prentice Hall, 1996, Lemma
4.6), solved by the Bartels-Stewart algorithm (Bartels and Stewart, "Solution
of the matrix equation AX + XB = C", Comm. ACM 15(9), 1972) in
:func:`scipy.linalg.solve_continuous_lyapunov`.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ._validate import as_batch, require_stable


def h2_norm(A, B=None, C=None, D=None) -> float:
    """H2 norm (the norm, not its square) of a stable strictly proper system.

    Parameters
    ----------
    A, B, C, D : array_like or control.StateSpace
        Shapes (n, n), (n, m), (p, n), (p, m); ``D`` must be zero or ``None``.

    Returns
    -------
    float
        ``sqrt(trace(C P C^T))``, ``P`` the controllability Gramian.

    Raises
    ------
    ValueError
        If ``D != 0`` (the H2 norm is infinite), if ``A`` has an eigenvalue
        with ``Re >= 0`` (named in the message), or on inconsistent shapes.

    Notes
    -----
    Zhou, Doyle and Glover (1996), Lemma 4.6; Bartels and Stewart (1972).

    Examples
    --------
    ``1 / (s + a)`` has H2 norm ``1 / sqrt(2 a)``:

    >>> bool(abs(h2_norm([[-2.0]], [[1.0]], [[1.0]]) - 0.5) < 1e-15)
    True
    """
    A, B, C, D = as_batch(A, B, C, D, batched=False)
    return float(_h2(A, B, C, D)[0])


def h2_norm_batch(A, B, C, D=None) -> np.ndarray:
    """H2 norms of N stable strictly proper systems (Zhou, Doyle and Glover, 1996, Lemma 4.6).

    Parameters
    ----------
    A, B, C, D : array_like
        Stacks of shapes (N, n, n), (N, n, m), (N, p, n), (N, p, m); ``D`` zero or ``None``.

    Returns
    -------
    (N,) ndarray
        ``sqrt(trace(C P C^T))`` of each system, ``P`` its controllability Gramian by
        Bartels and Stewart (1972).  SciPy has no stacked Lyapunov solver, so this loops over
        the systems (about 1 ms each for n = 40).

    Raises
    ------
    ValueError
        As :func:`h2_norm`, for the first system that is unstable or not strictly proper.
    """
    A, B, C, D = as_batch(A, B, C, D, batched=True)
    return _h2(A, B, C, D)


def _h2(A, B, C, D):
    nz = np.flatnonzero(np.any(D != 0, axis=(1, 2)))
    if nz.size:
        where = f"system {nz[0]}: " if A.shape[0] > 1 else ""
        raise ValueError(f"{where}D is not zero: the H2 norm of a system with a "
                         f"direct feedthrough is infinite")
    require_stable(A)
    out = np.empty(A.shape[0])
    for k in range(A.shape[0]):
        if A.shape[-1] == 0:
            out[k] = 0.0
            continue
        P = scipy.linalg.solve_continuous_lyapunov(A[k], -B[k] @ B[k].T)
        out[k] = np.sqrt(max(np.trace(C[k] @ P @ C[k].T), 0.0))
    return out
