"""The reference formulation of the D-G scaling SDP, through cvxpy.

The fast solvers of :class:`vvbench.mu.DGProblem` (the interior point method
of :mod:`vvbench.mu.ipm`, the direct Clarabel call of
:mod:`vvbench.mu.clarabel_sdp`) build the LMI of Fan, Tits & Doyle (1991) /
Young (1993) by hand.  This module writes the same SDP through a modelling
layer, as a check that is easy to read: the tests and benchmarks compare the
fast solvers against it (``DGProblem(..., solver="cvxpy-clarabel")`` or any
cvxpy solver name).  It is not on any analyzer's path.

The SDP is written in a DPP form (Agrawal et al., "Differentiable convex
optimization layers", NeurIPS 2019: parameters enter affinely, products of a
parameter and a variable only): the LMI is linear in the scalings, its
coefficient matrices (functions of the pre-scaled matrix ``N``) are cvxpy
Parameters, and it is embedded in a real symmetric LMI through
``X -> [[Re X, -Im X], [Im X, Re X]]``.  It is compiled once per structure and
re-solved for every frequency.  This keeps the PSD cone at the size of the
LMI (the Schur-complement form doubles it, and an interior-point solver's work
grows with the cube of the cone's entries).
"""

from __future__ import annotations

import warnings

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ._core import block_slices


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


def installed_solvers() -> list[str]:
    """Names of the cvxpy solvers installed here (``DGProblem``'s other ``solver`` values)."""
    return list(cp.installed_solvers())


class ReferenceSDP:
    """The D-G SDP of one structure as a compiled (DPP) cvxpy problem.

    Parameters
    ----------
    structure : BlockStructure
    n_out, n_in : int
        Performance channels (non-zero: the worst-case gain, objective
        ``gamma^2``; zero: the mu feasibility problem with ``D >= I``).
    use_g : bool
        False drops the G scalings (the D-only bound).

    Notes
    -----
    ``N^H Dl N + j(G N - N^H G^H) - Dr <= 0`` with coefficient matrices
    ``N^H E_k N`` (``E_k`` a basis of the admissible ``Dl``) and
    ``j(F_k N - N^H F_k^H)`` (a basis of ``G``) as Parameters.
    """

    def __init__(self, structure, n_out: int = 0, n_in: int = 0, use_g: bool = True):
        self.structure = s = structure
        self.n_out, self.n_in = p, m = int(n_out), int(n_in)
        self.kind = "gain" if (p or m) else "mu"
        self.use_g = bool(use_g)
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
        """The coefficient matrices of the LMI at the pre-scaled matrix ``N``."""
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

    def solve(self, N, solver: str = "CLARABEL", solver_opts: dict | None = None):
        """Solve at the pre-scaled matrix ``N``: ``(D, G, status)``, ``D`` None on failure.

        ``solver`` is a cvxpy solver name; ``solver_opts`` go to
        ``cvxpy.Problem.solve``.
        """
        self._set_parameters(N)
        try:
            with warnings.catch_warnings():
                # the status says "optimal_inaccurate"; the certificate decides.
                warnings.simplefilter("ignore", UserWarning)
                self.problem.solve(solver=solver, **dict(solver_opts or {}))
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
