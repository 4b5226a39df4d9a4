"""``dg-validate``: a second checker of the D-G certificates, sharing no numerical routine with their producers.

``dgcheck`` re-verifies ``"dg-intervals"`` and ``"dg-boxes"`` certificates
with :mod:`vvbench.mu`'s routines, the ones the analyzers build them with.
This checker imports nothing from :mod:`vvbench.mu` (nor the certificate
classes of :mod:`vvbench.certificates`): it reads the certificate's JSON
itself, rebuilds ``N(jw) = D + C (jwI - A)^-1 B`` from the problem's LFR
state space (:meth:`vvbench.LFR.interconnection`), forms the scalings and
the LMI with its own code, and proves the LMI on each frequency interval
without the producers' Hamiltonian test (no eigenvalue of a Hamiltonian
matrix or pencil is computed): by enclosures of the LMI's largest
eigenvalue on sub-intervals, refined by bisection.

The LMI (Fan, Tits & Doyle, IEEE TAC 36(1), 1991; with the performance
channels for a gain bound ``gamma``, Young, "Robustness analysis with real
parametric and dynamic uncertainty", Caltech PhD thesis, 1993) at the
balanced ``N = T_l M T_r^-1`` is::

    L(N) = N^H Dl N + j (Gh N - N^H Gh^H) - Dr,   Dl = diag(Dz, I),  Dr = diag(Dw, gamma^2 I)

and ``L(N(jw)) < 0`` proves that the worst-case gain at ``w`` is below ``gamma``.

Why an enclosure is a proof
---------------------------
On a sub-interval ``w = c + t``, ``|t| <= h``, with ``R0 = (jcI - A)^-1``
and ``h ||R0|| < 1``, the resolvent's Neumann series (valid for any, also
non-normal, ``A``) gives the Taylor polynomial and its exact remainder::

    N(c + t) = P(t) + E(t),   P(t) = sum_{i <= K} t^i N_i,   N_i = (-j)^i C R0^(i+1) B,
    E(t) = (-jt)^(K+1) (C R0) (I + jt R0)^-1 R0^(K+1) B,
    ||E(t)|| <= h^(K+1) ||C R0|| ||R0^(K+1) B|| / (1 - h ||R0||).

``L(P(t))`` is a matrix polynomial in ``t``; its part ``L(N_0 + t N_1)``
is matrix-convex in ``t`` (its ``t^2`` coefficient ``N_1^H Dl N_1`` is
positive semidefinite), so its largest eigenvalue, a convex and monotone
function of the matrix (Horn & Johnson, *Matrix Analysis*, 2nd ed., 2013,
section 4.3), is largest at ``t = -h`` or ``t = h``.  Each further term
``t^m Q_m`` (``m = 2 .. 2K``) adds at most ``h^2 max(lambda_max(Q_2), 0)``
or ``h^m ||Q_m||_F`` to it (Weyl's inequality), and the remainder adds at
most ``2 ||P^H Dl E|| + 2 ||Gh E|| + ||Dl|| ||E||^2``, the first two bounded
through the factors ``P^H Dl (C R0)`` and ``Gh (C R0)`` (large G scalings
meet ``C R0`` where it is small).  So::

    max over |t| <= h of lambda_max(L(c + t)) <= max(lambda_max(L(N_0 -+ h N_1)))
                                                  + sum_m (term of Q_m) + (remainder's)

and the LMI holds on the sub-interval when the right side is negative with
a rounding margin.  A sub-interval that fails is halved (the remainder is
``O(h^(K+1))``); one whose centre violates the LMI by more than the
rounding is a counterexample: the certificate is rejected there.
``[lo, inf)`` is bounded by ``||R(w)|| <= 1 / (w - ||A||)`` around
``N(inf) = D``.

Which parts of the intervals are proved.  A producer ends an interval where
its LMI becomes singular (only semidefinite there: no margin is left), and
starts the next one before that end.  The checker takes the greedy chain of
intervals that covers the band and proves each on its part of it,
consecutive ones meeting at the middle of their overlap: that proves the
gain bound on the whole band, away from the ends.  Every interval's claim is
also tested at points (``SAMPLES`` of it, and ``END = 1e-6`` of its length
inside each end): an interval claimed past the frequency where its LMI
fails is rejected there, as are scalings that fail anywhere they are tested.

Rounding.  The eigenvalues and norms are computed in floating point by
backward-stable routines (LAPACK), so a margin covers their errors: the
eigenvalue tests ask for ``-1e3 m eps`` times the size of the LMI's terms
(``m`` its order), ``||R0||`` is bounded as ``||R0~|| / (1 - ||I - R0~ Z||)``
for the computed inverse ``R0~`` (a Neumann series), and the errors of the
``R0^i B`` and ``C R0`` are bounded from their residuals and added to the
Taylor coefficients'.  An error ``dX`` of ``R0^i B`` meets the LMI through
``P^H Dl C`` and ``Gh C``; since ``(jcI - A) dX`` is bounded by the residuals
alone, it is also met through ``P^H Dl C R0`` and ``Gh C R0``, and the
smaller bound is taken: near a lightly damped pole ``||R0||`` is large, but
large G scalings meet ``C R0`` where it is small (on a box of Req2, damping
0.005: an error bound of 7e-6 of the LMI where the other gave 1.5e-4).
This is not interval arithmetic: it is a proof in exact arithmetic with
margins for backward-stable rounding, as the eigenvalue tests of the
producers are.

Frequency-parameter intervals.  An interval whose record has ``frequency``
(the frequency a repeated real parameter of the interval: Ferreres &
Biannic, ACC 1998) holds scalings of the augmented structure at one
constant matrix, so it is proved by one enclosure: this checker builds
``M_w = [[-jh T^-1 R T, T^-1 R B], [-jh C R T, D + C R B]]`` from the
interval's middle ``w0``, half-width ``h`` and state basis ``T``, with
``R = (j w0 I - A)^-1``: its upper LFT with ``delta I`` is ``M(j(w0 + h
delta))`` for ``delta`` in ``[-1, 1]`` (solve ``(jw - A) x = B u`` with
``jw = j w0 + j h delta``, in the states ``x = T xi``).  The errors of the two
solves are bounded from their residuals and verified inverses as above, and
their effect on the LMI as at a point; the LMI's largest eigenvalue must be
negative by more than that and the rounding margin.

Shared with the producers, unavoidably: the problem's LFR (the benchmark
itself, including its exact restriction to a sub-box,
:meth:`vvbench.LFR.restrict`, for ``"dg-boxes"``) and the theorem that a
negative definite LMI proves the bound.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from vvbench import hookimpl

KINDS = ("dg-intervals", "dg-boxes")
_EPS = np.finfo(float).eps
#: Relative margin, per row of the LMI, over the size of its terms (as backward-stable
#: eigenvalue routines need: Golub & Van Loan, Matrix Computations, 4th ed., 8.1.2).
ROUNDING = 1e3
#: Sub-intervals an interval is cut into before any test, and the most evaluated per certificate.
FIRST_PIECES, MAX_EVALUATIONS, BATCH = 8, 400_000, 256
#: Smallest state weight, relative to the largest, in the scaling of the resolvent (see _LMI.enclose).
TRIM = 1e-4
#: Order of the Taylor polynomial of N(jw) on a sub-interval (the remainder is O(h^(ORDER+1))).
ORDER = 5
#: How close to an interval's ends its claim is tested, relative to its length, and the other points
#: of it tested (fractions), besides the parts of the band it is proved on.
END, SAMPLES = 1e-6, (0.02, 0.25, 0.5, 0.75, 0.98)
#: Narrowest sub-interval, relative to its centre frequency (below it the test says "cannot decide").
MIN_WIDTH = 1e-12
#: Relative tolerance of a Hermitian D or G as read from JSON (the writers' floats).
HERMITIAN_RTOL = 1e-9


class Invalid(Exception):
    """The certificate is wrong (a verdict)."""


class Undecided(Exception):
    """The certificate could not be proved within the limits (no verdict)."""


# ------------------------------------------------------------------ reading ----

def _get(obj, key, where):
    if not isinstance(obj, Mapping):
        raise Invalid(f"malformed certificate: {where or 'the certificate'} is not a JSON object")
    if key not in obj:
        raise Invalid(f"malformed certificate: {where + '.' if where else ''}{key} is missing")
    return obj[key]


def _float(x, where, finite=True):
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise Invalid(f"malformed certificate: {where} is {x!r}, expected a number")
    x = float(x)
    if math.isnan(x) or (finite and math.isinf(x)):
        raise Invalid(f"malformed certificate: {where} is {x!r}, expected a finite number")
    return x


def _matrix(x, shape, where):
    try:
        m = np.asarray(_get(x, "re", where), float) + 1j * np.asarray(_get(x, "im", where), float)
    except (TypeError, ValueError):
        raise Invalid(f"malformed certificate: {where} is not a matrix of numbers") from None
    if m.shape != shape or not np.all(np.isfinite(m)):
        raise Invalid(f"malformed certificate: {where} has shape {m.shape}, expected finite {shape}")
    if np.abs(m - m.conj().T).max(initial=0.0) > HERMITIAN_RTOL * max(np.abs(m).max(initial=0.0), 1e-300):
        raise Invalid(f"{where} is not Hermitian")
    return (m + m.conj().T) / 2


def _blocks(problem):
    """``(name, kind, rows, cols)`` of the problem's uncertainty blocks, in order."""
    return [(b.name, b.kind, b.rows, b.cols) for b in problem.lft.structure]


