"""The D-G scaling SDP without cvxpy: its affine basis, and a direct Clarabel call.

The LMI of Fan, Tits & Doyle (1991) / Young (1993) for the pre-scaled matrix
``N`` is affine in the real coordinates ``x`` of the scalings::

    L(x) = N^H Dl N + j (Gh N - N^H Gh^H) - Dr = C + sum_k x_k A_k  <=  0,

with ``Dl = blkdiag(Dz, I_p)``, ``Dr = blkdiag(Dw, t I_m)`` for the worst-case
gain (``t = gamma^2``) and ``Dl = Dz``, ``Dr = Dw`` for mu.  :class:`LMIBasis`
holds, per structure, dense basis tensors of ``Dz``, ``Dw`` and ``Gh`` (one
slice per real coordinate), so that the ``A_k`` at a new frequency are three
batched products.  :func:`solve_clarabel` hands the SDP to Clarabel directly:
the Hermitian LMI is embedded in a real symmetric one through
``X -> [[Re X, -Im X], [Im X, Re X]]`` and passed in Clarabel's scaled
upper-triangular ``svec`` (column-major upper triangle, off-diagonal entries
times ``sqrt 2``: the convention is tested on a small SDP with a known answer
in ``tests/mu/test_dg_fast.py``).
"""

from __future__ import annotations

import contextlib
import ctypes
import re

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from ._core import block_slices

_SQRT2 = np.sqrt(2.0)


def _hermitian_basis(r: int):
    """Real coordinates of an r x r Hermitian matrix: the basis matrices in the
    order (diagonal and real part of (a, b), then imaginary part) of
    :func:`vvbench.mu.upper._hermitian_block`."""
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

    # ------------------------------------------------------------ the LMI --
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


def _coords(B, X):
    """Real coordinates of X in the (orthogonal) basis B."""
    Bf = B.reshape(len(B), -1)
    return np.real(Bf.conj() @ np.asarray(X, complex).ravel()) / np.real(
        np.einsum("ki,ki->k", Bf.conj(), Bf))


# --------------------------------------------------------------- Clarabel ----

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

    def solve(self, N):
        import clarabel

        C, A = self.basis.matrices(N)
        Al = self.sv(A).T           # L = C + sum x_k A_k <= 0  <=>  -L in PSD:
        bl = -self.sv(C)            # s = -svec(C) - Al x
        Afull = sp.csc_matrix(np.vstack([Al, self._Ablk]))
        b = np.concatenate([bl, self._bblk])
        n = self.basis.n
        s = clarabel.DefaultSettings()
        s.verbose = False
        for k, v in self.settings.items():
            setattr(s, k, v)
        solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), self.q, Afull, b, self._cones, s)
        sol = solver.solve()
        return np.array(sol.x), str(sol.status), sol


# -------------------------------------------------- interior point method ----

_SET_THREADS = ("scipy_openblas_set_num_threads64_", "scipy_openblas_set_num_threads",
                "openblas_set_num_threads64_", "openblas_set_num_threads")
_GET_THREADS = ("scipy_openblas_get_num_threads64_", "scipy_openblas_get_num_threads",
                "openblas_get_num_threads64_", "openblas_get_num_threads")


def _openblas_handles():
    """(set, get) thread-count functions of each OpenBLAS loaded in this process."""
    try:
        with open("/proc/self/maps") as f:
            paths = sorted(set(re.findall(r"(/\S*openblas\S*\.so\S*)", f.read())))
    except OSError:
        return []
    out = []
    for path in paths:
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        fs = [next((getattr(lib, n) for n in names if hasattr(lib, n)), None)
              for names in (_SET_THREADS, _GET_THREADS)]
        if None not in fs:
            out.append(tuple(fs))
    return out


@contextlib.contextmanager
def single_thread_blas():
    """Run the block with one BLAS thread (threadpoolctl if installed, else the
    OpenBLAS entry points found in this process; a no-op when neither is).

    The interior point method works on matrices of tens of rows: OpenBLAS's
    threads cost more than they bring there, by 4x and more on a loaded
    2-core machine (measured on the 18-repetition benchmark matrices)."""
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        threadpool_limits = None
    if threadpool_limits is not None:
        with threadpool_limits(limits=1, user_api="blas"):
            yield
        return
    handles = _openblas_handles()
    saved = [get() for _, get in handles]
    for set_, _ in handles:
        set_(1)
    try:
        yield
    finally:
        for (set_, _), n in zip(handles, saved):
            set_(n)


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

    def schur(self, Z, Sinv, Lz, Li):
        """``H_kj = Re tr(F_k Z F_j S^-1)`` (HKM) as ``Re(U^H U)``, ``U_k = Lz^H F_k Li^H``.

        Symmetric positive semidefinite by construction.  ``U`` comes from two
        matrix products over all ``k`` at once, and ``Re(U^H U)`` from the real
        view of ``U`` (``[Re U, Im U]``, a symmetric rank-k update): half the
        flops of the complex product, whose imaginary part is not needed.
        """
        n, m = len(self.F), len(self.F0)
        W = (Lz.conj().T @ self.F.transpose(1, 0, 2).reshape(m, n * m)).reshape(m, n, m)
        U = np.ascontiguousarray(W.transpose(1, 0, 2).reshape(n * m, m) @ Li.conj().T).reshape(n, m * m)
        Uv = U.view(np.float64)
        return Uv @ Uv.T


