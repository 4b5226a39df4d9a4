"""Osborne balancing of a matrix over a block structure.

The diagonal similarity ``T M T^-1`` that commutes with the uncertainty leaves
mu unchanged; choosing it to minimize a Frobenius norm (Osborne, "On
pre-conditioning of matrices", J. ACM 7, 1960, in the block form of Packard &
Doyle, "The complex structured singular value", Automatica 29(1), 1993, sec.
9) gives a cheap upper bound ``sigma_max(T M T^-1)`` and a well-conditioned
matrix for the D-G solvers of :mod:`vvbench.mu.upper`.
"""

from __future__ import annotations

import numpy as np

from vvbench.lft.structure import Block, BlockStructure

from ._core import check_matrix, check_structure
from .certificate import make_certificate

#: Name of the performance block appended for the worst-case gain.
_PERF = "__performance__"


def _augmented(structure: BlockStructure, n_out: int, n_in: int) -> BlockStructure:
    """The structure with the performance channels as one more full block (gain problems)."""
    if n_out or n_in:
        return structure.append(Block(_PERF, "full", max(n_in, 1), max(n_out, 1)))
    return structure


def osborne_scaling(M, structure, n_out: int = 0, n_in: int = 0, max_iter: int = 50,
                    tol: float = 1e-8) -> np.ndarray:
    """Per-block Osborne balancing of ``M``: one positive scalar per block.

    Minimizes ``f(x) = sum_ij ||M_ij||_F^2 x_i / x_j`` (the squared Frobenius
    norm of ``S M S^-1`` with ``S = blkdiag(d_i I)``, ``x_i = d_i^2``) over
    positive ``x``: Osborne's objective (Osborne 1960), which is convex in
    ``u = log x`` (Kalantari, Khachiyan & Shokoufandeh, "On the complexity of
    matrix balancing", SIAM J. Matrix Anal. Appl. 18(2), 1997), a sum of
    exponentials of ``u_i - u_j``.  Newton's method with a backtracking line
    search (Boyd & Vandenberghe, *Convex Optimization*, 2004, sec. 9.5)
    solves it: the Hessian is the Laplacian of the blocks' coupling graph
    with weights ``W_ij + W_ji``, ``W_ij = ||M_ij||^2 x_i / x_j``, and a
    term ``floor (x_i + 1 / x_i)`` keeps blocks that nothing couples at
    one.  Osborne's own coordinate iteration (one block row and column at
    a time) converges linearly; from Python it cost eight times as much on
    the channel-wise structures of Req2's loop LFR (26 to 27 blocks; 3.7 ms
    against 0.45 ms a call, stopped at the same 1e-3 in log, where it was
    still up to 0.14 % above the optimum that Newton reaches to rounding).  With performance
    channels, the last scalar is the performance block's and the result is
    normalized so that it equals one.

    Parameters
    ----------
    max_iter : int
        Newton steps at most (they converge quadratically: a few suffice).
    tol : float
        Stop when a step moves no ``log x_i`` by more than this.

    Returns
    -------
    d : (k,) or (k + 1,) ndarray
    """
    structure = check_structure(structure)
    M = check_matrix(M, structure, n_out, n_in, stack=False)
    aug = _augmented(structure, n_out, n_in)
    zs = aug.slices("cols")
    ws = aug.slices("rows")
    if n_out or n_in:
        zs[-1] = slice(structure.cols, structure.cols + n_out)
        ws[-1] = slice(structure.rows, structure.rows + n_in)
    k = len(aug)
    # block sums of |M|^2 as one product with the blocks' indicator matrices
    Pz = np.zeros((k, M.shape[0]))
    Pw = np.zeros((k, M.shape[1]))
    for i, (zi, wi) in enumerate(zip(zs, ws)):
        Pz[i, zi] = 1.0
        Pw[i, wi] = 1.0
    B = Pz @ (np.abs(M) ** 2) @ Pw.T
    np.fill_diagonal(B, 0.0)
    u = _newton_balance(B, 1e-300 + 1e-30 * B.max(), max_iter, tol)
    x = np.exp(u - (u[-1] if (n_out or n_in) else u.max()))
    return np.sqrt(x)