def _read_intervals(obj, problem):
    """The intervals of a ``"dg-intervals"`` JSON record, checked against the problem."""
    if _get(obj, "kind", "") != "dg-intervals":
        raise Invalid(f"kind {obj.get('kind')!r} is not 'dg-intervals'")
    blocks = _blocks(problem)
    got = _get(obj, "structure", "")
    try:
        theirs = [(b["name"], b["kind"], int(b["rows"]), int(b.get("cols") or b["rows"])) for b in got]
    except (TypeError, KeyError, ValueError):
        raise Invalid("malformed certificate: structure is not a list of blocks") from None
    if theirs != blocks:
        raise Invalid(f"structure {theirs} is not the problem's {blocks}")
    n_out, n_in = problem.lft.shape
    if (_get(obj, "n_out", ""), _get(obj, "n_in", "")) != (n_out, n_in):
        raise Invalid(f"channels {(obj['n_out'], obj['n_in'])} are not the problem's {(n_out, n_in)}")
    ivs = _get(obj, "intervals", "")
    if not isinstance(ivs, list) or not ivs:
        raise Invalid("malformed certificate: intervals is not a non-empty list")
    out = []
    n = problem.lft.nstates
    for k, iv in enumerate(ivs):
        at = f"intervals[{k}]"
        lo, hi = _float(_get(iv, "lo", at), at + ".lo"), _float(_get(iv, "hi", at), at + ".hi", finite=False)
        value = _float(_get(iv, "value", at), at + ".value")
        if not 0 <= lo <= hi or value <= 0:
            raise Invalid(f"{at}: expected 0 <= lo <= hi and a positive value, got [{lo}, {hi}], {value}")
        ivb, basis = blocks, None
        if isinstance(iv, Mapping) and iv.get("frequency") is not None:
            basis, groups = _frequency_blocks(iv["frequency"], n, at + ".frequency")
            if not (math.isfinite(hi) and lo < hi):
                raise Invalid(f"{at}: a frequency-parameter interval must be finite with lo < hi, got [{lo}, {hi}]")
            ivb = [(f"frequency#{j}", "real", g, g) for j, g in enumerate(groups)] + blocks
        scal, D, G = (_get(iv, key, at) for key in ("scaling", "D", "G"))
        if not all(isinstance(x, list) and len(x) == len(ivb) for x in (scal, D, G)):
            raise Invalid(f"malformed certificate: {at}: expected scaling, D and G per block ({len(ivb)})")
        t, Ds, Gs = [], [], []
        for i, (name, kind, rows, cols) in enumerate(ivb):
            x = np.atleast_1d(np.asarray(scal[i], float)) if isinstance(scal[i], (list, int, float)) else None
            if x is None or not (x.size == 1 or (kind != "full" and x.size == rows)) or not np.all(x > 0) \
                    or not np.all(np.isfinite(x)):
                raise Invalid(f"{at}.scaling[{i}] ({name}): expected positive numbers, one or {rows}")
            t.append(x)
            r = rows if kind != "full" else 1
            Ds.append(_matrix(D[i], (r, r), f"{at}.D[{i}]"))
            if G[i] is None:
                Gs.append(None)
            elif kind == "real":
                Gs.append(_matrix(G[i], (rows, rows), f"{at}.G[{i}]"))
            else:
                raise Invalid(f"{at}.G[{i}]: a G scaling on the {kind} block {name!r} (G is for real blocks only)")
        out.append((lo, hi, value, t, Ds, Gs, ivb, basis))
    return out


