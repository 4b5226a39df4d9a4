"""Boxes of the parameter space and their binary split trees.

A :class:`Box` is an axis-aligned box of named real parameters, in physical
units, and a node of a binary split tree: :meth:`Box.halve` cuts a leaf in
two along one parameter and keeps the two parts as its children, so the
leaves of a tree always tile its root exactly (no gap, no overlap), and a
tree is rebuilt by anyone from the root and the split points alone.  That is
how the branch-and-bound analyses (of mu, Ferreres, *A practical approach to
robustness analysis with aeronautical applications*, 1999, ch. 6; of the
probability of violation, Thai, Roos & Biannic, ACC 2019) partition the
box, and how their certificates state the partition
(:class:`vvbench.certificates.DGBoxes`).

:meth:`Box.restrict` gives the exact LFR of the system over the box
(:meth:`vvbench.LFR.restrict`).  What an analyzer learns of a box (a bound,
a certificate, a status) goes in :attr:`Box.data`, or in the fields of a
subclass, which :meth:`Box.child` passes on to the parts.

>>> import vvbench
>>> root = Box.from_parameters(vvbench.problem("req1").parameters)
>>> left, right = root.halve("mB")
>>> left.ranges()["mB"], right.ranges()["mB"]
((800.0, 1000.0), (1000.0, 1200.0))
>>> [leaf is left for leaf in root.leaves()]
[True, False]
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Sequence

import numpy as np


class Box:
    """An axis-aligned box of named parameters, a node of a binary split tree.

    Parameters
    ----------
    names : sequence of str
        The parameters, in the order of ``lo`` and ``hi``.
    lo, hi : array_like
        Lower and upper ends per parameter (physical units), ``lo <= hi``.

    Attributes
    ----------
    split : int or None
        Index of the parameter this node was halved along (None for a leaf).
    at : float or None
        Where it was cut.
    children : list of Box
        The two parts (empty for a leaf).
    data : dict
        What an analyzer knows of the box; not copied to the children.
    """

    def __init__(self, names: Sequence[str], lo, hi):
        self.names = tuple(names)
        self.lo = np.array(lo, dtype=float).reshape(-1)
        self.hi = np.array(hi, dtype=float).reshape(-1)
        if not (len(self.names) == self.lo.size == self.hi.size):
            raise ValueError(f"a box needs one (lo, hi) per parameter: {len(self.names)} names, "
                             f"{self.lo.size} lower and {self.hi.size} upper ends")
        bad = [n for n, a, b in zip(self.names, self.lo, self.hi) if not (math.isfinite(a) and math.isfinite(b)
                                                                        and a <= b)]
        if bad:
            raise ValueError(f"box range of {bad[0]!r} must be finite with lo <= hi, got "
                             f"[{self.lo[self.names.index(bad[0])]}, {self.hi[self.names.index(bad[0])]}]")
        self.split: int | None = None
        self.at: float | None = None
        self.children: list[Box] = []
        self.data: dict = {}

    # ------------------------------------------------------------ construction
    @classmethod
    def from_parameters(cls, parameters: Iterable, **kw) -> Box:
        """The whole box of :class:`vvbench.Parameter` s (their ``low``, ``high``)."""
        ps = list(parameters)
        return cls([p.name for p in ps], [p.low for p in ps], [p.high for p in ps], **kw)

    @classmethod
    def from_ranges(cls, ranges: dict, **kw) -> Box:
        """A box from ``{name: (lo, hi)}``."""
        return cls(list(ranges), [r[0] for r in ranges.values()], [r[1] for r in ranges.values()], **kw)

    def child(self, lo: np.ndarray, hi: np.ndarray) -> Box:
        """A part of this box with ends ``lo``, ``hi``: what :meth:`halve` builds.

        Subclasses that carry knowledge inherited by the parts (a proof that
        holds on every sub-box) override it.
        """
        return type(self)(self.names, lo, hi)

    # ------------------------------------------------------------ geometry
    def ranges(self) -> dict[str, tuple[float, float]]:
        """``{name: (lo, hi)}``, as :meth:`vvbench.LFR.restrict` takes them."""
        return {n: (float(a), float(b)) for n, a, b in zip(self.names, self.lo, self.hi)}

    @property
    def centre(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @property
    def widths(self) -> np.ndarray:
        return self.hi - self.lo

    def index(self, axis: int | str) -> int:
        """The position of parameter ``axis`` (a name or an index)."""
        if isinstance(axis, str):
            if axis not in self.names:
                raise ValueError(f"no parameter {axis!r} in this box; it has {list(self.names)}")
            return self.names.index(axis)
        j = int(axis)
        if not 0 <= j < len(self.names):
            raise ValueError(f"axis {axis} out of range for a box of {len(self.names)} parameters")
        return j

    def contains(self, X) -> np.ndarray:
        """Whether each row of ``X`` (physical points) lies in the closed box."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        return np.all((X >= self.lo) & (X <= self.hi), axis=1)

    def vertices(self, max_count: int | None = None, rng: np.random.Generator | None = None) -> np.ndarray:
        """The box's vertices (rows, physical): all ``2^n`` of them, or ``max_count`` drawn at random.

        Drawn with replacement by ``rng`` when ``2^n > max_count``.
        """
        n = len(self.names)
        if max_count is None or 2**n <= max_count:
            U = ((np.arange(2**n)[:, None] >> np.arange(n)) & 1).astype(float)
        else:
            if rng is None:
                raise ValueError(f"{2**n} vertices exceed max_count={max_count}: a random generator is needed")
            U = rng.integers(0, 2, size=(max_count, n)).astype(float)
        return self.lo + U * (self.hi - self.lo)

    def restrict(self, lfr):
        """The exact LFR of ``lfr`` over this box (:meth:`vvbench.LFR.restrict`)."""
        return lfr.restrict(self.ranges())

    # ------------------------------------------------------------ the tree
    def halve(self, axis: int | str, at: float | None = None) -> list[Box]:
        """Split this leaf in two along ``axis`` (at its middle unless ``at``); return the two parts."""
        if self.children:
            raise ValueError("only a leaf can be split: this box was split already")
        j = self.index(axis)
        at = 0.5 * (self.lo[j] + self.hi[j]) if at is None else float(at)
        if not self.lo[j] <= at <= self.hi[j]:
            raise ValueError(f"split point {at} of {self.names[j]!r} outside [{self.lo[j]}, {self.hi[j]}]")
        lo_hi, hi_lo = self.hi.copy(), self.lo.copy()
        lo_hi[j], hi_lo[j] = at, at
        self.split, self.at = j, at
        self.children = [self.child(self.lo.copy(), lo_hi), self.child(hi_lo, self.hi.copy())]
        return self.children

    def partition(self, axes: Iterable[int | str], depth: int) -> Box:
        """Halve every leaf along each of ``axes``, ``depth`` times: ``2^(depth len(axes))`` leaves."""
        axes = list(axes)
        for _ in range(depth):
            for a in axes:
                for leaf in list(self.leaves()):
                    leaf.halve(a)
        return self

    def leaves(self) -> Iterator[Box]:
        """The leaves under this node, left to right."""
        if self.children:
            for c in self.children:
                yield from c.leaves()
        else:
            yield self

    def __repr__(self) -> str:
        inner = ", ".join(f"{n}=[{a:.6g}, {b:.6g}]" for n, a, b in zip(self.names, self.lo, self.hi))
        return f"{type(self).__name__}({inner})"