class _ElementaryBlock(_Block):
    """A block whose basis matrices have few nonzero entries (``D_i >= floor I``).

    With ``F_k = sum_p B[p, k] e_{a_p} e_{b_p}^T`` over the index pairs ``p``
    where some ``F_k`` is nonzero, ``tr(F_k Z F_j V) = sum_{p,q} B[p,k] B[q,j]
    Z[b_p, a_q] V[b_q, a_p]``: the Schur complement is gathered from ``Z``
    and ``V = S^-1`` in ``O(P^2)`` instead of formed from ``n`` products of
    ``m x m`` matrices (the Kronecker form of the Schur complement of
    structured SDPs; Vandenberghe, Balakrishnan, Wallin, Hansson & Roh,
    "Interior-point algorithms for semidefinite programming problems derived
    from the KYP lemma", LNCIS 312, 2005).  The same numbers as
    :meth:`_Block.schur` (tested).
    """

    __slots__ = ("a", "b", "B")

    def __init__(self, idx, F0, F):
        super().__init__(idx, F0, F)
        self.a, self.b, self.B = _pairs(self.F)

    def schur(self, Z, Sinv, Lz, Li):
        T = Z[np.ix_(self.b, self.a)] * Sinv[np.ix_(self.b, self.a)].T
        return np.real(self.B.T @ (self.B.T @ T.T).T)


def _pairs(E):
    """``(a, b, B)``: the index pairs where any of the matrices ``E[k]`` is nonzero, and the
    sparse ``(pairs, k)`` matrix of their entries."""
    nz = np.any(E != 0, axis=0)
    a, b = np.nonzero(nz)
    return a, b, sp.csr_matrix(E[:, a, b].T)


def _herm(X):
    return (X + X.conj().T) / 2


def _max_step(X, dX, Lx=None):
    """Largest alpha <= 1e30 with X + alpha dX >= 0 (X > 0)."""
    if Lx is None:
        Lx = np.linalg.cholesky(X)
    Li = np.linalg.inv(Lx)
    lam = np.linalg.eigvalsh(_herm(Li @ dX @ Li.conj().T))[0]
    return 1e30 if lam >= 0 else -1.0 / lam


def sdp_ipm(blocks, c, x0, S0=None, Z0=None, tol=1e-8, max_iter=60, step=0.98):
    """Primal-dual path following (HKM direction, Mehrotra predictor-corrector)
    for ``min c^T x  s.t.  S_b(x) >= 0`` over Hermitian blocks.

    The Schur complement ``H_kj = sum_b Re tr(F_k Z F_j S^-1)`` is formed as
    ``Re(U^H U)`` with ``U_k = Lz^H F_k Ls^-H`` (Cholesky factors of Z and S),
    so it is symmetric positive semidefinite by construction.  An infeasible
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
        Rp = [b.value(x) - s for b, s in zip(blocks, S)]
        mu = sum(np.real(np.vdot(s, z)) for s, z in zip(S, Z)) / nu
        pobj = c @ x
        dobj = -sum(np.real(np.vdot(b.F0, z)) for b, z in zip(blocks, Z))
        rd = c - sum(b.adjoint(z, n) for b, z in zip(blocks, Z))
        rp = max(np.linalg.norm(r) for r in Rp) / (1 + max(np.linalg.norm(b.F0) for b in blocks))
        gap = abs(pobj - dobj) / (1 + abs(pobj) + abs(dobj))
        if gap < tol and rp < tol and np.linalg.norm(rd) / (1 + np.linalg.norm(c)) < tol:
            status = "solved"
            break
        Sinv, H = [], np.zeros((n, n))
        for b, ls, lz, z in zip(blocks, Ls, Lz, Z):
            Li = np.linalg.inv(ls)
            Sinv.append(Li.conj().T @ Li)
            H[np.ix_(b.idx, b.idx)] += b.schur(z, Sinv[-1], lz, Li)
        H = (H + H.T) / 2
        H[np.diag_indices(n)] += 1e-14 * np.max(np.abs(np.diag(H)))
        try:
            cf = scipy.linalg.cho_factor(H, lower=True, check_finite=False)
        except np.linalg.LinAlgError:
            status = "numerical"
            break

        def direction(Rc):
            r = -c.copy()
            for b, z, si, rpb, rcb in zip(blocks, Z, Sinv, Rp, Rc):
                r += b.adjoint((rcb - z @ rpb) @ si, n)
            dx = scipy.linalg.cho_solve(cf, r, check_finite=False)
            dS = [b.apply(dx) + rpb for b, rpb in zip(blocks, Rp)]
            dZ = [_herm((rcb - z @ ds) @ si) - z for z, ds, si, rcb in zip(Z, dS, Sinv, Rc)]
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
        S = [_herm(s + ap * ds) for s, ds in zip(S, dS)]
        Z = [_herm(z + ad * dz) for z, dz in zip(Z, dZ)]
    return x, {"status": status, "iterations": it, "gap": gap, "primal_residual": rp, "S": S,
               "Z": Z}


def ipm_blocks(basis: LMIBasis, C, A, floor: float):
    """The blocks of the D-G SDP: ``-L(x) >= 0``, and ``D_i >= floor I`` of all
    uncertainty blocks as one block-diagonal matrix (fewer, larger matrix
    operations: the interior point method's time is mostly Python overhead).
    The second block's matrices are elementary (the entries of the D
    blocks): its Schur complement is gathered (:class:`_ElementaryBlock`).
    """
    blocks = [_Block(np.arange(basis.n), -C, -A)]
    sizes = [r for _, r in basis.blocks]
    nd, k1 = sum(sizes), basis.blocks[-1][0].stop
    F = np.zeros((k1, nd, nd), complex)
    o = 0
    for Bk, (sl, r) in zip(basis.block_matrices(), basis.blocks):
        F[sl, o:o + r, o:o + r] = 1.0 if Bk is None else Bk
        o += r
    blocks.append(_ElementaryBlock(np.arange(k1), -floor * np.eye(nd), F))
    return blocks