def _frequency_blocks(obj, n, where):
    """``(T, groups)`` of a frequency-parameter interval: an invertible ``n x n`` basis, block sizes summing to n."""
    groups = _get(obj, "groups", where)
    if not isinstance(groups, list) or not groups or not all(
            isinstance(g, int) and not isinstance(g, bool) and g >= 1 for g in groups):
        raise Invalid(f"malformed certificate: {where}.groups is {groups!r}, expected positive block sizes")
    if sum(groups) != n:
        raise Invalid(f"{where}.groups: the blocks hold {sum(groups)} states, the problem has {n}")
    b = _get(obj, "basis", where)
    try:
        T = np.asarray(_get(b, "re", where + ".basis"), float) + 1j * np.asarray(_get(b, "im", where + ".basis"), float)
    except (TypeError, ValueError):
        raise Invalid(f"malformed certificate: {where}.basis is not a matrix of numbers") from None
    if T.shape != (n, n) or not np.all(np.isfinite(T)):
        raise Invalid(f"malformed certificate: {where}.basis has shape {T.shape}, expected finite {(n, n)}")
    return T, groups


# ------------------------------------------------------------------ the LMI ----

def _gamma(k):
    """``gamma_k``, the relative error bound of ``k`` sums or products (Higham 2002, 3.1)."""
    return 1.01 * k * _EPS


def _fro(x):
    return np.linalg.norm(x, axis=(-2, -1))


def _inverse_bound(Z, R0, g):
    """``(|Z|, r0)``: ``r0 >= ||Z^-1||`` from any ``R0`` (a computed inverse), as
    ``||R0|| / (1 - ||I - R0 Z||)`` (a Neumann series), ``inf`` where not proved."""
    n = Z.shape[-1]
    aZ = np.abs(Z)
    eta = _fro(np.eye(n)[None] - R0 @ Z) + g * _fro(np.abs(R0) @ aZ + np.eye(n)[None])
    return aZ, np.where(eta < 1, _fro(R0) / (1 - eta), np.inf)


def _frequency_matrix(lfr, lo, hi, T, r, s):
    """``(N, e)``: the balanced constant matrix ``N = diag(r) M_w diag(s)`` of a frequency-parameter
    interval (module docstring) and, per row ``i``, ``e[i] >= ||N[i] - N~[i]||``, the error of the
    computed one.

    The balancing is folded into the solves (``T diag(s_f)`` and ``T diag(1/r_f)`` for the
    basis, ``B diag(s_o)``, ``diag(r_o) C``), so that the errors, bounded from the residuals
    and verified inverses (Higham, 2002, 3.5), are those of the balanced matrix itself: the
    scales span decades, and an error of ``M_w`` carried through them would not be.  Row by
    row, because the LMI meets them through block-diagonal scalings of very different sizes
    (G scalings of 1e4 on blocks whose rows are accurate to 1e-9).
    """
    A, B, C, D = (np.asarray(x, float) for x in lfr.interconnection())
    n = len(A)
    w0, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    g = _gamma(n + 2)
    # the same M_w in the states scaled by a balancing of A (powers of two, so exact): the raw
    # states span decades (|A| ~ 1e5 on the benchmark), and the residual bounds grow with |Z|
    p2 = _balancing(A)
    A, B, C, T = A * (p2[None, :] / p2[:, None]), B / p2[:, None], C * p2[None, :], T / p2[:, None]
    Tr, Tl = T * s[None, :n], T / r[None, :n]
    Bs, Cs, Ds = B * s[None, n:], r[n:, None] * C, r[n:, None] * D * s[None, n:]
    Z = 1j * w0 * np.eye(n) - A
    rhs = np.hstack([Tr, Bs.astype(complex)])
    aZ, rZ = _inverse_bound(Z, np.linalg.inv(Z), g)
    rZ = float(np.max(rZ))
    if not math.isfinite(rZ):
        raise Undecided(f"j w0 I - A is not proved invertible (interval [{lo:.9g}, {hi:.9g}])")
    X = np.linalg.solve(Z, rhs)
    dX = rZ * (_fro(rhs - Z @ X) + g * _fro(np.abs(rhs) + aZ @ np.abs(X)))
    # Y = (Z Tl)^-1 rhs in one solve, row i of its error through row i of W^-1, W = Z Tl: a state
    # far from w0 has a small row there (1 / |j w0 - lambda_i|), which a bound through ||Z^-1||
    # and then Tl^-1 would lose.  W~ = fl(Z Tl) has |W~ - W| <= g |Z| |Tl|.
    W = Z @ Tl
    F = g * (aZ @ np.abs(Tl))
    Wi = np.linalg.inv(W)
    Y = np.linalg.solve(W, rhs)
    aWi = np.abs(Wi)
    res = (_fro(rhs - W @ Y) + g * _fro(np.abs(rhs) + np.abs(W) @ np.abs(Y)) + _fro(F @ np.abs(Y)))
    # ||row_i(W^-1)|| <= ||row_i(Wi)|| + ||row_i(I - Wi W)|| ||W^-1||  (W^-1 - Wi = (I - Wi W) W^-1)
    E = np.linalg.norm(np.eye(n) - Wi @ W, axis=1) + g * np.linalg.norm(aWi @ np.abs(W) + np.eye(n), axis=1) \
        + np.linalg.norm(aWi @ F, axis=1)
    eta = float(np.sqrt(E @ E))
    if not eta < 1:
        raise Undecided(f"the state basis is not proved invertible (interval [{lo:.9g}, {hi:.9g}])")
    nWi = _fro(Wi) / (1 - eta)
    eY = (np.linalg.norm(Wi, axis=1) + E * nWi) * res
    CX = Cs @ X
    eCX = np.linalg.norm(Cs, axis=1) * dX + g * np.linalg.norm(np.abs(Cs) @ np.abs(X), axis=1)
    N = np.block([[-1j * h * Y[:, :n], Y[:, n:]], [-1j * h * CX[:, :n], Ds + CX[:, n:]]])
    top = max(h, 1.0)
    e = np.concatenate([top * eY, top * eCX + g * np.linalg.norm(np.abs(Ds) + np.abs(CX[:, n:]), axis=1)])
    return N, e


