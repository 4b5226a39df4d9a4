"""Exact linear fractional representations (LFR) of uncertain linear systems.

An :class:`LFR` is the upper linear fractional transformation

    H = F_u(M, blkdiag(I_n / s, delta_1 I_r1, ..., delta_k I_rk))

of a constant matrix ``M`` over a block structure whose first block is the
integrator ``1/s`` (the states) and whose other blocks are named real
parameters, repeated.  Treating ``1/s`` as one more repeated block makes every
operation of the algebra (series, sum, concatenation, inverse, feedback,
interconnection, substitution of values) an operation on constant matrices;
this is the formalism of the LFR toolbox (Magni, *Linear fractional
representation toolbox for use with Matlab*, ONERA TR 2006) and of Zhou, Doyle
and Glover (*Robust and Optimal Control*, 1996, ch. 10).

Every operation is exact: no approximation and no sampling.  Blocks that
belong to the same parameter are merged (their repetitions add up), so a
system built from one parameter twice holds that parameter once.

:class:`LFR` is the one long unit of the package (about 570 lines, some 50
methods, none over 40 lines): it is the algebra itself, its operators
(``+``, ``-``, ``@``, :meth:`~LFR.inv`, :meth:`~LFR.feedback`,
:meth:`~LFR.restrict`, ...) and its evaluations (:meth:`~LFR.freqresp`,
:meth:`~LFR.statespace_batch`) acting on one representation, as the methods
of ``numpy.ndarray`` or ``control.StateSpace`` do.  What is not the algebra
lives beside it: the wiring of several systems (:mod:`.wiring`: ``hstack``,
``vstack``, ``interconnect``), the parsing of parameter values
(:mod:`.values`).  :func:`append`, :func:`block_diag` and :func:`lift` stay
here: the operators are built on them.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import scipy.linalg as sla

from .parameters import Parameter
from .structure import Block, BlockStructure
from .values import normalized_point, normalized_points

#: Name of the integrator block ``1/s``, whose repetitions are the states.
INTEGRATOR = "1/s"

_WELL_POSED_RCOND = 1e-13


def _as_matrix(x, name: str = "matrix") -> np.ndarray:
    a = np.asarray(x)
    if a.ndim == 0:
        a = a.reshape(1, 1)
    if a.ndim != 2:
        raise ValueError(f"{name} must be a scalar or a 2-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} has non-finite entries")
    return a.astype(complex if np.iscomplexobj(a) else float, copy=False)


class LFR:
    """An uncertain linear system as an upper LFT over named real parameters.

    Parameters
    ----------
    M : (R + p, R + m) array_like
        The constant interconnection matrix; its first ``R = sum(sizes)``
        rows and columns are the channels of the blocks, in the order of
        ``blocks``.
    blocks : sequence of (str, int)
        The blocks ``(name, repetitions)``.  The name :data:`INTEGRATOR`
        denotes ``1/s``; any other name is a real parameter, normalized to
        ``[-1, 1]``.
    parameters : mapping of str to Parameter, optional
        The physical definition of the parameter blocks (needed to evaluate at
        physical values).

    Notes
    -----
    ``F_u(M, Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12`` with the
    partition of ``M`` at ``R``.  Build systems with the constructors
    (:meth:`constant`, :meth:`from_statespace`, :meth:`parameter`) and combine
    them with ``+``, ``-``, ``@`` (series), :meth:`inv`, :meth:`feedback`,
    :func:`hstack`, :func:`vstack`, :func:`block_diag`, :func:`interconnect`.
    """

    __array_priority__ = 100  # so that ndarray @ LFR calls LFR.__rmatmul__

    def __init__(
        self,
        M,
        blocks: Sequence[tuple[str, int]] = (),
        parameters: Mapping[str, Parameter] | None = None,
    ) -> None:
        M = _as_matrix(M, "M")
        blocks = tuple((str(n), int(r)) for n, r in blocks if int(r) > 0)
        names = [n for n, _ in blocks]
        if len(set(names)) != len(names):
            raise ValueError(f"blocks must have distinct names, got {names}")
        if INTEGRATOR in names and names[0] != INTEGRATOR:
            raise ValueError("the integrator block must come first")
        R = sum(r for _, r in blocks)
        if M.shape[0] < R or M.shape[1] < R:
            raise ValueError(f"M of shape {M.shape} is smaller than its {R} block channels")
        self._M = M
        self._blocks = blocks
        self._R = R
        params = dict(parameters or {})
        self._parameters = {n: params[n] for n in names if n in params}

    # ------------------------------------------------------------------ views
    @property
    def M(self) -> np.ndarray:
        """The constant interconnection matrix (a copy)."""
        return self._M.copy()

    @property
    def shape(self) -> tuple[int, int]:
        """``(outputs, inputs)`` of the system."""
        return (self._M.shape[0] - self._R, self._M.shape[1] - self._R)

    @property
    def blocks(self) -> tuple[tuple[str, int], ...]:
        """All blocks ``(name, repetitions)``, the integrator included."""
        return self._blocks

    @property
    def nstates(self) -> int:
        return dict(self._blocks).get(INTEGRATOR, 0)

    @property
    def parameter_blocks(self) -> tuple[tuple[str, int], ...]:
        return tuple(b for b in self._blocks if b[0] != INTEGRATOR)

    @property
    def structure(self) -> BlockStructure:
        """The block structure of the uncertainty (repeated real scalars)."""
        return BlockStructure(Block(n, "real", r) for n, r in self.parameter_blocks)

    @property
    def parameters(self) -> tuple[Parameter, ...]:
        """The parameters of the system, each with its number of repetitions."""
        out = []
        for n, r in self.parameter_blocks:
            if n in self._parameters:
                out.append(self._parameters[n].with_repetitions(r))
        return tuple(out)

    @property
    def repetitions(self) -> dict[str, int]:
        return dict(self.parameter_blocks)

    @property
    def is_complex(self) -> bool:
        return np.iscomplexobj(self._M)

    def __repr__(self) -> str:
        p, m = self.shape
        bl = ", ".join(f"{n}:{r}" for n, r in self._blocks)
        return f"<LFR {p}x{m} [{bl}]>"

    def _split(self):
        R = self._R
        M = self._M
        return M[:R, :R], M[:R, R:], M[R:, :R], M[R:, R:]

    def _offsets(self) -> dict[str, slice]:
        out, k = {}, 0
        for n, r in self._blocks:
            out[n] = slice(k, k + r)
            k += r
        return out

    # ----------------------------------------------------------- constructors
    @classmethod
    def constant(cls, D) -> "LFR":
        """A constant gain matrix (no block)."""
        return cls(_as_matrix(D, "constant gain"))

    @classmethod
    def from_statespace(cls, sys=None, *, A=None, B=None, C=None, D=None) -> "LFR":
        """A known LTI system ``C (sI - A)^-1 B + D`` (``control.StateSpace`` or matrices).

        Continuous time only: the integrator block is ``1/s``.
        """
        if sys is not None:
            dt = getattr(sys, "dt", 0)
            if dt not in (0, None):
                raise ValueError(f"only continuous-time systems are supported, got dt={dt!r}")
            A, B, C, D = sys.A, sys.B, sys.C, sys.D
        A, B, C, D = (np.atleast_2d(np.asarray(x, dtype=float)) for x in (A, B, C, D))
        n = A.shape[0]
        if n == 0 or A.size == 0:
            return cls.constant(D)
        if A.shape != (n, n) or B.shape[0] != n or C.shape[1] != n or D.shape != (C.shape[0], B.shape[1]):
            raise ValueError(
                f"inconsistent state-space shapes A{A.shape} B{B.shape} C{C.shape} D{D.shape}"
            )
        return cls(np.block([[A, B], [C, D]]), [(INTEGRATOR, n)])

    @classmethod
    def parameter(cls, p: Parameter) -> "LFR":
        """The physical value of an ``"affine"`` parameter, ``mid + half delta``."""
        if p.map != "affine":
            raise ValueError(
                f"parameter {p.name!r} has map {p.map!r}: its physical value is not an LFT of delta; "
                "use LFR.normalized"
            )
        return cls(np.array([[0.0, 1.0], [p.half, p.mid]]), [(p.name, 1)], {p.name: p})

    @classmethod
    def normalized(cls, p: Parameter) -> "LFR":
        """The normalized value ``delta`` of a parameter, as a 1x1 system."""
        return cls(np.array([[0.0, 1.0], [1.0, 0.0]]), [(p.name, 1)], {p.name: p})

    @classmethod
    def scaled_identity(cls, x: "LFR", n: int) -> "LFR":
        """``x I_n`` for a scalar system ``x`` (``n`` copies: ``n`` times its repetitions)."""
        return block_diag(*([x] * n))

    @classmethod
    def from_low_rank(cls, p: Parameter, U, V, D=0.0, normalized: bool = True) -> "LFR":
        """``D + U (delta I_k) V`` with ``k = U.shape[1]``: a rank-``k`` affine term in one block.

        This realizes an affine matrix function of one parameter with as few
        repetitions as the rank of its coefficient.
        """
        U = _as_matrix(U, "U")
        V = _as_matrix(V, "V")
        k = U.shape[1]
        if V.shape[0] != k:
            raise ValueError(f"U has {k} columns but V has {V.shape[0]} rows")
        D = np.broadcast_to(np.asarray(D, dtype=float), (U.shape[0], V.shape[1]))
        if not normalized:
            if p.map != "affine":
                raise ValueError(f"parameter {p.name!r} is not affine")
            D = D + p.mid * (U @ V)
            U = U * p.half
        M = np.block([[np.zeros((k, k)), V], [U, D]])
        return cls(M, [(p.name, k)], {p.name: p})

    # ------------------------------------------------------------ primitives
    def _with(self, M, blocks=None) -> "LFR":
        return LFR(M, self._blocks if blocks is None else blocks, self._parameters)

    def reorder(self, order: Sequence[str]) -> "LFR":
        """The same system with its parameter blocks in the given order.

        ``order`` lists parameter names; blocks not named keep their relative
        order after the named ones.  The integrator stays first.
        """
        names = [n for n, _ in self.parameter_blocks]
        unknown = [n for n in order if n not in names]
        if unknown:
            raise ValueError(f"unknown blocks {unknown}; blocks are {names}")
        new = ([INTEGRATOR] if self.nstates else []) + list(order) + [n for n in names if n not in order]
        off = self._offsets()
        perm = np.concatenate([np.arange(off[n].start, off[n].stop) for n in new]).astype(int)
        full = np.concatenate([perm, np.arange(self._R, self._M.shape[0])]).astype(int)
        fullc = np.concatenate([perm, np.arange(self._R, self._M.shape[1])]).astype(int)
        bl = dict(self._blocks)
        return self._with(self._M[np.ix_(full, fullc)], [(n, bl[n]) for n in new])

    def _interconnect(self, Q, R, S, T) -> "LFR":
        """Close ``u = Q y + R r`` and output ``e = S y + T r`` (r: new inputs, e: new outputs).

        Exact: with ``X = I - Q D`` invertible (well-posedness),
        ``u = X^-1 (Q C w + R r)`` substituted in ``z = A w + B u`` and
        ``e = S (C w + D u) + T r``.
        """
        A, B, C, D = self._split()
        p, m = self.shape
        Q = np.asarray(Q).reshape(m, p)
        X = np.eye(m) - Q @ D
        if m:
            lu = sla.lu_factor(X) if X.size else None
            rc = 1.0 / np.linalg.cond(X) if X.size else 1.0
            if not np.isfinite(rc) or rc < _WELL_POSED_RCOND:
                raise ValueError("the interconnection is not well posed: I - Q D is singular")
            Xi_QC = sla.lu_solve(lu, Q @ C)
            Xi_R = sla.lu_solve(lu, R)
        else:
            Xi_QC = np.zeros((0, C.shape[1]))
            Xi_R = np.zeros((0, R.shape[1]))
        top = np.hstack([A + B @ Xi_QC, B @ Xi_R])
        bottom = np.hstack([S @ C + S @ D @ Xi_QC, S @ D @ Xi_R + T])
        return self._with(np.vstack([top, bottom]))

    # ------------------------------------------------------------ operations
    def __matmul__(self, other) -> "LFR":
        """Series connection ``self @ other``: the output of ``other`` drives ``self``."""
        other = lift(other)
        if self.shape[1] != other.shape[0]:
            raise ValueError(
                f"series connection of a {self.shape} system after a {other.shape} system: "
                f"{self.shape[1]} inputs do not match {other.shape[0]} outputs"
            )
        pa, ma = self.shape
        pb, mb = other.shape
        H = append(self, other)
        Q = np.zeros((ma + mb, pa + pb))
        Q[:ma, pa:] = np.eye(ma)
        R = np.vstack([np.zeros((ma, mb)), np.eye(mb)])
        S = np.hstack([np.eye(pa), np.zeros((pa, pb))])
        return H._interconnect(Q, R, S, np.zeros((pa, mb)))

    def __rmatmul__(self, other) -> "LFR":
        return lift(other) @ self

    def __mul__(self, other) -> "LFR":
        """Multiplication by a scalar (or 1x1 system) on the outputs."""
        if np.isscalar(other):
            return self._map_outputs(other * np.eye(self.shape[0]))
        other = lift(other)
        if other.shape == (1, 1) and self.shape != (1, 1):
            return block_diag(*([other] * self.shape[0])) @ self
        return self @ other

    def __rmul__(self, other) -> "LFR":
        if np.isscalar(other):
            return self * other
        return lift(other) * self

    def __add__(self, other) -> "LFR":
        other = lift(other, like=self)
        if self.shape != other.shape:
            raise ValueError(f"cannot add systems of shapes {self.shape} and {other.shape}")
        p, m = self.shape
        H = append(self, other)
        return H._interconnect(
            np.zeros((2 * m, 2 * p)),
            np.vstack([np.eye(m), np.eye(m)]),
            np.hstack([np.eye(p), np.eye(p)]),
            np.zeros((p, m)),
        )

    def __radd__(self, other) -> "LFR":
        return self + other

    def __neg__(self) -> "LFR":
        return self._map_outputs(-np.eye(self.shape[0]))

    def __sub__(self, other) -> "LFR":
        return self + (-lift(other, like=self))

    def __rsub__(self, other) -> "LFR":
        return (-self) + other

    def __truediv__(self, other) -> "LFR":
        if np.isscalar(other):
            return self * (1.0 / other)
        return self @ lift(other).inv()

    def _map_outputs(self, L) -> "LFR":
        A, B, C, D = self._split()
        L = np.asarray(L)
        return self._with(np.block([[A, B], [L @ C, L @ D]]))

    def _map_inputs(self, Rm) -> "LFR":
        A, B, C, D = self._split()
        Rm = np.asarray(Rm)
        return self._with(np.block([[A, B @ Rm], [C, D @ Rm]]))

    def __getitem__(self, key) -> "LFR":
        """Selection of outputs and inputs: ``H[rows, cols]`` (ints, slices or index lists)."""
        if not isinstance(key, tuple) or len(key) != 2:
            raise ValueError("select channels with H[outputs, inputs]")
        p, m = self.shape
        rows = np.arange(p)[key[0]]
        cols = np.arange(m)[key[1]]
        rows, cols = np.atleast_1d(rows), np.atleast_1d(cols)
        R = self._R
        ri = np.concatenate([np.arange(R), R + rows]).astype(int)
        ci = np.concatenate([np.arange(R), R + cols]).astype(int)
        return self._with(self._M[np.ix_(ri, ci)])

    def differentiated(self, k: int = 1) -> "LFR":
        """``s^k H(s)``: the outputs differentiated ``k`` times, over the same blocks; exact.

        With ``x`` the states and ``y = C2 x + D2 [w; u]`` (``w`` the
        parameter channels), ``D2 = 0`` gives ``s y = C2 A x + C2 B [w; u]``
        for every value of the parameters: the rows of ``y`` become
        ``[C2 A, C2 B]``.  Each of the ``k`` steps needs the feedthrough of the
        outputs to vanish, i.e. ``H`` strictly proper whatever the parameters
        (:meth:`relative_degree`).

        Raises
        ------
        ValueError
            ``k`` is negative, or ``s^k H`` is not proper.
        """
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k must be a non-negative integer, got {k!r}")
        if k > self.relative_degree():
            raise ValueError(f"s^{k} H(s) is not proper: the outputs' relative degree is {self.relative_degree()}")
        n, R = self.nstates, self._R
        M = self._M.copy()
        for _ in range(int(k)):
            M[R:] = M[R:, :n] @ M[:n]
        return self._with(M)

    def relative_degree(self, cap: int = 8) -> int:
        """The largest ``k <= cap`` such that ``s^k H(s)`` is proper for every value of the parameters.

        ``k`` differentiations of the outputs (:meth:`differentiated`) need
        ``D2 = 0, C2 B = 0, ..., C2 A^(k-2) B = 0`` exactly, ``B`` and ``D2``
        over the parameter channels and the inputs alike (the parameter
        loop closes through them).  Outputs that vanish identically have
        every degree: ``cap`` is returned.
        """
        n, R = self.nstates, self._R
        rows = self._M[R:]
        k = 0
        while k < cap and rows.size and not np.any(rows[:, n:]) and n:
            rows = rows[:, :n] @ self._M[:n]
            k += 1
        return cap if not rows.size else k

    @property
    def T(self) -> "LFR":
        """Transpose: ``F_u(M, Delta)^T = F_u(M^T, Delta)`` for scalar blocks."""
        return self._with(self._M.T.copy())

    def inv(self) -> "LFR":
        """Inverse system; needs an invertible feedthrough ``M22`` (Zhou et al., 1996, sec. 10.2)."""
        p, m = self.shape
        if p != m:
            raise ValueError(f"only a square system has an inverse, this one is {p}x{m}")
        A, B, C, D = self._split()
        rc = 1.0 / np.linalg.cond(D) if D.size else 1.0
        if not np.isfinite(rc) or rc < _WELL_POSED_RCOND:
            raise ValueError("the system has no proper inverse: its feedthrough M22 is singular")
        Di = np.linalg.inv(D)
        return self._with(np.block([[A - B @ Di @ C, B @ Di], [-Di @ C, Di]]))

    def feedback(self, other=None, sign: float = -1.0) -> "LFR":
        """Closed loop ``y = self (r + sign * other y)``, i.e. ``(I - sign self other)^-1 self``."""
        p, m = self.shape
        other = LFR.constant(np.eye(m, p)) if other is None else lift(other)
        if other.shape != (m, p):
            raise ValueError(f"feedback of a {self.shape} system needs a {(m, p)} system, got {other.shape}")
        H = append(self, other)
        Q = np.zeros((m + p, p + m))
        Q[:m, p:] = sign * np.eye(m)
        Q[m:, :p] = np.eye(p)
        R = np.vstack([np.eye(m), np.zeros((p, m))])
        S = np.hstack([np.eye(p), np.zeros((p, m))])
        return H._interconnect(Q, R, S, np.zeros((p, m)))

    def lower_lft(self, K, n_meas: int, n_ctrl: int) -> "LFR":
        """Lower LFT ``F_l(self, K)``: the last ``n_meas`` outputs feed ``K``, whose outputs
        drive the last ``n_ctrl`` inputs."""
        K = lift(K)
        if K.shape != (n_ctrl, n_meas):
            raise ValueError(f"K must be {(n_ctrl, n_meas)}, got {K.shape}")
        p, m = self.shape
        pz, mw = p - n_meas, m - n_ctrl
        H = append(self, K)
        Q = np.zeros((m + n_meas, p + n_ctrl))
        Q[mw:m, p:] = np.eye(n_ctrl)
        Q[m:, pz:p] = np.eye(n_meas)
        R = np.zeros((m + n_meas, mw))
        R[:mw] = np.eye(mw)
        S = np.zeros((pz, p + n_ctrl))
        S[:, :pz] = np.eye(pz)
        return H._interconnect(Q, R, S, np.zeros((pz, mw)))

    # ------------------------------------------------------------ evaluation
    def normalize(self, values: Mapping[str, float] | None = None, *, strict: bool = True) -> dict[str, float]:
        """Normalized values of the parameter blocks from physical ``values`` (missing: nominal).

        ``strict``: an unknown name is an error (else ignored); see
        :func:`vvbench.lft.values.normalized_point`.
        """
        return normalized_point(self._parameters, [n for n, _ in self.parameter_blocks], values,
                                strict=strict)

    def substitute(self, deltas: Mapping[str, complex]) -> "LFR":
        """Close some blocks at given normalized values (the integrator at a value of ``1/s``).

        Returns the LFR over the remaining blocks (exact partial upper LFT).
        """
        names = dict(self._blocks)
        unknown = [k for k in deltas if k not in names]
        if unknown:
            raise ValueError(f"unknown block(s) {unknown}; blocks are {list(names)}")
        off = self._offsets()
        closed = [n for n, _ in self._blocks if n in deltas]
        kept = [n for n, _ in self._blocks if n not in deltas]
        ci = np.concatenate([np.arange(off[n].start, off[n].stop) for n in closed] or [[]]).astype(int)
        dvec = np.concatenate([np.full(names[n], deltas[n], dtype=complex) for n in closed] or [[]])
        if not np.iscomplexobj(self._M) and np.all(np.imag(dvec) == 0):
            dvec = dvec.real
        ki = np.concatenate(
            [np.arange(off[n].start, off[n].stop) for n in kept] + [np.arange(self._R, self._M.shape[0])]
        ).astype(int)
        kj = np.concatenate(
            [np.arange(off[n].start, off[n].stop) for n in kept] + [np.arange(self._R, self._M.shape[1])]
        ).astype(int)
        M = self._M
        Mcc = M[np.ix_(ci, ci)]
        X = np.eye(len(ci)) - Mcc * dvec[None, :]
        Z = np.linalg.solve(X, M[np.ix_(ci, kj)]) if len(ci) else np.zeros((0, len(kj)))
        Mn = M[np.ix_(ki, kj)] + (M[np.ix_(ki, ci)] * dvec[None, :]) @ Z
        return LFR(Mn, [(n, names[n]) for n in kept], self._parameters)

    def restrict(self, ranges: Mapping[str, tuple[float, float]]) -> "LFR":
        """The same system over a sub-box: each named parameter on a physical sub-range.

        The blocks keep their names and repetitions; their normalized values
        in [-1, 1] now span the sub-ranges.  With ``delta = c + h delta'``
        (:meth:`Parameter.restrict`) and ``X = I - M11 C``::

            M'11 = X^-1 M11 H,            M'12 = X^-1 M12,
            M'21 = M21 (C X^-1 M11 + I) H,  M'22 = M22 + M21 C X^-1 M12,

        exact wherever the centre ``C`` is a well-posed point (Zhou et al.,
        1996, sec. 10.2, on star products with a constant).
        """
        unknown = [k for k in ranges if k not in self._parameters]
        if unknown:
            raise ValueError(f"unknown parameter(s) {unknown}; expected names among {list(self._parameters)}")
        off = self._offsets()
        R = self._R
        c = np.zeros(R)
        h = np.ones(R)
        params = dict(self._parameters)
        for name, (lo, hi) in ranges.items():
            sub, cc, hh = self._parameters[name].restrict(lo, hi)
            params[name] = sub
            c[off[name]] = cc
            h[off[name]] = hh
        A, B, Cm, D = self._split()
        X = np.eye(R) - A * c[None, :]
        XA = np.linalg.solve(X, A)
        XB = np.linalg.solve(X, B)
        top = np.hstack([XA * h[None, :], XB])
        bottom = np.hstack([(Cm * c[None, :]) @ XA * h[None, :] + Cm * h[None, :], D + (Cm * c[None, :]) @ XB])
        return LFR(np.vstack([top, bottom]), self._blocks, params)

    def fix(self, **values: float) -> "LFR":
        """Close parameter blocks at physical values: ``H.fix(theta=0.3)``."""
        deltas = {}
        for k, v in values.items():
            if k not in self._parameters:
                raise ValueError(f"unknown parameter {k!r}; expected one of {list(self._parameters)}")
            deltas[k] = self._parameters[k].normalize(v)
        return self.substitute(deltas)

    def close_parameters(self, deltas: np.ndarray) -> np.ndarray:
        """State-space matrices at a batch of normalized parameter points.

        Parameters
        ----------
        deltas : (N, k) array
            Normalized values of the ``k`` parameter blocks, in the order of
            :attr:`parameter_blocks`.

        Returns
        -------
        (N, n + p, n + m) array
            ``[[A, B], [C, D]]`` at each point (``n`` states).
        """
        deltas = self._check_deltas(deltas)
        n = self.nstates
        M = self._M
        R = self._R
        dfull = self._repeated(deltas)  # (N, Rp)
        ci = np.arange(n, R)
        kj_r = np.concatenate([np.arange(n), np.arange(R, M.shape[0])])
        kj_c = np.concatenate([np.arange(n), np.arange(R, M.shape[1])])
        return _close_diagonal(M[np.ix_(ci, ci)], M[np.ix_(ci, kj_c)], M[np.ix_(kj_r, ci)],
                               M[np.ix_(kj_r, kj_c)], dfull)

    def _check_deltas(self, deltas) -> np.ndarray:
        deltas = np.asarray(deltas, dtype=float)
        pb = self.parameter_blocks
        if deltas.ndim != 2 or deltas.shape[1] != len(pb):
            raise ValueError(
                f"deltas must have shape (N, {len(pb)}) for blocks {[n for n, _ in pb]}, got {deltas.shape}"
            )
        return deltas

    def _repeated(self, deltas) -> np.ndarray:
        """``(N, Rp)``: each block's value repeated over its channels (the diagonal of Delta)."""
        return np.repeat(deltas, np.array([r for _, r in self.parameter_blocks], dtype=int), axis=1)

    def frequency_response(self, deltas, w) -> np.ndarray:
        """Frequency responses at a batch of normalized parameter points, through ``M(jw)``.

        ``F_u(M(jw), Delta) = M22 + M21 Delta (I - M11 Delta)^-1 M12`` with
        ``M(jw)`` of :meth:`frequency_lft` (the states closed once per
        frequency) and ``Delta`` the points' repeated scalars (Zhou, Doyle &
        Glover, *Robust and Optimal Control*, 1996, sec. 10.1): one solve of
        the parameter channels' size per point and frequency, instead of
        closing the parameters at each point and solving with the states
        (:meth:`statespace_batch` and :func:`vvbench.numerics.freqresp_batch`,
        which give the same responses to rounding).  Where ``M(jw)`` is not
        finite (the interconnection with its parameter channels open has a
        pole at ``jw``), that frequency goes the state-space way.

        Parameters
        ----------
        deltas : (N, k) array
            Normalized values of the parameter blocks, as for :meth:`close_parameters`.
        w : array_like
            Frequencies in rad/s.

        Returns
        -------
        (N, len(w), p, m) complex array
        """
        from ..numerics import freqresp_batch

        deltas = self._check_deltas(deltas)
        w = _check_freqs(w)
        try:
            Mw = self.frequency_lft(w)[1]
        except np.linalg.LinAlgError:  # jw I - A singular at one of them: NaN there, the state-space way
            Mw = np.stack([self._frequency_lft_or_nan(wk) for wk in w])
        R = self.structure.cols
        d = self._repeated(deltas)
        H = np.empty((len(deltas), len(w)) + self.shape, complex)
        bad = ~np.all(np.isfinite(Mw), axis=(1, 2))
        for k in np.flatnonzero(~bad):  # one frequency at a time: memory of N solves, not N x len(w)
            M = Mw[k]
            H[:, k] = _close_diagonal(M[:R, :R], M[:R, R:], M[R:, :R], M[R:, R:], d)
        if np.any(bad):
            H[:, bad] = freqresp_batch(*self.statespace_batch(deltas), w[bad])
        return H

    def frequency_response_pairs(self, deltas, w) -> np.ndarray:
        """The response of each point at a frequency of its own: ``F_u(M(j w_i), Delta_i)``.

        As :meth:`frequency_response`, for pairs (point ``i``, frequency
        ``w[i]``) instead of every point at every frequency: ``M(j w_i)`` is
        one solve with the states per pair (all of them in one stacked
        LAPACK call), then one with the parameter channels.  Where some
        ``M(j w_i)`` is not finite (the interconnection with its parameter
        channels open has a pole there), the pairs go the state-space way.

        Parameters
        ----------
        deltas : (N, k) array
            Normalized values of the parameter blocks.
        w : (N,) array_like
            One frequency per point, in rad/s.

        Returns
        -------
        (N, p, m) complex array
        """
        from ..numerics.frequency_response import eval_pairs

        deltas = self._check_deltas(deltas)
        w = _check_freqs(w)
        if w.shape != (len(deltas),):
            raise ValueError(f"expected one frequency per point ({len(deltas)}), got {w.shape[0]}")
        R, idx = self.structure.cols, np.arange(len(deltas))
        A, B, C, D = (x[None] for x in self.interconnection())
        try:
            with np.errstate(all="ignore"):
                Mw = eval_pairs(A, B, C, D, np.zeros(len(w), np.intp), w)
        except np.linalg.LinAlgError:
            Mw = None
        if Mw is None or not np.all(np.isfinite(Mw)):
            return eval_pairs(*self.statespace_batch(deltas), idx, w)
        return _close_diagonal(Mw[:, :R, :R], Mw[:, :R, R:], Mw[:, R:, :R], Mw[:, R:, R:], self._repeated(deltas))

    def _frequency_lft_or_nan(self, w: float) -> np.ndarray:
        """``M(jw)`` at one frequency, NaN where ``jw`` is a pole of it (a singular solve)."""
        try:
            return self.frequency_lft([w])[1][0]
        except np.linalg.LinAlgError:
            st = self.structure
            return np.full((st.cols + self.shape[0], st.rows + self.shape[1]), np.nan, complex)

    def statespace_batch(self, deltas) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(A, B, C, D)`` stacks at normalized points ``(N, k)`` (:meth:`close_parameters`, split)."""
        ABCD = self.close_parameters(np.atleast_2d(deltas))
        n = self.nstates
        return ABCD[:, :n, :n], ABCD[:, :n, n:], ABCD[:, n:, :n], ABCD[:, n:, n:]

    def _deltas_from(self, values) -> np.ndarray:
        """(N, k) normalized values from physical values (:func:`vvbench.lft.values.normalized_points`)."""
        return normalized_points(self._parameters, [n for n, _ in self.parameter_blocks], values)

    def statespace(self, values: Mapping[str, float] | None = None):
        """The LTI system at physical parameter values, as a ``control.StateSpace``."""
        import control

        d = self._deltas_from(values or {})
        if d.shape[0] != 1:
            raise ValueError("statespace() takes one parameter point")
        return control.ss(*(x[0] for x in self.statespace_batch(d)))

    def freqresp(self, values, w, *, method: str = "solve", max_cond: float | None = None) -> np.ndarray:
        """Frequency response at physical parameter values.

        Parameters
        ----------
        values : dict, sequence of dicts or DataFrame
            Physical parameter values (missing names: nominal).  A dict of
            scalars is one point; a dict of arrays, a sequence or a DataFrame
            is a batch.
        w : array_like
            Frequencies in rad/s.
        method : {"solve", "eig"}
            See :func:`vvbench.numerics.freqresp_batch`: ``"solve"`` (LU per
            frequency, backward stable) or ``"eig"`` (modal, faster on many
            frequencies, guarded by ``max_cond`` on the eigenvectors).  The
            modal formula sums O(1) residues: where the response is small
            (the input sensitivity at 1e-3 rad/s, ``|S| ~ 1e-5``) its
            relative error grows as ``eps cond(V) / |H|`` (3e-8 measured,
            against 6e-10 for ``"solve"``).
        max_cond : float, optional
            Guard of ``method="eig"`` (default that of :mod:`vvbench.numerics`).

        Returns
        -------
        ndarray
            ``(len(w), p, m)`` for one point given as a dict of scalars,
            ``(N, len(w), p, m)`` for a batch.
        """
        from ..numerics import freqresp_batch

        single = isinstance(values, Mapping) and all(np.ndim(v) == 0 for v in values.values())
        if values is None:
            single = True
        d = self._deltas_from(values or {})
        w = _check_freqs(w)
        kw = {} if max_cond is None else {"max_cond": max_cond}
        H = freqresp_batch(*self.statespace_batch(d), w, method=method, **kw)
        return H[0] if single else H

    def interconnection(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """State-space data of ``M(s)``, the system seen by the parameter blocks.

        Returns ``(A, B, C, D)`` with ``M(s) = C (sI - A)^-1 B + D``, inputs
        ``[w_Delta; u]`` and outputs ``[z_Delta; y]`` (the parameter channels
        first, in the order of :attr:`structure`), so that the response is
        ``F_u(M(jw), Delta)``.  This is what a mu analysis needs, e.g. to
        extend a bound from one frequency to an interval.
        """
        n = self.nstates
        M = self._M
        return M[:n, :n].copy(), M[:n, n:].copy(), M[n:, :n].copy(), M[n:, n:].copy()

    def frequency_lft(self, w) -> tuple[BlockStructure, np.ndarray]:
        """``M(jw)`` over the parameter blocks: the integrator closed at each frequency.

        Returns
        -------
        structure : BlockStructure
            The real repeated-scalar blocks.
        Mw : (len(w), Rp + p, Rp + m) complex array
            The constant LFT matrix at each frequency, so that
            ``F_u(Mw[k], Delta)`` is the response at ``w[k]``.
        """
        from ..numerics import freqresp_batch

        w = _check_freqs(w)
        n = self.nstates
        M = self._M
        if n == 0:
            return self.structure, np.broadcast_to(M.astype(complex), (len(w),) + M.shape).copy()
        H = freqresp_batch(M[None, :n, :n], M[None, :n, n:], M[None, n:, :n], M[None, n:, n:], w, method="solve")
        return self.structure, H[0]


# ------------------------------------------------------------------ helpers
def _close_diagonal(M11, M12, M21, M22, d) -> np.ndarray:
    """``M22 + M21 D (I - M11 D)^-1 M12`` with ``D = diag(d[i])`` for each row ``d[i]``: the upper
    LFT closed by a diagonal uncertainty, for a batch ``d`` of shape ``(N, r)``; the blocks are one
    matrix each, or a stack of ``N`` (one per row of ``d``)."""
    n, r = len(d), M11.shape[-1]
    if r == 0:
        return np.broadcast_to(M22, (n,) + M22.shape[-2:]).copy()
    X = np.eye(r) - M11 * d[:, None, :]  # D scales the columns of M11 and M21
    Z = np.linalg.solve(X, np.broadcast_to(M12, (n,) + M12.shape[-2:]))
    return M22 + (M21 * d[:, None, :]) @ Z


def _check_freqs(w) -> np.ndarray:
    w = np.atleast_1d(np.asarray(w, dtype=float))
    if w.ndim != 1:
        raise ValueError(f"frequencies must be a 1-D array of finite rad/s values, got shape {w.shape}")
    bad = w[~np.isfinite(w)]
    if bad.size:
        raise ValueError(f"frequencies must be finite rad/s values, got {float(bad[0])!r} ({bad.size} of {w.size})")
    return w


# The operations of LFR are written with the wiring functions, which build on
# LFR: imported here, once LFR exists (this module is imported first, by vvbench.lft).


# ------------------------------------------------ the operators' building blocks ----

def lift(x, like: LFR | None = None) -> LFR:
    """An LFR from an LFR, a matrix, a scalar or a ``control`` LTI system."""
    if isinstance(x, LFR):
        return x
    if hasattr(x, "A") and hasattr(x, "B") and hasattr(x, "C") and hasattr(x, "D"):
        return LFR.from_statespace(x)
    if hasattr(x, "num") and hasattr(x, "den"):
        import control

        return LFR.from_statespace(control.ss(x))
    a = np.asarray(x)
    if a.ndim == 0 and like is not None:
        return LFR.constant(a * np.eye(*like.shape))
    return LFR.constant(a)


def append(*systems) -> LFR:
    """Block-diagonal union: inputs and outputs concatenated, blocks merged by name.

    The blocks of the same name are merged into one block whose repetitions
    are the sum; the order of blocks is that of their first appearance, the
    integrator first.  Parameters of the same name must be the same parameter.
    """
    systems = [lift(s) for s in systems]
    params: dict[str, Parameter] = {}
    for s in systems:
        for n, p in s._parameters.items():
            if n in params and params[n] != p:
                raise ValueError(f"two different parameters are named {n!r}: {params[n]} and {p}")
            params[n] = p
    order: list[str] = []
    for s in systems:
        for n, _ in s._blocks:
            if n not in order:
                order.append(n)
    if INTEGRATOR in order:
        order.remove(INTEGRATOR)
        order.insert(0, INTEGRATOR)
    # internal channel indices of each system in the merged order
    sizes = {n: 0 for n in order}
    for s in systems:
        for n, r in s._blocks:
            sizes[n] += r
    start, k = {}, 0
    for n in order:
        start[n] = k
        k += sizes[n]
    Rtot = k
    ptot = sum(s.shape[0] for s in systems)
    mtot = sum(s.shape[1] for s in systems)
    dtype = complex if any(s.is_complex for s in systems) else float
    M = np.zeros((Rtot + ptot, Rtot + mtot), dtype=dtype)
    used = {n: 0 for n in order}
    po = mo = 0
    for s in systems:
        idx = []
        for n, r in s._blocks:
            idx.extend(range(start[n] + used[n], start[n] + used[n] + r))
            used[n] += r
        p, m = s.shape
        rows = np.array(idx + list(range(Rtot + po, Rtot + po + p)), dtype=int)
        cols = np.array(idx + list(range(Rtot + mo, Rtot + mo + m)), dtype=int)
        M[np.ix_(rows, cols)] = s._M
        po += p
        mo += m
    return LFR(M, [(n, sizes[n]) for n in order], params)


def block_diag(*systems) -> LFR:
    """Block-diagonal system (alias of :func:`append`)."""
    return append(*systems)
