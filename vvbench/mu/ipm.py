"""A primal-dual interior point method for the D-G scaling SDP.

``min c^T x  s.t.  S_b(x) = F0_b + sum_k x_k F_bk >= 0`` over complex
Hermitian blocks, with the HKM search direction (Helmberg, Rendl, Vanderbei &
Wolkowicz, SIAM J. Optim. 6(2), 1996; Kojima, Shindoh & Hara, SIAM J. Optim.
7(1), 1997; Monteiro, SIAM J. Optim. 7(3), 1997) and Mehrotra's
predictor-corrector (SIAM J. Optim. 2(4), 1992), as in SDPT3 (Toh, Todd &
Tutuncu, Optim. Methods Softw. 11, 1999).  The D-G problem is small (tens of
rows) but solved at thousands of frequencies: the blocks are kept few and
their Schur complements are gathered from the LMI's structure
(:func:`ipm_blocks`), with BLAS on one thread (:func:`single_thread_blas`).
"""

from __future__ import annotations

import contextlib

import numpy as np
import scipy.linalg
from threadpoolctl import ThreadpoolController

from ._core import herm
from .lmi_basis import LMIBasis, elementary_pairs

#: The process's BLAS libraries, found once: scanning the loaded libraries costs
#: 1.5 ms a call (threadpool_limits), a solve's few percent; the libraries that
#: numpy and scipy use are loaded when this module is imported.
_BLAS: ThreadpoolController | None = None


@contextlib.contextmanager
def single_thread_blas():
    """Run the block with one BLAS thread (threadpoolctl, on the BLAS libraries
    loaded at the first call: numpy's and scipy's among them).

    The interior point method works on matrices of tens of rows: OpenBLAS's
    threads cost more than they bring there, by 4x and more on a loaded
    2-core machine (measured on the 18-repetition benchmark matrices).
    """
    global _BLAS
    if _BLAS is None:
        _BLAS = ThreadpoolController()
    with _BLAS.limit(limits=1, user_api="blas"):
        yield


class _Block:
    """One Hermitian block ``S_b(x) = F0 + sum_k x[idx_k] F[k] >= 0`` of the SDP."""

    __slots__ = ("idx", "F0", "F", "Ff")

    def __init__(self, idx, F0, F):
        self.idx = np.asarray(idx, int)
        self.F0 = np.asarray(F0, complex)
        self.F = np.asarray(F, complex)
        self.Ff = self.F.reshape(len(self.F), -1)

    def value(self, x):
        return self.F0 + np.tensordot(x[self.idx], self.F, axes=1)

    def apply(self, dx):
        return np.tensordot(dx[self.idx], self.F, axes=1)

    def adjoint(self, Y, n):
        """``k -> Re tr(F_k Y)`` scattered into a length-n vector."""
        out = np.zeros(n)
        np.add.at(out, self.idx, np.real(self.Ff @ Y.T.ravel()))
        return out


class _ElementaryBlock(_Block):
    """A block whose basis matrices are congruences of matrices with few nonzero entries.

    With ``F_k = Phi^H E_k Phi`` and ``E_k = sum_p B[k, p] e_{a_p}
    e_{b_p}^T`` over the index pairs ``p`` where some ``E_k`` is nonzero,
    ``tr(F_k Z F_j V) = sum_{p,q} B[k,p] B[j,q] Zh[b_p, a_q] Vh[b_q, a_p]``
    with ``Zh = Phi Z Phi^H`` and ``Vh = Phi V Phi^H``: the Schur complement
    is gathered from ``Zh`` and ``Vh = Phi S^-1 Phi^H`` in ``O(P^2)``
    instead of formed from ``n`` products of ``m x m`` matrices (the
    Kronecker form of the Schur complement of structured SDPs; Vandenberghe,
    Balakrishnan, Wallin, Hansson & Roh, "Interior-point algorithms for
    semidefinite programming problems derived from the KYP lemma", LNCIS
    312, 2005).  ``Phi`` is the identity for the ``D_i >= floor I`` block
    (``E_k = F_k``) and ``[N; I]`` for the D-G LMI
    (:meth:`vvbench.mu.lmi_basis.LMIBasis.lifted`).  The trace formula's
    numbers (tested); on the 26-channel Req2 loop LMI (249 coordinates, 497
    pairs) in 0.37 of the time of forming ``Re(U^H U)``, ``U_k = Lz^H F_k
    Ls^-H``, from dense products.

    Parameters
    ----------
    idx, F0, F
        As for :class:`_Block`.
    pairs : (a, b, B), optional
        Of the ``E_k`` (:func:`vvbench.mu.lmi_basis.elementary_pairs`); of
        ``F`` itself by default.
    Phi : (L, m) ndarray, optional
        The congruence; the identity by default.
    """

    __slots__ = ("B", "flat", "shape", "Phi")

    def __init__(self, idx, F0, F, pairs=None, Phi=None):
        super().__init__(idx, F0, F)
        a, b, B = elementary_pairs(self.F) if pairs is None else pairs
        self.B, self.Phi = B.tocsr(), Phi
        size = len(self.F0) if Phi is None else Phi.shape[0]
        self.flat = (b[:, None] * size + a[None, :]).ravel()  # Zh[b_p, a_q] at [p, q]
        self.shape = (len(a), len(a))

    def schur(self, Z, Sinv):
        """``H_kj = Re tr(F_k Z F_j S^-1)`` for the block's coordinates, from ``Z`` and ``S^-1``."""
        if self.Phi is not None:
            PhiH = self.Phi.conj().T
            Z, Sinv = self.Phi @ Z @ PhiH, self.Phi @ Sinv @ PhiH
        T = Z.ravel()[self.flat].reshape(self.shape) * Sinv.ravel()[self.flat].reshape(self.shape).T
        return np.real(self.B @ (self.B @ T.T).T)


