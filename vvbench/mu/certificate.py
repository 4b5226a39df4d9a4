"""D-G scalings as certificates of mu and worst-case-gain upper bounds.

The upper bound of the mixed structured singular value of Fan, Tits and Doyle
(IEEE TAC 36(1), 1991), in the LMI form of Young (PhD thesis, Caltech, 1993)::

    M^H Dl M + j (G M - M^H G^H) - beta^2 Dr  <=  0                    (mu)

with ``Dl`` (on the block inputs ``z``) and ``Dr`` (on the block outputs
``w``) built from Hermitian positive definite ``D_i`` (full ``r_i x r_i`` for a
repeated scalar, ``d_i I`` for a full block) and Hermitian ``G_i`` on the
repeated *real* scalars only, proves ``mu(M) <= beta``.  For the worst-case
gain (skewed mu, see e.g. Fan & Tits, IEEE TAC 37(1), 1992) the performance
block is normalized to one, ``Dl = blkdiag(Dz, I)``, ``Dr = blkdiag(Dw, gamma^2
I)``, and the LMI proves ``||F_u(M, Delta)|| <= gamma`` for every ``Delta`` of
the structure with ``||Delta_i|| <= 1``.

For *fixed* scalings the smallest ``beta`` (or ``gamma``) is a generalized
eigenvalue, so a certificate never needs a solver to be checked: the value is
recomputed from the scalings and confirmed by an eigenvalue test with a
margin for rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from vvbench.lft.structure import BlockStructure

from ._core import block_slices, check_matrix, check_structure

Kind = Literal["mu", "gain"]

# A certificate passes when the largest eigenvalue of the LMI matrix is below
# -_MARGIN * eps * (size of its terms): a backward-stable eigensolver is wrong
# by a few eps times that size, so a matrix that passes is negative definite.
_MARGIN = 1e3
_EPS = np.finfo(float).eps


@dataclass(frozen=True)
class Certificate:
    """Scalings that prove an upper bound.

    Attributes
    ----------
    structure : BlockStructure
        The uncertainty structure (without the performance block).
    D : tuple of ndarray
        Per block: ``(r, r)`` Hermitian positive definite for a repeated
        scalar, ``(1, 1)`` (the scalar ``d``) for a full block.
    G : tuple of ndarray or None
        Per block: ``(r, r)`` Hermitian for a repeated real scalar, ``None``
        otherwise.
    value : float
        The bound proven: ``beta`` for ``kind="mu"``, ``gamma`` for ``"gain"``.
    kind : {"mu", "gain"}
    n_out, n_in : int
        Performance channels (``kind="gain"`` only).
    """

    structure: BlockStructure
    D: tuple
    G: tuple
    value: float
    kind: Kind = "mu"
    n_out: int = 0
    n_in: int = 0
    info: dict = field(default_factory=dict, compare=False)

    def scaling_matrices(self):
        """``(Dz, Dw, Ghat)``: Dz on the block inputs, Dw on the block outputs,
        Ghat of shape ``(rows, cols)`` (w-side x z-side)."""
        return scaling_matrices(self.structure, self.D, self.G)


def scaling_matrices(structure: BlockStructure, D, G):
    nz, nw = structure.cols, structure.rows
    Dz = np.zeros((nz, nz), complex)
    Dw = np.zeros((nw, nw), complex)
    Gh = np.zeros((nw, nz), complex)
    for (b, rs, cs), Di, Gi in zip(block_slices(structure), D, G):
        Di = np.asarray(Di, complex)
        if b.is_scalar:
            Dz[cs, cs] = Di
            Dw[rs, rs] = Di
            if Gi is not None:
                Gh[rs, cs] = Gi
        else:
            Dz[cs, cs] = Di.reshape(()) * np.eye(b.cols)
            Dw[rs, rs] = Di.reshape(()) * np.eye(b.rows)
    return Dz, Dw, Gh


def _check_scalings(structure: BlockStructure, D, G) -> str | None:
    """None if (D, G) have the structure that commutes with Delta, else why not."""
    if len(D) != len(structure) or len(G) != len(structure):
        return f"expected {len(structure)} D and G blocks, got {len(D)} and {len(G)}"
    for b, Di, Gi in zip(structure, D, G):
        Di = np.asarray(Di)
        shape = (b.rows, b.rows) if b.is_scalar else (1, 1)
        if Di.shape != shape:
            return f"D of block {b.name!r} has shape {Di.shape}, expected {shape}"
        if not np.array_equal(Di, Di.conj().T):
            return f"D of block {b.name!r} is not Hermitian"
        lam = np.linalg.eigvalsh(Di)
        if not lam[0] > _MARGIN * _EPS * abs(lam[-1]) * Di.shape[0]:
            return f"D of block {b.name!r} is not positive definite (eigenvalues {lam[0]:.3g} ..)"
        if b.kind == "real":
            if Gi is None:
                continue
            Gi = np.asarray(Gi)
            if Gi.shape != (b.rows, b.rows) or not np.array_equal(Gi, Gi.conj().T):
                return f"G of block {b.name!r} must be Hermitian {(b.rows, b.rows)}"
        elif Gi is not None and np.any(np.asarray(Gi) != 0):
            return f"G of block {b.name!r} must be None: G is only for real blocks"
    return None


def _lmi_scalings(structure, D, G, kind: Kind, n_out: int, n_in: int):
    """``(Dl, Dr0, Ghat)`` of the LMI, with the performance channels for a gain."""
    Dz, Dw, Gh = scaling_matrices(structure, D, G)
    if kind != "gain":
        return Dz, Dw, Gh
    nz, nw = structure.cols, structure.rows
    Dl = np.zeros((nz + n_out, nz + n_out), complex)
    Dl[:nz, :nz] = Dz
    Dl[nz:, nz:] = np.eye(n_out)
    Dr0 = np.zeros((nw + n_in, nw + n_in), complex)
    Dr0[:nw, :nw] = Dw
    Ghat = np.zeros((nw + n_in, nz + n_out), complex)
    Ghat[:nw, :nz] = Gh
    return Dl, Dr0, Ghat


def _lmi_terms(M: np.ndarray, structure, D, G, kind: Kind, n_out: int, n_in: int):
    """``A = M^H Dl M + j(G M - M^H G^H)``, the ``Dr`` without the bound, and
    the size of the terms (for the rounding margin)."""
    Dl, Dr0, Gh = _lmi_scalings(structure, D, G, kind, n_out, n_in)
    Dw = Dr0[:structure.rows, :structure.rows]
    GM = Gh @ M
    A = M.conj().T @ Dl @ M + 1j * (GM - GM.conj().T)
    A = (A + A.conj().T) / 2
    size = np.linalg.norm(M, 2) ** 2 * np.linalg.norm(Dl, 2) + 2 * np.linalg.norm(GM, 2)
    return A, Dr0, size, Dw


def lmi_matrix(M, cert: Certificate, value: float | None = None) -> np.ndarray:
    """The Hermitian matrix that the certificate makes negative definite."""
    M = check_matrix(M, cert.structure, cert.n_out, cert.n_in, stack=False)
    v = cert.value if value is None else value
    A, Dr0, _, _ = _lmi_terms(M, cert.structure, cert.D, cert.G, cert.kind, cert.n_out, cert.n_in)
    return A - _dr(Dr0, v, cert.kind, cert.n_in)


def _dr(Dr0, v, kind, n_in):
    if kind == "gain":
        Dr = Dr0.copy()
        k = Dr.shape[0] - n_in
        Dr[k:, k:] = v**2 * np.eye(n_in)
        return Dr
    return v**2 * Dr0


def _passes(A, Dr, size) -> bool:
    L = A - Dr
    tol = _MARGIN * _EPS * L.shape[0] * (size + np.linalg.norm(Dr, 2))
    return bool(np.linalg.eigvalsh(L)[-1] < -tol)


def certified_value(M, structure, D, G, kind: Kind = "mu", n_out: int = 0, n_in: int = 0) -> float:
    """Smallest bound that fixed scalings (D, G) prove, ``inf`` if none.

    The LMI with fixed scalings is a generalized eigenvalue problem in
    ``beta^2`` (``kind="mu"``) or, after a Schur complement on the
    uncertainty channels, an eigenvalue problem in ``gamma^2``
    (``kind="gain"``).  The eigenvalue is then inflated by relative steps of
    1e-12, 1e-11, ... until the eigenvalue test of :func:`check_certificate`
    passes, so that the value returned is always certified.
    """
    M = check_matrix(M, structure, n_out, n_in, stack=False)
    why = _check_scalings(structure, D, G)
    if why is not None:
        raise ValueError(f"scalings are not admissible: {why}")
    A, Dr0, size, Dw = _lmi_terms(M, structure, D, G, kind, n_out, n_in)
    if kind == "gain":
        nw = structure.rows
        S = Dw - A[:nw, :nw]
        try:
            C = np.linalg.cholesky((S + S.conj().T) / 2)
        except np.linalg.LinAlgError:
            return float("inf")
        X = np.linalg.solve(C, A[:nw, nw:])
        Q = A[nw:, nw:] + X.conj().T @ X
        lam = np.linalg.eigvalsh((Q + Q.conj().T) / 2)[-1]
    else:
        C = np.linalg.cholesky(Dw)
        X = np.linalg.solve(C, np.linalg.solve(C, A).conj().T)
        lam = np.linalg.eigvalsh((X + X.conj().T) / 2)[-1]
    v = np.sqrt(max(lam, 0.0))
    tiny = np.sqrt(_EPS * max(size, _EPS))
    for k in range(40):
        if not np.isfinite(v) or v > 1e150:  # nothing is certified: stop before v**2 overflows
            break
        if _passes(A, _dr(Dr0, v, kind, n_in), size):
            return float(v)
        v = v * (1 + 10.0 ** (k - 12)) + tiny * 10.0 ** (k / 2)
    return float("inf")


def check_certificate(M, structure, cert: Certificate) -> tuple[bool, float]:
    """Verify a certificate by an eigenvalue test, without any solver.

    Parameters
    ----------
    M : (n, m) array_like
        The matrix at one frequency (with the performance channels for a
        ``"gain"`` certificate).
    structure : BlockStructure
        Must equal ``cert.structure``.
    cert : Certificate

    Returns
    -------
    ok : bool
        True when the scalings have the admissible structure (Hermitian
        positive definite D commuting with Delta, Hermitian G on real blocks
        only) and ``lmi_matrix(M, cert)`` is negative definite with a margin
        of ``1e3 * eps * n * (size of its terms)``.
    value : float
        The smallest bound these scalings certify (``inf`` if none); it is
        ``<= cert.value`` whenever ``ok``.

    Notes
    -----
    Fan, Tits & Doyle (1991); Young (1993): a negative definite LMI matrix
    implies ``mu(M) < beta``, resp. the worst-case gain ``< gamma``.
    """
    M = _checked(M, structure, cert)
    if _check_scalings(cert.structure, cert.D, cert.G) is not None:
        return False, float("inf")
    ok = bool(certificate_holds_at(M, structure, cert)[0])
    value = certified_value(M, cert.structure, cert.D, cert.G, cert.kind, cert.n_out, cert.n_in)
    return ok, value


def certificate_holds(M, structure, cert: Certificate) -> bool:
    """The ``ok`` of :func:`check_certificate` alone: the eigenvalue test at ``cert.value``.

    Cheaper than :func:`check_certificate` (which also recomputes the
    smallest value the scalings prove), for callers that test the same
    certificate at many frequencies (:func:`certificate_holds_at` tests a
    whole stack at once).
    """
    return bool(certificate_holds_at(M, structure, cert)[0])


def certificate_holds_at(Ms, structure, cert: Certificate) -> np.ndarray:
    """:func:`certificate_holds` at each matrix of a stack ``Ms`` (one per frequency), at once.

    The same eigenvalue test with the same rounding margin, the scaling
    matrices formed once and the eigenvalues of the whole stack computed in
    one batched call: what a frequency sweep checks at an interval's sample
    points.

    Returns
    -------
    ndarray of bool
        One verdict per matrix; all False if the scalings are not admissible.
    """
    structure = check_structure(structure)
    if structure != cert.structure:
        raise ValueError(f"structure {structure!r} is not the certificate's {cert.structure!r}")
    Ms = check_matrix(Ms, structure, cert.n_out, cert.n_in)
    Ms = Ms if Ms.ndim == 3 else Ms[None]
    if not np.isfinite(cert.value) or _check_scalings(cert.structure, cert.D, cert.G) is not None:
        return np.zeros(len(Ms), bool)
    Dl, Dr0, Gh = _lmi_scalings(cert.structure, cert.D, cert.G, cert.kind, cert.n_out, cert.n_in)
    Dr = _dr(Dr0, cert.value, cert.kind, cert.n_in)
    MH = np.conj(np.swapaxes(Ms, 1, 2))
    GM = Gh @ Ms
    A = MH @ Dl @ Ms + 1j * (GM - np.conj(np.swapaxes(GM, 1, 2)))
    L = (A + np.conj(np.swapaxes(A, 1, 2))) / 2 - Dr
    size = (np.linalg.norm(Ms, 2, axis=(1, 2)) ** 2 * np.linalg.norm(Dl, 2)
            + 2 * np.linalg.norm(GM, 2, axis=(1, 2)))
    tol = _MARGIN * _EPS * L.shape[1] * (size + np.linalg.norm(Dr, 2))
    with np.errstate(invalid="ignore"):
        top = np.linalg.eigvalsh(L)[:, -1]
    return top < -tol


def _checked(M, structure, cert: Certificate) -> np.ndarray:
    structure = check_structure(structure)
    if structure != cert.structure:
        raise ValueError(f"structure {structure!r} is not the certificate's {cert.structure!r}")
    return check_matrix(M, structure, cert.n_out, cert.n_in, stack=False)


def make_certificate(M, structure, D, G, kind: Kind = "mu", n_out: int = 0, n_in: int = 0,
                     **info) -> Certificate:
    """The certificate of given scalings ``(D, G)`` at ``M``: the value they prove, with its margin.

    Parameters
    ----------
    M : (cols + n_out, rows + n_in) complex array
        The matrix at one frequency (the uncertainty loop and, for a gain,
        the performance channels).
    structure : BlockStructure
    D, G : sequences of arrays, per block
        Scalings (from a solver, a neighbouring frequency, a parent box);
        projected on Hermitian matrices first.  ``G`` entries may be None.
    kind : {"mu", "gain"}
    n_out, n_in : int
        Performance channels (``kind="gain"``).
    **info
        Kept in :attr:`Certificate.info` (e.g. ``w0``, ``scaling``).

    Returns
    -------
    Certificate
        Its ``value`` is what :func:`certified_value` proves for these
        scalings (``inf`` if nothing); for a gain the scalings are first
        given their best common factor against the fixed performance
        scaling (:func:`_rescale_for_gain`).  No solver is called: this is
        how known scalings are reused at a new frequency or on a sub-box.
    """
    D = tuple(np.asarray((np.asarray(d) + np.asarray(d).conj().T) / 2, complex) for d in D)
    G = tuple(None if g is None else (np.asarray(g) + np.asarray(g).conj().T) / 2 for g in G)
    if kind == "gain":
        D, G = _rescale_for_gain(M, structure, D, G, n_out, n_in)
    value = certified_value(M, structure, D, G, kind, n_out, n_in)
    return Certificate(structure, D, G, value, kind, n_out, n_in, info)


def _rescale_for_gain(M, structure, D, G, n_out, n_in):
    """Best common factor c of (c D, c G) against the fixed performance scaling.

    The mu LMI is homogeneous in (D, G), the skewed one is not (the
    performance block is normalized to one): the gamma certified by fixed
    scalings depends on a common factor, which is a one-dimensional search
    (golden section on log c).  It turns the Osborne scalings, and rough
    solver output, into finite certified bounds.

    The LMI is affine in c, ``c A1 + A0 - blkdiag(c Dw, gamma^2 I)``, so the
    terms are formed once and each trial value of c costs one Cholesky
    factorization of the uncertainty channels and one small eigenvalue
    problem (the Schur complement of :func:`certified_value`); only the
    chosen c is then certified with the rounding margin, by the caller.
    """
    M = check_matrix(M, structure, n_out, n_in, stack=False)
    # the terms at c = 1, split into what scales with c (A1) and the performance rows (A0)
    A, _, _, Dw = _lmi_terms(M, structure, D, G, "gain", n_out, n_in)
    nw = structure.rows
    Mp = M[structure.cols:]
    A0 = Mp.conj().T @ Mp
    A0 = (A0 + A0.conj().T) / 2
    A1 = A - A0

    def raw(logc):
        c = 10.0**logc
        S = c * (Dw - A1[:nw, :nw]) - A0[:nw, :nw]
        try:
            C = np.linalg.cholesky((S + S.conj().T) / 2)
        except np.linalg.LinAlgError:
            return 1e300 * (1 + abs(logc))
        X = np.linalg.solve(C, c * A1[:nw, nw:] + A0[:nw, nw:])
        Q = c * A1[nw:, nw:] + A0[nw:, nw:] + X.conj().T @ X
        lam = np.linalg.eigvalsh((Q + Q.conj().T) / 2)[-1]
        return float(np.sqrt(max(lam, 0.0))) if np.isfinite(lam) else 1e300 * (1 + abs(logc))

    # gamma(c) is quasi-convex in c (for each gamma the feasible c form an interval: the LMI is
    # affine in c), so a bracket of the minimum is found on a grid and refined by golden section.
    # Scalings reused from a neighbouring frequency or box are near their best factor, c ~ 1:
    # a local grid first, the full range only when the minimum is not inside it.
    grid = np.linspace(-1.5, 1.5, 7)
    vals = [raw(x) for x in grid]
    k = int(np.argmin(vals))
    if not (0 < k < len(grid) - 1 and vals[k] < 1e300):
        grid = np.linspace(-8, 8, 33)
        vals = [raw(x) for x in grid]
        k = int(np.argmin(vals))
    a, b = grid[max(k - 1, 0)], grid[min(k + 1, len(grid) - 1)]
    r = (np.sqrt(5) - 1) / 2
    x1, x2 = b - r * (b - a), a + r * (b - a)
    f1, f2 = raw(x1), raw(x2)
    # 26 steps shrink the bracket (1 decade at most) below 1e-5 decades: c to 3e-5 relative
    for _ in range(26):
        if f1 <= f2:
            b, x2, f2 = x2, x1, f1
            x1 = b - r * (b - a)
            f1 = raw(x1)
        else:
            a, x1, f1 = x1, x2, f2
            x2 = a + r * (b - a)
            f2 = raw(x2)
    best = min([(vals[k], grid[k]), (f1, x1), (f2, x2), (raw(0.0), 0.0)])[1]
    c = 10.0**best
    return tuple(c * d for d in D), tuple(None if g is None else c * g for g in G)
