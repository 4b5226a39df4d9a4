"""The certificates of a worst-case H2 bound: D-G pieces bounding every input column's gain on ``[0, inf]``
(``h2-cover``), and a storage function with multipliers (``h2-dissipation``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import ClassVar

import numpy as np

from vvbench.lft.structure import BlockStructure

from .base import (CertificateError, CertificateRecord, _block, _count, _field, _header, _join, _list, _number,
                   _real_matrix)
from .dg import DGInterval


def piece_integral(lo: float, hi: float, level: float, power: int) -> float:
    """``int_lo^hi (level w^-power)^2 dw``: what a piece of an :class:`H2Cover` adds to its column's integral.

    ``inf`` where the integral diverges (``power >= 1`` down to 0, ``power = 0`` up to infinity).
    """
    if hi <= lo:
        return 0.0
    if power == 0:
        return level**2 * (hi - lo)
    if lo <= 0:
        return math.inf
    a = 2 * power - 1
    return level**2 * (lo**-a - (0.0 if math.isinf(hi) else hi**-a)) / a


def _bound_json(cert) -> dict:
    """The fields every H2 bound's record starts with: kind, version, value, channels, structure."""
    return {"kind": cert.kind, "version": cert.version, "value": cert.value, "n_out": cert.n_out, "n_in": cert.n_in,
            "structure": [{"name": b.name, "kind": b.kind, "rows": b.rows, "cols": b.cols} for b in cert.structure]}


def _bound_fields(obj) -> tuple:
    """``(value, n_out, n_in, structure)`` of an H2 bound's record, validated."""
    value = _number(_field(obj, "value", ""), "value")
    n_out, n_in = _count(_field(obj, "n_out", ""), "n_out"), _count(_field(obj, "n_in", ""), "n_in")
    blocks = _list(_field(obj, "structure", ""), "structure")
    return value, n_out, n_in, BlockStructure(_block(b, f"structure[{i}]") for i, b in enumerate(blocks))


@dataclass(frozen=True, eq=False)
class H2Piece:
    """``|w^power G(jw) e_j| <= interval.value`` for ``w`` in ``[interval.lo, interval.hi]``.

    ``interval`` holds D-G scalings of the system ``s^power G e_j`` (the
    outputs differentiated ``power`` times: :meth:`vvbench.LFR.differentiated`),
    in the format of a ``"dg-intervals"`` interval.
    """

    power: int
    interval: DGInterval

    def to_json(self) -> dict:
        return {"power": self.power, **self.interval.to_json()}

    @property
    def integral(self) -> float:
        iv = self.interval
        return piece_integral(iv.lo, iv.hi, iv.value, self.power)


