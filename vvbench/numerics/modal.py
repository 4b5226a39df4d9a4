"""The modal start of the band H-infinity norm: a good lower bound, cheaply, from an eigendecomposition.

One eigendecomposition ``A = V diag(lambda) V^-1`` per system gives the
modal form ``H(jw) = (C V) diag(1 / (jw - lambda)) (V^-1 B) + D``, whose
value at a frequency costs a diagonal scaling and a small product.
:func:`modal_start` samples it at the band edges, on a uniform grid (for the
broad peaks) and at the frequencies ``|Im lambda|`` of the poles in the band
(near which the peaks of lightly damped modes sit), then refines every
sampled local maximum within 1 % of the best by the Illinois variant of
regula falsi on the analytic slope of ``sigma_max`` (Dowell and Jarratt, "A
modified regula falsi method for computing the root of an equation", BIT
11(2), 1971, pp. 168-174).  The frequency found starts the certified
iteration of :mod:`vvbench.numerics.hinf` (Bruinsma and Steinbuch, 1990),
which re-evaluates it with a backward-stable solve: the start never decides
the result, only how many iterations it takes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["modal_start"]

#: Uniform grid of the modal start: enough to land near every broad peak.
_MODAL_GRID = 32
#: The modal start refines the sampled local maxima within this factor of the best
#: sample: a sample at a mode's ``|Im lambda|`` is within O(zeta) of that mode's peak.
_REFINE_WITHIN = 0.99


def _modal_sigma(CV, lam, ViB, D, w):
    """``sigma_max`` of the modal form at ``w[k]`` for system ``k`` of the stacks (-inf if not finite)."""
    # a batched matmul, 2 to 3 times faster than the three-operand einsum on this problem's sizes
    H = (CV * (1.0 / (1j * w[:, None] - lam))[:, None, :]) @ ViB + D
    if H.shape[1] > H.shape[2]:
        H = np.swapaxes(H, 1, 2)
    # the top eigenvalue of H H^* (the smaller side) costs less than an SVD
    s = np.sqrt(np.abs(np.linalg.eigvalsh(H @ np.swapaxes(H.conj(), 1, 2))[:, -1]))
    return np.where(np.isfinite(s), s, -np.inf)


def _modal_slope(CV, lam, ViB, D, w):
    """``sigma_max`` of the modal form and its derivative in ``w``, ``Re(u^H H'(jw) v)``.

    ``H'(jw) = (C V) diag(-j / (jw - lambda)^2) (V^-1 B)``; ``u``, ``v`` the
    top singular vectors (the derivative of a simple singular value).
    """
    r = 1.0 / (1j * w[:, None] - lam)
    H = (CV * r[:, None, :]) @ ViB + D
    dH = (CV * (-1j * r * r)[:, None, :]) @ ViB
    U, sv, Vh = np.linalg.svd(H)
    slope = np.einsum("kp,kpm,km->k", U[:, :, 0].conj(), dH, Vh[:, 0, :].conj()).real
    ok = np.isfinite(sv[:, 0]) & np.isfinite(slope)
    return np.where(ok, sv[:, 0], -np.inf), np.where(ok, slope, 0.0)


def _illinois_refine(stacks, a, b, best_x, best_f, xtol=1e-10, maxiter=40):
    """Local maxima of ``sigma_max`` on brackets ``[a, b]``: Illinois regula falsi on its slope.

    Where the slope is > 0 at ``a`` and < 0 at ``b`` the bracket holds a
    local maximum; the Illinois variant of regula falsi (Dowell and Jarratt,
    BIT 11(2), 1971) halves the slope kept at an end that stays put twice, so
    it converges superlinearly where plain regula falsi would stall.  Returns
    the best point and value seen per bracket (the sampled ``best_x,
    best_f`` where no sample beat them).
    """
    (_, ga), (_, gb) = _modal_slope(*stacks, a), _modal_slope(*stacks, b)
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


def modal_start(B, C, D, lam, V, wmin, wmax):
    """Frequency of the best modal-sweep value per system (``wmin`` where none is finite).

    Raises ``numpy.linalg.LinAlgError`` when some ``V`` is singular.
    """
    N = B.shape[0]
    w0 = np.full(N, wmin)
    ViB = np.linalg.solve(V, B.astype(complex))
    CV = C @ V
    ws = np.sort(np.concatenate([
        np.broadcast_to([wmin, wmax], (N, 2)),
        np.broadcast_to(np.linspace(wmin, wmax, _MODAL_GRID), (N, _MODAL_GRID)),
        np.clip(np.abs(lam.imag), wmin, wmax),
    ], axis=1), axis=1)
    K = ws.shape[1]
    rep = np.repeat(np.arange(N), K)
    s = _modal_sigma(CV[rep], lam[rep], ViB[rep], D[rep], ws.ravel()).reshape(N, K)
    pad = np.full((N, 1), -np.inf)
    left, right = np.hstack([pad, s[:, :-1]]), np.hstack([s[:, 1:], pad])
    sysi, i = np.nonzero((s > left) & (s >= right) & (s >= _REFINE_WITHIN * s.max(axis=1)[:, None]))
    # brackets end at the nearest *different* samples (pole frequencies repeat)
    prev = np.stack([np.searchsorted(row, row, side="left") - 1 for row in ws])
    nxt = np.stack([np.searchsorted(row, row, side="right") for row in ws])
    a = ws[sysi, np.maximum(prev[sysi, i], 0)]
    b = ws[sysi, np.minimum(nxt[sysi, i], K - 1)]
    best_x, best_f = _illinois_refine((CV[sysi], lam[sysi], ViB[sysi], D[sysi]), a, b,
                                      ws[sysi, i], s[sysi, i])
    order = np.lexsort((best_f, sysi))  # per system, the last is the best
    last = np.r_[sysi[order][1:] != sysi[order][:-1], True] if sysi.size else np.zeros(0, bool)
    w0[sysi[order][last]] = best_x[order][last]
    return w0
