"""The frequency as a repeated real parameter: one D-G bound for a whole frequency interval.

On ``[lo, hi]``, with ``w0 = (lo + hi) / 2``, ``h = (hi - lo) / 2`` and
``w = w0 + h delta`` (``delta`` real in ``[-1, 1]``), the frequency response
``M(jw) = D + C (jwI - A)^-1 B`` of a state-space ``(A, B, C, D)`` is an upper
LFT of ``delta I_n`` (``n`` states) with a constant matrix.  In the states
``x = T xi`` of any invertible basis ``T``, with ``R = (j w0 I - A)^-1``::

    xi = T^-1 R (B u - j h T v),  v = delta xi,   z = C x + D u,

    M_w = [ -j h T^-1 R T    T^-1 R B     ]
          [ -j h C R T        D + C R B    ] ,    F_u(M_w, delta I_n) = M(j (w0 + h delta)),

exactly.  The frequency block goes first, the blocks of ``M`` keep their
order after it, and the performance channels stay last.  A D-G bound of
``M_w`` for the augmented structure (one more real repeated block) bounds
the worst-case gain at every frequency of the interval at once: no
Hamiltonian test, no frequency grid (Ferreres & Biannic, "A mu analysis
technique without frequency gridding", ACC 1998; the same idea in ONERA's
SMAC, Roos, CACSD 2013).

Why a basis.  The scalings of ``delta I_n`` may be any ``n x n`` Hermitian
``D > 0`` and ``G``, which makes the LMI large.  In the modal basis
(``T`` the eigenvectors of ``A``) the states are decoupled, and a state far
from the interval sees its resolvent ``1 / (jw - lambda_i)`` move little
with ``delta``: its scalings may be ``1 x 1`` (as if each such state had a
frequency of its own, a relaxation: still sound, slightly conservative)
while the states the interval moves a lot (the lightly damped modes inside
or near it) keep a full block together.  Measured on Req2, loop 1, optimal
gains, a box of 1/16 of every range, band halves ``[0, 6]`` and ``[6, 12]``
(largest pointwise bound 1.1003 and 1.3986): all 39 states ``1 x 1``:
1.5107 and 1.5115; the 13 states with ``|lambda| < 15`` in one block:
1.1017 and 1.3989 (see :data:`MAX_COUPLED` for the cost).

The split into blocks is free (any is sound); the basis must be invertible
and is kept with the certificate, since the scalings refer to it
(:class:`vvbench.certificates.DGInterval`'s ``frequency``).
"""

from __future__ import annotations

import math
import numpy as np
import scipy.linalg as sla

from vvbench.certificates import FrequencyBlocks, frequency_structure  # noqa: F401 - frequency_structure is re-exported