def _max_step(X, dX, Lx=None):
    """Largest alpha <= 1e30 with X + alpha dX >= 0 (X > 0)."""
    if Lx is None:
        Lx = np.linalg.cholesky(X)
    Li = np.linalg.inv(Lx)
    lam = np.linalg.eigvalsh(herm(Li @ dX @ Li.conj().T))[0]
    return 1e30 if lam >= 0 else -1.0 / lam


def _residuals(blocks, c, x, S, Z, nu):
    """Primal residuals ``S_b(x) - S_b``, the duality measure ``mu``, and the relative
    duality gap, primal and dual infeasibilities that the stopping test compares to ``tol``."""
    n = len(c)
    Rp = [b.value(x) - s for b, s in zip(blocks, S)]
    mu = sum(np.real(np.vdot(s, z)) for s, z in zip(S, Z)) / nu
    pobj = c @ x
    dobj = -sum(np.real(np.vdot(b.F0, z)) for b, z in zip(blocks, Z))
    rd = c - sum(b.adjoint(z, n) for b, z in zip(blocks, Z))
    rp = max(np.linalg.norm(r) for r in Rp) / (1 + max(np.linalg.norm(b.F0) for b in blocks))
    gap = abs(pobj - dobj) / (1 + abs(pobj) + abs(dobj))
    return Rp, mu, gap, rp, np.linalg.norm(rd) / (1 + np.linalg.norm(c))


def _newton_system(blocks, Ls, Z, n):
    """``S_b^-1`` per block and the Cholesky factor of the Schur complement (None if it
    is not numerically positive definite), from the Cholesky factors of ``S`` and from ``Z``."""
    Sinv, H = [], np.zeros((n, n))
    for b, ls, z in zip(blocks, Ls, Z):
        Li = np.linalg.inv(ls)
        Sinv.append(Li.conj().T @ Li)
        H[np.ix_(b.idx, b.idx)] += b.schur(z, Sinv[-1])
    H = (H + H.T) / 2
    H[np.diag_indices(n)] += 1e-14 * np.max(np.abs(np.diag(H)))
    try:
        return Sinv, scipy.linalg.cho_factor(H, lower=True, check_finite=False)
    except np.linalg.LinAlgError:
        return Sinv, None


