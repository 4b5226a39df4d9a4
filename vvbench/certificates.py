"""Certificate formats as types: what an analyzer's ``Result.certificate`` may hold.

Each kind of certificate is a frozen dataclass with a JSON round trip:
``to_json()`` gives the dict stored in ``Result.certificate`` (and in the
``certificate`` column of a result table), ``from_json(obj)`` reads one back
and validates it, raising :class:`CertificateError` (a one-line message
naming the field and what was expected).  :func:`load_certificate`
dispatches on ``obj["kind"]``.  The formats are version 1:

``"dg-intervals"`` (:class:`DGIntervals`)
    D-G scalings of a worst-case-gain upper bound on frequency intervals
    covering a band (Fan, Tits & Doyle, IEEE TAC 36(1), 1991, for the bound;
    Ferreres & Biannic, IJRNC 11, 2001, for the intervals)::

        {"kind": "dg-intervals", "version": 1, "value": max of the interval values,
         "band": [wmin, wmax], "n_out": p, "n_in": m,
         "structure": [{"name": .., "kind": "real", "rows": r, "cols": r}, ...],
         "intervals": [{"lo": .., "hi": .., "w0": .., "value": ..,
                        "scaling": [per block: d_i, or the r channel scales of a repeated scalar],
                        "D": [{"re": [[..]], "im": [[..]]} per block],
                        "G": [{"re": .., "im": ..} or null per block]}, ...]}

    ``D`` and ``G`` are given in the balanced coordinates ``T_l M T_r^-1``,
    ``T = blkdiag(d_i I or diag(t_i))`` named by ``scaling``.

``"dg-boxes"`` (:class:`DGBoxes`)
    A split tree of the parameter box with a ``"dg-intervals"`` certificate
    on every leaf box::

        {"kind": "dg-boxes", "version": 1, "value": ..,
         "tree": {"split": name, "at": x, "children": [node, node]} | {"leaf": dg-intervals}}

``"prob-boxes"`` (:class:`ProbBoxes`)
    A partition of the parameter box into boxes classified good (the
    requirement holds everywhere in it), bad (violated everywhere) or
    undecided, as in probabilistic mu-analysis (Thai, Roos & Biannic, ACC
    2019), with the history of the probability interval::

        {"kind": "prob-boxes", "version": 1, "parameters": [names],
         "ranges": [[low, high] per parameter],
         "boxes": [[[lo per parameter], [hi per parameter], "good" | "bad" | "undecided"], ...],
         "history": [[seconds, lower, upper, boxes], ...]}

The single-frequency scalings of :class:`vvbench.mu.Certificate` are the
solver's object; :meth:`DGInterval.certificate` and
:meth:`DGInterval.from_interval` convert between the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Iterator, Mapping, Sequence

import numpy as np

from vvbench.lft.structure import Block, BlockStructure

__all__ = [
    "CertificateError", "CertificateRecord", "DGInterval", "DGIntervals", "DGSplit", "DGBoxes",
    "ProbBox", "ProbBoxes", "load_certificate", "KINDS", "BOX_STATUSES",
]

#: The statuses of a box of a ``"prob-boxes"`` certificate.
BOX_STATUSES = ("good", "bad", "undecided")
#: Relative asymmetry up to which a scaling matrix counts as Hermitian (rounding of a solver's output).
HERMITIAN_RTOL = 1e-9


class CertificateError(ValueError):
    """A certificate that does not have the format its kind defines (one line: field and expectation)."""


# ----------------------------------------------------------------- field readers ----

_PER_BLOCK = " (one per block of the structure)"

def _field(obj, key, where):
    if not isinstance(obj, Mapping):
        raise CertificateError(f"{where or 'certificate'}: expected a JSON object, got {type(obj).__name__}")
    if key not in obj:
        raise CertificateError(f"{_join(where, key)}: missing")
    return obj[key]


def _join(where, key):
    if isinstance(key, int):
        return f"{where}[{key}]"
    return f"{where}.{key}" if where else key


def _number(x, where, finite=True) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise CertificateError(f"{where}: expected a number, got {x!r}")
    x = float(x)
    if finite and not math.isfinite(x):
        raise CertificateError(f"{where}: expected a finite number, got {x!r}")
    return x


def _count(x, where) -> int:
    if isinstance(x, bool) or not isinstance(x, int) or x < 0:
        raise CertificateError(f"{where}: expected a non-negative integer, got {x!r}")
    return x


def _list(x, where, length=None, per="") -> list:
    if not isinstance(x, (list, tuple)):
        raise CertificateError(f"{where}: expected a list, got {type(x).__name__}")
    if length is not None and len(x) != length:
        raise CertificateError(f"{where}: expected {length} entries{per}, got {len(x)}")
    return list(x)


def _string(x, where) -> str:
    if not isinstance(x, str):
        raise CertificateError(f"{where}: expected a string, got {x!r}")
    return x


def _header(cls, obj):
    kind = _field(obj, "kind", "")
    if kind != cls.kind:
        raise CertificateError(f"kind: expected {cls.kind!r}, got {kind!r}")
    version = _field(obj, "version", "")
    if version != cls.version:
        raise CertificateError(f"version: expected {cls.version} for kind {cls.kind!r}, got {version!r}")


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


def _complex_matrix(x, where, shape) -> np.ndarray:
    re, im = _field(x, "re", where), _field(x, "im", where)
    try:
        m = np.asarray(re, float) + 1j * np.asarray(im, float)
    except (TypeError, ValueError):
        raise CertificateError(f"{where}: expected 're' and 'im' as {shape[0]}x{shape[1]} lists of numbers") from None
    if m.shape != shape:
        raise CertificateError(f"{where}: expected a {shape[0]}x{shape[1]} matrix, got shape {m.shape}")
    if not np.all(np.isfinite(m)):
        raise CertificateError(f"{where}: expected finite entries")
    if np.abs(m - m.conj().T).max(initial=0.0) > HERMITIAN_RTOL * max(np.abs(m).max(initial=0.0), 1e-300):
        raise CertificateError(f"{where}: expected a Hermitian matrix")
    return _frozen(m)


def _complex_json(m) -> dict:
    return {"re": m.real.tolist(), "im": m.imag.tolist()}


def _block(x, where) -> Block:
    name = _string(_field(x, "name", where), _join(where, "name"))
    kind = _string(_field(x, "kind", where), _join(where, "kind"))
    rows = _count(_field(x, "rows", where), _join(where, "rows"))
    cols = x.get("cols")
    if cols is not None:
        cols = _count(cols, _join(where, "cols"))
    try:
        return Block(name, kind, rows, cols)
    except ValueError as exc:
        raise CertificateError(f"{where}: {exc}") from None


# ----------------------------------------------------------------- the base ----

class CertificateRecord:
    """What every certificate type has: a ``kind``, a ``version`` and a JSON round trip.

    Two records are equal when their JSON is.
    """

    kind: ClassVar[str]
    version: ClassVar[int] = 1

    def to_json(self) -> dict:  # pragma: no cover - every concrete type defines it
        raise NotImplementedError

    @classmethod
    def from_json(cls, obj) -> "CertificateRecord":  # pragma: no cover - every concrete type defines it
        raise NotImplementedError

    def __eq__(self, other):
        if not isinstance(other, CertificateRecord) or type(self) is not type(other):
            return NotImplemented
        return self.to_json() == other.to_json()

    __hash__ = None


# ----------------------------------------------------------------- dg-intervals ----

@dataclass(frozen=True, eq=False)
class DGInterval:
    """D-G scalings certifying ``value`` on the frequency interval ``[lo, hi]``.

    Attributes
    ----------
    lo, hi : float
        The interval, rad/s (``hi`` may be ``inf``).
    w0 : float
        The frequency at which the scalings were computed (``nan`` if unknown).
    value : float
        The gain bound they certify on the interval.
    scaling : tuple of ndarray
        Per block, the balancing of ``T_l M T_r^-1``: one positive number, or
        for a repeated scalar one per repetition (:func:`vvbench.mu.scaling_vectors`).
    D : tuple of ndarray
        Per block, Hermitian: ``(r, r)`` for a repeated scalar, ``(1, 1)`` for a full block.
    G : tuple of ndarray or None
        Per block, Hermitian ``(r, r)`` for a repeated real scalar; ``None`` (zero) otherwise
        and wherever the scalings use none.
    """

    lo: float
    hi: float
    w0: float
    value: float
    scaling: tuple
    D: tuple
    G: tuple

    def to_json(self) -> dict:
        return {
            "lo": self.lo, "hi": self.hi, "w0": self.w0, "value": self.value,
            "scaling": [float(x[0]) if x.size == 1 else x.tolist() for x in self.scaling],
            "D": [_complex_json(d) for d in self.D],
            "G": [None if g is None else _complex_json(g) for g in self.G],
        }

    @classmethod
    def from_json(cls, obj, structure: BlockStructure, where: str = "interval") -> "DGInterval":
        """Read one interval of a certificate of ``structure``; see :class:`DGIntervals`."""
        lo = _number(_field(obj, "lo", where), _join(where, "lo"))
        hi = _number(_field(obj, "hi", where), _join(where, "hi"), finite=False)
        if not lo <= hi:
            raise CertificateError(f"{where}: expected lo <= hi, got [{lo!r}, {hi!r}]")
        w0 = _number(_field(obj, "w0", where), _join(where, "w0"), finite=False)
        value = _number(_field(obj, "value", where), _join(where, "value"))
        n = len(structure)
        scaling = []
        for i, (b, x) in enumerate(zip(structure, _list(_field(obj, "scaling", where), _join(where, "scaling"), n, _PER_BLOCK))):
            at = f"{_join(where, 'scaling')}[{i}]"
            vals = _list(x, at) if isinstance(x, (list, tuple)) else [x]
            if not (len(vals) == 1 or (b.is_scalar and len(vals) == b.rows)):
                raise CertificateError(f"{at}: expected a positive number per block (or, for a repeated scalar, "
                                       f"one per repetition: {b.rows}), got {len(vals)} numbers")
            vals = np.array([_number(v, at) for v in vals], float)
            if np.any(vals <= 0):
                raise CertificateError(f"{at}: expected positive numbers, got {vals.tolist()}")
            scaling.append(_frozen(vals))
        D = tuple(_complex_matrix(x, f"{_join(where, 'D')}[{i}]", (b.rows, b.rows) if b.is_scalar else (1, 1))
                  for i, (b, x) in enumerate(zip(structure, _list(_field(obj, "D", where), _join(where, "D"), n, _PER_BLOCK))))
        G = []
        for i, (b, x) in enumerate(zip(structure, _list(_field(obj, "G", where), _join(where, "G"), n, _PER_BLOCK))):
            at = f"{_join(where, 'G')}[{i}]"
            if x is None:  # G = 0, admissible for every block
                G.append(None)
            elif b.kind == "real":
                G.append(_complex_matrix(x, at, (b.rows, b.rows)))
            else:
                raise CertificateError(f"{at}: expected null for the {b.kind} block {b.name!r}")
        return cls(lo, hi, w0, value, tuple(scaling), D, tuple(G))

    @classmethod
    def from_interval(cls, interval, band=None) -> "DGInterval":
        """From a :class:`vvbench.mu.FrequencyInterval` whose certificate's ``info`` holds
        ``"scaling"`` (and ``"w0"``), clipped to ``band`` if given."""
        c = interval.certificate
        lo, hi = float(interval.lo), float(interval.hi)
        if band is not None:
            lo, hi = max(lo, float(band[0])), min(hi, float(band[1]))
        return cls(lo, hi, float(c.info.get("w0", math.nan)), float(interval.value),
                   tuple(_frozen(np.atleast_1d(np.asarray(x, float))) for x in c.info["scaling"]),
                   tuple(_frozen(np.asarray(d, complex)) for d in c.D),
                   tuple(None if g is None else _frozen(np.asarray(g, complex)) for g in c.G))

    def certificate(self, structure: BlockStructure, n_out: int, n_in: int):
        """The scalings as a :class:`vvbench.mu.Certificate` of kind ``"gain"`` (in the balanced coordinates)."""
        from vvbench.mu import Certificate

        return Certificate(structure, self.D, self.G, self.value, "gain", n_out, n_in,
                           info={"w0": self.w0, "scaling": list(self.scaling)})


@dataclass(frozen=True, eq=False)
class DGIntervals(CertificateRecord):
    """Kind ``"dg-intervals"``: D-G scalings on intervals covering ``band`` (module docstring).

    Attributes
    ----------
    value : float
        The largest interval value: the certified bound on the band.
    band : tuple of float
    n_out, n_in : int
        Performance channels of the LFR.
    structure : BlockStructure
    intervals : tuple of DGInterval
    """

    kind: ClassVar[str] = "dg-intervals"

    value: float
    band: tuple
    n_out: int
    n_in: int
    structure: BlockStructure
    intervals: tuple

    def to_json(self) -> dict:
        return {
            "kind": self.kind, "version": self.version, "value": self.value, "band": list(self.band),
            "n_out": self.n_out, "n_in": self.n_in,
            "structure": [{"name": b.name, "kind": b.kind, "rows": b.rows, "cols": b.cols} for b in self.structure],
            "intervals": [iv.to_json() for iv in self.intervals],
        }

    @classmethod
    def from_json(cls, obj) -> "DGIntervals":
        _header(cls, obj)
        value = _number(_field(obj, "value", ""), "value")
        band = _list(_field(obj, "band", ""), "band", 2)
        wmin, wmax = _number(band[0], "band[0]"), _number(band[1], "band[1]", finite=False)
        if not 0 <= wmin <= wmax:
            raise CertificateError(f"band: expected 0 <= wmin <= wmax, got [{wmin!r}, {wmax!r}]")
        n_out, n_in = _count(_field(obj, "n_out", ""), "n_out"), _count(_field(obj, "n_in", ""), "n_in")
        blocks = _list(_field(obj, "structure", ""), "structure")
        structure = BlockStructure(_block(b, f"structure[{i}]") for i, b in enumerate(blocks))
        intervals = tuple(DGInterval.from_json(iv, structure, f"intervals[{k}]")
                          for k, iv in enumerate(_list(_field(obj, "intervals", ""), "intervals")))
        return cls(value, (wmin, wmax), n_out, n_in, structure, intervals)

    @classmethod
    def from_intervals(cls, band, intervals, structure: BlockStructure, n_out: int, n_in: int) -> "DGIntervals":
        """The certificate of a complete band cover.

        Parameters
        ----------
        band : (float, float)
            The band covered; the intervals are clipped to it.
        intervals : sequence of vvbench.mu.FrequencyInterval
            Their certificates' ``info`` holds ``"scaling"`` and ``"w0"``.
        structure : BlockStructure
        n_out, n_in : int
        """
        ivs = tuple(DGInterval.from_interval(iv, band) for iv in intervals)
        value = max((iv.value for iv in ivs), default=math.inf)
        return cls(value, (float(band[0]), float(band[1])), int(n_out), int(n_in), structure, ivs)


# ----------------------------------------------------------------- dg-boxes ----

@dataclass(frozen=True, eq=False)
class DGSplit:
    """A split node of a ``"dg-boxes"`` tree: parameter ``split`` cut at ``at``.

    ``children`` are the parts below and above ``at``, each a :class:`DGSplit`
    or a leaf :class:`DGIntervals`.
    """

    split: str
    at: float
    children: tuple

    def to_json(self) -> dict:
        return {"split": self.split, "at": self.at, "children": [_node_json(c) for c in self.children]}


def _node_json(node) -> dict:
    return {"leaf": node.to_json()} if isinstance(node, DGIntervals) else node.to_json()


def _node(obj, where):
    if not isinstance(obj, Mapping):
        raise CertificateError(f"{where}: expected a JSON object, got {type(obj).__name__}")
    if "leaf" in obj:
        try:
            return DGIntervals.from_json(obj["leaf"])
        except CertificateError as exc:
            raise CertificateError(f"{where}.leaf.{exc}") from None
    name = _string(_field(obj, "split", where), _join(where, "split"))
    at = _number(_field(obj, "at", where), _join(where, "at"))
    children = _list(_field(obj, "children", where), _join(where, "children"), 2)
    return DGSplit(name, at, tuple(_node(c, f"{where}.children[{i}]") for i, c in enumerate(children)))


@dataclass(frozen=True, eq=False)
class DGBoxes(CertificateRecord):
    """Kind ``"dg-boxes"``: a split tree of the parameter box, a :class:`DGIntervals` on every leaf.

    Attributes
    ----------
    value : float
        The bound certified on the whole box (at least every leaf's value).
    tree : DGSplit or DGIntervals
    """

    kind: ClassVar[str] = "dg-boxes"

    value: float
    tree: Any

    def to_json(self) -> dict:
        return {"kind": self.kind, "version": self.version, "value": self.value, "tree": _node_json(self.tree)}

    @classmethod
    def from_json(cls, obj) -> "DGBoxes":
        _header(cls, obj)
        return cls(_number(_field(obj, "value", ""), "value"), _node(_field(obj, "tree", ""), "tree"))

    @classmethod
    def from_split_tree(cls, value: float, node) -> "DGBoxes":
        """From a split tree: a :class:`vvbench.lft.Box` tree whose leaves hold
        ``data["certificate"]``, or a tree of dicts (a split node has ``"split"``, ``"at"`` and two
        ``"children"``, a leaf ``"certificate"``); a leaf's certificate is a :class:`DGIntervals`
        or its JSON."""
        from vvbench.lft import Box

        def build(n):
            if isinstance(n, Box):
                if n.children:
                    return DGSplit(n.names[n.split], float(n.at), tuple(build(c) for c in n.children))
                c = n.data["certificate"]
                return c if isinstance(c, DGIntervals) else DGIntervals.from_json(c)
            if "children" in n:
                return DGSplit(str(n["split"]), float(n["at"]), tuple(build(c) for c in n["children"]))
            c = n["certificate"]
            return c if isinstance(c, DGIntervals) else DGIntervals.from_json(c)

        return cls(float(value), build(node))

    def boxes(self, ranges: Mapping[str, tuple]) -> Iterator[tuple[dict, DGIntervals]]:
        """``(ranges, leaf)`` of every leaf, the boxes rebuilt from ``ranges`` (the full box) and
        the split points, left to right.

        Raises
        ------
        CertificateError
            A split names a parameter not in ``ranges`` or a point not strictly inside its range.
        """
        stack = [(self.tree, dict(ranges), "tree")]
        while stack:
            node, box, where = stack.pop()
            if isinstance(node, DGIntervals):
                yield box, node
                continue
            if node.split not in box:
                raise CertificateError(f"{where}.split: expected one of {sorted(box)}, got {node.split!r}")
            lo, hi = box[node.split]
            if not lo < node.at < hi:
                raise CertificateError(f"{where}.at: expected a point strictly inside {node.split} "
                                       f"[{lo!r}, {hi!r}], got {node.at!r}")
            stack += [(node.children[1], dict(box, **{node.split: (node.at, hi)}), f"{where}.children[1]"),
                      (node.children[0], dict(box, **{node.split: (lo, node.at)}), f"{where}.children[0]")]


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


KINDS = {c.kind: c for c in (DGIntervals, DGBoxes, ProbBoxes)}


def load_certificate(obj) -> CertificateRecord:
    """The typed certificate of ``obj`` (a certificate's JSON dict), by its ``"kind"``.

    Raises
    ------
    CertificateError
        ``obj`` is not a dict with a known ``kind``, or not of that kind's format.
    """
    if isinstance(obj, CertificateRecord):
        return obj
    kind = _field(obj, "kind", "")
    if kind not in KINDS:
        raise CertificateError(f"kind: expected one of {sorted(KINDS)}, got {kind!r}")
    return KINDS[kind].from_json(obj)
