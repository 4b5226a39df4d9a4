"""The ``prob-boxes`` certificate: a partition of the box into good, bad and undecided boxes."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Sequence



from .base import (BOX_STATUSES, CertificateError, CertificateRecord, _count, _field, _header, _list,
                   _number, _string)

# ----------------------------------------------------------------- prob-boxes ----

@dataclass(frozen=True, eq=False)
class ProbBox:
    """A box ``[lo, hi]`` (physical values, in the certificate's parameter order) and its status."""

    lo: tuple
    hi: tuple
    status: str

    def to_json(self) -> list:
        return [list(self.lo), list(self.hi), self.status]


@dataclass(frozen=True, eq=False)
class ProbBoxes(CertificateRecord):
    """Kind ``"prob-boxes"``: a partition of the parameter box into good, bad and undecided boxes.

    Attributes
    ----------
    parameters : tuple of str
    ranges : tuple of (float, float)
        The box, per parameter.
    boxes : tuple of ProbBox
    history : tuple of (float, float, float, int)
        ``(seconds, lower, upper, boxes)``: the probability interval over the run.
    """

    kind: ClassVar[str] = "prob-boxes"

    parameters: tuple
    ranges: tuple
    boxes: tuple
    history: tuple

    def to_json(self) -> dict:
        return {"kind": self.kind, "version": self.version, "parameters": list(self.parameters),
                "ranges": [list(r) for r in self.ranges], "boxes": [b.to_json() for b in self.boxes],
                "history": [list(h) for h in self.history]}

    @classmethod
    def from_json(cls, obj) -> "ProbBoxes":
        _header(cls, obj)
        names = tuple(_string(x, f"parameters[{i}]")
                      for i, x in enumerate(_list(_field(obj, "parameters", ""), "parameters")))
        if len(set(names)) != len(names):
            raise CertificateError(f"parameters: expected distinct names, got {list(names)}")
        n = len(names)
        ranges = []
        for i, r in enumerate(_list(_field(obj, "ranges", ""), "ranges", n)):
            a, b = (_number(x, f"ranges[{i}]") for x in _list(r, f"ranges[{i}]", 2))
            if not a < b:
                raise CertificateError(f"ranges[{i}]: expected low < high, got [{a!r}, {b!r}]")
            ranges.append((a, b))
        boxes = []
        for k, row in enumerate(_list(_field(obj, "boxes", ""), "boxes")):
            where = f"boxes[{k}]"
            lo_, hi_, status = _list(row, where, 3)
            lo = tuple(_number(x, f"{where}[0]") for x in _list(lo_, f"{where}[0]", n))
            hi = tuple(_number(x, f"{where}[1]") for x in _list(hi_, f"{where}[1]", n))
            bad = [j for j in range(n) if not lo[j] < hi[j]]
            if bad:
                j = bad[0]
                raise CertificateError(f"{where}: expected lo < hi along {names[j]}, got [{lo[j]!r}, {hi[j]!r}]")
            if status not in BOX_STATUSES:
                raise CertificateError(f"{where}[2]: expected one of {BOX_STATUSES}, got {status!r}")
            boxes.append(ProbBox(lo, hi, status))
        history = []
        for k, row in enumerate(_list(_field(obj, "history", ""), "history")):
            where = f"history[{k}]"
            t, lower, upper, count = _list(row, where, 4)
            t = _number(t, f"{where}[0]")
            lower, upper = _number(lower, f"{where}[1]"), _number(upper, f"{where}[2]")
            if not 0.0 <= lower <= upper <= 1.0:
                raise CertificateError(f"{where}: expected 0 <= lower <= upper <= 1, got [{lower!r}, {upper!r}]")
            history.append((t, lower, upper, _count(count, f"{where}[3]")))
        return cls(names, tuple(ranges), tuple(boxes), tuple(history))

    @classmethod
    def from_rows(cls, parameters: Sequence, rows, history=()) -> "ProbBoxes":
        """From ``parameters`` (:class:`vvbench.Parameter`, their ranges the box), box rows
        ``[lo, hi, status, ...]`` (extra entries, e.g. a probability, are dropped) and history rows."""
        return cls(tuple(p.name for p in parameters), tuple((float(p.low), float(p.high)) for p in parameters),
                   tuple(ProbBox(tuple(map(float, r[0])), tuple(map(float, r[1])), str(r[2])) for r in rows),
                   tuple((float(h[0]), float(h[1]), float(h[2]), int(h[3])) for h in history))

    def box_ranges(self, box: ProbBox) -> dict:
        """``{name: (lo, hi)}`` of one box, as :meth:`vvbench.lft.Distribution.box_probability` reads it."""
        return {n: (a, b) for n, a, b in zip(self.parameters, box.lo, box.hi)}