@dataclass(frozen=True, eq=False)
class H2Cover(CertificateRecord):
    """Kind ``"h2-cover"``: an upper bound of the worst-case H2 norm over the box.

    With ``G`` stable and strictly proper, ``sup ||G||_2^2 <= (1/pi) sum_j
    int_0^inf sup |G(jw) e_j|^2 dw`` (Parseval, column by column; Paganini,
    IEEE TAC 44(2), 1999, on its conservatism).  Each column's pieces
    bound ``|G(jw) e_j|`` by ``value w^-power`` on their intervals, which
    cover ``[0, inf]``; ``value`` is at least
    ``sqrt((1/pi) sum_j sum_pieces int (value w^-power)^2)``::

        {"kind": "h2-cover", "version": 1, "value": H2 bound, "n_out": p, "n_in": m,
         "structure": [blocks, as in "dg-intervals"],
         "columns": [[{"power": k, "lo": .., "hi": .., "w0": .., "value": ..,
                       "scaling": .., "D": .., "G": ..}, ...] per input column]}

    The scalings of a piece are those of a ``"dg-intervals"`` interval of
    the system ``s^power G e_j`` (one input, ``p`` outputs), in its balanced
    coordinates; a piece reaching ``hi = inf`` needs ``power >= 1``.
    """

    kind: ClassVar[str] = "h2-cover"

    value: float
    n_out: int
    n_in: int
    structure: BlockStructure
    columns: tuple

    def to_json(self) -> dict:
        return {
            **_bound_json(self),
            "columns": [[p.to_json() for p in col] for col in self.columns],
        }

    @classmethod
    def from_json(cls, obj) -> "H2Cover":
        _header(cls, obj)
        value, n_out, n_in, structure = _bound_fields(obj)
        columns = []
        for j, col in enumerate(_list(_field(obj, "columns", ""), "columns", n_in, " (one per input column)")):
            pieces = []
            for i, x in enumerate(_list(col, f"columns[{j}]")):
                where = f"columns[{j}][{i}]"
                power = _count(_field(x, "power", where), _join(where, "power"))
                iv = DGInterval.from_json(x, structure, where)
                if iv.frequency is not None:
                    raise CertificateError(f"{where}.frequency: expected null (pieces hold pointwise scalings)")
                if math.isinf(iv.hi) and power < 1:
                    raise CertificateError(f"{where}: a piece reaching infinity needs power >= 1, got {power}")
                pieces.append(H2Piece(power, iv))
            columns.append(tuple(pieces))
        return cls(value, n_out, n_in, structure, tuple(columns))

    @classmethod
    def from_pieces(cls, value: float, columns, structure: BlockStructure, n_out: int, n_in: int) -> "H2Cover":
        """From the pieces of :func:`vvbench.mu.h2_cover` (objects with ``lo, hi, power, level, certificate``,
        the certificate's ``info`` holding ``"scaling"`` and ``"w0"``), per column."""
        cols = tuple(tuple(H2Piece(int(p.power), DGInterval.from_interval(
            SimpleNamespace(lo=p.lo, hi=p.hi, value=p.level, certificate=p.certificate))) for p in col)
            for col in columns)
        return cls(float(value), int(n_out), int(n_in), structure, cols)


@dataclass(frozen=True, eq=False)
class DissipationBlock:
    """The multipliers of one repeated real parameter (``r`` repetitions) in an :class:`H2Dissipation`.

    ``X`` (``2r x 2r``, positive semidefinite) and ``Y`` (skew) the multiplier of ``(q_i, qdot_i)
    -> (p_i, pdot_i)`` in the dissipation inequality; ``Xs`` (``r x r``) and ``Ys`` (skew) that
    of ``q_i -> p_i`` in the storage's lower bound; in a version 1 certificate, ``H`` (``r x r``,
    symmetric) the Popov term ``q_i' H p_i`` of the storage (``None`` in version 2, whose storage
    is a quadratic form in ``(x, p)``).
    """

    X: np.ndarray
    Y: np.ndarray
    Xs: np.ndarray
    Ys: np.ndarray
    H: np.ndarray | None = None

    def to_json(self) -> dict:
        out = {k: getattr(self, k).tolist() for k in ("X", "Y", "Xs", "Ys")}
        if self.H is not None:
            out["H"] = self.H.tolist()
        return out

    @classmethod
    def from_json(cls, obj, r: int, where: str, popov: bool = False) -> "DissipationBlock":
        shapes = {"X": (2 * r, "symmetric"), "Y": (2 * r, "skew"), "Xs": (r, "symmetric"), "Ys": (r, "skew")}
        if popov:
            shapes["H"] = (r, "symmetric")
        elif isinstance(obj, dict) and "H" in obj:
            raise CertificateError(f"{_join(where, 'H')}: a Popov term belongs to version 1; version 2's "
                                   "storage is a quadratic form in (x, p)")
        return cls(**{k: _real_matrix(_field(obj, k, where), _join(where, k), (n, n), sym)
                      for k, (n, sym) in shapes.items()})