def _balancing(A):
    """Powers of two ``p`` such that ``diag(p)^-1 A diag(p)`` has rows and columns of similar norms
    (Osborne's iteration, as LAPACK's gebal without permutations: Parlett & Reinsch, Numer. Math. 13, 1969)."""
    n = len(A)
    p = np.ones(n)
    off = np.abs(A) * (1 - np.eye(n))
    for _ in range(100):
        done = True
        for i in range(n):
            # column i and row i of diag(p)^-1 A diag(p), off the diagonal
            c, rr = np.sum(off[:, i] * p[i] / p), np.sum(off[i, :] * p / p[i])
            if c == 0 or rr == 0:
                continue
            f = np.exp2(np.round(0.5 * np.log2(rr / c)))
            if f != 1 and (c * f + rr / f) < 0.95 * (c + rr):
                p[i] *= f
                done = False
        if done:
            break
    return p


class _Scalings:
    """What :class:`_LMI` reads of an LFR to build the scalings alone (no states, a zero matrix of
    the blocks' shape): a frequency-parameter interval's matrix comes from :func:`_frequency_matrix`,
    already balanced."""

    def __init__(self, blocks, shape):
        rows = sum(c for *_, c in blocks) + shape[0]
        cols = sum(r for _, _, r, _ in blocks) + shape[1]
        self.M, self.shape = np.zeros((rows, cols)), shape

    def interconnection(self):
        return np.zeros((0, 0)), np.zeros((0, self.M.shape[1])), np.zeros((self.M.shape[0], 0)), self.M


def _prove_frequency_interval(lfr, blocks, t, Ds, Gs, value, lo, hi, T):
    """Prove the LMI of a frequency-parameter interval at its constant matrix (one enclosure)."""
    lmi = _LMI(_Scalings(blocks, lfr.shape), blocks, t, Ds, Gs, value)
    N, e = _frequency_matrix(lfr, lo, hi, T, lmi.r, lmi.s)
    lam, size = lmi.top(N[None])
    # L(N) - L(N~) = N~^H Dl dN + dN^H Dl N~ + dN^H Dl dN + j (Gh dN - dN^H Gh^H), dN = sum of its rows
    # e_i^T dN_i: each product through the column of N~^H Dl, of Gh, that meets row i
    cols = np.linalg.norm(np.conj(N.T) @ lmi.Dl, axis=0) + np.linalg.norm(lmi.Gh, axis=0)
    err = 2 * float(cols @ e) + lmi.nDl * float(e @ e)
    tol = ROUNDING * _EPS * lmi.m * size[0]
    if lam[0] - tol - err >= 0:
        raise Invalid(f"the LMI fails at its frequency-parameter matrix (largest eigenvalue {lam[0]:.3g} >= 0)")
    if not lam[0] + tol + err < 0:
        raise Undecided(f"cannot decide the frequency-parameter LMI (largest eigenvalue {lam[0]:.3g}, "
                        f"margin {tol + err:.3g})")
    return 1


