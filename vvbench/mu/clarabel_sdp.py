"""The D-G scaling SDP handed to Clarabel directly, without a modelling layer.

Clarabel (Goulart & Chen, "Clarabel: an interior-point solver for conic
programs with quadratic objectives", arXiv:2405.12762, 2024) takes
``min q^T x  s.t.  A x + s = b, s in K``.  The Hermitian LMI of
:class:`~vvbench.mu.lmi_basis.LMIBasis` is embedded in a real symmetric one
through ``X -> [[Re X, -Im X], [Im X, Re X]]`` and passed in Clarabel's scaled
upper-triangular ``svec`` (column-major upper triangle, off-diagonal entries
times ``sqrt 2``: the convention is tested on a small SDP with a known answer
in ``tests/mu/test_dg_solvers.py``).  :class:`~vvbench.mu.DGProblem` uses it with
``solver="clarabel-direct"``, and where its interior point method breaks down
on a gain problem.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .lmi_basis import LMIBasis

_SQRT2 = np.sqrt(2.0)


class _Svec:
    """Clarabel's scaled svec of the real embedding of n x n Hermitian matrices."""

    def __init__(self, n: int):
        iu, ju = np.triu_indices(2 * n)
        order = np.lexsort((iu, ju))  # column-major upper triangle
        self.i, self.j = iu[order], ju[order]
        self.scale = np.where(self.i == self.j, 1.0, _SQRT2)
        self.n = n
        self.dim = len(self.i)

    def __call__(self, H):
        """svec(emb(H)) for H of shape (..., n, n)."""
        n = self.n
        E = np.empty(H.shape[:-2] + (2 * n, 2 * n))
        E[..., :n, :n] = E[..., n:, n:] = H.real
        E[..., :n, n:] = -H.imag
        E[..., n:, :n] = H.imag
        return E[..., self.i, self.j] * self.scale


def _block_cones(basis: LMIBasis, floor: float, svecs: dict):
    """Rows ``A x + s = b`` of ``D_i >= floor I`` per block."""
    import clarabel

    rows, rhs, cones = [], [], []
    for Bk, (sl, r) in zip(basis.block_matrices(), basis.blocks):
        if Bk is None:
            row = np.zeros((1, basis.n))
            row[0, sl.start] = -1.0
            rows.append(row)
            rhs.append(np.array([-floor]))
            cones.append(clarabel.NonnegativeConeT(1))
        else:
            sv = svecs.setdefault(r, _Svec(r))
            row = np.zeros((sv.dim, basis.n))
            row[:, sl] = -sv(Bk).T
            rows.append(row)
            rhs.append(-floor * sv(np.eye(r)))
            cones.append(clarabel.PSDTriangleConeT(2 * r))
    return rows, rhs, cones


class ClarabelSDP:
    """The SDP of one structure in Clarabel's standard form, ``A x + s = b``.

    Only the LMI rows depend on the frequency; the block constraints
    ``D_i >= floor I`` and the cost are built once.
    """

    def __init__(self, basis: LMIBasis, floor: float, settings: dict | None = None):
        self.basis = basis
        self.sv = _Svec(basis.nw)
        rows, rhs, cones = _block_cones(basis, floor, {})
        self._Ablk = np.vstack(rows)
        self._bblk = np.concatenate(rhs)
        import clarabel

        self._cones = [clarabel.PSDTriangleConeT(2 * basis.nw)] + cones
        self.q = basis.objective()
        self.settings = dict(settings or {})

    def solve(self, N, floor_scale: float = 1.0):
        """The SDP at ``N``, the floor of the D blocks times ``floor_scale``: ``(x, status, solution)``."""
        import clarabel

        C, A = self.basis.matrices(N)
        Al = self.sv(A).T           # L = C + sum x_k A_k <= 0  <=>  -L in PSD:
        bl = -self.sv(C)            # s = -svec(C) - Al x
        Afull = sp.csc_matrix(np.vstack([Al, self._Ablk]))
        b = np.concatenate([bl, self._bblk * floor_scale])  # the block rows' right side is -floor
        n = self.basis.n
        s = clarabel.DefaultSettings()
        s.verbose = False
        for k, v in self.settings.items():
            setattr(s, k, v)
        solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), self.q, Afull, b, self._cones, s)
        sol = solver.solve()
        return np.array(sol.x), str(sol.status), sol
