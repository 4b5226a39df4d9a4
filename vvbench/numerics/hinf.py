"""H-infinity norm of a stable continuous-time system on a frequency band.

Three methods share one batched core (a single system is a batch of one):

``"hamiltonian"`` (default)
    The two-step algorithm of Bruinsma and Steinbuch, "A fast algorithm to
    compute the H-infinity norm of a transfer function matrix", Systems &
    Control Letters 14(4), 1990, pp. 287-293, built on the Hamiltonian test of
    Boyd, Balakrishnan and Kabamba, "A bisection method for computing the
    H-infinity norm of a transfer matrix and related problems", Math. Control
    Signals Systems 2(3), 1989, pp. 207-219: ``gamma`` is a singular value of
    ``H(jw)`` iff ``jw`` is an eigenvalue of the Hamiltonian ``M(gamma)``.
    Restricted to a band ``[wmin, wmax]``: only the imaginary eigenvalues with
    ``w`` in the band count, and the band edges are evaluated as candidates
    (as in Bruinsma and Steinbuch's remark on finite frequency intervals).
    It stops with a certificate: no crossing of ``(1 + 2 tol) peak`` in the
    band, so the true band norm lies in ``[peak, (1 + 2 tol) peak]``.
``"sweep"``
    A sampled search: a log grid over the band plus the frequencies
    ``|Im lambda|`` and ``|lambda|`` of every pole in the band (where the
    sharp peaks of lightly damped modes sit), then golden-section refinement
    (Kiefer, "Sequential minimax search for a maximum", Proc. AMS 4(3), 1953)
    of every sampled local maximum within a factor 2 of the best sample.  Cheaper, but with no certificate: a peak
    that falls between samples and away from every pole frequency is missed.
``"modal"``
    The modal start below and nothing more: the best frequency of the modal
    sweep, its gain re-evaluated with the backward-stable solve.  That value
    is the gain at a frequency of the band, so a lower bound of the band
    norm, exact to rounding where it is evaluated; that it is the peak is
    not certified (no Hamiltonian test).  For the points of a search whose
    values only guide it (a branch and bound's sampled points): on 520
    closed loops of ``req2:loop2:band=11-12@initial`` (39 states, the band
    ``[11, 12]`` rad/s) it agreed with the certified value to the last bit,
    at 0.27 of its cost (0.26 against 0.96 ms a point, alone on a 2-core
    machine: ``benchmarks/bench_norms.py``).  On the 200 random 40-state
    systems there (12 modes of damping 0.005, band ``[0, 12]``) it was up
    to 0.96 % low, at 0.28 of the cost.  On an unbounded band, where ``V``
    is singular, or from a given ``start_w``, the certified Hamiltonian
    value is returned instead.

Where the Hamiltonian iteration starts (``start``) only changes how many
iterations it needs; it certifies its result from any lower bound:

``"modal"`` (default on a finite band)
    One eigendecomposition ``A = V diag(lambda) V^-1`` per system (it is
    also the stability test), a cheap modal sweep
    ``(C V) diag(1 / (jw - lambda)) (V^-1 B) + D`` at the band edges, a
    32-point uniform grid (for the broad peaks) and the frequencies
    ``|Im lambda|`` of the poles in the band (near which the peaks of lightly
    damped modes sit), then refinement of every sampled local maximum within
    1 % of the best by the Illinois variant of regula falsi on the analytic
    slope of ``sigma_max`` (Dowell and Jarratt, "A modified regula falsi
    method for computing the root of an equation", BIT 11(2), 1971,
    pp. 168-174).  The best frequency is re-evaluated with the
    backward-stable solve and handed to the iteration, which then mostly
    certifies it in one Hamiltonian eigenvalue problem instead of climbing
    through four or five.  Where ``V`` is singular (a defective ``A``) the
    ``"poles"`` start is used.
``"poles"``
    The band edges and the pole frequencies ``|Im lambda|``, ``|lambda|``,
    evaluated with the backward-stable solve (the start of the ``"sweep"``
    samples).  Used on an unbounded band, where the uniform grid of the
    modal start has no meaning.

On 200 closed loops of the benchmark's ``req2`` (39 states) the modal start
is about 3.5 times faster than the pole start, on the 40-state systems of
``benchmarks/bench_norms.py`` about 1.6 times (medians of paired rounds on a
loaded 2-core machine); the two agree to the certificate
(``tests/numerics/test_hinf.py``).  A nearly singular ``V`` only spoils the
start, never the result.

Why the Hamiltonian is the default: on the benchmark-sized case (40 states,
3x3, 12 modes of damping 0.005, band [0, 12] rad/s, ``benchmarks/bench_norms.py``)
it is both faster (about 5-6 ms against 13-22 ms for the sweep, whose 280-point
grid of 40x40 solves costs more than the three or four 80x80 eigenvalue
problems) and certified; the sweep agreed with it to 1e-11 on 200 such systems.

The returned frequency is the one where ``sigma_max(H(jw))`` was evaluated to
give the returned peak: re-evaluating it reproduces the peak to rounding.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ._validate import as_batch, check_band, require_stable
from .frequency_response import sigma_max_pairs
from .modal import modal_start

#: ``|Re(lambda)| <= _IMAG_TOL * |lambda|`` classifies a Hamiltonian eigenvalue
#: as imaginary.  Generous on purpose: a spurious candidate costs one extra
#: evaluation, a missed one would end the iteration early.
_IMAG_TOL = 1e-6
#: Below this reciprocal condition of ``R = D^T D - gamma^2 I`` the Hamiltonian
#: is replaced by the extended pencil, which needs no inverse of ``R``.
_R_RCOND_MIN = 1e-8
#: Golden ratio conjugate.
_INVPHI = (np.sqrt(5.0) - 1.0) / 2.0

METHODS = ("hamiltonian", "sweep", "modal")
STARTS = ("modal", "poles")


def hinf_norm(A, B=None, C=None, D=None, band=(0.0, np.inf), tol=1e-9,
              method="hamiltonian", start="modal", unstable="raise"):
    """H-infinity norm of a stable continuous-time system on a frequency band.

    ``max_{w in band} sigma_max(C (jw I - A)^-1 B + D)``.

    Parameters
    ----------
    A, B, C, D : array_like or control.StateSpace
        State-space matrices of shapes (n, n), (n, m), (p, n), (p, m)
        (``D=None`` for zero), or one continuous-time ``StateSpace`` as ``A``.
    band : (float, float)
        Frequency band ``(wmin, wmax)`` in rad/s, ``0 <= wmin <= wmax <= inf``.
    tol : float
        Relative tolerance: the true band norm lies in
        ``[peak, (1 + 2 tol) peak]`` (``method="hamiltonian"``).
    method : {"hamiltonian", "sweep", "modal"}
        See the module docstring.
    start : {"modal", "poles"}
        Where the Hamiltonian iteration starts (module docstring); ``"modal"``
        falls back to ``"poles"`` on an unbounded band.  Ignored by the sweep
        and by the modal method.
    unstable : {"raise", "inf"}
        What a system whose ``A`` is not Hurwitz gives: a ``ValueError``, or
        the value ``(inf, nan)`` (for samplers, to which an unstable point is
        a result, not an error).

    Returns
    -------
    peak : float
        ``sigma_max(H(j w_peak))``.
    w_peak : float
        Frequency of the peak in the band; ``inf`` when the supremum is the
        high-frequency limit ``sigma_max(D)`` of an unbounded band.

    Raises
    ------
    ValueError
        If ``A`` has an eigenvalue with ``Re >= 0`` (named in the message;
        with ``unstable="raise"``), or on inconsistent shapes, band or options.

    Notes
    -----
    Bruinsma and Steinbuch, Systems & Control Letters 14 (1990) 287-293;
    Boyd, Balakrishnan and Kabamba, Math. Control Signals Systems 2 (1989)
    207-219.  When ``R = gamma^2 I - D^T D`` is (nearly) singular -- ``gamma``
    close to a singular value of ``D``, possible on a finite band where
    ``sigma_max(D)`` may exceed the band's peak -- the imaginary eigenvalues
    are taken from the extended pencil of order ``2n + p + m`` instead
    (Van Dooren's formulation, see Benner, Sima and Voigt, "L-infinity-norm
    computation for continuous-time descriptor systems using structured
    matrix pencils", IEEE TAC 57(1), 2012).

    Examples
    --------
    Second-order system with ``wn = 2``, ``zeta = 0.1``: peak
    ``1 / (2 zeta sqrt(1 - zeta^2))`` at ``wn sqrt(1 - 2 zeta^2)``.

    >>> import numpy as np
    >>> A = [[0.0, 1.0], [-4.0, -0.4]]; B = [[0.0], [4.0]]; C = [[1.0, 0.0]]
    >>> peak, w = hinf_norm(A, B, C, None)
    >>> bool(np.isclose(peak, 1 / (0.2 * np.sqrt(0.99)), rtol=1e-12))
    True
    >>> bool(np.isclose(w, 2 * np.sqrt(0.98), rtol=1e-6))
    True
    """
    A, B, C, D = as_batch(A, B, C, D, batched=False)
    peak, w = _hinf(A, B, C, D, band, tol, method, start, unstable)
    return float(peak[0]), float(w[0])


def hinf_norm_batch(A, B, C, D=None, band=(0.0, np.inf), tol=1e-9,
                    method="hamiltonian", start="modal", unstable="raise", start_w=None):
    """H-infinity norms on a band of N stable systems of the same dimensions.

    Same as :func:`hinf_norm` with ``A`` of shape (N, n, n), ``B`` (N, n, m),
    ``C`` (N, p, n), ``D`` (N, p, m) or ``None``.  Eigenvalue problems and
    frequency evaluations of all systems are stacked into single LAPACK calls.

    Parameters
    ----------
    start : {"modal", "poles"}
    unstable : {"raise", "inf"}
        As in :func:`hinf_norm`; with ``"inf"`` the stable systems are solved
        together and the others get ``(inf, nan)``.
    start_w : (N,) array, optional
        A frequency in the band per system where the gain is already high
        (e.g. from a cheaper sweep): the Hamiltonian iteration starts from
        the gain there instead of ``start``.  It saves iterations; the result
        is certified from any start.

    Returns
    -------
    peak, w_peak : ndarray, shape (N,)

    Examples
    --------
    The second-order system of :func:`hinf_norm` and an unstable one:

    >>> import numpy as np
    >>> A = np.array([[[0.0, 1.0], [-4.0, -0.4]], [[0.0, 1.0], [-4.0, 0.4]]])
    >>> B = np.array([[[0.0], [4.0]]] * 2); C = np.array([[[1.0, 0.0]]] * 2)
    >>> peak, w = hinf_norm_batch(A, B, C, band=(0.0, 12.0), unstable="inf")
    >>> bool(np.isclose(peak[0], 1 / (0.2 * np.sqrt(0.99)), rtol=1e-12)), float(peak[1]), float(w[1])
    (True, inf, nan)
    """
    A, B, C, D = as_batch(A, B, C, D, batched=True)
    return _hinf(A, B, C, D, band, tol, method, start, unstable, start_w)


def _hinf(A, B, C, D, band, tol, method, start="modal", unstable="raise", start_w=None):
    wmin, wmax = check_band(band)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if start not in STARTS:
        raise ValueError(f"start must be one of {STARTS}, got {start!r}")
    if unstable not in ("raise", "inf"):
        raise ValueError(f"unstable must be 'raise' or 'inf', got {unstable!r}")
    if not 0 < tol < 1:
        raise ValueError(f"tol must be in (0, 1), got {tol!r}")
    # the modal method is the Hamiltonian path from the modal start, stopped before the iteration
    certify = method != "modal"
    if not certify:
        method, start = "hamiltonian", "modal"
    if start_w is not None and method == "hamiltonian":
        w0 = np.asarray(start_w, dtype=float).reshape(-1)
        if w0.shape != (A.shape[0],) or np.any(~np.isfinite(w0)) or np.any((w0 < wmin) | (w0 > wmax)):
            raise ValueError(f"start_w must hold one finite frequency in the band per system, got {start_w!r}")
    modal = (method == "hamiltonian" and start == "modal" and start_w is None
             and np.isfinite(wmax) and A.shape[-1] > 0)
    # the modal start needs the eigenvectors; its eigenvalues are also the stability test
    lam, V = np.linalg.eig(A) if modal else (None, None)
    poles = require_stable(A, poles=lam, unstable=unstable)
    ok = np.all(poles.real < 0, axis=1)
    N = A.shape[0]
    peak, w = np.full(N, np.inf), np.full(N, np.nan)
    if not ok.any():
        return peak, w
    if not ok.all():
        A, B, C, D, poles = A[ok], B[ok], C[ok], D[ok], poles[ok]
        V = None if V is None else V[ok]
        start_w = None if start_w is None else w0[ok]
    elif start_w is not None:
        start_w = w0
    if modal:
        try:
            start_w = modal_start(B, C, D, poles, V, wmin, wmax)
        except np.linalg.LinAlgError:  # a defective A (singular V): the pole frequencies instead
            start_w = None
        if start_w is not None and not certify:  # the gain there, not certified as the peak
            peak[ok], w[ok] = _start_from(A, B, C, D, poles, start_w, wmin, wmax)
            return peak, w
    # without a modal sweep (an unbounded band, a defective A, a given start_w) every method but the
    # sweep certifies
    if start_w is not None and method == "hamiltonian":
        p0, w0 = _start_from(A, B, C, D, poles, start_w, wmin, wmax)
        peak[ok], w[ok] = _bruinsma_steinbuch(A, B, C, D, p0, w0, wmin, wmax, tol)
        return peak, w
    p0, w0 = _candidates(A, B, C, D, poles, wmin, wmax, grid=method == "sweep")
    if method == "hamiltonian":
        p0, w0 = _bruinsma_steinbuch(A, B, C, D, p0, w0, wmin, wmax, tol)
    peak[ok], w[ok] = p0, w0
    return peak, w


def _start_from(A, B, C, D, poles, start_w, wmin, wmax):
    """The gain at ``start_w`` or a band edge, whichever is higher, with the backward-stable solve."""
    N = A.shape[0]
    # the band edges too: a start where the gain is 0 (a zero of the system) would stall
    ws = [start_w, np.full(N, wmin)] + ([np.full(N, wmax)] if np.isfinite(wmax) else [])
    gains = np.stack([sigma_max_pairs(A, B, C, D, np.arange(N), x) for x in ws])
    best = gains.argmax(axis=0)
    p0 = gains[best, np.arange(N)]
    w0 = np.stack(ws)[best, np.arange(N)]
    if np.any(p0 <= 0):
        peak, w = _candidates(A, B, C, D, poles, wmin, wmax, grid=False)
        p0, w0 = np.where(p0 > 0, p0, peak), np.where(p0 > 0, w0, w)
    return p0, w0


def _pole_frequencies(poles, wmin, wmax):
    """``|Im lambda|`` and ``|lambda|`` of every pole, clipped to the band: (N, 2n)."""
    return np.clip(np.concatenate([np.abs(poles.imag), np.abs(poles)], axis=1), wmin, wmax)


def _sweep_grid(poles, wmin, wmax, points=200):
    """Per-system log grid over the band, scaled on the poles: (N, points)."""
    N = poles.shape[0]
    mag = np.abs(poles) if poles.shape[1] else np.ones((N, 1))
    lo = np.maximum(0.01 * np.maximum(mag.min(axis=1), 1e-8), wmin)
    hi = np.minimum(100.0 * np.maximum(mag.max(axis=1), 1e-8), wmax)
    hi = np.maximum(hi, lo)
    t = np.linspace(0.0, 1.0, points)
    grid = np.exp(np.log(lo)[:, None] + t * (np.log(hi) - np.log(lo))[:, None])
    return np.clip(grid, wmin, wmax)


def _candidates(A, B, C, D, poles, wmin, wmax, grid):
    """Best sampled frequency per system, refined by golden section if ``grid``.

    Samples: the finite band edges, the pole frequencies in the band, and with
    ``grid`` a log grid (the sweep method).  With ``grid`` every sampled local
    maximum is refined inside its neighbouring samples.
    """
    N = A.shape[0]
    edges = np.array([wmin] + ([wmax] if np.isfinite(wmax) else []))
    parts = [np.broadcast_to(edges, (N, edges.size)), _pole_frequencies(poles, wmin, wmax)]
    if grid:
        parts.append(_sweep_grid(poles, wmin, wmax))
    ws = np.sort(np.concatenate(parts, axis=1), axis=1)
    K = ws.shape[1]
    s = sigma_max_pairs(A, B, C, D, np.repeat(np.arange(N), K), ws.ravel()).reshape(N, K)
    k = np.argmax(s, axis=1)
    peak, w = s[np.arange(N), k], ws[np.arange(N), k]
    if grid and K > 1:
        left = np.concatenate([np.full((N, 1), -np.inf), s[:, :-1]], axis=1)
        right = np.concatenate([s[:, 1:], np.full((N, 1), -np.inf)], axis=1)
        # refine the local maxima within a factor 2 of the best sample: a sample at a mode's
        # |Im lambda| is within O(zeta) of that mode's peak, so no other can win
        sysi, i = np.nonzero((s > left) & (s >= right) & (s >= 0.5 * peak[:, None]))
        # brackets end at the nearest *different* samples: pole frequencies come in
        # conjugate pairs and clipping repeats the edges, so samples repeat
        prev = np.stack([np.searchsorted(row, row, side="left") - 1 for row in ws])
        nxt = np.stack([np.searchsorted(row, row, side="right") for row in ws])
        lo = ws[sysi, np.maximum(prev[sysi, i], 0)]
        hi = ws[sysi, np.minimum(nxt[sysi, i], K - 1)]
        peak, w = _golden_refine(A, B, C, D, sysi, lo, hi, peak, w)
    if not np.isfinite(wmax):  # high-frequency limit sigma_max(D)
        sD = np.linalg.svd(D, compute_uv=False)[:, 0] if min(D.shape[1:]) else np.zeros(N)
        at_inf = sD > peak
        peak, w = np.where(at_inf, sD, peak), np.where(at_inf, np.inf, w)
    return peak, w


def _golden_refine(A, B, C, D, sysi, lo, hi, peak, w, xtol=1e-10):
    """Golden-section maximization of ``sigma_max`` on brackets ``[lo, hi]`` of systems ``sysi``.

    All brackets advance together, one stacked evaluation per iteration; the
    best value found per system replaces ``(peak, w)`` where it is higher.
    Stops when every bracket is narrower than ``xtol`` relative to its centre:
    near a peak of half-width ``zeta w`` the value is then within about
    ``(xtol / zeta)^2`` of the maximum.
    """
    peak, w = peak.copy(), w.copy()
    if sysi.size == 0:
        return peak, w
    f = lambda x: sigma_max_pairs(A, B, C, D, sysi, x)  # noqa: E731
    a, b = lo.astype(float), hi.astype(float)
    c, d = b - _INVPHI * (b - a), a + _INVPHI * (b - a)
    fc, fd = sigma_max_pairs(A, B, C, D, np.r_[sysi, sysi], np.r_[c, d]).reshape(2, -1)
    best_f, best_x = np.where(fc >= fd, fc, fd), np.where(fc >= fd, c, d)
    scale = np.maximum(0.5 * (a + b), 1e-12)
    width = np.max((b - a) / scale)
    iters = int(np.ceil(np.log(max(width, xtol) / xtol) / -np.log(_INVPHI)))
    for _ in range(iters):
        left = fc >= fd  # the maximum is in [a, d]
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c, d, fc, fd = (np.where(left, b - _INVPHI * (b - a), d),
                        np.where(left, c, a + _INVPHI * (b - a)),
                        np.where(left, np.nan, fd), np.where(left, fc, np.nan))
        x = np.where(left, c, d)
        fx = f(x)
        fc, fd = np.where(left, fx, fc), np.where(left, fd, fx)
        better = fx > best_f
        best_f, best_x = np.where(better, fx, best_f), np.where(better, x, best_x)
    order = np.lexsort((best_f, sysi))  # per system, the last is the best
    last = np.r_[sysi[order][1:] != sysi[order][:-1], True]
    k, fk, xk = sysi[order][last], best_f[order][last], best_x[order][last]
    up = fk > peak[k]
    peak[k[up]], w[k[up]] = fk[up], xk[up]
    return peak, w


def _bruinsma_steinbuch(A, B, C, D, peak, w, wmin, wmax, tol, maxiter=60):
    """Bruinsma-Steinbuch iteration from the lower bounds ``peak`` reached at ``w``."""
    peak, w = peak.copy(), w.copy()
    active = np.flatnonzero((peak > 0) & np.isfinite(w))
    for _ in range(maxiter):
        if active.size == 0:
            break
        gamma = (1.0 + 2.0 * tol) * peak[active]
        crossings = _imaginary_crossings(A[active], B[active], C[active], D[active], gamma)
        sysi, mids = [], []
        for j, wc in enumerate(crossings):
            wc = wc[(wc >= wmin) & (wc <= wmax)]
            if wc.size == 0:
                continue
            edges = [wmin] + ([wmax] if np.isfinite(wmax) else [])
            pts = np.unique(np.concatenate([edges, wc]))
            mids.append(0.5 * (pts[:-1] + pts[1:]))
            sysi.append(np.full(pts.size - 1, active[j]))
        if not mids:
            break
        sysi, mids = np.concatenate(sysi), np.concatenate(mids)
        s = sigma_max_pairs(A, B, C, D, sysi, mids)
        order = np.lexsort((s, sysi))
        last = np.r_[sysi[order][1:] != sysi[order][:-1], True]
        k, sk, wk = sysi[order][last], s[order][last], mids[order][last]
        up = sk > peak[k]
        peak[k[up]], w[k[up]] = sk[up], wk[up]
        # continue only where a midpoint rose above gamma: a genuine crossing
        gamma_k = gamma[np.searchsorted(active, k)]  # active is sorted
        active = k[sk > gamma_k]
    return peak, w


def _imaginary_crossings(A, B, C, D, gamma):
    """Per system, the ``w >= 0`` with ``jw`` an eigenvalue of the Hamiltonian at ``gamma``."""
    N, n = A.shape[:2]
    m, p = B.shape[2], C.shape[1]
    sD = np.linalg.svd(D, compute_uv=False) if min(m, p) else np.zeros((N, 0))
    g2 = gamma ** 2
    gap = np.min(np.abs(sD ** 2 - g2[:, None]), axis=1, initial=np.inf) / g2
    # singular values of D beyond min(p, m) are zero: R or S then has -gamma^2
    gap = np.minimum(gap, 1.0)
    ham = gap >= _R_RCOND_MIN
    eigs = [None] * N
    if ham.any():
        k = np.flatnonzero(ham)
        H = _hamiltonian(A[k], B[k], C[k], D[k], gamma[k])
        for j, lam in zip(k, np.linalg.eigvals(H)):
            eigs[j] = lam
    for j in np.flatnonzero(~ham):
        M, E = _extended_pencil(A[j], B[j], C[j], D[j], gamma[j])
        lam = scipy.linalg.eigvals(M, E)
        eigs[j] = lam[np.isfinite(lam)]
    out = []
    for lam in eigs:
        imag = np.abs(lam.real) <= _IMAG_TOL * np.maximum(np.abs(lam), 1e-300)
        out.append(np.abs(lam.imag[imag]))
    return out


def _hamiltonian(A, B, C, D, gamma):
    """Stacked Hamiltonians ``M(gamma)`` (Boyd, Balakrishnan and Kabamba, 1989, eq. (2)).

    With ``R = D^T D - gamma^2 I`` and ``S = D D^T - gamma^2 I``::

        M = [[A - B R^-1 D^T C,       -gamma B R^-1 B^T      ],
             [gamma C^T S^-1 C,       -(A - B R^-1 D^T C)^T  ]]
    """
    m, p = B.shape[2], C.shape[1]
    g = gamma[:, None, None]
    Dt = np.swapaxes(D, 1, 2)
    R = Dt @ D - g ** 2 * np.eye(m)
    S = D @ Dt - g ** 2 * np.eye(p)
    RiDtC = np.linalg.solve(R, Dt @ C)
    RiBt = np.linalg.solve(R, np.swapaxes(B, 1, 2))
    SiC = np.linalg.solve(S, C)
    F = A - B @ RiDtC
    top = np.concatenate([F, -g * (B @ RiBt)], axis=2)
    bot = np.concatenate([g * (np.swapaxes(C, 1, 2) @ SiC), -np.swapaxes(F, 1, 2)], axis=2)
    return np.concatenate([top, bot], axis=1)


def _extended_pencil(A, B, C, D, gamma):
    """Pencil ``(M, E)`` of order ``2n + p + m`` whose finite eigenvalues ``jw`` mark
    ``gamma`` as a singular value of ``H(jw)``, with no inverse of ``R``.

    From ``H v = gamma u``, ``H^* u = gamma v`` with ``x = (jwI - A)^-1 B v``,
    ``z = (-jwI - A^T)^-1 C^T u``: ``jw x = A x + B v``, ``jw z = -A^T z - C^T u``,
    ``0 = C x + D v - gamma u``, ``0 = B^T z + D^T u - gamma v``.
    """
    n, m, p = A.shape[0], B.shape[1], C.shape[0]
    Z = np.zeros
    M = np.block([
        [A, Z((n, n)), B, Z((n, p))],
        [Z((n, n)), -A.T, Z((n, m)), -C.T],
        [C, Z((p, n)), D, -gamma * np.eye(p)],
        [Z((m, n)), B.T, -gamma * np.eye(m), D.T],
    ])
    E = np.zeros_like(M)
    E[:2 * n, :2 * n] = np.eye(2 * n)
    return M, E