class _LMI:
    """The LMI of one interval's scalings along the frequency axis of one LFR."""

    def __init__(self, lfr, blocks, t, Ds, Gs, value):
        A, B, C, D = (np.asarray(x, float) for x in lfr.interconnection())
        n_out, n_in = lfr.shape
        rows = np.concatenate([np.full(c, x[0]) if x.size == 1 else x for (_, _, r, c), x in zip(blocks, t)]
                              + [np.ones(n_out)])
        cols = np.concatenate([np.full(r, x[0]) if x.size == 1 else x for (_, _, r, c), x in zip(blocks, t)]
                              + [np.ones(n_in)])
        self.A, self.B = A, B / cols[None, :]
        self.C, self.D = rows[:, None] * C, rows[:, None] * D / cols[None, :]
        nz, nw = sum(c for *_, c in blocks), sum(r for _, _, r, _ in blocks)
        self.Dl = np.zeros((nz + n_out,) * 2, complex)
        self.Dr = np.zeros((nw + n_in,) * 2, complex)
        self.Gh = np.zeros((nw + n_in, nz + n_out), complex)
        oz = ow = 0
        for (name, kind, r, c), Di, Gi in zip(blocks, Ds, Gs):
            lam = np.linalg.eigvalsh(Di)
            if not lam[0] > ROUNDING * _EPS * Di.shape[0] * abs(lam[-1]):
                raise Invalid(f"D of block {name!r} is not positive definite (eigenvalues {lam[0]:.3g} ..)")
            if kind == "full":
                self.Dl[oz:oz + c, oz:oz + c] = Di[0, 0] * np.eye(c)
                self.Dr[ow:ow + r, ow:ow + r] = Di[0, 0] * np.eye(r)
            else:
                self.Dl[oz:oz + c, oz:oz + c] = Di
                self.Dr[ow:ow + r, ow:ow + r] = Di
                if Gi is not None:
                    self.Gh[ow:ow + r, oz:oz + c] = Gi
            oz, ow = oz + c, ow + r
        self.Dl[nz:, nz:] = np.eye(n_out)
        self.Dr[nw:, nw:] = value ** 2 * np.eye(n_in)
        # The congruence S L S, S = diag(s) ~ Dr^-1/2 in powers of two (exact), has the sign of L
        # and eigenvalues of the same relative size on every block: the margin of a block with
        # a small D (down to the producers' floor 1e-6) is then not lost below the others'.
        sr = np.exp2(np.round(-0.5 * np.log2(np.real(np.diag(self.Dr)))))
        #: the balanced matrix is diag(r) M diag(s)
        self.r, self.s = rows, sr / cols
        self.B, self.D = self.B * sr[None, :], self.D * sr[None, :]
        self.Gh, self.Dr = sr[:, None] * self.Gh, sr[:, None] * self.Dr * sr[None, :]
        self.nDl, self.nGh = (np.linalg.norm(x, 2) for x in (self.Dl, self.Gh))
        self.aDl, self.aGh, self.fDr = np.abs(self.Dl), np.abs(self.Gh), np.linalg.norm(self.Dr)
        self.nA = np.linalg.norm(self.A, 2) if self.A.size else 0.0
        self.fC, self.fD = np.linalg.norm(self.C), np.linalg.norm(self.D)
        self.m = len(self.Dr)

    def _point_error(self, nNDlC, nDlN0, nGC, fC, d, rho, through=None, r0=None):
        """Bound of ``||L(N0) - L(N0~)||`` at a point: ``N0 - N0~ = C dX + (rounding rho)``,
        ``||dX|| <= d``, met through ``N0^H Dl C`` and ``Gh C`` (norms ``nNDlC``, ``nGC``).

        With ``through`` (a bound of ``||N0^H Dl C Z^-1|| + ||Gh C Z^-1||``) and ``r0 >=
        ||Z^-1||``, the same terms are also bounded as ``through x d / r0``: ``d / r0`` bounds
        ``||Z dX||`` (the residual's part of ``d``, see :meth:`enclose`), and near a lightly damped
        pole, where ``||Z^-1||`` is large, the scalings meet ``C Z^-1`` where it is small."""
        e = fC * d + rho
        met = (nNDlC + nGC) * d
        if through is not None:
            met = np.minimum(met, through * d / r0)
        return 2 * (met + self.nDl * e * fC * d + (nDlN0 + self.nGh) * rho) + self.nDl * e ** 2

    def top(self, N):
        """``lambda_max(L(N))`` for a stack of ``N``, and the size of the LMI's terms."""
        NH = np.conj(np.swapaxes(N, 1, 2))
        GN = self.Gh @ N
        L = NH @ self.Dl @ N + 1j * (GN - np.conj(np.swapaxes(GN, 1, 2))) - self.Dr
        L = (L + np.conj(np.swapaxes(L, 1, 2))) / 2
        # the size of the terms entry by entry (Higham's bound of a product's rounding, |N|^H |Dl| |N|
        # ...): with the columns of N scaled by S, a norm-wise size would be dominated by columns
        # that Dl weights little
        aN = np.abs(N)
        size = (_fro(np.swapaxes(aN, 1, 2) @ self.aDl @ aN) + 2 * _fro(self.aGh @ aN) + self.fDr)
        return np.linalg.eigvalsh(L)[:, -1], size

    def enclose(self, c, h):
        """Upper bounds of ``lambda_max(L(w))`` on ``[c - h, c + h]`` (stacks ``c``, ``h``), and
        lower bounds of it at ``c`` (a counterexample where positive), both with their rounding
        margins (module docstring); ``inf`` where ``h ||R0|| >= 1``."""
        n = len(self.A)
        k = len(c)
        if n == 0:
            N0 = np.broadcast_to(self.D.astype(complex), (k,) + self.D.shape)
            lam, size = self.top(N0)
            tol = ROUNDING * _EPS * self.m * size
            return lam + tol, lam - tol
        K = ORDER
        Z = 1j * c[:, None, None] * np.eye(n)[None] - self.A[None]
        g = _gamma(n + 2)
        H = h[:, None, None]
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            B = np.broadcast_to(self.B, (k,) + self.B.shape)
            C = np.broadcast_to(self.C, (k,) + self.C.shape)
            R0 = np.linalg.inv(Z)
            X1, Y = R0 @ B, C @ R0
            # The same M(jw) in the states scaled by T = diag(t), powers of two (exact): t_i
            # equalizes state i's column of C R0 with its row of R0 B, so that the norms in the
            # remainder bound, ||C R0 T^-1|| ||T R0^k T^-1|| ||T R0 B||, are close to the norm of
            # their product (measured on the benchmark: 2e6 -> 80, for a true 27).
            ny, nx = np.linalg.norm(Y, axis=1), np.linalg.norm(X1, axis=2)
            ny = np.maximum(ny, TRIM * ny.max(axis=1, keepdims=True) + 1e-300)
            nx = np.maximum(nx, TRIM * nx.max(axis=1, keepdims=True) + 1e-300)
            t = np.exp2(np.round(0.5 * np.log2(ny / nx)))
            Z, R0 = t[:, :, None] * Z / t[:, None, :], t[:, :, None] * R0 / t[:, None, :]
            B, C, Y = t[:, :, None] * B, C / t[:, None, :], Y / t[:, None, :]
            aZ, r0 = _inverse_bound(Z, R0, g)
            # X_i = R0^i B, their errors d_i from the residuals: X_i - X~_i = Z^-1 (X~_{i-1} - Z X~_i)
            # + Z^-1 (X_{i-1} - X~_{i-1}) (Higham, Accuracy and Stability, 2nd ed., 2002, 3.5)
            Xs, ds, prev, dprev = [], [], B, 0.0
            for _ in range(K + 1):
                Xi = R0 @ prev
                res = _fro(prev - Z @ Xi) + g * _fro(np.abs(prev) + aZ @ np.abs(Xi))
                dprev = r0 * (res + dprev)
                Xs.append(Xi)
                ds.append(dprev)
                prev = Xi
            dY = r0 * (_fro(C - Y @ Z) + g * _fro(np.abs(C) + np.abs(Y) @ aZ))
            # the Taylor coefficients N_i = (-j)^i C R0^(i+1) B of N(c + t), and their errors
            fC = _fro(C)
            # (each error is C dX_i, dX_i the error of R0^(i+1) B, plus the product's own rounding rho_i)
            Ns, rho = [], []
            for i in range(K + 1):
                Ni = (-1j) ** i * (C @ Xs[i])
                err = g * fC * _fro(Xs[i])
                if i == 0:
                    Ni = self.D[None] + Ni
                    err = err + g * (self.fD + _fro(Ni))
                Ns.append(Ni)
                rho.append(err)
            eN = [fC * ds[i] + rho[i] for i in range(K + 1)]
            NH = [np.conj(np.swapaxes(x, 1, 2)) for x in Ns]
            DlN = [self.Dl[None] @ x for x in Ns]
            hp = [h ** i for i in range(2 * K + 1)]
            errP = sum(hp[i] * eN[i] for i in range(K + 1))
            nDlN = np.stack([_fro(x) for x in DlN])
            DlP = sum(hp[i] * nDlN[i] for i in range(K + 1)) + self.nDl * errP
            # the errors' effect through the factors they meet, P^H Dl C and Gh C (as the remainder's)
            dXP = sum(hp[i] * ds[i] for i in range(K + 1))
            rhoP = sum(hp[i] * rho[i] for i in range(K + 1))
            DlC = self.Dl[None] @ C
            PDlC = sum(hp[i] * _fro(NH[i] @ DlC) for i in range(K + 1)) + self.nDl * errP * fC
            GC = _fro(self.Gh[None] @ C)
            # the same factors met through C R0 (the remainder's, below): X_i - X~_i = Z^-1 (r_i +
            # X_{i-1} - X~_{i-1}), r_i the exact residual, so ||Z dX_i|| <= ds[i] / r0 and
            # P^H Dl C dX_i = (P^H Dl C Z^-1) (Z dX_i); C Z^-1 is the computed Y within dY
            nY = _fro(Y) + dY
            DlY = self.Dl[None] @ Y
            nl = _fro(np.concatenate([NH[i] @ DlY for i in range(K + 1)] + [self.Gh[None] @ Y])).reshape(K + 2, k)
            left = (sum(hp[i] * nl[i] for i in range(K + 1)) + nl[K + 1]
                    + (DlP + self.nGh) * dY + self.nDl * errP * nY)
            met = np.minimum((PDlC + GC) * dXP, left * dXP / r0)
            ePi = 2 * met + 2 * (DlP + self.nGh) * rhoP + self.nDl * errP ** 2
            # the convex part, L(N0 + t N1), at the ends (its largest eigenvalue is largest there)
            lams, sizes = self.top(np.concatenate([Ns[0], Ns[0] - H * Ns[1], Ns[0] + H * Ns[1]]))
            lam0, lo_, hi_ = lams.reshape(3, k)
            size0, size_lo, size_hi = sizes.reshape(3, k)
            poly = np.maximum(lo_, hi_)
            size = np.maximum(size_lo, size_hi)
            # the coefficients of t^m, m >= 2, of L(P(t)) - L(N0 + t N1), P the Taylor polynomial:
            # t^m Q_m has largest eigenvalue at most h^m max(lambda_max(Q_m), 0) for even m and
            # h^m ||Q_m|| for odd m (Weyl's inequality sums them)
            Qs, szs = [], []
            for m in range(2, 2 * K + 1):
                Q = np.zeros((k, self.m, self.m), complex)
                sz = np.zeros(k)
                for i in range(max(0, m - K), min(m, K) + 1):
                    j = m - i
                    if i <= 1 and j <= 1:
                        continue
                    Q = Q + NH[i] @ DlN[j]
                    sz = sz + _fro(NH[i]) * _fro(DlN[j])
                if m <= K:
                    GN = self.Gh[None] @ Ns[m]
                    Q = Q + 1j * (GN - np.conj(np.swapaxes(GN, 1, 2)))
                    sz = sz + 2 * _fro(GN)
                Qs.append((Q + np.conj(np.swapaxes(Q, 1, 2))) / 2)
                szs.append(sz)
            # m = 2 by its eigenvalues (its sign counts), the smaller higher terms by Frobenius norms
            lm = np.linalg.eigvalsh(Qs[0])
            poly = poly + hp[2] * (np.maximum(lm[:, -1], 0.0) + ROUNDING * _EPS * self.m * szs[0])
            for m in range(3, 2 * K + 1):
                poly = poly + hp[m] * (_fro(Qs[m - 2]) + ROUNDING * _EPS * self.m * szs[m - 2])
            # the remainder E(t) = (-jt)^(K+1) (C R0) (I + jt R0)^-1 R0^(K+1) B, through the factors
            # it meets (P^H Dl (C R0) and Gh (C R0)), not the product of their norms: G scalings of
            # 1e4 meet C R0 in directions where it is small (measured on Req2's members)
            q = h * r0
            XK = _fro(Xs[K]) + ds[K]
            core = np.where(q < 1, h ** (K + 1) * XK / (1 - q), np.inf)
            e = nY * core
            rest = 2 * left * core + self.nDl * e ** 2 + 2 * e * self.nDl * errP + ePi
            bound = poly + rest + ROUNDING * _EPS * self.m * size
            # a counterexample needs the LMI's eigenvalue above zero by more than its rounding
            through0 = nl[0] + nl[K + 1] + (nDlN[0] + self.nGh) * dY
            e0 = self._point_error(_fro(NH[0] @ DlC), nDlN[0], GC, fC, ds[0], rho[0], through0, r0)
            at_c = lam0 - ROUNDING * _EPS * self.m * size0 - e0
        bound = np.where(np.isfinite(bound), bound, np.inf)
        return bound, np.where(np.isfinite(r0), at_c, -np.inf)

    def violation(self, w):
        """Lower bounds of ``lambda_max(L(w))`` at the frequencies ``w`` (a counterexample where
        ``>= 0``), with the rounding margins of :meth:`enclose` at ``h = 0``: one solve a point."""
        k, n = len(w), len(self.A)
        D = np.broadcast_to(self.D.astype(complex), (k,) + self.D.shape)
        if n == 0:
            lam, size = self.top(D)
            return lam - ROUNDING * _EPS * self.m * size
        g = _gamma(n + 2)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            Z = 1j * w[:, None, None] * np.eye(n)[None] - self.A[None]
            R0 = np.linalg.inv(Z)
            aZ, r0 = _inverse_bound(Z, R0, g)
            B = np.broadcast_to(self.B, (k,) + self.B.shape)
            X = R0 @ B
            d = r0 * (_fro(B - Z @ X) + g * _fro(np.abs(B) + aZ @ np.abs(X)))
            N0 = D + self.C[None] @ X
            rho = g * (self.fC * _fro(X) + self.fD + _fro(N0))
            lam0, size0 = self.top(N0)
            NH = np.conj(np.swapaxes(N0, 1, 2))
            err = self._point_error(_fro(NH @ (self.Dl @ self.C)[None]), _fro(self.Dl[None] @ N0),
                                    _fro(self.Gh @ self.C), self.fC, d, rho)
            out = lam0 - ROUNDING * _EPS * self.m * size0 - err
        return np.where(np.isfinite(out), out, -np.inf)

    def tail(self, w):
        """An upper bound of ``lambda_max(L(v))`` for every ``v >= w > ||A||``."""
        N = self.D.astype(complex)[None]
        lam, size = self.top(N)
        e = np.linalg.norm(self.C, 2) * np.linalg.norm(self.B, 2) / (w - self.nA) if len(self.A) else 0.0
        DlN = np.linalg.norm(self.Dl @ N[0], 2)
        return lam[0] + 2 * DlN * e + self.nDl * e ** 2 + 2 * self.nGh * e + ROUNDING * _EPS * self.m * (size[0] + e)


