"""The D-G certificates: scalings on frequency intervals (``dg-intervals``) and split trees of boxes (``dg-boxes``)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar, Iterator, Mapping

import numpy as np

from vvbench.lft.structure import Block, BlockStructure

from .base import (_PER_BLOCK, CertificateError, CertificateRecord, _block, _complex_json,
                   _complex_matrix, _count, _field, _frozen, _header, _join, _list, _number, _string)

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
    frequency : FrequencyBlocks or None
        None for scalings of ``M(jw)`` itself, proved on the interval through the
        Hamiltonian test.  Otherwise the frequency is a repeated real parameter of the
        interval (:mod:`vvbench.mu.frequency`): ``scaling``, ``D`` and ``G`` are those of
        the augmented structure (the frequency blocks first, of sizes
        ``frequency.groups``, then the blocks of the certificate), at the constant matrix
        ``M_w`` built in the state basis ``frequency.basis`` from ``w0 = (lo + hi) / 2``
        and ``h = (hi - lo) / 2``; the interval is finite.
    """

    lo: float
    hi: float
    w0: float
    value: float
    scaling: tuple
    D: tuple
    G: tuple
    frequency: Any = None

    def to_json(self) -> dict:
        out = {
            "lo": self.lo, "hi": self.hi, "w0": self.w0, "value": self.value,
            "scaling": [float(x[0]) if x.size == 1 else x.tolist() for x in self.scaling],
            "D": [_complex_json(d) for d in self.D],
            "G": [None if g is None else _complex_json(g) for g in self.G],
        }
        if self.frequency is not None:
            out["frequency"] = {"groups": list(self.frequency.groups), "basis": _complex_json(self.frequency.basis)}
        return out

    @classmethod
    def from_json(cls, obj, structure: BlockStructure, where: str = "interval") -> "DGInterval":
        """Read one interval of a certificate of ``structure``; see :class:`DGIntervals`."""
        lo = _number(_field(obj, "lo", where), _join(where, "lo"))
        hi = _number(_field(obj, "hi", where), _join(where, "hi"), finite=False)
        if not lo <= hi:
            raise CertificateError(f"{where}: expected lo <= hi, got [{lo!r}, {hi!r}]")
        w0 = _number(_field(obj, "w0", where), _join(where, "w0"), finite=False)
        value = _number(_field(obj, "value", where), _join(where, "value"))
        frequency = None
        if isinstance(obj, Mapping) and obj.get("frequency") is not None:
            frequency = FrequencyBlocks.from_json(obj["frequency"], _join(where, "frequency"))
            if not (math.isfinite(hi) and lo < hi):
                raise CertificateError(f"{where}: a frequency-parameter interval needs finite lo < hi, "
                                       f"got [{lo!r}, {hi!r}]")
            structure = frequency.structure(structure)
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
        return cls(lo, hi, w0, value, tuple(scaling), D, tuple(G), frequency)

    @classmethod
    def from_interval(cls, interval, band=None) -> "DGInterval":
        """From a :class:`vvbench.mu.FrequencyInterval` whose certificate's ``info`` holds
        ``"scaling"`` (and ``"w0"``), clipped to ``band`` if given."""
        c = interval.certificate
        lo, hi = float(interval.lo), float(interval.hi)
        if band is not None:
            lo, hi = max(lo, float(band[0])), min(hi, float(band[1]))
        fb = c.info.get("frequency")
        if fb is not None:
            # the scalings hold for the interval they were built on (its middle and half-width
            # define the matrix), so it is kept whole; it may reach past the band
            lo, hi = float(interval.lo), float(interval.hi)
        return cls(lo, hi, float(c.info.get("w0", math.nan)), float(interval.value),
                   tuple(_frozen(np.atleast_1d(np.asarray(x, float))) for x in c.info["scaling"]),
                   tuple(_frozen(np.asarray(d, complex)) for d in c.D),
                   tuple(None if g is None else _frozen(np.asarray(g, complex)) for g in c.G),
                   fb)


def frequency_structure(structure: BlockStructure, groups) -> BlockStructure:
    """``structure`` with the frequency blocks in front: a real block ``frequency#k`` of size ``groups[k]`` each."""
    return BlockStructure([Block(f"frequency#{k}", "real", int(g)) for k, g in enumerate(groups)] + list(structure))


