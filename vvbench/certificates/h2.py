"""The certificate of a worst-case H2 bound: D-G pieces bounding every input column's gain on ``[0, inf]`` (``h2-cover``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from types import SimpleNamespace
from typing import ClassVar

from vvbench.lft.structure import BlockStructure

from .base import CertificateError, CertificateRecord, _block, _count, _field, _header, _join, _list, _number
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
            "kind": self.kind, "version": self.version, "value": self.value, "n_out": self.n_out, "n_in": self.n_in,
            "structure": [{"name": b.name, "kind": b.kind, "rows": b.rows, "cols": b.cols} for b in self.structure],
            "columns": [[p.to_json() for p in col] for col in self.columns],
        }

    @classmethod
    def from_json(cls, obj) -> "H2Cover":
        _header(cls, obj)
        value = _number(_field(obj, "value", ""), "value")
        n_out, n_in = _count(_field(obj, "n_out", ""), "n_out"), _count(_field(obj, "n_in", ""), "n_in")
        blocks = _list(_field(obj, "structure", ""), "structure")
        structure = BlockStructure(_block(b, f"structure[{i}]") for i, b in enumerate(blocks))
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
