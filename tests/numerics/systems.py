"""Test systems for the norm kernels: lightly damped modal systems in a dense basis."""

from __future__ import annotations

import control
import numpy as np
import scipy.linalg
import scipy.optimize


def second_order(wn, zeta):
    """``wn^2 / (s^2 + 2 zeta wn s + wn^2)`` in controllable canonical form."""
    A = np.array([[0.0, 1.0], [-wn ** 2, -2.0 * zeta * wn]])
    return A, np.array([[0.0], [wn ** 2]]), np.array([[1.0, 0.0]]), np.zeros((1, 1))


def random_modal(rng, *, modes, reals, p, m, zeta=0.005, wrange=(0.3, 40.0), feedthrough=False):
    """A stable system with ``modes`` second-order modes of damping ``zeta`` (frequencies
    log-uniform in ``wrange``) and ``reals`` real poles, in a random orthogonal basis so
    that ``A`` is dense."""
    blocks = [np.array([[0.0, 1.0], [-w ** 2, -2 * zeta * w]])
              for w in np.exp(rng.uniform(*np.log(wrange), size=modes))]
    blocks += [np.array([[-a]]) for a in np.exp(rng.uniform(np.log(0.1), np.log(50.0), size=reals))]
    A = scipy.linalg.block_diag(*blocks)
    n = A.shape[0]
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    B = rng.standard_normal((n, m))
    C = rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if feedthrough else np.zeros((p, m))
    return Q @ A @ Q.T, Q @ B, C @ Q.T, D


def control_sigma(sys, w):
    """``sigma_max`` of python-control's own evaluation (``StateSpace.horner``) at ``w``."""
    H = np.moveaxis(sys.horner(1j * np.atleast_1d(np.asarray(w, float))), -1, 0)
    return np.linalg.svd(H, compute_uv=False)[:, 0]


def dense_sweep_peak(A, B, C, D, band, points=20000):
    """Independent reference: python-control evaluation on a dense log grid of the band
    (relative spacing below 1e-3, well under the half-width 0.005 of a mode's peak), then
    bounded Brent refinement of the ten highest local maxima."""
    sys = control.ss(A, B, C, D)
    wmin, wmax = band
    lo = max(wmin, 1e-4)
    w = np.unique(np.r_[wmin, np.geomspace(lo, wmax, points), wmax])
    s = control_sigma(sys, w)
    i = np.flatnonzero(np.r_[True, s[1:] > s[:-1]] & np.r_[s[:-1] >= s[1:], True])
    best, wbest = s.max(), w[s.argmax()]
    for k in i[np.argsort(s[i])[-10:]]:
        a, b = w[max(k - 1, 0)], w[min(k + 1, w.size - 1)]
        if b <= a:
            continue
        r = scipy.optimize.minimize_scalar(lambda x: -control_sigma(sys, x)[0], bounds=(a, b),
                                           method="bounded", options={"xatol": 1e-12 * b})
        if -r.fun > best:
            best, wbest = -r.fun, r.x
    return best, wbest


def exact_sigma(A, B, C, D, w, dps=40):
    """``sigma_max(H(jw))`` in 40-digit arithmetic (mpmath) for the float data as given:
    the reference for the accuracy of a double-precision evaluation."""
    import mpmath as mp

    with mp.workdps(dps):
        n = A.shape[0]
        M = mp.matrix(n, n)
        for i in range(n):
            for j in range(n):
                M[i, j] = (1j * mp.mpf(w) if i == j else 0) - mp.mpf(A[i, j])
        H = mp.matrix(C.tolist()) * (mp.inverse(M) * mp.matrix(B.tolist())) + mp.matrix(D.tolist())
        return float(max(mp.svd_c(H, compute_uv=False)))


def recheck_tolerance(A, w):
    """Relative accuracy to expect of a backward-stable double evaluation of ``H(jw)``:
    ``eps * cond(jwI - A)`` (first-order perturbation bound for the solve, Higham,
    *Accuracy and Stability of Numerical Algorithms*, 2002, Thm 7.2), at least 1e-12."""
    kappa = np.linalg.cond(1j * w * np.eye(A.shape[0]) - A)
    return max(1e-12, 4 * np.finfo(float).eps * kappa)