@dataclass(frozen=True, eq=False)
class FrequencyBlocks:
    """The frequency blocks of a frequency-parameter interval (:class:`DGInterval`).

    Attributes
    ----------
    basis : ndarray
        ``(n, n)`` complex, invertible: the state basis ``T`` the frequency blocks refer to.
    groups : tuple of int
        Sizes of the frequency blocks, in ``T``'s column order; they sum to ``n``.
    """

    basis: np.ndarray
    groups: tuple

    def structure(self, structure: BlockStructure) -> BlockStructure:
        """The augmented structure: a real block ``frequency#k`` of size ``groups[k]`` each, then ``structure``."""
        return frequency_structure(structure, self.groups)

    @classmethod
    def from_json(cls, obj, where: str = "frequency") -> "FrequencyBlocks":
        groups = _list(_field(obj, "groups", where), _join(where, "groups"))
        groups = tuple(_count(g, f"{_join(where, 'groups')}[{i}]") for i, g in enumerate(groups))
        if not groups or min(groups) < 1:
            raise CertificateError(f"{_join(where, 'groups')}: expected positive block sizes, got {list(groups)}")
        n = sum(groups)
        basis = _complex_matrix(_field(obj, "basis", where), _join(where, "basis"), (n, n), hermitian=False)
        return cls(_frozen(basis), groups)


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
    #: Points of each interval (fractions of it), besides its middle and the band's ends, at which
    #: the LMI passes an eigenvalue test with a rounding margin: what the writer makes sure of
    #: (:meth:`vvbench.mu.Sweeper.interval`) and a checker re-tests.
    samples: ClassVar[tuple[float, ...]] = (0.02, 0.25, 0.5, 0.75, 0.98)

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
    or a leaf :class:`DGIntervals`.  ``shared`` (an H2 bound only) is an
    :class:`vvbench.certificates.H2Cover` of this node's box whose pieces
    every leaf below it also uses: a leaf's pieces and its ancestors'
    together cover ``[0, inf]``, each proved on its own node's box, which
    contains the leaf.
    """

    split: str
    at: float
    children: tuple
    shared: Any = None

    def to_json(self) -> dict:
        out = {"split": self.split, "at": self.at, "children": [_node_json(c) for c in self.children]}
        if self.shared is not None:
            out["shared"] = self.shared.to_json()
        return out


def _node_json(node) -> dict:
    return node.to_json() if isinstance(node, DGSplit) else {"leaf": node.to_json()}


def _leaf(obj):
    """A leaf's certificate: ``"dg-intervals"``, or ``"h2-cover"`` or ``"h2-dissipation"`` (a worst-case
    H2 bound of the box)."""
    from .h2 import H2Cover, H2Dissipation

    if isinstance(obj, (DGIntervals, H2Cover, H2Dissipation)):
        return obj
    kind = obj.get("kind") if isinstance(obj, Mapping) else None
    reader = {H2Cover.kind: H2Cover, H2Dissipation.kind: H2Dissipation}.get(kind, DGIntervals)
    return reader.from_json(obj)


def _node(obj, where):
    if not isinstance(obj, Mapping):
        raise CertificateError(f"{where}: expected a JSON object, got {type(obj).__name__}")
    if "leaf" in obj:
        try:
            return _leaf(obj["leaf"])
        except CertificateError as exc:
            raise CertificateError(f"{where}.leaf.{exc}") from None
    name = _string(_field(obj, "split", where), _join(where, "split"))
    at = _number(_field(obj, "at", where), _join(where, "at"))
    children = _list(_field(obj, "children", where), _join(where, "children"), 2)
    shared = obj.get("shared")
    if shared is not None:
        from .h2 import H2Cover

        if not (isinstance(shared, Mapping) and shared.get("kind") == H2Cover.kind):
            raise CertificateError(f"{_join(where, 'shared')}: expected an \"h2-cover\" certificate")
        try:
            shared = H2Cover.from_json(shared)
        except CertificateError as exc:
            raise CertificateError(f"{where}.shared.{exc}") from None
    return DGSplit(name, at, tuple(_node(c, f"{where}.children[{i}]") for i, c in enumerate(children)), shared)


@dataclass(frozen=True, eq=False)
class DGBoxes(CertificateRecord):
    """Kind ``"dg-boxes"``: a split tree of the parameter box, a :class:`DGIntervals` (or, for an H2
    bound, a :class:`vvbench.certificates.H2Cover` or :class:`vvbench.certificates.H2Dissipation`)
    on every leaf.

    For an H2 bound a split node may hold ``"shared"`` pieces (:class:`DGSplit`): a
    leaf's ``"h2-cover"`` then need only cover, with its ancestors' shared pieces, ``[0, inf]``.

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
        """From a :class:`vvbench.lft.Box` split tree whose leaves hold ``data["certificate"]``
        (a :class:`DGIntervals` or its JSON), split nodes optionally ``data["shared"]`` (an
        :class:`vvbench.certificates.H2Cover` or its JSON)."""
        from .h2 import H2Cover

        def build(n):
            if n.children:
                shared = n.data.get("shared")
                if shared is not None and not isinstance(shared, H2Cover):
                    shared = H2Cover.from_json(shared)  # an "h2-cover" only, as when read from JSON
                return DGSplit(n.names[n.split], float(n.at), tuple(build(c) for c in n.children), shared)
            return _leaf(n.data["certificate"])

        return cls(float(value), build(node))

    def boxes(self, ranges: Mapping[str, tuple]) -> Iterator[tuple[dict, DGIntervals]]:
        """``(ranges, leaf)`` of every leaf, the boxes rebuilt from ``ranges`` (the full box) and
        the split points, left to right.

        Raises
        ------
        CertificateError
            A split names a parameter not in ``ranges`` or a point not strictly inside its range.
        """
        for box, leaf, _ in self.paths(ranges):
            yield box, leaf

    def paths(self, ranges: Mapping[str, tuple]) -> Iterator[tuple[dict, Any, tuple]]:
        """``(ranges, leaf, shared)`` of every leaf, as :meth:`boxes`, with ``shared`` the
        ``(ranges, H2Cover)`` of its ancestors that have :attr:`DGSplit.shared` pieces, root first."""
        stack = [(self.tree, dict(ranges), "tree", ())]
        while stack:
            node, box, where, above = stack.pop()
            if not isinstance(node, DGSplit):
                yield box, node, above
                continue
            if node.shared is not None:
                above = above + ((box, node.shared),)
            if node.split not in box:
                raise CertificateError(f"{where}.split: expected one of {sorted(box)}, got {node.split!r}")
            lo, hi = box[node.split]
            if not lo < node.at < hi:
                raise CertificateError(f"{where}.at: expected a point strictly inside {node.split} "
                                       f"[{lo!r}, {hi!r}], got {node.at!r}")
            stack += [(node.children[1], dict(box, **{node.split: (node.at, hi)}), f"{where}.children[1]", above),
                      (node.children[0], dict(box, **{node.split: (lo, node.at)}), f"{where}.children[0]", above)]
