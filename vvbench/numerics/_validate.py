"""Shape and stability checks shared by the norm kernels.

Every public kernel of :mod:`vvbench.numerics` accepts one system
``(A, B, C, D)`` with ``A`` of shape ``(n, n)``, or a batch of systems of the
same dimensions with ``A`` of shape ``(N, n, n)``.  The helpers below turn the
inputs into float arrays with a leading batch axis and say clearly what is
wrong when the shapes do not fit.
"""

from __future__ import annotations

import numpy as np


def as_batch(A, B, C, D=None, *, batched: bool):
    """Return ``(A, B, C, D)`` as float arrays of shapes (N,n,n), (N,n,m), (N,p,n), (N,p,m).

    ``D=None`` means a zero feedthrough.  ``batched`` says whether the caller
    expects a leading batch axis (``hinf_norm_batch``) or not (``hinf_norm``).
    """
    if B is None and C is None and hasattr(A, "A") and hasattr(A, "dt"):
        A, B, C, D = _statespace_matrices(A)
    A, B, C = (np.asarray(X, dtype=float) for X in (A, B, C))
    nd = 3 if batched else 2
    what = "(N, n, n)" if batched else "(n, n)"
    if A.ndim != nd or A.shape[-1] != A.shape[-2]:
        raise ValueError(f"A must have shape {what}, got {A.shape}")
    if not batched:
        A, B, C = A[None], B[None], C[None]
        D = None if D is None else np.asarray(D, dtype=float)[None]
    N, n = A.shape[0], A.shape[-1]
    if B.ndim != 3 or B.shape[:2] != (N, n):
        raise ValueError(f"B must have shape {'(N, n, m)' if batched else '(n, m)'} with "
                         f"N={N}, n={n}, got {B.shape[int(not batched):]}")
    if C.ndim != 3 or C.shape[0] != N or C.shape[2] != n:
        raise ValueError(f"C must have shape {'(N, p, n)' if batched else '(p, n)'} with "
                         f"N={N}, n={n}, got {C.shape[int(not batched):]}")
    m, p = B.shape[2], C.shape[1]
    if D is None:
        D = np.zeros((N, p, m))
    else:
        D = np.asarray(D, dtype=float)
        if D.shape != (N, p, m):
            raise ValueError(f"D must have shape {'(N, p, m)' if batched else '(p, m)'} with "
                             f"p={p}, m={m}, got {D.shape[int(not batched):]}")
    for name, X in zip("ABCD", (A, B, C, D)):
        if not np.all(np.isfinite(X)):
            raise ValueError(f"{name} has non-finite entries")
    return A, B, C, D


def _statespace_matrices(sys):
    """``(A, B, C, D)`` of a continuous-time :class:`control.StateSpace`."""
    if getattr(sys, "dt", 0) not in (0, None):
        raise ValueError(f"only continuous-time systems are supported, got dt={sys.dt}")
    return sys.A, sys.B, sys.C, sys.D


def is_stable(A) -> bool | np.ndarray:
    """Whether a continuous-time state matrix is Hurwitz (all eigenvalues in Re < 0).

    Parameters
    ----------
    A : array_like, shape (n, n) or (N, n, n)

    Returns
    -------
    bool or ndarray of bool, shape (N,)
        ``True`` where every eigenvalue has a strictly negative real part.
        An empty (0 x 0) state matrix is stable.
    """
    A = np.asarray(A, dtype=float)
    if A.ndim not in (2, 3) or A.shape[-1] != A.shape[-2]:
        raise ValueError(f"A must have shape (n, n) or (N, n, n), got {A.shape}")
    if A.shape[-1] == 0:
        return True if A.ndim == 2 else np.ones(A.shape[0], dtype=bool)
    stable = np.all(np.linalg.eigvals(A).real < 0, axis=-1)
    return bool(stable) if A.ndim == 2 else stable


def require_stable(A: np.ndarray, poles: np.ndarray | None = None, unstable: str = "raise") -> np.ndarray:
    """Eigenvalues of the batch ``A`` (N, n, n), or ``poles`` if already computed.

    With ``unstable="raise"``, ``ValueError`` naming the first eigenvalue with
    ``Re >= 0``; with ``"inf"`` the caller sorts the systems out itself.
    """
    if poles is None:
        poles = np.linalg.eigvals(A) if A.shape[-1] else np.zeros(A.shape[:1] + (0,), complex)
    bad = np.argwhere(poles.real >= 0)
    if bad.size and unstable == "raise":
        k, i = bad[0]
        where = f"system {k}: " if A.shape[0] > 1 else ""
        raise ValueError(
            f"{where}the system is not stable: eigenvalue {poles[k, i]:.6g} of A has "
            f"real part >= 0 (the norm is infinite or undefined)")
    return poles


def check_band(band) -> tuple[float, float]:
    """``(wmin, wmax)`` with ``0 <= wmin <= wmax <= inf``."""
    try:
        wmin, wmax = (float(x) for x in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be a pair (wmin, wmax), got {band!r}") from None
    if not (0.0 <= wmin <= wmax) or np.isnan(wmax) or np.isinf(wmin):
        raise ValueError(f"band must satisfy 0 <= wmin <= wmax <= inf, got {band!r}")
    return wmin, wmax