#: A state is coupled with the others in one full frequency block when the interval moves its
#: resolvent by more than this share: ``h / |j w0 - lambda_i| > COUPLING``.
COUPLING = 0.1
#: The largest full frequency block (the LMI's unknowns grow with its square).  Measured on
#: Req2, loop 1, the box of 1/16 (band halves [0, 6], [6, 12]): 4 states 1.5134 / 1.4866 in
#: 7 s a solve, 8: 1.2141 / 1.4706 in 7 s, 12: 1.1028 / 1.4007 in 9 s, 17-18: 1.1028 / 1.4001
#: in 14-23 s.
MAX_COUPLED = 12
#: Largest condition number of an eigenvector basis; beyond it the Schur basis (unitary) is used.
MAX_BASIS_COND = 1e8
def frequency_basis(A, lo: float, hi: float, coupling: float = COUPLING,
                    max_coupled: int = MAX_COUPLED) -> FrequencyBlocks:
    """A basis and frequency blocks for the interval ``[lo, hi]`` (module docstring).

    The eigenvectors of ``A``, the states the interval moves by more than
    ``coupling`` first (at most ``max_coupled``, the most moved) as one
    block, every other state a block of its own.  Eigenvalues closer than
    :data:`CLUSTER` (relative) are one cluster: their eigenvectors, nearly
    parallel, are replaced by an orthonormal basis of the invariant subspace
    they span (so that the basis stays well conditioned: the benchmark's
    three actuators give three pairs at -300 +- 173j within 1e-3), and the
    cluster is one block.  Where the eigenvectors are still ill conditioned
    (a nearly defective ``A``), the Schur vectors (unitary).
    """
    A = np.asarray(A)
    n = A.shape[0]
    if n == 0:
        return FrequencyBlocks(np.zeros((0, 0), complex), ())
    w0, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    lam, V = np.linalg.eig(A)
    clusters = _clusters(lam)
    V = V.astype(complex)
    for c in clusters:
        if len(c) > 1:
            V[:, c] = np.linalg.qr(V[:, c])[0]
    if not np.all(np.isfinite(V)) or np.linalg.cond(V) > MAX_BASIS_COND:
        S, V = sla.schur(A.astype(complex), output="complex")
        lam = np.diag(S)
        clusters = [[i] for i in range(n)]
    with np.errstate(divide="ignore"):
        moved = h / np.abs(1j * w0 - lam)
    # the clusters the interval moves most, while they fit in one coupled block
    by = sorted(clusters, key=lambda c: -max(moved[c]))
    head, rest = [], []
    for c in by:
        if max(moved[c]) > coupling and len(head) + len(c) <= max_coupled:
            head += c
        else:
            rest.append(c)
    rest.sort(key=min)
    order = sorted(head) + [i for c in rest for i in c]
    groups = ((len(head),) if head else ()) + tuple(len(c) for c in rest)
    basis = np.array(V[:, order], complex)
    basis.flags.writeable = False  # the certificate keeps it as it is
    return FrequencyBlocks(basis, groups)


#: Eigenvalues closer than this, relative to their size (at least 1), are one cluster of frequency_basis.
CLUSTER = 1e-2


def _clusters(lam):
    """Groups of indices of eigenvalues closer than :data:`CLUSTER` (transitively), in index order."""
    n = len(lam)
    parent = list(range(n))

    def root(i):
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for i in range(n):
        for j in range(i + 1, n):
            if abs(lam[i] - lam[j]) < CLUSTER * max(1.0, abs(lam[i])):
                parent[root(i)] = root(j)
    out = {}
    for i in range(n):
        out.setdefault(root(i), []).append(i)
    return sorted(out.values(), key=min)


def frequency_matrix(ss, lo: float, hi: float, basis) -> np.ndarray:
    """``M_w`` of the module docstring: ``F_u(M_w, delta I_n) = M(j (w0 + h delta))`` on ``[lo, hi]``.

    Parameters
    ----------
    ss : (A, B, C, D)
        The state space of ``M(s)`` (:meth:`vvbench.LFR.interconnection`).
    lo, hi : float
        A finite interval, ``0 <= lo < hi``.
    basis : ndarray
        The invertible state basis ``T`` (:attr:`vvbench.certificates.FrequencyBlocks.basis`).
    """
    A, B, C, D = (np.asarray(x) for x in ss)
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo < hi):
        raise ValueError(f"a frequency interval needs finite 0 <= lo < hi, got [{lo!r}, {hi!r}]")
    n = A.shape[0]
    w0, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    T = np.asarray(basis, complex)
    if T.shape != (n, n):
        raise ValueError(f"basis has shape {T.shape}, expected ({n}, {n}) for {n} states")
    R = np.linalg.solve(1j * w0 * np.eye(n) - A, np.hstack([T, B.astype(complex)]))  # [R T, R B]
    top = np.linalg.solve(T, R)
    CR = C @ R
    return np.block([[-1j * h * top[:, :n], top[:, n:]], [-1j * h * CR[:, :n], D + CR[:, n:]]])
