"""A certified lower bound of a column's norm over the uncertainty: ``||F(Delta) v|| > b`` for all ``Delta``.

For an upper LFT at one frequency, ``F(Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12`` with
``Delta = blkdiag(delta_i I)`` real in ``[-1, 1]``, and a fixed unit vector ``v``, write ``x = (p,
e)`` (the parameter channels' outputs and a scalar input), ``q = M11 p + M12 v e`` and ``y = M21 p
+ M22 v e``.  With the D-G multipliers of real repeated scalars (Fan, Tits & Doyle, IEEE TAC
36(1), 1991), per block ``D_i >= 0`` and ``G_i`` Hermitian, the quadratic form::

    Q(x) = sum_i [q_i' D_i q_i - p_i' D_i p_i + j (p_i' G_i q_i - q_i' G_i p_i)]

equals ``sum_i (1 - delta_i^2) q_i' D_i q_i >= 0`` wherever ``p = Delta q``.  So if::

    Phi(D, G) = [M21, M22 v]' [M21, M22 v] / b^2 - e_e e_e' - Q  >  0     (as a matrix on x)

then at every ``Delta`` of the box with ``I - M11 Delta`` invertible, ``x = (p, 1)`` gives
``|y|^2 / b^2 - 1 > Q(x) >= 0``: ``||F(Delta) v|| > b`` (the S-procedure: Boyd, El Ghaoui, Feron
& Balakrishnan, *Linear Matrix Inequalities in System and Control Theory*, SIAM 1994, sec. 2.6.3).
Where ``I - M11 Delta`` is singular, ``F`` has a pole at the frequency: on a closed loop, a point
that is not stable.

Since ``||F v|| >= |u' F v|`` for every unit ``u``, this holds wherever the scalar test through
the inverse of ``u' F v`` with fixed ``u`` does (the rows of ``[M21, M22 v]`` that ``u`` picks are
all of them here), and the same multipliers serve every output direction, which may turn with
``Delta``.  Then ``sigma_max(F(Delta)) > b`` on the whole box: a MIMO gain's violation.

:func:`column_lower_bound` finds ``D, G`` maximizing the smallest eigenvalue of ``Phi`` (one SDP, the
interior point method of :mod:`vvbench.mu.ipm`); :func:`column_matrix` builds
``Phi`` from given scalings, for a checker.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._core import block_slices
from .balance import channel_scaling, scaling_vectors
from .certificate import Certificate
from .lmi_basis import LMIBasis

#: Smallest eigenvalue of each ``D_i`` the SDP asks for (``Phi`` is divided by ``b^2``): keeps
#: ``D > 0`` certain in floating point.
D_FLOOR = 1e-7
#: Range of the balancing's channel scales (the performance channels' scale is 1).
SCALE_RANGE = 1e3
#: A certificate's smallest eigenvalue must exceed this many times ``n eps`` times the scale of
#: its products (:func:`_size`): ten times what a checker allows for their rounding.
ROUNDING = 1000.0


def _closed(M, structure, v) -> np.ndarray:
    """``[M_:r, M_r: v]``: ``M`` with its inputs closed by the column ``v`` (one input ``e``)."""
    c, r = structure.cols, structure.rows
    M = np.asarray(M, complex)
    v = np.asarray(v, complex).reshape(-1, 1)
    if M.shape[0] <= c or M.shape[1] <= r or M.shape[1] - r != v.shape[0]:
        raise ValueError(f"column bound: M of shape {M.shape} does not fit the structure's {c} x {r} "
                         f"channels and a vector of length {v.shape[0]}")
    return np.hstack([M[:, :r], M[:, r:] @ v])


def _parts(Mv, structure):
    """``(Q, P, Y)`` of a closed matrix (:func:`_closed`): ``q = Q x``, ``p = P x``, ``y = Y x`` on
    ``x = (p, e)``."""
    c, r = structure.cols, structure.rows
    return Mv[:c], np.hstack([np.eye(r), np.zeros((r, 1))]), Mv[c:]


def _matrix(Q, P, Y, structure, bound, D, G) -> np.ndarray:
    """:func:`column_matrix` from the parts of :func:`_parts`."""
    Phi = Y.conj().T @ Y / bound**2
    Phi[-1, -1] -= 1.0
    for (b, rs, cs), Di, Gi in zip(block_slices(structure), D, G):
        q, p = Q[cs], P[rs]
        Di = np.asarray(Di, complex)
        if b.is_scalar:
            Phi -= q.conj().T @ Di @ q - p.conj().T @ Di @ p
        else:  # a full block: the scalar d on both sides
            d = Di.real.item()
            Phi -= d * (q.conj().T @ q - p.conj().T @ p)
        if Gi is not None:
            cross = 1j * (p.conj().T @ np.asarray(Gi, complex) @ q)
            Phi -= cross + cross.conj().T
    return (Phi + Phi.conj().T) / 2


def column_matrix(M, structure, v, bound: float, D, G) -> np.ndarray:
    """``Phi(D, G)`` of the module (Hermitian, ``rows + 1`` square) for the constant matrix ``M``
    of ``structure`` (its parameter channels first) and the column ``v``: positive definite
    proves ``||F(Delta) v|| > bound`` over the unit box."""
    return _matrix(*_parts(_closed(M, structure, v), structure), structure, bound, D, G)


_BASES: dict = {}


def _basis(structure) -> LMIBasis:
    """The D-G basis of ``structure`` (with G), built once per structure: a run solves thousands
    of these SDPs on a few structures."""
    key = tuple((b.kind, b.is_scalar, b.rows, b.cols) for b in structure)
    if key not in _BASES:
        if len(_BASES) > 64:
            _BASES.clear()
        _BASES[key] = LMIBasis(structure, use_g=True)
    return _BASES[key]


def _size(Q, Y, structure, bound, D, G) -> float:
    """A scale of the rounding in :func:`column_matrix`'s products, from the parts of
    :func:`_parts`: ``||Y||^2 + 1`` plus, per block, ``||D_i|| (||q_i||^2 + 1) + 2 ||G_i|| ||q_i||``
    (each term's products are accurate to a few ``n eps`` of it: Higham, *Accuracy and Stability
    of Numerical Algorithms*, 2002, sec. 3.5)."""
    size = np.linalg.norm(Y / bound, 2) ** 2 + 1.0
    for (b, _, cs), Di, Gi in zip(block_slices(structure), D, G):
        nq = np.linalg.norm(Q[cs], 2)
        size += np.linalg.norm(np.atleast_2d(Di), 2) * (nq**2 + 1.0)
        if Gi is not None:
            size += 2 * np.linalg.norm(Gi, 2) * nq
    return float(size) * Q.shape[1] * np.finfo(float).eps


def column_lower_bound(M, structure, v, bound: float) -> Certificate | None:
    """Scalings ``D, G`` that prove ``||F(Delta) v|| > bound`` over the unit box, or ``None``.

    The SDP maximizes ``tau`` subject to ``Phi(D, G) >= tau I`` and ``D_i >= floor I``, on the
    matrix balanced channel by channel (:func:`vvbench.mu.channel_scaling`, as the D-G upper
    bounds), by the interior point method of :mod:`vvbench.mu.ipm` with its Schur complement
    gathered from the congruence ``[M11, M12 v; I, 0; I]`` of the D-G basis's elementary matrices
    (:meth:`vvbench.mu.lmi_basis.LMIBasis.lifted`) and of the identity; the scalings are mapped
    back and the matrix of :func:`column_matrix` recomputed from them.

    Parameters
    ----------
    M : (cols + p, rows + m) complex array
        The constant matrix of an upper LFT at one frequency (the parameter channels first).
    structure : BlockStructure
        The parameter blocks (real repeated scalars carry ``G``).
    v : (m,) complex array
        The column's direction (any length: the bound is on ``||F v||``).
    bound : float

    Returns
    -------
    Certificate or None
        ``kind="mu"`` scalings whose ``value`` is the smallest eigenvalue of
        :func:`column_matrix` recomputed from them (positive), or ``None`` when
        the SDP finds none or the recomputed matrix is not positive definite.
    """
    from .ipm import _ElementaryBlock, floor_block, sdp_ipm, single_thread_blas

    if not bound > 0:
        raise ValueError(f"column bound: the bound must be positive, got {bound!r}")
    # the input closed by v, then the channel-wise Osborne balancing of the result, as for the D-G
    # upper bounds: a diagonal T per block commutes with Delta and maps the scalings by congruence
    Mv = _closed(M, structure, v)
    n_out = Mv.shape[0] - structure.cols
    # clipped: a channel that the column does not reach gets an unbounded scale, whose congruence
    # would then drown the matrix's smallest eigenvalue in rounding
    scaling = [np.clip(t, 1.0 / SCALE_RANGE, SCALE_RANGE) for t in channel_scaling(Mv, structure, n_out, 1)]
    sz, sw = scaling_vectors(structure, scaling, n_out, 1)
    Q, P, Y = _parts(sz[:, None] * Mv / sw[None, :], structure)
    n = Q.shape[1]
    basis = _basis(structure)
    k = basis.n
    a, b, B = basis.lifted()
    L = basis.nz + basis.nw  # the identity's rows in the congruence, after q and p
    Psi = np.vstack([Q, P, np.eye(n)])
    # S(x, tau) = Y'Y / b^2 - e e' - sum_k x_k Psi' E_k Psi - tau I, tau maximized; E_k has few
    # nonzero entries (the pairs a, b), so F_k = sum_p B2[k, p] conj(Psi[a_p])' Psi[b_p]
    a2, b2 = np.append(a, np.arange(L, L + n)), np.append(b, np.arange(L, L + n))
    B2 = sp.bmat([[-B, None], [None, -sp.csr_matrix(np.ones((1, n)))]], format="csr")
    pairs = Psi[a2].conj()[:, :, None] * Psi[b2][:, None, :]
    F = (B2 @ pairs.reshape(len(a2), -1)).reshape(k + 1, n, n)
    F0 = Y.conj().T @ Y / bound**2
    F0[-1, -1] -= 1.0
    blocks = [_ElementaryBlock(np.arange(k + 1), F0, F, (a2, b2, B2), Psi), floor_block(basis, D_FLOOR)]
    c = np.zeros(k + 1)
    c[k] = -1.0
    with single_thread_blas():
        z, _ = sdp_ipm(blocks, c, np.zeros(k + 1), S0=[np.eye(len(blk.F0)) for blk in blocks])
    if not (np.all(np.isfinite(z)) and z[k] > 0):
        return None
    D, G = basis.scalings(z[:k])
    TT = [np.outer(t, t) if np.size(t) > 1 else np.asarray(t).reshape(()) ** 2 for t in scaling]
    D = [Di * tt for Di, tt in zip(D, TT)]
    G = [None if Gi is None else Gi * tt for Gi, tt in zip(G, TT)]
    D = [(d + d.conj().T) / 2 for d in D]
    G = [None if g is None else (g + g.conj().T) / 2 for g in G]
    Q, P, Y = _parts(Mv, structure)  # the unbalanced matrix, which a checker rebuilds
    margin = float(np.linalg.eigvalsh(_matrix(Q, P, Y, structure, bound, D, G))[0])
    if not margin > ROUNDING * _size(Q, Y, structure, bound, D, G):
        return None
    if any(not np.linalg.eigvalsh(d)[0] > 1e-10 * np.abs(d).max(initial=0.0) for d in D):
        return None
    return Certificate(structure, tuple(D), tuple(G), margin, "mu", info={"column": True})