@dataclass(frozen=True, eq=False)
class H2Dissipation(CertificateRecord):
    """Kind ``"h2-dissipation"``: an upper bound of the worst-case H2 norm over the box by one
    storage function.

    On the system seen by the parameters (:meth:`vvbench.LFR.interconnection`) with its states
    scaled by the powers of two ``scaling`` (``x = diag(scaling) xb``) and its parameter channels
    by the powers of two ``channel_scaling`` (``p = diag(c) pb``, ``qb = diag(c)^-1 q``, which
    leaves every ``delta_i I`` unchanged; all ones where the key is absent), exact similarities
    in floating point, with ``xdot = A x + B1 p + B2 w``, ``q = C1 x + D11 p``,
    ``z = C2 x`` and ``p = Delta q``: the storage ``V = u' P u``, ``u = (x, p)`` (version 2;
    version 1: ``V = x' P x + q' H p``, a Popov term per block) and the multipliers of
    :class:`DissipationBlock` make ``dV/dt + z'z <= 0`` along every trajectory for every
    constant ``Delta`` of the box, and ``V >= 0``; since ``p(0) = 0`` after an impulse at each
    input (``C1 B2 = 0``), ``||G||_2^2 <= trace(B2' Px B2)``, ``Px`` the states' block of ``P``
    (Feron, SIAM J. Control Optim. 35(1), 1997, for the multiplier approach to robust H2
    performance; :mod:`vvbench.mu.h2_lmi` for the inequalities)::

        {"kind": "h2-dissipation", "version": 2, "value": H2 bound, "n_out": p, "n_in": m,
         "structure": [blocks, as in "dg-intervals"], "scaling": [n powers of two],
         "P": [[(n + R) x (n + R)]], "blocks": [{"X": .., "Y": .., "Xs": .., "Ys": ..} per block],
         "channel_scaling": [R powers of two, optional]}

    Version 1 (still read) has ``"P": [[n x n]]`` and an ``"H"`` in every block.  ``P`` is given
    in the scaled states and channels, the multipliers in the scaled channels.
    """

    kind: ClassVar[str] = "h2-dissipation"
    version: ClassVar[int] = 2
    #: The versions read: 1 has a Popov storage ``x' P x + q' H p``.
    versions: ClassVar[tuple] = (1, 2)

    value: float
    n_out: int
    n_in: int
    structure: BlockStructure
    scaling: np.ndarray
    P: np.ndarray
    blocks: tuple
    channel_scaling: np.ndarray | None = None
    source_version: int = 2

    def to_json(self) -> dict:
        out = {
            **_bound_json(self), "version": self.source_version,
            "scaling": self.scaling.tolist(), "P": self.P.tolist(), "blocks": [b.to_json() for b in self.blocks],
        }
        if self.channel_scaling is not None:
            out["channel_scaling"] = self.channel_scaling.tolist()
        return out

    @classmethod
    def from_json(cls, obj) -> "H2Dissipation":
        version = _header(cls, obj)
        value, n_out, n_in, structure = _bound_fields(obj)
        scaling = _powers_of_two(_field(obj, "scaling", ""), "scaling")
        n = len(scaling) + (structure.rows if version >= 2 else 0)
        P = _real_matrix(_field(obj, "P", ""), "P", (n, n), "symmetric")
        per = _list(_field(obj, "blocks", ""), "blocks", len(structure), " (one per block of the structure)")
        mult = tuple(DissipationBlock.from_json(x, b.rows, f"blocks[{i}]", popov=version == 1)
                     for i, (b, x) in enumerate(zip(structure, per)))
        channels = None
        if "channel_scaling" in obj:
            channels = _powers_of_two(obj["channel_scaling"], "channel_scaling")
            if channels.size != structure.rows:
                raise CertificateError(f"channel_scaling: expected {structure.rows} entries (the structure's "
                                       f"channels), got {channels.size}")
        return cls(value, n_out, n_in, structure, scaling, P, mult, channels, version)


def _powers_of_two(obj, where: str) -> np.ndarray:
    values = [_number(x, f"{where}[{i}]") for i, x in enumerate(_list(obj, where))]
    for i, x in enumerate(values):
        if not (x > 0 and math.frexp(x)[0] == 0.5):
            raise CertificateError(f"{where}[{i}]: expected a positive power of two, got {x!r}")
    return np.array(values, dtype=float)