def sdp_ipm(blocks, c, x0, S0=None, Z0=None, tol=1e-8, max_iter=60, step=0.98):
    """Primal-dual path following (HKM direction, Mehrotra predictor-corrector)
    for ``min c^T x  s.t.  S_b(x) >= 0`` over Hermitian blocks.

    The Schur complement ``H_kj = sum_b Re tr(F_k Z F_j S^-1)`` (HKM) is the
    sum of the blocks' :meth:`_ElementaryBlock.schur`, gathered from their
    elementary coefficients (symmetric to rounding, symmetrized).  An infeasible
    primal start is allowed (the residual ``S_b(x) - S_b`` is driven to zero).

    Returns
    -------
    x : ndarray
    info : dict
        ``status`` ("solved" or "max_iter" / "numerical"), ``iterations``,
        ``gap`` (relative duality gap), ``primal_residual``.
    """
    n = len(c)
    x = np.array(x0, float)
    S = [b.value(x) if S0 is None else S0[i] for i, b in enumerate(blocks)]
    Z = [np.eye(len(b.F0)) if Z0 is None else Z0[i] for i, b in enumerate(blocks)]
    nu = sum(len(b.F0) for b in blocks)
    status, it = "max_iter", 0
    gap = np.inf
    rp = np.inf
    for it in range(1, max_iter + 1):
        try:
            Ls = [np.linalg.cholesky(s) for s in S]
            Lz = [np.linalg.cholesky(z) for z in Z]
        except np.linalg.LinAlgError:
            status = "numerical"
            break
        Rp, mu, gap, rp, rd = _residuals(blocks, c, x, S, Z, nu)
        if gap < tol and rp < tol and rd < tol:
            status = "solved"
            break
        Sinv, cf = _newton_system(blocks, Ls, Z, n)
        if cf is None:
            status = "numerical"
            break

        def direction(Rc):
            r = -c.copy()
            for b, z, si, rpb, rcb in zip(blocks, Z, Sinv, Rp, Rc):
                r += b.adjoint((rcb - z @ rpb) @ si, n)
            dx = scipy.linalg.cho_solve(cf, r, check_finite=False)
            dS = [b.apply(dx) + rpb for b, rpb in zip(blocks, Rp)]
            dZ = [herm((rcb - z @ ds) @ si) - z for z, ds, si, rcb in zip(Z, dS, Sinv, Rc)]
            return dx, dS, dZ

        def step_to(Rc):
            """Direction and step lengths to the boundary, None if not finite."""
            with np.errstate(all="ignore"):
                dx, dS, dZ = direction(Rc)
            if not (np.all(np.isfinite(dx)) and all(np.all(np.isfinite(d)) for d in dZ)):
                return None
            ap = min([1.0] + [_max_step(s, d, l) for s, d, l in zip(S, dS, Ls)])
            ad = min([1.0] + [_max_step(z, d, l) for z, d, l in zip(Z, dZ, Lz)])
            return dx, dS, dZ, ap, ad

        pred = step_to([np.zeros_like(s) for s in S])
        if pred is None:
            status = "numerical"
            break
        _, dS, dZ, ap, ad = pred
        mu_aff = sum(np.real(np.vdot(s + ap * ds, z + ad * dz))
                     for s, ds, z, dz in zip(S, dS, Z, dZ)) / nu
        sigma = min(1.0, (mu_aff / mu) ** 3)
        corr = step_to([sigma * mu * np.eye(len(s)) - dz @ ds for s, ds, dz in zip(S, dS, dZ)])
        if corr is None:
            status = "numerical"
            break
        dx, dS, dZ, ap, ad = corr
        ap, ad = min(1.0, step * ap), min(1.0, step * ad)
        x = x + ap * dx
        S = [herm(s + ap * ds) for s, ds in zip(S, dS)]
        Z = [herm(z + ad * dz) for z, dz in zip(Z, dZ)]
    return x, {"status": status, "iterations": it, "gap": gap, "primal_residual": rp, "S": S,
               "Z": Z}


def ipm_blocks(basis: LMIBasis, C, A, floor: float, N):
    """The blocks of the D-G SDP: ``-L(x) >= 0``, and ``D_i >= floor I`` of all
    uncertainty blocks as one block-diagonal matrix (fewer, larger matrix
    operations: the interior point method's time is mostly Python overhead).
    The second block's matrices are elementary (the entries of the D
    blocks), the first's congruences of elementary ones by ``[N; I]``
    (``N`` the matrix of ``C, A = basis.matrices(N)``): both Schur
    complements are gathered (:class:`_ElementaryBlock`).
    """
    a, b, B = basis.lifted()  # -A_k = Phi^H (-E_k) Phi
    Phi = np.vstack([np.asarray(N, complex), np.eye(basis.nw)])
    return [_ElementaryBlock(np.arange(basis.n), -C, -A, (a, b, -B), Phi), floor_block(basis, floor)]


def floor_block(basis: LMIBasis, floor: float) -> _ElementaryBlock:
    """The block ``D_i >= floor I`` of all the uncertainty blocks of ``basis``, as one
    block-diagonal matrix of the D coordinates (elementary: the entries of the D blocks)."""
    sizes = [r for _, r in basis.blocks]
    nd, k1 = sum(sizes), basis.blocks[-1][0].stop
    F = np.zeros((k1, nd, nd), complex)
    o = 0
    for Bk, (sl, r) in zip(basis.block_matrices(), basis.blocks):
        F[sl, o:o + r, o:o + r] = 1.0 if Bk is None else Bk
        o += r
    return _ElementaryBlock(np.arange(k1), -floor * np.eye(nd), F)