def _refute(w, at):
    """Raise :class:`Invalid` at the first frequency of ``w`` where the lower bound ``at`` of the
    LMI's largest eigenvalue is not negative: a counterexample."""
    bad = at >= 0
    if np.any(bad):
        i = int(np.argmax(bad))
        raise Invalid(f"the LMI fails at {w[i]:.12g} rad/s (largest eigenvalue {at[i]:.3g} >= 0)")


def _prove(lmi, lo, hi, budget):
    """Prove ``L(w) < 0`` on ``[lo, hi]``; returns the evaluations used.  Raises
    :class:`Invalid` at a frequency where it fails, :class:`Undecided` past the budget."""
    used = 0
    if math.isinf(hi):
        w = max(lo, 2 * lmi.nA + 1.0)
        while lmi.tail(w) >= 0:
            w *= 4
            if w > 1e15:
                raise Invalid(f"the LMI is not proved negative definite as w -> inf (interval [{lo:.9g}, inf))")
        hi = w
    edges = np.linspace(lo, hi, FIRST_PIECES + 1)
    c, h = (edges[:-1] + edges[1:]) / 2, np.full(FIRST_PIECES, (hi - lo) / (2 * FIRST_PIECES))
    if hi == lo:
        c, h = np.array([lo]), np.array([0.0])
    while len(c):
        # the sub-intervals left, at most BATCH at a time (the leftmost first), so that memory
        # stays bounded however many a hard interval needs
        cb, hb, c, h = c[:BATCH], h[:BATCH], c[BATCH:], h[BATCH:]
        used += len(cb)
        if used > budget:
            raise Undecided(f"not proved on [{lo:.9g}, {hi:.9g}] within {budget} evaluations")
        bound, at_c = lmi.enclose(cb, hb)
        _refute(cb, at_c)
        left = bound >= 0
        cb, hb = cb[left], hb[left]
        tiny = hb <= MIN_WIDTH * np.maximum(np.abs(cb), 1.0)
        if np.any(tiny):
            raise Undecided(f"cannot decide the LMI near {cb[np.argmax(tiny)]:.12g} rad/s (margin below rounding)")
        c = np.concatenate([cb - hb / 2, cb + hb / 2, c])
        h = np.concatenate([hb / 2, hb / 2, h])
    return used


