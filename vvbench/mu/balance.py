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


def osborne_scaling(M, structure, n_out: int = 0, n_in: int = 0, sweeps: int = 100,
                    tol: float = 1e-8) -> np.ndarray:
    """Per-block Osborne balancing of ``M``: one positive scalar per block.

    Minimizes ``sum_ij ||M_ij||_F^2 d_i^2 / d_j^2`` (the Frobenius norm of
    ``S M S^-1`` with ``S = blkdiag(d_i I)``) by Osborne's coordinate
    iteration (Osborne 1960), one block row/column at a time.  With
    performance channels, the last scalar is the performance block's and the
    result is normalized so that it equals one.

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
    floor = 1e-300 + 1e-30 * B.max()
    x = np.ones(k)  # x_i = d_i^2
    for _ in range(sweeps):
        x_old = x.copy()
        for i in range(k):
            num = B[:, i] @ x + floor
            den = B[i, :] @ (1.0 / x) + floor
            x[i] = np.sqrt(num / den)
        x /= x.max()
        if np.max(np.abs(np.log(x / x_old))) < tol:
            break
    if n_out or n_in:
        x = x / x[-1]
    return np.sqrt(x)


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
    # only, and 0.1 % in log is plenty (Gauss-Seidel needs ~50 sweeps for it here).
    # Balancing to the optimum does not narrow prob-mu's intervals although it is cheaper:
    # Newton's method on log d, run at the same time as these sweeps (one worker each,
    # 300 s, Req2 loop 2), left 1.117 against 0.989 points on one seed and 0.895 against
    # 0.935 on another (README, the prob-mu changes not kept).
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
