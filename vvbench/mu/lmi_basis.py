"""The D-G scaling LMI as an affine function of real coordinates.

The LMI of Fan, Tits & Doyle, "Robustness in the presence of mixed parametric
uncertainty and unmodeled dynamics", IEEE TAC 36(1), 1991 / Young, *Robustness
with Parametric and Dynamic Uncertainty*, PhD thesis, Caltech, 1993, for the
pre-scaled matrix ``N`` is affine in the real coordinates ``x`` of the
scalings::

    L(x) = N^H Dl N + j (Gh N - N^H Gh^H) - Dr = C + sum_k x_k A_k  <=  0,

with ``Dl = blkdiag(Dz, I_p)``, ``Dr = blkdiag(Dw, t I_m)`` for the worst-case
gain (``t = gamma^2``) and ``Dl = Dz``, ``Dr = Dw`` for mu.  :class:`LMIBasis`
holds, per structure, dense basis tensors of ``Dz``, ``Dw`` and ``Gh`` (one
slice per real coordinate), so that the ``A_k`` at a new frequency are three
batched products.  The solvers of :mod:`vvbench.mu.ipm` and
:mod:`vvbench.mu.clarabel_sdp` work on it.

Each ``A_k`` is also a congruence ``Phi^H E_k Phi`` with ``Phi = [N; I]`` of a
matrix ``E_k`` with a few nonzero entries, the same at every frequency
(:meth:`LMIBasis.lifted`): the interior point method gathers its Schur
complement from it.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ._core import block_slices


def _hermitian_basis(r: int):
    """Real coordinates of an r x r Hermitian matrix: the basis matrices in the
    order (diagonal and real part of (a, b), then imaginary part) of
    :func:`vvbench.mu.reference._hermitian_block`."""
    out = []
    for a in range(r):
        for b in range(a, r):
            E = np.zeros((r, r), complex)
            E[a, b] = E[b, a] = 1.0
            out.append(E)
            if b > a:
                E = np.zeros((r, r), complex)
                E[a, b], E[b, a] = 1j, -1j
                out.append(E)
    return out


class LMIBasis:
    """The affine map from real scaling coordinates to the LMI matrix.

    Coordinates ``x = [D coordinates, t (gain only), G coordinates]``.  The
    D coordinates of a repeated scalar block are those of a Hermitian matrix,
    a full block has one (the scalar ``d``).

    Attributes
    ----------
    nx, ng : int
        Numbers of D (plus ``t``) and G coordinates.
    t : int or None
        Index of ``t = gamma^2`` (gain), else None.
    blocks : list of (slice, int)
        Per uncertainty block, the coordinates of its D and its size in the
        real embedding (1 for a full block or a 1 x 1 scalar).
    """

    def __init__(self, structure, n_out: int = 0, n_in: int = 0, use_g: bool = True):
        self.structure = structure
        self.n_out, self.n_in = p, m = int(n_out), int(n_in)
        self.kind = "gain" if (p or m) else "mu"
        nz, nw = structure.cols + p, structure.rows + m
        self.nz, self.nw = nz, nw
        Dz, Dw, G, self.blocks, self._gblocks = [], [], [], [], []
        for b, rs, cs in block_slices(structure):
            k0 = len(Dz)
            if b.is_scalar:
                for E in _hermitian_basis(b.rows):
                    Z = np.zeros((nz, nz), complex)
                    W = np.zeros((nw, nw), complex)
                    Z[cs, cs] = E
                    W[rs, rs] = E
                    Dz.append(Z)
                    Dw.append(W)
            else:
                Z = np.zeros((nz, nz), complex)
                W = np.zeros((nw, nw), complex)
                Z[cs, cs] = np.eye(b.cols)
                W[rs, rs] = np.eye(b.rows)
                Dz.append(Z)
                Dw.append(W)
            self.blocks.append((slice(k0, len(Dz)), b.rows if b.is_scalar else 1))
        self.t = None
        Cz = np.zeros((nz, nz), complex)
        if self.kind == "gain":
            self.t = len(Dz)
            Dz.append(np.zeros((nz, nz), complex))
            W = np.zeros((nw, nw), complex)
            W[structure.rows:, structure.rows:] = np.eye(m)
            Dw.append(W)
            Cz[structure.cols:, structure.cols:] = np.eye(p)
        self.nx = len(Dz)
        for b, rs, cs in block_slices(structure):
            k0 = len(G)
            if b.kind == "real" and use_g:
                for E in _hermitian_basis(b.rows):
                    F = np.zeros((nw, nz), complex)
                    F[rs, cs] = E
                    G.append(F)
            self._gblocks.append(slice(k0, len(G)) if len(G) > k0 else None)
        self.ng = len(G)
        self.n = self.nx + self.ng
        self._Dz = np.array(Dz)
        self._Dw = np.array(Dw)
        self._G = np.array(G) if G else np.zeros((0, nw, nz), complex)
        self._Cz = Cz
        self._lifted = None  # (a, b, B) of lifted(), on first use

    # ------------------------------------------------------------ the LMI --
    def lifted(self):
        """The coefficients as congruences of elementary matrices: ``(a, b, B)``.

        With ``Phi = [N; I_nw]``, ``A_k = Phi^H E_k Phi`` for the
        ``(nz + nw)``-square matrices ``E_k = blkdiag(Dz_k, -Dw_k)`` of a D
        coordinate and ``E_k = [[0, -j Gh_k^H], [j Gh_k, 0]]`` of a G
        coordinate, whatever ``N``.  ``a, b`` are the index pairs where some
        ``E_k`` is nonzero (a few per coordinate), ``B`` the sparse
        ``(n, pairs)`` matrix of their entries: ``E_k = sum_p B[k, p]
        e_{a_p} e_{b_p}^T``.  Computed once per structure.
        """
        if self._lifted is None:
            nz, L = self.nz, self.nz + self.nw
            E = np.zeros((self.n, L, L), complex)
            E[:self.nx, :nz, :nz] = self._Dz
            E[:self.nx, nz:, nz:] = -self._Dw
            E[self.nx:, :nz, nz:] = -1j * self._G.conj().transpose(0, 2, 1)
            E[self.nx:, nz:, :nz] = 1j * self._G
            self._lifted = elementary_pairs(E)
        return self._lifted

    def matrices(self, N):
        """``(C, A)``: ``L(x) = C + sum_k x_k A[k]`` (complex Hermitian)."""
        NH = N.conj().T
        C = NH @ self._Cz @ N
        AD = NH @ self._Dz @ N - self._Dw
        if self.ng:
            GN = self._G @ N
            AG = 1j * (GN - GN.conj().transpose(0, 2, 1))
            A = np.concatenate([AD, AG])
        else:
            A = AD
        return C, A

    def objective(self):
        """Cost vector: ``t`` for the gain, the sum of traces of D for mu."""
        c = np.zeros(self.n)
        if self.kind == "gain":
            c[self.t] = 1.0
        else:
            c = self.trace_weights(np.ones(len(self.blocks)))
        return c

    def trace_weights(self, w):
        """Cost vector of ``sum_i w_i tr(D_i)`` (one weight per block)."""
        c = np.zeros(self.n)
        for wi, Bk, (sl, r) in zip(w, self.block_matrices(), self.blocks):
            c[sl] = wi * (1.0 if Bk is None else np.real(np.einsum("kii->k", Bk)))
        return c

    def block_matrices(self):
        """Per block, the basis of its D (``(K, r, r)`` complex, or None for a
        scalar coordinate)."""
        out = []
        for (b, rs, _), (sl, r) in zip(block_slices(self.structure), self.blocks):
            out.append(self._Dw[sl][:, rs, rs] if r > 1 else None)
        return out

    def scalings(self, x):
        """``(D, G)`` lists of the structure from the coordinates ``x``."""
        D, G = [], []
        for (b, rs, _), (sl, r) in zip(block_slices(self.structure), self.blocks):
            Dk = np.einsum("k,kij->ij", x[sl], self._Dw[sl][:, rs, rs])
            D.append(Dk if b.is_scalar else Dk[:1, :1])
        for (b, rs, cs), sl in zip(block_slices(self.structure), self._gblocks):
            if sl is None:
                G.append(None)
            else:
                G.append(np.einsum("k,kij->ij", x[self.nx + sl.start: self.nx + sl.stop],
                                   self._G[sl][:, rs, cs]))
        return D, G

    def coordinates(self, D, G, t=None):
        """Inverse of :meth:`scalings` (least squares on the basis)."""
        x = np.zeros(self.n)
        for (b, rs, _), (sl, r), Dk in zip(block_slices(self.structure), self.blocks, D):
            Bk = self._Dw[sl][:, rs, rs]
            x[sl] = _coords(Bk, np.asarray(Dk) * (np.eye(b.rows) if not b.is_scalar else 1))
        for (b, rs, cs), sl, Gk in zip(block_slices(self.structure), self._gblocks, G):
            if sl is not None and Gk is not None:
                x[self.nx + sl.start: self.nx + sl.stop] = _coords(self._G[sl][:, rs, cs], Gk)
        if self.t is not None and t is not None:
            x[self.t] = t
        return x


def elementary_pairs(E):
    """``(a, b, B)`` of the matrices ``E[k]``: the index pairs ``(a_p, b_p)`` where any of them is
    nonzero and the sparse ``(k, pairs)`` matrix of their entries (``E[k] = sum_p B[k, p]
    e_{a_p} e_{b_p}^T``)."""
    a, b = np.nonzero(np.any(E != 0, axis=0))
    return a, b, sp.csr_matrix(E[:, a, b])


def _coords(B, X):
    """Real coordinates of X in the (orthogonal) basis B."""
    Bf = B.reshape(len(B), -1)
    return np.real(Bf.conj() @ np.asarray(X, complex).ravel()) / np.real(
        np.einsum("ki,ki->k", Bf.conj(), Bf))