# ------------------------------------------------------------------ checking ----

def _chain(ivs, band):
    """``(k, a, b)``: the intervals a cover of ``band`` needs, in order, each with the part
    ``[a, b]`` of the band its LMI must be proved on.

    The chain is the greedy one (from the band's start, the interval that
    reaches farthest); consecutive intervals meet at the middle of their
    overlap, away from both ends.
    """
    wmin, wmax = band
    order = sorted(range(len(ivs)), key=lambda k: ivs[k][0])
    chain, reach, i = [], wmin, 0
    while not chain or reach < wmax:
        best = None
        while i < len(order) and ivs[order[i]][0] <= reach:
            if best is None or ivs[order[i]][1] > ivs[best][1]:
                best = order[i]
            i += 1
        if best is None or (chain and ivs[best][1] <= reach):
            nxt = min((ivs[k][0] for k in order if ivs[k][0] > reach), default=None)
            if nxt is None:
                raise Invalid(f"the band is covered only up to {reach:.9g} of {wmax:.9g} rad/s")
            raise Invalid(f"gap in the band: [{reach:.9g}, {nxt:.9g}] rad/s is not covered")
        chain.append(best)
        reach = ivs[best][1]
    parts = []
    for j, k in enumerate(chain):
        a = wmin if j == 0 else 0.5 * (ivs[k][0] + ivs[chain[j - 1]][1])
        b = wmax if j == len(chain) - 1 else 0.5 * (ivs[chain[j + 1]][0] + ivs[k][1])
        parts.append((k, a, b))
    return parts


def _claims(lmi, lo, hi, band):
    """Test the interval's claim at its sample points and just inside its ends: a point where its
    LMI fails by more than the rounding is a counterexample (raises :class:`Invalid`)."""
    wmin, wmax = band
    a, b = max(lo, wmin), min(hi, wmax)
    if not math.isfinite(b):
        return 0
    cut = END * (b - a)
    w = np.array([a + cut, b - cut] + [a + f * (b - a) for f in SAMPLES])
    _refute(w, lmi.violation(w))
    return len(w)


