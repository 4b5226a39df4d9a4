"""Gradients of the largest singular value of an LFR's response.

For ``F(Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12`` the derivative
along a block is

    dF = M21 (I - Delta M11)^-1 dDelta (I - M11 Delta)^-1 M12,

and for a simple largest singular value ``sigma`` with singular vectors
``u, v``, ``d sigma = Re(u^H dF v)`` (Lancaster, "On eigenvalues of matrices
dependent on a parameter", Numer. Math. 6, 1964; Stewart and Sun, *Matrix
Perturbation Theory*, 1990, sec. IV.2).  With respect to frequency,
``dF/dw = -j C (jw I - A)^-2 B`` at fixed parameters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .lfr import LFR


@dataclass(frozen=True)
class GainGradient:
    """Largest singular value at a point and its derivatives.

    Attributes
    ----------
    gain : float
        ``sigma_max(F(jw))``.
    d_delta : (k,) array
        Derivative with respect to the normalized parameters, in the order of
        :attr:`LFR.parameter_blocks`.
    d_w : float
        Derivative with respect to the frequency (rad/s).
    gap : float
        ``sigma_1 - sigma_2``: the derivative is exact only where the largest
        singular value is simple (``gap > 0``).
    """

    gain: float
    d_delta: np.ndarray
    d_w: float
    gap: float


def gain_gradient(lfr: LFR, deltas, w: float) -> GainGradient:
    """``sigma_max`` of the response at normalized parameters ``deltas`` and frequency ``w``, with gradients.

    Parameters
    ----------
    lfr : LFR
    deltas : (k,) array
        Normalized values of the parameter blocks (order of ``lfr.parameter_blocks``).
    w : float
        Frequency, rad/s.
    """
    deltas = np.asarray(deltas, dtype=float)
    pb = lfr.parameter_blocks
    if deltas.shape != (len(pb),):
        raise ValueError(f"deltas must have shape ({len(pb)},) for blocks {[n for n, _ in pb]}, got {deltas.shape}")
    _, Mw = lfr.frequency_lft([w])
    M = Mw[0]
    reps = np.array([r for _, r in pb], dtype=int)
    R = int(reps.sum())
    d = np.repeat(deltas, reps)
    M11, M12, M21, M22 = M[:R, :R], M[:R, R:], M[R:, :R], M[R:, R:]
    Xr = np.linalg.solve(np.eye(R) - M11 * d[None, :], M12)  # (I - M11 D)^-1 M12
    Xl = np.linalg.solve((np.eye(R) - d[:, None] * M11).T, M21.T).T  # M21 (I - D M11)^-1
    F = M22 + (M21 * d[None, :]) @ Xr
    U, s, Vh = np.linalg.svd(F)
    u, v = U[:, 0], Vh[0].conj()
    contrib = np.real((u.conj() @ Xl) * (Xr @ v))  # per channel
    starts = np.concatenate([[0], np.cumsum(reps)])
    g_delta = np.add.reduceat(contrib, starts[:-1]) if R else np.zeros(0)
    # frequency derivative at fixed parameters, from the closed state space
    A, B, C, _ = (x[0] for x in lfr.statespace_batch(deltas))
    Z = 1j * w * np.eye(len(A)) - A
    Y = np.linalg.solve(Z, np.linalg.solve(Z, B))
    dF = -1j * (C @ Y)
    g_w = float(np.real(u.conj() @ dF @ v))
    gap = float(s[0] - s[1]) if len(s) > 1 else float(s[0])
    return GainGradient(float(s[0]), g_delta, g_w, gap)