def _newton_balance(B, floor: float, max_iter: int, tol: float) -> np.ndarray:
    """``u = log x`` minimizing ``sum_ij B_ij e^(u_i - u_j) + floor sum_i (e^u_i + e^-u_i)``
    (:func:`osborne_scaling`), by damped Newton steps from ``u = 0``."""
    k = len(B)

    def f(u):
        e = np.exp(u)
        return e @ B @ (1.0 / e) + floor * np.sum(e + 1.0 / e)

    u = np.zeros(k)
    fu = f(u)
    diag = np.diag_indices(k)
    with np.errstate(over="ignore", invalid="ignore"):
        for _ in range(max_iter):
            e = np.exp(u)
            W = e[:, None] * B / e[None, :]
            g = W.sum(axis=1) - W.sum(axis=0) + floor * (e - 1.0 / e)
            S = W + W.T
            H = -S
            deg = S.sum(axis=1)
            # the Laplacian is singular along u + c: a relative nudge fixes the level
            H[diag] += deg + floor * (e + 1.0 / e) + 1e-12 * deg.max()
            try:
                step = np.linalg.solve(H, -g)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(step)):
                break
            # Backtracking; near the optimum the decrease of f drops below its rounding (blocks
            # coupled a million times more weakly than the rest), and the full step is taken.
            a, slack = 1.0, 1e-13 * abs(fu)
            while True:
                fn = f(u + a * step)
                if fn <= fu + slack or a < 1e-8:
                    break
                a *= 0.5
            if not fn <= fu + slack:
                break
            u, fu = u + a * step, fn
            if np.max(np.abs(a * step)) < tol:
                break
    return u


def channel_scaling(M, structure, n_out: int = 0, n_in: int = 0, **kwargs) -> list[np.ndarray]:
    """Osborne balancing of ``M`` channel by channel inside repeated scalar blocks.

    For a repeated scalar block ``delta I_r`` any invertible ``T_i`` commutes
    with the block, so the balancing may give each of its ``r`` channels a
    scale of its own (``T_i = diag(t)``); a full block keeps one scalar.  This
    is :func:`osborne_scaling` on the structure with every repetition split
    into a ``1 x 1`` block.  It matters where channels of one block differ by
    decades (the rotation block ``sigma4 I16`` of the full set: the balanced
    matrix has norm 0.2 channel-wise against 35 block-wise at 0.12 rad/s,
    where the D-G solve then fails).

    Returns
    -------
    list of ndarray
        Per block: the ``r`` channel scales of a repeated scalar block, the
        one scalar of a full block; normalized so that the performance
        block's scale is one.
    """
    structure = check_structure(structure)
    parts = []
    for b in structure:
        if b.is_scalar:
            parts.extend(Block(f"{b.name}#{k}", b.kind, 1, 1) for k in range(b.rows))
        else:
            parts.append(b)
    # Any positive scales give an exact similarity: balance matters for conditioning
    # only, and 0.1 % in log is plenty.
    kwargs.setdefault("tol", 1e-3)
    d = osborne_scaling(M, BlockStructure(parts), n_out, n_in, **kwargs)
    out, k = [], 0
    for b in structure:
        n = b.rows if b.is_scalar else 1
        out.append(np.asarray(d[k:k + n], float))
        k += n
    return out


def scaling_vectors(structure, scaling, n_out: int = 0, n_in: int = 0):
    """Row and column scale vectors of ``T_l M T_r^-1`` for per-block ``scaling``.

    ``scaling[i]`` is a positive number (``d_i I``) or, for a repeated scalar
    block, ``r`` positive numbers (``diag(t)``, see :func:`channel_scaling`).
    The performance channels get one.
    """
    rows, cols = [], []
    if len(scaling) != len(structure):
        raise ValueError(f"expected one scaling per block ({len(structure)}), got {len(scaling)}")
    for b, x in zip(structure, scaling):
        x = np.atleast_1d(np.asarray(x, float))
        if x.size == 1:
            rows.append(np.full(b.cols, x[0]))
            cols.append(np.full(b.rows, x[0]))
        elif b.is_scalar and x.size == b.rows:
            rows.append(x)
            cols.append(x)
        else:
            raise ValueError(f"scaling of block {b.name!r} must be 1 number"
                             + (f" or {b.rows}" if b.is_scalar else "") + f", got {x.size}")
        if not np.all(np.isfinite(x)) or np.any(x <= 0):
            raise ValueError(f"scaling of block {b.name!r} must be positive and finite, got {x}")
    return (np.concatenate(rows + [np.ones(n_out)]), np.concatenate(cols + [np.ones(n_in)]))


def osborne_certificate(M, structure, n_out: int, n_in: int, kind: str):
    """The certificate of the channel-wise balancing: ``D = diag(t^2)``, ``G = 0``.

    ``diag(t^2)`` on a repeated scalar block is an admissible D scaling, so
    the balancing of :func:`channel_scaling` is itself a certified bound.
    """
    t = channel_scaling(M, structure, n_out, n_in)
    D = [np.diag(ti**2).astype(complex) if b.is_scalar else np.array([[ti[0] ** 2]], complex)
         for b, ti in zip(structure, t)]
    G = [None] * len(structure)
    return make_certificate(M, structure, D, G, kind, n_out, n_in, method="osborne")