def _check_leaf(problem, lfr, obj, upper, budget):
    """``(value, intervals, evaluations)`` of a ``"dg-intervals"`` record proved on ``lfr``."""
    if problem.norm != "hinf" or problem.band is None:
        raise Invalid(f"{problem.id} is not an H-infinity problem on a band")
    view = _View(lfr)
    blocks = _blocks(view)
    ivs = _read_intervals(obj, view)
    top = max(v for _, _, v, *_ in ivs)
    if upper is None or not upper >= top:
        raise Invalid(f"upper bound {upper} is below the certified value {top:.12g}")
    used = 0
    needed = {k: (a, b) for k, a, b in _chain(ivs, problem.band)}
    for k, (lo, hi, value, t, Ds, Gs, ivb, basis) in enumerate(ivs):
        try:
            if basis is not None:  # the whole interval at once, whatever part of the band it is needed on
                used += _prove_frequency_interval(lfr, ivb, t, Ds, Gs, value, lo, hi, basis)
                continue
            lmi = _LMI(lfr, blocks, t, Ds, Gs, value)
            used += _claims(lmi, lo, hi, problem.band)
            if k in needed:
                used += _prove(lmi, *needed[k], budget - used)
        except (Invalid, Undecided) as exc:
            where = f", on [{needed[k][0]:.9g}, {needed[k][1]:.9g}]" if k in needed else ""
            raise type(exc)(f"interval {k} [{lo:.9g}, {hi:.9g}] at value {value:.12g}{where}: {exc}") from None
    return top, len(ivs), used


class _View:
    """What :func:`_read_intervals` reads of a problem: its (possibly restricted) LFR."""

    def __init__(self, lfr):
        self.lft = lfr


def _leaves(tree, box, where="tree"):
    """``(ranges, leaf JSON)`` of a ``"dg-boxes"`` split tree, the boxes rebuilt from ``box``."""
    stack = [(tree, dict(box), where)]
    while stack:
        node, rng, at = stack.pop()
        if not isinstance(node, Mapping):
            raise Invalid(f"malformed certificate: {at} is not a JSON object")
        if "leaf" in node:
            yield rng, node["leaf"]
            continue
        name, cut = _get(node, "split", at), _float(_get(node, "at", at), at + ".at")
        kids = _get(node, "children", at)
        if name not in rng:
            raise Invalid(f"{at}.split: {name!r} is not a parameter of the box {sorted(rng)}")
        lo, hi = rng[name]
        if not lo < cut < hi or not isinstance(kids, list) or len(kids) != 2:
            raise Invalid(f"{at}: a cut of {name} at {cut!r} strictly inside [{lo!r}, {hi!r}] into two children expected")
        stack += [(kids[1], dict(rng, **{name: (cut, hi)}), f"{at}.children[1]"),
                  (kids[0], dict(rng, **{name: (lo, cut)}), f"{at}.children[0]")]


def check(problem, result, budget: int = MAX_EVALUATIONS) -> tuple:
    """``(verdict, why)`` for a D-G certificate of ``result.upper_bound`` on ``problem``.

    ``verdict`` is True (proved), False (wrong: a frequency where the LMI
    fails, a gap, a malformed record, ...) or ``"partial"`` (nothing found
    wrong, but not proved within ``budget`` evaluations of the enclosure).
    """
    cert = result.certificate
    cert = cert.to_json() if hasattr(cert, "to_json") else cert
    try:
        kind = _get(cert, "kind", "")
        if kind == "dg-intervals":
            top, n, used = _check_leaf(problem, problem.lft, cert, result.upper_bound, budget)
            return True, (f"proved independently: the LMI is negative definite on {n} intervals "
                          f"({used} enclosures), value {top:.9g}")
        if kind != "dg-boxes":
            raise Invalid(f"kind {kind!r} is not one of {KINDS}")
        full = {p.name: (p.low, p.high) for p in problem.parameters}
        leaves = used = 0
        for ranges, leaf in _leaves(_get(cert, "tree", ""), full):
            lfr = problem.lft.restrict(ranges) if ranges != full else problem.lft
            try:
                _, _, u = _check_leaf(problem, lfr, leaf, result.upper_bound, budget - used)
            except (Invalid, Undecided) as exc:
                box = ", ".join(f"{k} [{float(a):.6g}, {float(b):.6g}]" for k, (a, b) in ranges.items())
                raise type(exc)(f"box {box}: {exc}") from None
            used += u
            leaves += 1
        return True, f"proved independently on {leaves} boxes ({used} enclosures), value {result.upper_bound:.9g}"
    except Invalid as exc:
        return False, str(exc)
    except Undecided as exc:
        return "partial", str(exc)
    except (ValueError, TypeError, np.linalg.LinAlgError) as exc:
        return False, f"malformed certificate ({type(exc).__name__}: {exc})"


@hookimpl
def vvbench_check_certificate(problem, result):
    cert = result.certificate
    kind = cert.get("kind") if isinstance(cert, Mapping) else getattr(cert, "kind", None)
    if kind not in KINDS or _has_h2_leaves(cert):
        return None  # an H2 bound's split tree: not a gain bound this checker proves
    return check(problem, result)


def _has_h2_leaves(cert) -> bool:
    """Whether a ``"dg-boxes"`` tree holds ``"h2-cover"`` or ``"h2-dissipation"`` leaves (worst-case H2
    bounds, checked by ``dgcheck`` alone)."""
    if not isinstance(cert, Mapping):
        cert = cert.to_json()
    node = cert.get("tree")
    while isinstance(node, Mapping):
        if "leaf" in node:
            return isinstance(node["leaf"], Mapping) and node["leaf"].get("kind") in ("h2-cover", "h2-dissipation")
        children = node.get("children")
        node = children[0] if isinstance(children, (list, tuple)) and children else None
    return False
