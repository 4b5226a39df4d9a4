"""Vectorized frequency responses of batches of state-space systems."""

from __future__ import annotations

import numpy as np

# Above this condition number of the eigenvector matrix, the modal formula
# loses more than ~1e-16 * cond digits; 1e6 keeps errors near 1e-10.
_EIG_COND_MAX = 1e6
_CHUNK_BYTES = 256 * 2**20


def ss_freqresp(A, B, C, D, w, *, method: str = "solve") -> np.ndarray:
    """``H(jw) = C (jw I - A)^-1 B + D`` for a batch of systems and frequencies.

    Parameters
    ----------
    A : (N, n, n) array
    B : (N, n, m) array
    C : (N, p, n) array
    D : (N, p, m) array
    w : (K,) array
        Frequencies in rad/s.
    method : {"solve", "eig", "auto"}
        ``"solve"``: an LU solve of ``(jw I - A) X = B`` per system and
        frequency (backward stable, Golub and Van Loan, *Matrix
        Computations*, 4th ed., sec. 3.3), in chunks that bound the memory.
        ``"eig"``: the modal formula ``C V diag(1/(jw - lambda)) V^-1 B + D``
        (one eigendecomposition per system, then O(n) per frequency).
        ``"auto"``: ``"eig"`` for the systems whose eigenvector matrix has a
        condition number below 1e6, ``"solve"`` for the others.
        The modal formula is much faster on batches but sums O(1) residue
        terms: where the response is small (an input sensitivity at low
        frequency, ``|S| ~ 1e-5``) its relative error grows as
        ``eps cond(V) / |H|`` (3e-8 seen on Req2 at 1e-3 rad/s, against 6e-10
        for ``"solve"``; a Schur-form back substitution, even after
        balancing, gave 1e-7).  The default is therefore ``"solve"``.

    Returns
    -------
    (N, K, p, m) complex array
    """
    A, B, C, D = (np.asarray(x) for x in (A, B, C, D))
    if A.ndim == 2:
        A, B, C, D = A[None], B[None], C[None], D[None]
    N, n, _ = A.shape
    p, m = D.shape[1:]
    w = np.asarray(w, dtype=float)
    if method not in ("auto", "solve", "eig"):
        raise ValueError(f"method {method!r} is not 'solve', 'eig' or 'auto'")
    if n == 0:
        return np.broadcast_to(D[:, None].astype(complex), (N, len(w), p, m)).copy()
    out = np.empty((N, len(w), p, m), dtype=complex)
    todo = np.arange(N)
    if method in ("auto", "eig"):
        lam, V = np.linalg.eig(A)
        cond = np.linalg.cond(V)
        good = cond < _EIG_COND_MAX if method == "auto" else np.ones(N, bool)
        idx = np.flatnonzero(good)
        if idx.size:
            VB = np.linalg.solve(V[idx], B[idx].astype(complex))  # (Ng, n, m)
            CV = C[idx] @ V[idx]  # (Ng, p, n)
            R = 1.0 / (1j * w[None, :, None] - lam[idx][:, None, :])  # (Ng, K, n)
            out[idx] = np.einsum("gpn,gkn,gnm->gkpm", CV, R, VB, optimize=True) + D[idx][:, None]
        todo = np.flatnonzero(~good)
    if todo.size:
        # chunks of systems and frequencies keep the (c, k, n, n) stack near _CHUNK_BYTES
        per_pair = 16 * n * (n + m)
        kf = max(1, min(len(w), _CHUNK_BYTES // per_pair))
        per = max(1, _CHUNK_BYTES // (per_pair * kf))
        eye = np.eye(n)
        for s in range(0, todo.size, per):
            ii = todo[s : s + per]
            for f in range(0, len(w), kf):
                wk = w[f : f + kf]
                Z = 1j * wk[None, :, None, None] * eye - A[ii][:, None]  # (c, k, n, n)
                X = np.linalg.solve(Z, np.broadcast_to(B[ii][:, None], Z.shape[:2] + (n, m)))
                out[ii, f : f + kf] = C[ii][:, None] @ X + D[ii][:, None]
    return out

