"""Certified upper bounds of mixed mu and of the worst-case gain.

Two methods, both returning a :class:`~vvbench.mu.certificate.Certificate`
whose value is recomputed from the scalings (never an SDP objective):

- ``"osborne"``: per-block diagonal balancing (Osborne, J. ACM 7, 1960, in
  the block form of e.g. Packard & Doyle, Automatica 29(1), 1993, sec. 9),
  ``D = diag(d_i^2 I)``, ``G = 0``;
- ``"dg"`` (and ``"d"``: the same with ``G = 0``): the LMI bound of Fan, Tits
  & Doyle (1991) / Young (1993) with full Hermitian ``D_i``, ``G_i`` on
  repeated real scalars, solved by cvxpy.

The SDP is written in a DPP form (Agrawal et al., "Differentiable convex
optimization layers", 2019: parameters enter affinely, products of a
parameter and a variable only): the LMI is linear in the scalings, its
coefficient matrices (functions of the pre-scaled matrix ``N``) are cvxpy
Parameters, and it is embedded in a real symmetric LMI through
``X -> [[Re X, -Im X], [Im X, Re X]]``.  It is compiled once per structure and
re-solved for every frequency.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from vvbench.lft.structure import Block, BlockStructure

from ._core import block_slices, check_matrix, check_structure
from .certificate import Certificate, certified_value, make_certificate
from .dg_fast import ClarabelSDP, LMIBasis, ipm_blocks, sdp_ipm, single_thread_blas

_PERF = "__performance__"


@dataclass(frozen=True)
class UpperBound:
    """A certified upper bound.

    Attributes
    ----------
    value : float
        ``beta`` with ``mu(M) <= beta`` (or ``gamma`` bounding the worst-case
        gain); equal to ``certificate.value``.
    certificate : Certificate
        The scalings; :func:`~vvbench.mu.check_certificate` re-verifies them.
    status : str
        How it was obtained: ``"osborne"``, or the last solver status.
    method : str
    """

    value: float
    certificate: Certificate
    status: str
    method: str


# ---------------------------------------------------------------- Osborne ----

def _augmented(structure: BlockStructure, n_out: int, n_in: int) -> BlockStructure:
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


def _osborne_certificate(M, structure, n_out, n_in, kind):
    # diag(t^2) on a repeated scalar block is an admissible D: the channel-wise balancing.
    t = channel_scaling(M, structure, n_out, n_in)
    D = [np.diag(ti**2).astype(complex) if b.is_scalar else np.array([[ti[0] ** 2]], complex)
         for b, ti in zip(structure, t)]
    G = [None] * len(structure)
    return make_certificate(M, structure, D, G, kind, n_out, n_in, method="osborne")


# --------------------------------------------------------------- D-G SDP ----

def _herm(X):
    X = np.asarray(X, complex)
    return (X + X.conj().T) / 2


def _emb_stack(Q):
    """Columns vec_F(emb(Q_k)) of the real embeddings
    X -> [[Re X, -Im X], [Im X, Re X]] of a stack of complex matrices."""
    k, n, m = Q.shape
    E = np.empty((k, 2 * n, 2 * m))
    E[:, :n, :m] = E[:, n:, m:] = Q.real
    E[:, :n, m:] = -Q.imag
    E[:, n:, :m] = Q.imag
    return E.transpose(0, 2, 1).reshape(k, -1).T


class _Embedding:
    """Sparse linear map from a variable vector to the real embedding of a
    complex matrix, ``vec_F(emb(X)) = P @ x + c``."""

    def __init__(self, n_rows: int, n_cols: int):
        self.shape = (2 * n_rows, 2 * n_cols)
        self.nr, self.nc = n_rows, n_cols
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.const = np.zeros(4 * n_rows * n_cols)

    def _idx(self, r, c):
        return r + c * self.shape[0]

    def add(self, r, c, var, re=1.0, im=0.0):
        """Entry (r, c) of X gets (re + j im) * x[var] (var None: a constant)."""
        nr, nc = self.nr, self.nc
        for rr, cc, v in ((r, c, re), (r + nr, c + nc, re), (r + nr, c, im), (r, c + nc, -im)):
            if v == 0:
                continue
            if var is None:
                self.const[self._idx(rr, cc)] += v
            else:
                self.rows.append(self._idx(rr, cc))
                self.cols.append(var)
                self.vals.append(v)

    def expr(self, x: cp.Variable):
        P = sp.csc_matrix((self.vals, (self.rows, self.cols)),
                          shape=(self.shape[0] * self.shape[1], x.size))
        return cp.reshape(P @ x + self.const, self.shape, order="F")


class _Terms:
    """Complex entries (r, c, coefficient, variable) of a scaling matrix that
    is multiplied by the frequency-dependent N (variable -1: a constant)."""

    def __init__(self):
        self.e: list[tuple] = []

    def add(self, r, c, var, re=1.0, im=0.0):
        self.e.append((r, c, complex(re, im), -1 if var is None else var))

    def arrays(self):
        r, c, coef, v = zip(*self.e) if self.e else ((), (), (), ())
        return np.array(r, int), np.array(c, int), np.array(coef, complex), np.array(v, int)


def _hermitian_block(targets, offsets, r, counter):
    """Declare the variables of an r x r Hermitian block in each target at
    the given (row, col) offsets; return [(a, b, i_re, i_im)]."""
    out = []
    for a in range(r):
        for b in range(a, r):
            i_re = counter[0]
            counter[0] += 1
            i_im = None
            if b > a:
                i_im = counter[0]
                counter[0] += 1
            out.append((a, b, i_re, i_im))
            for E, (ro, co) in zip(targets, offsets):
                E.add(ro + a, co + b, i_re, 1.0)
                if b > a:
                    E.add(ro + b, co + a, i_re, 1.0)
                    E.add(ro + a, co + b, i_im, 0.0, 1.0)
                    E.add(ro + b, co + a, i_im, 0.0, -1.0)
    return out


def _read_hermitian(entries, r, x):
    H = np.zeros((r, r), complex)
    for a, b, i_re, i_im in entries:
        H[a, b] = x[i_re] + (1j * x[i_im] if i_im is not None else 0)
        H[b, a] = np.conj(H[a, b])
    return H


class DGProblem:
    """The D-G scaling SDP of one structure, set up once and solved per frequency.

    Parameters
    ----------
    structure : BlockStructure
    n_out, n_in : int
        Performance channels: non-zero for the worst-case gain (skewed mu).
    use_g : bool
        False gives the D-only bound (``G = 0``), cheaper and still certified.
    solver : str
        ``"ipm"`` (default): the primal-dual interior point method of
        :mod:`vvbench.mu.dg_fast` on the complex Hermitian LMI, no cvxpy (tens
        of milliseconds on the 18-repetition benchmark structure);
        ``"clarabel-direct"``: the same SDP handed to Clarabel without cvxpy;
        ``"cvxpy-clarabel"`` or any cvxpy solver name (``"CLARABEL"``,
        ``"SCS"``, ...): the reference cvxpy formulation below, compiled once
        (DPP).  SCS's first-order answers are too coarse here (NOTES.md).
    solver_opts : dict, optional
        ``"ipm"``: ``tol`` (relative duality gap, default 1e-7) and
        ``max_iter``; ``"clarabel-direct"``: Clarabel settings; cvxpy: passed
        to ``Problem.solve``.
    fallback : bool
        Where the IPM breaks down on a gain problem, solve the same SDP with
        Clarabel (default).  Ten times slower on the benchmark's full set
        (15 to 18 s a solve against 1.5 s): a branch and bound that would
        rather split the box than wait turns it off, and gets the Osborne
        bound instead.

    Notes
    -----
    Fan, Tits & Doyle (1991); Young (1993).  The LMI
    ``N^H Dl N + j(G N - N^H G^H) - Dr <= 0`` is linear in the scalings with
    coefficients ``N^H E_k N`` (``E_k`` a basis of the admissible ``Dl``) and
    ``j(F_k N - N^H F_k^H)`` (a basis of ``G``).  In the cvxpy formulation
    those coefficient matrices are Parameters (computed in numpy at each
    frequency), so the problem is DPP and compiled once.  This keeps the PSD
    cone at the size of the LMI (the Schur-complement form doubles it, and an
    interior-point solver's work grows with the cube of the cone's entries).
    For mu the LMI is homogeneous in ``beta``: a feasibility problem in
    ``N = S M S^-1 / beta`` with ``D >= I``, bisected by :meth:`upper_bound`.
    For the worst-case gain the objective is ``gamma^2`` itself (one solve).
    Whatever the solver, the value returned is the one the scalings certify.
    """

    _FAST = ("ipm", "clarabel-direct")

    def __init__(self, structure, n_out: int = 0, n_in: int = 0, use_g: bool = True,
                 solver: str = "ipm", solver_opts: dict | None = None, fallback: bool = True):
        self.fallback = bool(fallback)
        self.structure = check_structure(structure)
        self.n_out, self.n_in = int(n_out), int(n_in)
        self.kind = "gain" if (n_out or n_in) else "mu"
        self.use_g = bool(use_g)
        self.solver = "CLARABEL" if solver == "cvxpy-clarabel" else solver
        self.solver_opts = dict(solver_opts or {})
        self._floor = 1e-6 if self.kind == "gain" else 1.0
        if self.solver in self._FAST:
            self._basis = LMIBasis(self.structure, self.n_out, self.n_in, self.use_g)
            if self.solver == "clarabel-direct":
                self._clarabel = ClarabelSDP(self._basis, self._floor, self.solver_opts)
        else:
            self._build()

    def _build(self):
        s, p, m = self.structure, self.n_out, self.n_in
        self._nw = nw = s.rows + m
        El, Eg, Er = _Terms(), _Terms(), _Embedding(nw, nw)
        cnt, gcnt = [0], [0]
        self._dvars, self._gvars, block_embs = [], [], []
        for b, rs, cs in block_slices(s):
            if b.is_scalar:
                Eb = _Embedding(b.rows, b.rows)
                ent = _hermitian_block([El, Er, Eb], [(cs.start,) * 2, (rs.start,) * 2, (0, 0)],
                                       b.rows, cnt)
                self._dvars.append(ent)
                if b.kind == "real" and self.use_g:
                    self._gvars.append(_hermitian_block([Eg], [(rs.start, cs.start)], b.rows, gcnt))
                else:
                    self._gvars.append(None)
            else:
                i = cnt[0]
                cnt[0] += 1
                Eb = _Embedding(1, 1)
                Eb.add(0, 0, i)
                for j in range(b.cols):
                    El.add(cs.start + j, cs.start + j, i)
                for j in range(b.rows):
                    Er.add(rs.start + j, rs.start + j, i)
                self._dvars.append(i)
                self._gvars.append(None)
            block_embs.append(Eb)
        if self.kind == "gain":
            self._t = cnt[0]
            cnt[0] += 1
            for j in range(p):
                El.add(s.cols + j, s.cols + j, None)
            for j in range(m):
                Er.add(s.rows + j, s.rows + j, self._t)
        self._nx, self._ng = cnt[0], gcnt[0]
        self._El, self._Eg = El.arrays(), Eg.arrays()
        self._x = x = cp.Variable(self._nx)
        nn = 4 * nw * nw
        self.Px = cp.Parameter((nn, self._nx), name="NH_Dl_N")
        Lvec = self.Px @ x
        if self.kind == "gain":
            self.Pc = cp.Parameter(nn, name="NH_I_N")
            Lvec = Lvec + self.Pc
        if self._ng:
            self._g = cp.Variable(self._ng)
            self.Pg = cp.Parameter((nn, self._ng), name="jGN")
            Lvec = Lvec + self.Pg @ self._g
        L = cp.reshape(Lvec, (2 * nw, 2 * nw), order="F") - Er.expr(x)
        cons = [-(L + L.T) / 2 >> 0]
        # D >= floor I per block: strict definiteness for the certificate and,
        # for mu, the normalization that the homogeneous LMI leaves free.
        floor = 1e-6 if self.kind == "gain" else 1.0
        for Eb in block_embs:
            X = Eb.expr(x)
            if Eb.shape == (2, 2):
                cons.append(X[0, 0] >= floor)
            else:
                cons.append((X + X.T) / 2 >> floor * np.eye(Eb.shape[0]))
        if self.kind == "gain":
            obj = x[self._t]
        else:
            obj = cp.sum([Eb.expr(x)[0, 0] if Eb.shape == (2, 2) else cp.trace(Eb.expr(x)) / 2
                          for Eb in block_embs])
        self.problem = cp.Problem(cp.Minimize(obj), cons)
        assert self.problem.is_dpp()

    def _set_parameters(self, N):
        nw = self._nw
        r, c, coef, v = self._El
        Q = np.zeros((self._nx + 1, nw, nw), complex)
        np.add.at(Q, v, coef[:, None, None] * N[r, :].conj()[:, :, None] * N[c, :][:, None, :])
        self.Px.value = _emb_stack(Q[: self._nx])
        if self.kind == "gain":
            self.Pc.value = _emb_stack(Q[-1:])[:, 0]
        if self._ng:
            r, c, coef, v = self._Eg
            Y = np.zeros((self._ng, nw, nw), complex)
            np.add.at(Y, (v, r), coef[:, None] * N[c, :])
            self.Pg.value = _emb_stack(1j * (Y - Y.conj().transpose(0, 2, 1)))

    def _solve(self, N, d=None):
        if self.solver == "ipm":
            return self._solve_ipm(N, d=d)
        if self.solver == "clarabel-direct":
            x, status, _ = self._clarabel.solve(N)
            if not np.all(np.isfinite(x)) or x.size != self._basis.n:
                return None, None, status
            D, G = self._basis.scalings(x)
            return D, G, status
        self._set_parameters(N)
        try:
            with warnings.catch_warnings():
                # the status says "optimal_inaccurate"; the certificate decides.
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=self.solver, **self.solver_opts)
        except cp.error.SolverError as exc:
            return None, None, f"solver_error: {exc}"
        status = self.problem.status
        if self._x.value is None:
            return None, None, status
        x = self._x.value
        g = self._g.value if self._ng else None
        D = [np.array([[x[e]]], complex) if isinstance(e, int) else _read_hermitian(e, b.rows, x)
             for b, e in zip(self.structure, self._dvars)]
        G = [None if e is None else _read_hermitian(e, b.rows, g)
             for b, e in zip(self.structure, self._gvars)]
        return D, G, status

    def _solve_ipm(self, N, d=None):
        B = self._basis
        C, A = B.matrices(N)
        c = B.objective()
        if self.kind == "gain" and d is not None:
            # Among (near-)optimal scalings, prefer a small D in M's coordinates:
            # the certificate's rounding margin grows with ||Dl|| there.
            d2 = np.asarray(d[:-1]) ** 2
            c = c + B.trace_weights(self.solver_opts.get("d_weight", 1e-6) * d2
                                    / max(1.0, d2.max()))
        blocks = ipm_blocks(B, C, A, self._floor)
        D0 = [np.eye(b.rows if b.is_scalar else 1) for b in self.structure]
        x0 = B.coordinates(D0, [None] * len(self.structure), t=1 + np.linalg.norm(N, 2) ** 2)
        S0 = [b.value(x0) for b in blocks]
        for k, Sk in enumerate(S0):  # an infeasible start: shift into the cone
            lam = np.linalg.eigvalsh(Sk)[0]
            scale = 1.0 if k else max(1.0, np.linalg.norm(Sk, 2) * 1e-2)
            if lam < 1e-2 * scale:
                S0[k] = Sk + (1e-2 * scale - lam) * np.eye(len(Sk))
        opts = {"tol": 1e-6, "max_iter": 60}
        opts.update({k: v for k, v in self.solver_opts.items() if k != "d_weight"})
        with single_thread_blas():
            x, info = sdp_ipm(blocks, c, x0, S0=S0, **opts)
        if not np.all(np.isfinite(x)):
            return None, None, info["status"]
        D, G = B.scalings(x)
        return D, G, info["status"]

    def _unscale(self, D, G, scaling, beta=1.0):
        """Scalings of the pre-scaled (and 1/beta-scaled) matrix -> of M.

        With ``N = T M T^-1``, ``T = diag(t)`` per block, the congruence by
        ``T`` turns the LMI in N into the LMI in M with ``T D T`` and ``T G T``.
        """
        TT = [np.outer(t, t) if np.size(t) > 1 else np.asarray(t).reshape(()) ** 2 for t in scaling]
        D = [Di * tt for Di, tt in zip(D, TT)]
        G = [None if Gi is None else Gi * tt * beta for Gi, tt in zip(G, TT)]
        return D, G

    def at_level(self, M, level: float) -> UpperBound:
        """Scalings from one SDP solve at the level ``level`` (mu only).

        One step of the bisection of :meth:`upper_bound`: the LMI of
        ``M / level`` (Fan, Tits & Doyle 1991), without the search for the
        smallest level.  Scalings feasible at ``level`` keep a margin at any
        larger value, which is what a frequency-interval certificate needs
        (:func:`~vvbench.mu.certified_interval`): a robust stability proof
        asks for ``mu < 1``, not for the smallest bound.

        Returns
        -------
        UpperBound
            The value the scalings certify (``inf`` when the solve found
            none); it may exceed ``level`` when the LMI is infeasible there.
        """
        if self.kind != "mu":
            raise ValueError("at_level is for mu problems (n_out = n_in = 0); the gain problem "
                             "minimizes its level in one solve (upper_bound)")
        level = float(level)
        if not (math.isfinite(level) and level > 0):
            raise ValueError(f"level must be a finite positive number, got {level!r}")
        M = check_matrix(M, self.structure, 0, 0, stack=False)
        scaling = channel_scaling(M, self.structure, 0, 0)
        sz, sw = scaling_vectors(self.structure, scaling, 0, 0)
        c, status = self._at_level(M, sz[:, None] * M / sw[None, :], scaling, level)
        method = "dg" if self.use_g else "d"
        if c is not None:
            return UpperBound(c.value, c, str(status), method)
        c = Certificate(self.structure, tuple(np.eye(b.rows if b.is_scalar else 1, dtype=complex)
                                              for b in self.structure),
                        (None,) * len(self.structure), math.inf, "mu", 0, 0, {"method": method})
        return UpperBound(math.inf, c, str(status), method)

    def _at_level(self, M, N0, scaling, level):
        """One mu SDP at ``level`` on the pre-scaled ``N0``: ``(certificate of M or None, status)``."""
        D, G, status = self._solve(N0 / level)
        if D is None:
            return None, status
        D, G = self._unscale(D, G, scaling, level)
        try:
            return make_certificate(M, self.structure, D, G, "mu", method="dg" if self.use_g else "d",
                                    level=level), status
        except (ValueError, np.linalg.LinAlgError):
            return None, status

    def upper_bound(self, M, lower: float = 0.0, rtol: float = 1e-4, max_iter: int = 30,
                    start: Certificate | None = None) -> UpperBound:
        """Certified D-G upper bound at one frequency.

        Parameters
        ----------
        M : (n, m) array_like
        lower : float
            A known lower bound (e.g. from :func:`~vvbench.mu.lower_bound`): the
            mu bisection starts from it.
        rtol : float
            Relative width of the final mu bisection bracket.
        max_iter : int
            Maximum number of SDP solves for mu.
        start : Certificate, optional
            Scalings from a neighbouring frequency (or grid member): their
            certified value at ``M`` (:func:`refine_certificate`, no solver) is
            a candidate, kept when the solve does no better.
        """
        M = check_matrix(M, self.structure, self.n_out, self.n_in, stack=False)
        # The IPM's gain scalings need no common-factor search (they are optimal
        # for the fixed performance scaling): the Osborne candidate and that
        # search are only a fallback there.
        direct = self.kind == "gain" and self.solver == "ipm"
        best = None if direct else _osborne_certificate(M, self.structure, self.n_out, self.n_in,
                                                        self.kind)
        if start is not None:
            c = refine_certificate(M, start)
            if best is None or c.value < best.value:
                best = c
        scaling = channel_scaling(M, self.structure, self.n_out, self.n_in)
        sz, sw = scaling_vectors(self.structure, scaling, self.n_out, self.n_in)
        N0 = sz[:, None] * M / sw[None, :]
        # per-block size of the scales, for the IPM's preference of small D in M's coordinates
        d = np.array([np.sqrt(np.mean(t**2)) for t in scaling] + [1.0])
        statuses = []

        def consider(D, G):  # the gain problem's scalings (mu: _at_level)
            nonlocal best
            vN = np.inf
            if direct:  # the value in the well-scaled coordinates: what rounding may cost in M's
                try:
                    vN = certified_value(N0, self.structure, [_herm(x) for x in D],
                                         [None if g is None else _herm(g) for g in G],
                                         self.kind, self.n_out, self.n_in)
                except (ValueError, np.linalg.LinAlgError):
                    pass
            D, G = self._unscale(D, G, scaling)
            method = "dg" if self.use_g else "d"
            try:
                c = None
                if direct:
                    D = tuple(_herm(Di) for Di in D)
                    G = tuple(None if Gi is None else _herm(Gi) for Gi in G)
                    v = certified_value(M, self.structure, D, G, self.kind, self.n_out, self.n_in)
                    if np.isfinite(v):
                        c = Certificate(self.structure, D, G, v, self.kind, self.n_out, self.n_in,
                                        {"method": method})
                if c is None or c.value > vN * (1 + 1e-5):
                    # far above: the checker's rounding margin in M's coordinates
                    # dominates; the common-factor search may recover it.
                    c2 = make_certificate(M, self.structure, D, G, self.kind, self.n_out,
                                          self.n_in, method=method)
                    c = c2 if c is None or c2.value < c.value else c
                if c is None:
                    c = make_certificate(M, self.structure, D, G, self.kind, self.n_out, self.n_in,
                                         method=method)
            except (ValueError, np.linalg.LinAlgError):
                return float("inf")
            if best is None or c.value < best.value:
                best = c
            return c.value

        if self.kind == "gain":
            D, G, status = self._solve(N0, d=d)
            statuses.append(status)
            if D is not None:
                consider(D, G)
            if direct and self.fallback and (best is None or not np.isfinite(best.value)):
                # the IPM broke down (seen on req1): the same SDP through Clarabel
                if not hasattr(self, "_clarabel"):
                    self._clarabel = ClarabelSDP(self._basis, self._floor)
                x, status, _ = self._clarabel.solve(N0)
                statuses.append(f"clarabel-direct: {status}")
                if x.size == self._basis.n and np.all(np.isfinite(x)):
                    consider(*self._basis.scalings(x))
            if best is None or not np.isfinite(best.value):
                osb = _osborne_certificate(M, self.structure, self.n_out, self.n_in, self.kind)
                if best is None or osb.value < best.value:
                    best = osb
        else:
            lo, hi = max(float(lower), 0.0), best.value
            if hi == 0:
                return UpperBound(0.0, best, "osborne", "dg")
            for _ in range(max_iter):
                if hi - lo <= rtol * hi:
                    break
                beta = (lo + hi) / 2 if lo > 0 else hi / 2
                c, status = self._at_level(M, N0, scaling, beta)
                statuses.append(status)
                v = float("inf") if c is None else c.value
                if c is not None and c.value < best.value:
                    best = c
                if v <= beta * (1 + rtol):
                    hi = min(hi, best.value)
                else:
                    lo = beta
        status = statuses[-1] if statuses else "osborne"
        if best.info.get("method") == "osborne":
            status = f"osborne ({status})"
        return UpperBound(best.value, best, str(status), "dg" if self.use_g else "d")


def refine_certificate(M, cert: Certificate) -> Certificate:
    """The certificate that the scalings of ``cert`` give at another matrix.

    The cheap path of a frequency sweep: scalings from the previous frequency
    (or grid member) certify a bound at ``M`` by an eigenvalue problem, no
    solver (for the worst-case gain after the best common factor of (D, G),
    see :func:`~vvbench.mu.certificate.make_certificate`).  Any scalings give
    a valid bound; this one is tight when ``M`` is close to the matrix that
    ``cert`` was computed for.
    """
    return make_certificate(M, cert.structure, cert.D, cert.G, cert.kind, cert.n_out, cert.n_in,
                            method="start")


def upper_bound(M, structure, method: str = "dg", n_out: int = 0, n_in: int = 0,
                problem: DGProblem | None = None, **kwargs):
    """Certified upper bound of mixed mu (or of the worst-case gain).

    Parameters
    ----------
    M : (n, m) or (nw, n, m) array_like
        The matrix, or a stack over frequencies.
    structure : BlockStructure
    method : {"dg", "d", "osborne"}
        ``"osborne"``: diagonal balancing only, no solver (fast first pass);
        ``"d"``: LMI with full D, G = 0; ``"dg"``: full D and G (tightest).
    n_out, n_in : int
        Performance channels; non-zero gives the worst-case gain bound
        ``max ||F_u(M, Delta)||`` over ``||Delta_i|| <= 1``.
    problem : DGProblem, optional
        A compiled problem to reuse (else one is compiled for this call and
        reused over the stack).
    **kwargs
        Passed to :meth:`DGProblem.upper_bound` (``lower``, ``rtol``, ...).

    Returns
    -------
    UpperBound or list of UpperBound
        One per frequency for a stack.

    Notes
    -----
    Every value is the one that the returned scalings certify, computed from
    them by :func:`~vvbench.mu.certificate.certified_value`; an inaccurate
    solve only makes it larger, never invalid.
    """
    structure = check_structure(structure)
    Ms = check_matrix(M, structure, n_out, n_in)
    if method not in ("dg", "d", "osborne"):
        raise ValueError(f"method must be 'dg', 'd' or 'osborne', got {method!r}")
    stack = Ms.ndim == 3
    Ms = Ms if stack else Ms[None]
    kind = "gain" if (n_out or n_in) else "mu"
    out = []
    if method == "osborne":
        for Mk in Ms:
            c = _osborne_certificate(Mk, structure, n_out, n_in, kind)
            out.append(UpperBound(c.value, c, "osborne", "osborne"))
    else:
        use_g = method == "dg"
        if problem is None:
            problem = DGProblem(structure, n_out, n_in, use_g=use_g)
        elif (problem.structure, problem.n_out, problem.n_in, problem.use_g) != (
                structure, n_out, n_in, use_g):
            raise ValueError("problem was compiled for another structure, channels or method")
        out = [problem.upper_bound(Mk, **kwargs) for Mk in Ms]
    return out if stack else out[0]


def worst_case_gain_upper_bound(M, structure, n_out: int, n_in: int, method: str = "dg", **kwargs):
    """Certified upper bound of ``max sigma_max(F_u(M, Delta))`` over the unit
    ball of the structure (skewed mu): :func:`upper_bound` with performance
    channels ``n_out`` (rows of M after the block inputs) and ``n_in``."""
    if not (n_out > 0 and n_in > 0):
        raise ValueError(f"n_out and n_in must be positive, got {n_out} and {n_in}")
    return upper_bound(M, structure, method=method, n_out=n_out, n_in=n_in, **kwargs)
